//! `bspc build`: compile a scene into a `.bsp` file (`format/SPEC.md`): a BSP tree
//! with ropes or rope trees, or a uniform grid.

use crate::info::{describe_tree, print_sections};
use crate::options::{
    BuildArgs, GridArgs, OneTermination, Outcome, check_output, check_sources, describe, describe_grid,
    load_scene, open_bsp, per_primitive, usage_error,
};
use clap::{Args as ClapArgs, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use ropebsp::build::clean::{clean_bsp, clean_grid};
use ropebsp::build::grid::DEFAULT_DENSITY;
use ropebsp::build::median::{self, MedianOptions};
use ropebsp::build::{ropes::set_ropes, sah, stats::TreeStats};
use ropebsp::file::{self, BspFile, Contents, FileError};
use ropebsp::layout::BuildRecord;
use ropebsp::method::{ChosenGrid, GridChoice};
use ropebsp::scene::Scene;
use ropebsp::view::RopeMode;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};

/// Arguments of `bspc build`.
#[derive(ClapArgs)]
pub struct Args {
    /// The scene: a .nff or .obj file, or a built-in generator such as spd:balls:4.
    scene: String,
    /// The file to write, replaced atomically: written beside it under a temporary
    /// name, then renamed over it. A symbolic link is followed: the file it points
    /// to is replaced and the link kept. A folder, a device or a pipe is refused,
    /// and so is any file the scene is read from.
    #[arg(short, long)]
    output: PathBuf,
    /// What to build: a tree by the SAH or the spatial median, or a uniform grid.
    #[arg(long, value_enum, default_value = "sah")]
    structure: StructureArg,
    /// Trees: what to link the leaves with [default: trees].
    #[arg(long, value_enum)]
    ropes: Option<RopeArg>,
    /// SAH trees: when a node becomes a leaf [default: auto].
    #[arg(long, value_enum)]
    termination: Option<OneTermination>,
    /// Remove from every leaf or grid cell the primitives that do not meet it
    /// (cleaning up, section 5).
    #[arg(long)]
    clean: bool,
    /// Trees: leave out the triangle blocks (section kind 8, 36 bytes per
    /// reference), from which the traversals test a leaf's triangles eight at a
    /// time; the file is then traced one primitive at a time.
    #[arg(long)]
    no_triangle_blocks: bool,
    #[command(flatten)]
    grid: GridFlags,
    /// Show no progress while working; the summary is printed all the same.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    build: BuildArgs,
}

/// The resolution of `--structure grid`.
#[derive(ClapArgs)]
struct GridFlags {
    #[command(flatten)]
    grid: GridArgs,
    /// Grid: the density of K = 1, 2, 4 … 32 whose traversal of the scene's 65 × 65
    /// eye rays takes the fewest counted cell steps and intersection tests, weighed
    /// by the automatic termination's costs (the same grid on every run).
    #[arg(long, conflicts_with_all = ["grid_density", "grid_res"])]
    grid_best: bool,
}

impl GridFlags {
    /// The first grid flag given, by name.
    fn given(&self) -> Option<&'static str> {
        self.grid.given().or(self.grid_best.then_some("--grid-best"))
    }

    fn choice(&self) -> GridChoice {
        let otherwise =
            if self.grid_best { GridChoice::LeastCost } else { GridChoice::Density(DEFAULT_DENSITY) };
        self.grid.choice(otherwise)
    }
}

/// The structures `build` makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum StructureArg {
    /// The surface-area heuristic (method B of the paper).
    Sah,
    /// Kaplan's spatial median (method A).
    Median,
    /// A uniform grid (method G), traversed by the 3D-DDA.
    Grid,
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

/// The name of a structure on the command line.
fn structure_flag(m: StructureArg) -> String {
    format!("--structure {}", m.to_possible_value().map_or("?".into(), |v| v.get_name().to_string()))
}

pub fn run(a: Args) -> Outcome {
    refuse_misplaced_flags(&a);
    check_output("build", &a.scene, &a.output);
    a.build.init_threads()?;
    let (scene, load_s) = stage(a.quiet, "loading the scene", || load_scene(&a.scene));
    let scene = scene?;
    check_sources("build", &scene, &a.output);
    println!("{}", describe(&scene.name, &scene.view()));
    let built =
        if a.structure == StructureArg::Grid { build_grid(&a, &scene)? } else { build_tree(&a, &scene)? };
    let times: Vec<String> = [("load", load_s)]
        .into_iter()
        .chain(built.times)
        .map(|(stage, s)| format!("{stage} {:.1} ms", s * 1e3))
        .collect();
    println!("time: {}", times.join(", "));
    let bytes = built.file.bytes().len();
    println!(
        "{}: {bytes} bytes, {} bytes per primitive",
        a.output.display(),
        per_primitive(bytes, scene.len())
    );
    print_sections(&built.file);
    Ok(ExitCode::SUCCESS)
}

/// Exits with a usage error when a flag is given to a structure it does not apply to.
fn refuse_misplaced_flags(a: &Args) {
    use StructureArg::{Grid, Median, Sah};
    let (t, grid) = (&a.build.tree, a.grid.given());
    let flags: [(&str, bool, &[StructureArg], &str); 6] = [
        ("--ropes", a.ropes.is_some(), &[Sah, Median], "trees"),
        ("--no-triangle-blocks", a.no_triangle_blocks, &[Sah, Median], "trees"),
        ("--termination", a.termination.is_some(), &[Sah], "--structure sah"),
        ("--splits", t.splits.is_some(), &[Sah], "--structure sah"),
        ("a --cost-* flag", t.cost_given(), &[Sah], "--structure sah"),
        (grid.unwrap_or_default(), grid.is_some(), &[Grid], "--structure grid"),
    ];
    if let Some((flag, _, _, to)) =
        flags.iter().find(|(_, given, to, _)| *given && !to.contains(&a.structure))
    {
        usage_error("build", format!("{flag} applies to {to}, not to {}", structure_flag(a.structure)));
    }
}

/// The file written, and the seconds each stage took.
struct Built {
    file: BspFile,
    times: Vec<(&'static str, f64)>,
}

/// The name and version of this tool, for the build record.
const TOOL: &str = concat!("bspc ", env!("CARGO_PKG_VERSION"));

fn build_tree(a: &Args, scene: &Scene) -> Result<Built, Box<dyn std::error::Error>> {
    let termination = a.termination.unwrap_or(OneTermination::Auto).mode();
    let opts = a.build.sah(termination);
    let (built, build_s) = stage(a.quiet, "building the tree", || {
        if a.structure == StructureArg::Median {
            let m = MedianOptions::default();
            (median::build(&scene.geometry.view(), &m), BuildRecord::median(&m, scene.len(), TOOL))
        } else {
            (sah::build(&scene.geometry.view(), &opts), BuildRecord::sah(&opts, scene.len(), TOOL))
        }
    });
    let (mut bsp, record) = built;
    let mode = match a.ropes.unwrap_or(RopeArg::Trees) {
        RopeArg::None => RopeMode::None,
        RopeArg::Ropes => RopeMode::Ropes,
        RopeArg::Trees => RopeMode::Trees,
    };
    let ropes = if a.clean { "clean and ropes" } else { "ropes" };
    let (removed, ropes_s) = stage(a.quiet, "adding ropes", || {
        let removed = a.clean.then(|| clean_bsp(&mut bsp, &scene.geometry.view()));
        set_ropes(&mut bsp, mode);
        if !a.no_triangle_blocks {
            bsp.add_triangle_blocks(&scene.geometry.triangles);
        }
        removed
    });
    let (written, write_s) = stage(a.quiet, "writing", || {
        file::write(&a.output, &Contents::of_tree(scene.view(), &bsp, &record).cleaned(a.clean))
    });
    named(&a.output, written)?;
    let f = open_bsp(&a.output)?;
    let v = f.tree().ok_or("the file written holds no tree")?;
    let s = TreeStats::of_view(&v, scene.len(), &opts.cost);
    println!("{}", describe_tree(&s, mode));
    if let Some(n) = removed {
        println!("cleaning removed {n} references");
    }
    Ok(Built { file: f, times: vec![("build", build_s), (ropes, ropes_s), ("write", write_s)] })
}

fn build_grid(a: &Args, scene: &Scene) -> Result<Built, Box<dyn std::error::Error>> {
    let (chosen, build_s) = stage(a.quiet, "building the grid", || a.grid.choice().build(&scene.view()));
    let ChosenGrid { mut grid, density, how, .. } = chosen?;
    let (removed, clean_s) =
        stage(a.quiet, "cleaning", || a.clean.then(|| clean_grid(&mut grid, &scene.geometry.view())));
    let r = grid.header.resolution;
    let record = BuildRecord::grid(r, density, scene.len(), TOOL);
    let (written, write_s) = stage(a.quiet, "writing", || {
        file::write(&a.output, &Contents::of_grid(scene.view(), &grid, &record).cleaned(a.clean))
    });
    named(&a.output, written)?;
    let f = open_bsp(&a.output)?;
    println!("grid chosen: {how}, resolution {},{},{}", r[0], r[1], r[2]);
    println!("{}", describe_grid(&f.grid().ok_or("the file written holds no grid")?));
    if let Some(n) = removed {
        println!("cleaning removed {n} references");
    }
    let mut times = vec![("build", build_s), ("write", write_s)];
    if a.clean {
        times.insert(1, ("clean", clean_s));
    }
    Ok(Built { file: f, times })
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

/// A write's error, naming the file where the error itself does not.
fn named(path: &Path, written: Result<(), FileError>) -> Result<(), Box<dyn std::error::Error>> {
    written.map_err(|e| match e {
        FileError::Io { .. } => e.into(),
        e => format!("{}: not written: {e}", path.display()).into(),
    })
}
