//! `bspc`: build, check, inspect and benchmark ropebsp BSP trees.

mod alloc;
mod bench;
mod build;
mod check;
mod info;
mod json;
mod measure;
mod mem;
mod options;
mod render;
mod source;
mod stats;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// What the help of the commands that read `.bsp` files says about their mapping.
const MAPPED: &str = "A .bsp file is memory-mapped, not copied: replace one by writing a new file \
    and renaming it over the old, as `bspc build` does. A file truncated or rewritten in place while a \
    command reads it kills that command with SIGBUS.";

#[global_allocator]
static ALLOCATOR: alloc::Counting = alloc::Counting;

/// Build, check, inspect and benchmark BSP trees with rope trees.
#[derive(Parser)]
#[command(version, about, after_help = MAPPED)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build a tree or a grid for a scene and write it to a .bsp file.
    Build(build::Args),
    /// Describe a .bsp file: header, build record, sections, tree; --verify checks it.
    #[command(after_help = MAPPED)]
    Info(info::Args),
    /// Build the tree in memory and compare every traversal with brute force.
    #[command(after_help = MAPPED)]
    Check(check::Args),
    /// Print the tree's numbers: nodes, leaves, depth, references, ropes, bytes.
    #[command(after_help = MAPPED)]
    Stats(stats::Args),
    /// Measure our traversals against the baselines on the same rays.
    Bench(bench::Args),
    /// The memory footprint of every structure, array by array, beside the baselines.
    #[command(after_help = MAPPED)]
    Mem(mem::Args),
    /// Render by the SPD rules to a PNG, or a heatmap of the traversal's work.
    Render(render::Args),
    /// The <Λ,Δ> measure of Table 2 per scene and method, beside the paper's.
    Measure(measure::Args),
}

fn main() -> ExitCode {
    // Die quietly on a closed pipe (`bspc info f.bsp | head`), as Unix tools do,
    // instead of panicking in `println!`.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE at startup, before any
    // thread exists, has no preconditions.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Build(a) => build::run(a),
        Command::Info(a) => info::run(a),
        Command::Check(a) => check::run(a),
        Command::Stats(a) => stats::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Mem(a) => mem::run(a),
        Command::Render(a) => render::run(a),
        Command::Measure(a) => measure::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("bspc: {e}");
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;

    /// Every subcommand's arguments are well formed: no two share a name.
    #[test]
    fn the_command_line_is_well_formed() {
        Cli::command().debug_assert();
    }
}
