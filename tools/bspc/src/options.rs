//! Options shared by the subcommands: how to build a tree, a grid's resolution.

use clap::{Args, CommandFactory, ValueEnum, error::ErrorKind};
use ropebsp::build::stats::CellStats;
use ropebsp::build::{CostModel, Termination, sah::SahOptions};
use ropebsp::file::{BspFile, FileError};
use ropebsp::geom::GeometryView;
use ropebsp::layout::BuildRecord;
use ropebsp::method::{GridChoice, Settings};
use ropebsp::scene::{Scene, SceneView};
use ropebsp::view::GridView;
use std::error::Error;
use std::fmt::Display;
use std::path::Path;

/// The result of a subcommand: an exit code, or an error to print.
pub type Outcome = Result<std::process::ExitCode, Box<dyn Error>>;

/// The termination modes on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TerminationArg {
    /// Maximum depth 18; at most 2 primitives make a leaf (the paper's).
    Paper,
    /// The cost alone decides; depth bound 8 + 1.3 log2 N.
    Auto,
    /// Both, one after the other.
    Both,
}

impl TerminationArg {
    /// The modes this stands for.
    pub fn modes(self) -> Vec<Termination> {
        match self {
            TerminationArg::Paper => vec![Termination::Paper],
            TerminationArg::Auto => vec![Termination::Auto],
            TerminationArg::Both => vec![Termination::Paper, Termination::Auto],
        }
    }
}

/// One termination mode on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OneTermination {
    /// Maximum depth 18; at most 2 primitives make a leaf (the paper's).
    Paper,
    /// The cost alone decides; depth bound 8 + 1.3 log2 N.
    Auto,
}

impl OneTermination {
    /// The mode this stands for.
    pub fn mode(self) -> Termination {
        match self {
            OneTermination::Paper => Termination::Paper,
            OneTermination::Auto => Termination::Auto,
        }
    }
}

/// The most random rays a command casts.
pub const MAX_RANDOM_RAYS: usize = 100_000_000;

/// A count of random rays, at most [`MAX_RANDOM_RAYS`].
pub fn random_ray_count(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n <= MAX_RANDOM_RAYS => Ok(n),
        Ok(_) => Err(format!("must be at most {MAX_RANDOM_RAYS}")),
        Err(e) => Err(e.to_string()),
    }
}

/// How to build the tree.
#[derive(Args, Clone, Debug)]
pub struct BuildArgs {
    #[command(flatten)]
    pub tree: TreeArgs,
    /// Worker threads (default: all cores).
    #[arg(long, value_parser = thread_count)]
    pub threads: Option<usize>,
}

/// The SAH tree's construction settings.
#[derive(Args, Clone, Debug)]
pub struct TreeArgs {
    /// T_T of formula 3: the cost of one traversal step [default: 1].
    #[arg(long, value_parser = positive)]
    pub cost_traversal: Option<f32>,
    /// T_i of formula 3: the cost of one intersection test [default: 0.75 with the
    /// automatic termination, 1.5 with the paper's].
    #[arg(long, value_parser = positive)]
    pub cost_intersection: Option<f32>,
    /// T_P of formula 3: the cost of the decision in the parent node [default: 0].
    #[arg(long, value_parser = not_negative)]
    pub cost_parent: Option<f32>,
    /// How a straddling primitive is counted: clipped to each half ("perfect
    /// splits"), or by its whole box as in the paper's method B. Default: perfect
    /// with the automatic termination, whole boxes with the paper's.
    #[arg(long, value_enum)]
    pub splits: Option<Splits>,
}

/// How the SAH builder counts a primitive that straddles a candidate plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Splits {
    /// Clipped to each half (Wald and Havran 2006).
    Perfect,
    /// By its whole bounding box (the paper).
    Boxes,
}

impl TreeArgs {
    /// The cost model for `termination`: the flags given, its defaults for the rest.
    pub fn cost(&self, termination: Termination) -> CostModel {
        let d = termination.cost();
        CostModel {
            traversal: self.cost_traversal.unwrap_or(d.traversal),
            intersection: self.cost_intersection.unwrap_or(d.intersection),
            parent: self.cost_parent.unwrap_or(d.parent),
        }
    }

    /// Was any cost given on the command line?
    pub fn cost_given(&self) -> bool {
        [self.cost_traversal, self.cost_intersection, self.cost_parent].iter().any(Option::is_some)
    }

    /// The SAH options for one termination mode.
    pub fn sah(&self, termination: Termination) -> SahOptions {
        let perfect_splits = match self.splits {
            Some(s) => s == Splits::Perfect,
            None => termination == Termination::Auto,
        };
        SahOptions { cost: self.cost(termination), termination, perfect_splits, ..SahOptions::default() }
    }
}

impl BuildArgs {
    /// The cost model for `termination`.
    pub fn cost(&self, termination: Termination) -> CostModel {
        self.tree.cost(termination)
    }

    /// The SAH options for one termination mode.
    pub fn sah(&self, termination: Termination) -> SahOptions {
        self.tree.sah(termination)
    }

    /// The settings of the methods of Table 2 with the SAH tree's `termination`
    /// and the grid `grid`.
    pub fn settings(&self, termination: Termination, grid: GridChoice) -> Settings {
        Settings { sah: self.sah(termination), grid, ..Settings::default() }
    }

    /// Sets up the thread pool.
    pub fn init_threads(&self) -> Result<(), Box<dyn Error>> {
        if let Some(n) = self.threads {
            rayon::ThreadPoolBuilder::new().num_threads(n).build_global()?;
        }
        Ok(())
    }
}

/// The resolution of a grid: at most one of these.
#[derive(Args, Clone, Debug)]
pub struct GridArgs {
    /// Grid: about K · N cells for N primitives [default: the fastest of K = 1,
    /// 2, 4 … 32 on 65 × 65 eye rays; for `build`, K = 8 unless --grid-best].
    #[arg(long, value_name = "K", value_parser = positive)]
    pub grid_density: Option<f32>,
    /// Grid: X × Y × Z cells, written X,Y,Z.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_resolution, conflicts_with = "grid_density", alias = "grid-resolution")]
    pub grid_res: Option<[u32; 3]>,
}

impl GridArgs {
    /// The first grid flag given, by name.
    pub fn given(&self) -> Option<&'static str> {
        if self.grid_density.is_some() { Some("--grid-density") } else { self.grid_res.map(|_| "--grid-res") }
    }

    /// The grid the flags ask for, `otherwise` when none is given.
    pub fn choice(&self, otherwise: GridChoice) -> GridChoice {
        match (self.grid_res, self.grid_density) {
            (Some(r), _) => GridChoice::Cells(r),
            (None, Some(k)) => GridChoice::Density(k),
            (None, None) => otherwise,
        }
    }
}

/// The cost model a file's tree was built with; the automatic termination's for a
/// median tree, which has none, or a file without a build record.
pub fn built_cost(f: &BspFile) -> CostModel {
    f.build_record().filter(|b| b.method != BuildRecord::MEDIAN).map_or(CostModel::AUTO, |b| b.cost())
}

/// Loads a scene and says what it holds.
pub fn load_scene(spec: &str) -> Result<Scene, Box<dyn Error>> {
    let scene = ropebsp::scene::load(spec)?;
    for w in &scene.warnings {
        eprintln!("bspc: warning: {spec}: {w}");
    }
    if scene.is_empty() {
        eprintln!("bspc: warning: {spec}: the scene holds no primitives");
    }
    Ok(scene)
}

/// Opens and checks a `.bsp` file; an error names the file.
pub fn open_bsp(path: impl AsRef<std::path::Path>) -> Result<BspFile, Box<dyn Error>> {
    let path = path.as_ref();
    ropebsp::file::open(path).map_err(|e| match e {
        // It names the file already.
        FileError::Io { .. } => e.into(),
        e => format!("{}: {e}", path.display()).into(),
    })
}

/// Does `spec` name a `.bsp` file (by its extension, or by its first bytes)?
pub fn is_bsp(spec: &str) -> bool {
    let path = std::path::Path::new(spec);
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("bsp")) {
        return true;
    }
    let mut magic = [0u8; 8];
    // Regular files only: a FIFO would block the read (and is refused by the reader).
    ropebsp::file::open_regular(path)
        .and_then(|(mut f, _)| std::io::Read::read_exact(&mut f, &mut magic))
        .is_ok()
        && magic == ropebsp::file::MAGIC
}

/// One line about a scene: primitives by kind and the box.
pub fn describe(name: &str, scene: &SceneView<'_>) -> String {
    describe_geometry(name, &scene.geometry)
}

/// One line about primitives: their number by kind and their box.
pub fn describe_geometry(name: &str, g: &GeometryView<'_>) -> String {
    let mut kinds = Vec::new();
    for (n, what) in [
        (g.triangles.len(), "triangles"),
        (g.polygons.len(), "polygons"),
        (g.spheres.len(), "spheres"),
        (g.cones.len(), "cones"),
    ] {
        if n > 0 {
            kinds.push(format!("{n} {what}"));
        }
    }
    let b = g.bounds_all();
    let bounds = if g.is_empty() {
        "no box".to_string()
    } else {
        format!(
            "box ({:.4}, {:.4}, {:.4}) .. ({:.4}, {:.4}, {:.4})",
            b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z
        )
    };
    let kinds = if kinds.is_empty() { "none".into() } else { kinds.join(", ") };
    format!("{name}: {} primitives ({kinds}), {bounds}", g.len())
}

/// `bytes` per primitive of `prims`, to two places; "-" without primitives.
pub fn per_primitive(bytes: usize, prims: usize) -> String {
    if prims == 0 { "-".to_string() } else { format!("{:.2}", bytes as f64 / prims as f64) }
}

/// A grid resolution on the command line: `X,Y,Z` (or `XxYxZ`, `X*Y*Z`), each at
/// least 1.
pub fn parse_resolution(s: &str) -> Result<[u32; 3], String> {
    let parts: Vec<&str> = s.split([',', 'x', 'X', '*']).collect();
    let bad =
        || format!("`{s}` is not a resolution such as 64,64,32 (three counts of cells, each at least 1)");
    let [x, y, z] = parts[..] else { return Err(bad()) };
    let n = |p: &str| p.trim().parse::<u32>().ok().filter(|&n| n > 0).ok_or_else(bad);
    Ok([n(x)?, n(y)?, n(z)?])
}

/// A count on the command line that must be at least 1 (threads, repetitions).
pub fn at_least_one(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(e.to_string()),
    }
}

/// The most worker threads a command takes: each is an operating-system thread.
pub const MAX_THREADS: usize = 1024;

/// A thread count on the command line: 1 to [`MAX_THREADS`].
pub fn thread_count(s: &str) -> Result<usize, String> {
    match at_least_one(s)? {
        n if n > MAX_THREADS => Err(format!("must be at most {MAX_THREADS}")),
        n => Ok(n),
    }
}

/// A finite number above zero.
pub fn positive(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
        Ok(_) => Err("must be a finite number above 0".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// A finite number, zero or more.
fn not_negative(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        Ok(_) => Err("must be a finite number, 0 or more".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// The most memory a command's rays and images may take, by the estimate of
/// [`fits`], before it refuses to start.
pub const MEMORY_LIMIT: u64 = 2 << 30;

/// `Ok` when `bytes`, a command's estimate of the memory its rays or image take,
/// is within [`MEMORY_LIMIT`]; otherwise an error that says what the estimate is
/// of (`what`) and what to change (`fix`), before anything is allocated.
pub fn fits(bytes: u64, what: &str, fix: &str) -> Result<(), Box<dyn Error>> {
    if bytes <= MEMORY_LIMIT {
        return Ok(());
    }
    let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
    Err(format!(
        "{what} would take about {:.1} GiB, more than {:.0} GiB: {fix}",
        gib(bytes),
        gib(MEMORY_LIMIT)
    )
    .into())
}

/// The lights a command's rays go to: the scene's, or the one a scene without
/// lights gets.
pub fn light_count(scene: &SceneView<'_>) -> u64 {
    scene.lights.len().max(1) as u64
}

/// Stops with a usage error of the subcommand `name`, as clap reports its own
/// (exit code 2).
pub fn usage_error(name: &str, message: impl Display) -> ! {
    let mut cli = crate::Cli::command();
    let error = match cli.find_subcommand(name).cloned() {
        Some(sub) => sub.bin_name(format!("bspc {name}")).error(ErrorKind::ArgumentConflict, message),
        None => cli.error(ErrorKind::ArgumentConflict, message),
    };
    error.exit()
}

/// Stops with a usage error of the subcommand `name` when `scene` is a `.bsp`
/// file, whose tree is built already, and a flag that sets how its tree would be
/// built is given: `--termination` (`termination`: whether it was), and the SAH
/// flags of `build` unless the command builds other trees from the file's
/// primitives with them (`build`: `None`).
pub fn refuse_build_flags_for_file(name: &str, scene: &str, termination: bool, build: Option<&BuildArgs>) {
    if !is_bsp(scene) {
        return;
    }
    let sah = build.map(|b| &b.tree);
    let given = [
        ("--termination", termination),
        ("--splits", sah.is_some_and(|t| t.splits.is_some())),
        ("a --cost-* flag", sah.is_some_and(TreeArgs::cost_given)),
    ];
    if let Some((flag, _)) = given.iter().find(|g| g.1) {
        usage_error(name, format!("{flag} sets how a tree is built; {scene} holds one built already"));
    }
}

/// Stops with a usage error of the subcommand `name`, before any work, when
/// `output` cannot be written: a folder, a device or a pipe (itself or where its
/// links lead), in a folder that does not exist, or the file `scene` itself (by
/// any name, link or hard link: the same device and inode), which writing would
/// replace.
pub fn check_output(name: &str, scene: &str, output: &Path) {
    let fail = |why: &str| -> ! { usage_error(name, format!("-o {}: {why}", output.display())) };
    let target = ropebsp::file::resolve_links(output).unwrap_or_else(|e| fail(&e.to_string()));
    match std::fs::metadata(&target) {
        Ok(m) if m.is_dir() => fail("is a folder"),
        Ok(m) if !m.is_file() => fail("is not a regular file (a device or a pipe); writing would replace it"),
        _ => {}
    }
    let dir = target.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() {
        fail("its folder does not exist");
    }
    refuse_input(name, output, Path::new(scene), "the scene being read");
}

/// Stops with a usage error of the subcommand `name` when `output` is one of the
/// files `scene` was read from (a material library, say), as [`check_output`]
/// does for the scene file.
pub fn check_sources(name: &str, scene: &Scene, output: &Path) {
    for source in &scene.sources {
        refuse_input(name, output, source, &format!("{}, which the scene reads", source.display()));
    }
}

/// Stops with a usage error of the subcommand `name` when `output` and `input`
/// are the same file (device and inode, links followed); `what` names the input.
fn refuse_input(name: &str, output: &Path, input: &Path, what: &str) {
    let (Ok(out), Ok(inp)) = (std::fs::metadata(output), std::fs::metadata(input)) else { return };
    #[cfg(unix)]
    let same = {
        use std::os::unix::fs::MetadataExt;
        (out.dev(), out.ino()) == (inp.dev(), inp.ino())
    };
    #[cfg(not(unix))]
    let same = output.canonicalize().ok().is_some_and(|o| input.canonicalize().ok() == Some(o));
    if same {
        usage_error(name, format!("-o {}: that is {what}; writing would replace it", output.display()));
    }
}

/// One line about a grid: resolution, cell size, cells, empty cells, references.
pub fn describe_grid(g: &GridView<'_>) -> String {
    let h = g.header;
    let s = CellStats::of_grid(g);
    format!(
        "grid: {}x{}x{} cells of {:.4} x {:.4} x {:.4}, {} cells ({} empty, {:.1}%), {} references \
         ({:.3} per primitive)",
        h.resolution[0],
        h.resolution[1],
        h.resolution[2],
        h.cell_size[0],
        h.cell_size[1],
        h.cell_size[2],
        s.cells,
        s.empty_cells,
        s.retnc(),
        s.refs,
        s.refs as f64 / s.primitives.max(1) as f64
    )
}
