//! The methods of Table 2 — A (median BSP, stack), B (SAH BSP, stack), BC (B
//! cleaned), C (SAH BSP, rope trees), CC (C cleaned), G (uniform grid, 3D-DDA) —
//! and two the paper does not measure, R (plain ropes) and GC (G cleaned): one
//! list, [`METHODS`], that `bspc check`, `bspc stats --all-methods` and `bspc
//! measure` build from.

use crate::check::{print_header, report};
use crate::options::{BuildArgs, Outcome, parse_resolution, positive};
use clap::Args as ClapArgs;
use ropebsp::build::clean::{clean_bsp, clean_grid};
use ropebsp::build::grid::{self, DENSITIES, Grid, GridError, Resolution};
use ropebsp::build::stats::{CellStats, TreeStats};
use ropebsp::build::{Bsp, CostModel, Termination, median, ropes::add_ropes, sah};
use ropebsp::check::{Workload, camera_of};
use ropebsp::geom::GeometryView;
use ropebsp::rays::eye_rays;
use ropebsp::scene::Scene;
use ropebsp::trace::{GridTracer, MailboxKind, Mailboxed, RopeTracer, StackTracer, Tracer, TraverseMailbox};
use ropebsp::view::RopeMode;
use std::error::Error;
use std::process::ExitCode;
use std::time::Instant;

/// The resolution of a grid: at most one of these.
#[derive(ClapArgs, Clone, Debug)]
pub struct GridArgs {
    /// Grid: about K · N cells for N primitives [default: the one of K = 1, 2, 4 …
    /// 32 of least counted cost on 65 × 65 eye rays; for `build`, K = 8 unless
    /// --grid-best].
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

/// How the resolution of a grid is chosen.
#[derive(Clone, Copy, Debug)]
pub enum GridChoice {
    /// Cells per axis.
    Cells([u32; 3]),
    /// About K · N cells.
    Density(f32),
    /// The one of [`DENSITIES`] of least counted traversal cost on the scene's
    /// 65 × 65 eye rays ([`grid::best`]; the paper chose each grid by measured time,
    /// section 6).
    Fastest,
}

/// A grid built as a [`GridChoice`] asks.
pub struct ChosenGrid {
    /// The grid.
    pub grid: Grid,
    /// The density it was built with, if it was built by density.
    pub density: Option<f32>,
    /// How its resolution was chosen, in words.
    pub how: String,
    /// The seconds its build took (not the search for a density).
    pub build_seconds: f64,
}

impl GridChoice {
    /// Builds the grid over `scene`. `Fastest` builds and times a grid of every
    /// density and keeps the fastest.
    pub fn build(self, scene: &Scene) -> Result<ChosenGrid, GridError> {
        let g = scene.view();
        let timed = |resolution, density, how| {
            let t = Instant::now();
            let grid = grid::build(&g, resolution)?;
            Ok(ChosenGrid { grid, density, how, build_seconds: t.elapsed().as_secs_f64() })
        };
        match self {
            GridChoice::Cells(r) => timed(Resolution::Cells(r), None, "as given".to_string()),
            GridChoice::Density(k) => timed(Resolution::Density(k), Some(k), format!("density K = {k}")),
            GridChoice::Fastest => {
                let rays = eye_rays(&camera_of(scene), 64);
                let best = grid::best(&g, &rays, &DENSITIES)?;
                let how = format!(
                    "density K = {} of {DENSITIES:?}, the least counted cost on {} eye rays",
                    best.density,
                    rays.len()
                );
                Ok(ChosenGrid {
                    grid: best.grid,
                    density: Some(best.density),
                    how,
                    build_seconds: best.build_seconds,
                })
            }
        }
    }
}

/// The structure a method starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Base {
    /// Kaplan's spatial-median tree.
    Median,
    /// The SAH tree of formula 3.
    Sah,
    /// The uniform grid.
    Grid,
}

/// A method: its base structure, whether it is cleaned up (section 5), and the
/// ropes a tree gets (none: the stack traversal).
#[derive(Debug)]
pub struct Method {
    /// The paper's letter, or a name of our own for a method it does not have.
    pub name: &'static str,
    /// One line about it.
    pub about: &'static str,
    base: Base,
    clean: bool,
    ropes: RopeMode,
}

impl Method {
    const fn new(
        name: &'static str,
        base: Base,
        clean: bool,
        ropes: RopeMode,
        about: &'static str,
    ) -> Method {
        Method { name, about, base, clean, ropes }
    }
}

/// Every method. A new method is one more entry here.
pub const METHODS: &[Method] = &[
    Method::new("A", Base::Median, false, RopeMode::None, "Kaplan's spatial-median BSP, stack traversal"),
    Method::new("B", Base::Sah, false, RopeMode::None, "SAH BSP tree (formula 3), stack traversal"),
    Method::new("BC", Base::Sah, true, RopeMode::None, "B, cleaned up (section 5)"),
    Method::new("R", Base::Sah, false, RopeMode::Ropes, "SAH BSP tree, plain ropes (not in the paper)"),
    Method::new("C", Base::Sah, false, RopeMode::Trees, "SAH BSP tree, rope-tree traversal (section 4)"),
    Method::new("CC", Base::Sah, true, RopeMode::Trees, "C, cleaned up (section 5)"),
    Method::new("G", Base::Grid, false, RopeMode::None, "uniform grid, 3D-DDA"),
    Method::new("GC", Base::Grid, true, RopeMode::None, "G, cleaned up (not in Table 2)"),
];

/// The method called `name` (in any case).
pub fn find(name: &str) -> Result<&'static Method, String> {
    METHODS.iter().find(|m| m.name.eq_ignore_ascii_case(name.trim())).ok_or_else(|| {
        let known: Vec<_> = METHODS.iter().map(|m| m.name).collect();
        format!("unknown method '{name}' (known: {})", known.join(", "))
    })
}

/// What the methods are built with.
pub struct Settings<'s> {
    /// The SAH tree's flags.
    pub build: &'s BuildArgs,
    /// The SAH tree's termination.
    pub termination: Termination,
    /// The grid's resolution.
    pub grid: GridChoice,
}

impl Settings<'_> {
    /// The cost model of the SAH tree's cost.
    pub fn cost(&self) -> CostModel {
        self.build.cost(self.termination)
    }
}

/// A method's structure.
#[derive(Clone)]
pub enum Structure {
    /// A tree, with the ropes its method uses.
    Tree(Bsp),
    /// A grid.
    Grid(Grid),
}

impl Structure {
    /// The method's traversal over the structure, with `mailbox` if one is given.
    pub fn tracer<'a>(&'a self, g: GeometryView<'a>, mailbox: Option<MailboxKind>) -> Box<dyn Tracer + 'a> {
        fn boxed<'a, T: Tracer + TraverseMailbox + 'a>(
            t: T,
            mailbox: Option<MailboxKind>,
        ) -> Box<dyn Tracer + 'a> {
            match mailbox {
                Some(kind) => Box::new(Mailboxed::new(t, kind)),
                None => Box::new(t),
            }
        }
        match self {
            Structure::Tree(b) if b.rope_mode == RopeMode::None => boxed(StackTracer(b.view(g)), mailbox),
            Structure::Tree(b) => boxed(RopeTracer(b.view(g)), mailbox),
            Structure::Grid(grid) => boxed(GridTracer(grid.view(g)), mailbox),
        }
    }

    /// The numbers of the structure, and the x of C(x) for rope trees.
    pub fn cells(&self, g: GeometryView<'_>, cost: &CostModel) -> (CellStats, Option<f64>) {
        match self {
            Structure::Tree(b) => {
                let stats = TreeStats::of(b, g.len(), cost);
                (CellStats::from(&stats), stats.neighbours())
            }
            Structure::Grid(grid) => (CellStats::of_grid(&grid.view(g)), None),
        }
    }
}

/// A method built over a scene.
pub struct Built {
    /// The method.
    pub method: &'static Method,
    /// Its structure.
    pub structure: Structure,
    /// TCB: the seconds its base structure took to build, and then its cleaning
    /// and ropes (not the copy of the base, nor a grid's choice of density).
    pub tcb: f64,
    /// The references cleaning removed.
    pub removed: usize,
}

/// Methods built over one scene.
pub struct Methods {
    /// Each method, in the order asked.
    pub built: Vec<Built>,
    /// The grid's resolution and how it was chosen, in words, if a method has one.
    pub grid: Option<String>,
}

/// Builds `methods` over `scene`. Each base structure is built once; each
/// method cleans and ropes a copy of it, the last to use it the base itself.
pub fn build_all(
    scene: &Scene,
    methods: &[&'static Method],
    s: &Settings<'_>,
) -> Result<Methods, Box<dyn Error>> {
    let g = scene.view();
    let mut bases: Vec<(Base, Option<Structure>, f64)> = Vec::new();
    let mut out = Methods { built: Vec::new(), grid: None };
    for (m, &method) in methods.iter().enumerate() {
        let i = bases.iter().position(|b| b.0 == method.base).unwrap_or(bases.len());
        if i == bases.len() {
            let t = Instant::now();
            let (base, seconds) = match method.base {
                Base::Median => {
                    let b = median::build(&g, &median::MedianOptions::default());
                    (Structure::Tree(b), t.elapsed().as_secs_f64())
                }
                Base::Sah => {
                    (Structure::Tree(sah::build(&g, &s.build.sah(s.termination))), t.elapsed().as_secs_f64())
                }
                Base::Grid => {
                    let c = s.grid.build(scene)?;
                    let [x, y, z] = c.grid.header.resolution;
                    out.grid = Some(format!("{x}x{y}x{z} ({})", c.how));
                    (Structure::Grid(c.grid), c.build_seconds)
                }
            };
            bases.push((method.base, Some(base), seconds));
        }
        let last = !methods[m + 1..].iter().any(|later| later.base == method.base);
        let (_, base, base_s) = &mut bases[i];
        let base =
            if last { base.take() } else { base.clone() }.expect("a base is taken by its last method only");
        let t = Instant::now();
        let (structure, removed) = match base {
            Structure::Tree(mut b) => {
                let removed = if method.clean { clean_bsp(&mut b, &g) } else { 0 };
                add_ropes(&mut b, method.ropes);
                (Structure::Tree(b), removed)
            }
            Structure::Grid(mut grid) => {
                let removed = if method.clean { clean_grid(&mut grid, &g) } else { 0 };
                (Structure::Grid(grid), removed)
            }
        };
        out.built.push(Built { method, structure, tcb: *base_s + t.elapsed().as_secs_f64(), removed });
    }
    Ok(out)
}

/// Every method with the paper's termination, for `check` and `stats`.
fn build_every(scene: &Scene, build: &BuildArgs, grid: &GridArgs) -> Result<Methods, Box<dyn Error>> {
    let all: Vec<&'static Method> = METHODS.iter().collect();
    build_all(
        scene,
        &all,
        &Settings { build, termination: Termination::Paper, grid: grid.choice(GridChoice::Fastest) },
    )
}

/// `bspc check`, every method: casts every ray of `work` with every method,
/// without and with each kind of mailbox, and prints a table; `true` when some
/// method disagrees with brute force.
pub fn check_all(
    scene: &Scene,
    work: &Workload,
    build: &BuildArgs,
    grid_args: &GridArgs,
) -> Result<bool, Box<dyn Error>> {
    let m = build_every(scene, build, grid_args)?;
    let removed = |name| m.built.iter().find(|b| b.method.name == name).map_or(0, |b| b.removed);
    println!(
        "methods of Table 2 (paper termination): grid {}; cleaning removed {} BSP and {} grid references",
        m.grid.as_deref().unwrap_or("-"),
        removed("BC"),
        removed("GC")
    );
    print_header();
    let mut failed = false;
    for b in &m.built {
        for mailbox in [None, Some(MailboxKind::Hashed), Some(MailboxKind::Stamps)] {
            failed |= report(b.structure.tracer(scene.view(), mailbox).as_ref(), b.method.name, work);
        }
    }
    Ok(failed)
}

/// `bspc stats --all-methods`: the structure part of Table 2 for every method.
pub fn print_stats(scene: &Scene, build: &BuildArgs, grid_args: &GridArgs) -> Outcome {
    let m = build_every(scene, build, grid_args)?;
    let cost = build.cost(Termination::Paper);
    let times: Vec<String> =
        m.built.iter().map(|b| format!("{} {:.1} ms", b.method.name, b.tcb * 1e3)).collect();
    println!("build: {}; grid {}", times.join(", "), m.grid.as_deref().unwrap_or("-"));
    println!(
        "{:<6} {:>9} {:>7} {:>7} {:>8} {:>8} {:>9} {:>8}",
        "method", "NC", "RETNC", "REVWV", "NADC", "NAOIFC", "removed", "x_neigh"
    );
    for b in &m.built {
        let (s, x) = b.structure.cells(scene.view(), &cost);
        println!(
            "{:<6} {:>9} {:>7.1} {:>7.1} {:>8.3} {:>8.2} {:>9} {:>8}",
            b.method.name,
            s.cells,
            s.retnc(),
            s.revwv(),
            s.nadc(),
            s.naoifc(),
            b.removed,
            x.map_or("-".to_string(), |x| format!("{x:.2}"))
        );
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::options::TreeArgs;

    fn same_tree(a: &Bsp, b: &Bsp) -> bool {
        (a.bounds, a.rope_mode) == (b.bounds, b.rope_mode)
            && a.nodes[..] == b.nodes[..]
            && a.leaves[..] == b.leaves[..]
            && a.refs[..] == b.refs[..]
            && a.ropes[..] == b.ropes[..]
            && a.leaf_boxes[..] == b.leaf_boxes[..]
            && a.rope_nodes[..] == b.rope_nodes[..]
    }

    /// Whether a method copies its base or takes it (the last to use it), it gets
    /// the base as built, cleaned and roped as the method says.
    #[test]
    fn every_method_gets_its_base_as_built_then_its_own_steps() {
        let scene = ropebsp::scene::load("spd:balls:2").unwrap();
        let g = scene.view();
        let tree =
            TreeArgs { cost_traversal: None, cost_intersection: None, cost_parent: None, splits: None };
        let build = BuildArgs { tree, threads: None };
        let names = ["C", "B", "A", "CC", "G", "BC", "GC", "R"];
        let methods: Vec<_> = names.iter().map(|n| find(n).unwrap()).collect();
        let settings =
            Settings { build: &build, termination: Termination::Paper, grid: GridChoice::Density(4.0) };
        let m = build_all(&scene, &methods, &settings).unwrap();
        assert_eq!(m.built.iter().map(|b| b.method.name).collect::<Vec<_>>(), names);
        let sah = sah::build(&g, &build.sah(Termination::Paper));
        let median = median::build(&g, &median::MedianOptions::default());
        let grid = grid::build(&g, Resolution::Density(4.0)).unwrap();
        let mut cleaned = 0;
        for b in &m.built {
            let method = b.method;
            match &b.structure {
                Structure::Tree(t) => {
                    let mut want = if method.base == Base::Median { median.clone() } else { sah.clone() };
                    let removed = if method.clean { clean_bsp(&mut want, &g) } else { 0 };
                    add_ropes(&mut want, method.ropes);
                    assert!(same_tree(t, &want), "method {}", method.name);
                    assert_eq!(b.removed, removed, "method {}", method.name);
                    cleaned += removed;
                }
                Structure::Grid(got) => {
                    let mut want = grid.clone();
                    let removed = if method.clean { clean_grid(&mut want, &g) } else { 0 };
                    assert_eq!(got.header, want.header);
                    assert_eq!((&got.cell_start[..], &got.refs[..]), (&want.cell_start[..], &want.refs[..]));
                    assert_eq!(b.removed, removed, "method {}", method.name);
                    cleaned += removed;
                }
            }
        }
        assert!(cleaned > 0, "cleaning removed nothing: the cleaned methods are not told apart");
    }
}
