//! The command line, end to end: every test runs the `bspc` binary. The helpers
//! they share are here.

mod arguments;
mod bench;
mod commands;
mod grid_files;
mod json;
mod measure;
mod mem;

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs `bspc` with `args`.
pub fn bspc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bspc")).args(args).output().expect("bspc runs")
}

/// What a run printed, standard output then standard error.
pub fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// A fresh, empty folder under the target directory.
pub fn tempdir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("bspc-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
