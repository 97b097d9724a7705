//! `bspc`: build, check, inspect and benchmark ropebsp BSP trees.

mod check;
mod methods;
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
    /// Build the tree in memory and compare every traversal with brute force.
    Check(check::Args),
    /// Print the tree's numbers: nodes, leaves, depth, references, ropes, bytes.
    Stats(stats::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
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
