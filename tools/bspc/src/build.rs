//! `bspc build`: compile a scene into a `.bsp` file (`format/SPEC.md`).

use crate::info::print_sections;
use crate::options::{BuildArgs, Outcome, describe, load_scene};
use clap::{Args as ClapArgs, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use ropebsp::build::median::{self, MedianOptions};
use ropebsp::build::{Termination, ropes::add_ropes, sah, stats::TreeStats};
use ropebsp::file::{self, Contents};
use ropebsp::layout::BuildRecord;
use ropebsp::view::RopeMode;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};

/// Arguments of `bspc build`.
#[derive(ClapArgs)]
pub struct Args {
    /// The scene: a .nff or .obj file, or a built-in generator such as spd:balls:4.
    scene: String,
    /// The file to write.
    #[arg(short, long)]
    output: PathBuf,
    /// How to choose the splitting planes.
    #[arg(long, value_enum, default_value = "sah")]
    method: Method,
    /// What to link the leaves with: nothing, ropes, or rope trees.
    #[arg(long, value_enum, default_value = "trees")]
    ropes: RopeArg,
    /// When a node becomes a leaf.
    #[arg(long, value_enum, default_value = "auto")]
    termination: OneTermination,
    /// Say nothing while working.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    build: BuildArgs,
}

/// The construction methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Method {
    /// The surface-area heuristic (method B of the paper).
    Sah,
    /// Kaplan's spatial median (method A).
    Median,
}

/// The rope kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum RopeArg {
    /// No ropes: stack traversal only.
    None,
    /// Ropes to the neighbour nodes.
    Ropes,
    /// Rope trees.
    Trees,
}

/// One termination mode.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum OneTermination {
    /// Maximum depth 18; at most 2 primitives make a leaf (the paper's).
    Paper,
    /// The cost alone decides; depth bound 8 + 1.3 log2 N.
    Auto,
}

pub fn run(a: Args) -> Outcome {
    a.build.init_threads()?;
    let (scene, load_s) = stage(a.quiet, "loading the scene", || load_scene(&a.scene));
    let scene = scene?;
    println!("{}", describe(&scene));
    let termination = match a.termination {
        OneTermination::Paper => Termination::Paper,
        OneTermination::Auto => Termination::Auto,
    };
    let opts = a.build.sah(termination);
    let tool = concat!("bspc ", env!("CARGO_PKG_VERSION"));
    let (built, build_s) = stage(a.quiet, "building the tree", || match a.method {
        Method::Sah => (sah::build(&scene.view(), &opts), BuildRecord::sah(&opts, scene.len(), tool)),
        Method::Median => {
            let m = MedianOptions::default();
            (median::build(&scene.view(), &m), BuildRecord::median(&m, scene.len(), tool))
        }
    });
    let (mut bsp, record) = built;
    let mode = match a.ropes {
        RopeArg::None => RopeMode::None,
        RopeArg::Ropes => RopeMode::Ropes,
        RopeArg::Trees => RopeMode::Trees,
    };
    let ((), ropes_s) = stage(a.quiet, "adding ropes", || add_ropes(&mut bsp, mode));
    let (written, write_s) =
        stage(a.quiet, "writing", || file::write(&a.output, &Contents::of_tree(&scene, &bsp, &record)));
    written?;
    let f = file::open(&a.output)?;
    let s = TreeStats::of_view(&f.tree().ok_or("the file written holds no tree")?, scene.len(), &opts.cost);
    println!(
        "tree: {} nodes ({} interior), {} leaves ({} empty), depth {}, {} references ({:.3} per primitive), {mode:?} ropes",
        s.nodes,
        s.nodes - s.leaves,
        s.leaves,
        s.empty_leaves,
        s.depth,
        s.refs,
        s.refs_per_primitive()
    );
    println!(
        "time: load {:.1} ms, build {:.1} ms, ropes {:.1} ms, write {:.1} ms",
        load_s * 1e3,
        build_s * 1e3,
        ropes_s * 1e3,
        write_s * 1e3
    );
    let bytes = f.bytes().len();
    println!(
        "{}: {bytes} bytes, {:.1} bytes per primitive",
        a.output.display(),
        bytes as f64 / scene.len().max(1) as f64
    );
    print_sections(&f);
    Ok(ExitCode::SUCCESS)
}

/// Runs `f`, with a spinner on stderr if it takes longer than a moment (and
/// stderr is a terminal, and not `quiet`); returns its result and the seconds taken.
fn stage<T>(quiet: bool, message: &str, f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let (done, wait) = mpsc::channel::<()>();
    let out = std::thread::scope(|s| {
        if !quiet && std::io::stderr().is_terminal() {
            s.spawn(move || {
                if let Err(RecvTimeoutError::Timeout) = wait.recv_timeout(Duration::from_millis(300)) {
                    let pb = ProgressBar::new_spinner();
                    if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} {elapsed}") {
                        pb.set_style(style);
                    }
                    pb.set_message(message.to_string());
                    pb.enable_steady_tick(Duration::from_millis(120));
                    let _ = wait.recv();
                    pb.finish_and_clear();
                }
            });
        }
        let out = f();
        drop(done);
        out
    });
    (out, t.elapsed().as_secs_f64())
}
