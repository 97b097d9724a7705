//! `bspc`: build, check, inspect and benchmark ropebsp BSP trees.

mod build;
mod check;
mod info;
mod options;
mod stats;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Build, check, inspect and benchmark BSP trees with rope trees.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build a tree for a scene and write it to a .bsp file.
    Build(build::Args),
    /// Describe a .bsp file: header, build record, sections, tree; --verify checks it.
    Info(info::Args),
    /// Build the tree in memory and compare every traversal with brute force.
    Check(check::Args),
    /// Print the tree's numbers: nodes, leaves, depth, references, ropes, bytes.
    Stats(stats::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Build(a) => build::run(a),
        Command::Info(a) => info::run(a),
        Command::Check(a) => check::run(a),
        Command::Stats(a) => stats::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("bspc: {e}");
            ExitCode::from(2)
        }
    }
}
