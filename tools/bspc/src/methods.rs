//! The methods of Table 2 — A (median BSP, stack), B (SAH BSP, stack), BC (B
//! cleaned), C (SAH BSP, rope trees; also plain ropes), CC (C cleaned), G (uniform
//! grid, 3D-DDA; GC cleaned) — each without and with mailboxes, for `bspc check`
//! and `bspc stats`.

use crate::check::{print_header, report};
use crate::options::{BuildArgs, Outcome, parse_resolution};
use clap::Args as ClapArgs;
use ropebsp::build::clean::{clean_bsp, clean_grid};
use ropebsp::build::grid::{self, DENSITIES, Grid, GridError, Resolution};
use ropebsp::build::stats::{CellStats, TreeStats};
use ropebsp::build::{Bsp, Termination, median, ropes::add_ropes, sah};
use ropebsp::check::{Workload, camera_of};
use ropebsp::rays::eye_rays;
use ropebsp::scene::Scene;
use ropebsp::trace::{GridTracer, MailboxKind, Mailboxed, RopeTracer, StackTracer, Tracer};
use ropebsp::view::RopeMode;
use std::error::Error;
use std::process::ExitCode;
use std::time::Instant;

/// How to build the grid of method G.
#[derive(ClapArgs, Clone, Debug)]
pub struct GridArgs {
    /// Grid of about K · N cells (default: the fastest of K = 1, 2, 4 … 32 on 65 × 65 eye rays).
    #[arg(long, value_name = "K")]
    pub grid_density: Option<f32>,
    /// Grid of X × Y × Z cells, written X,Y,Z.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_resolution, conflicts_with = "grid_density", alias = "grid-resolution")]
    pub grid_res: Option<[u32; 3]>,
}

impl GridArgs {
    /// The first grid flag given, by name.
    pub fn given(&self) -> Option<&'static str> {
        if self.grid_density.is_some() { Some("--grid-density") } else { self.grid_res.map(|_| "--grid-res") }
    }
}

/// How the resolution of a grid is chosen.
#[derive(Clone, Copy, Debug)]
pub enum GridChoice {
    /// Cells per axis.
    Cells([u32; 3]),
    /// About K · N cells.
    Density(f32),
    /// The fastest of [`DENSITIES`] on the scene's 65 × 65 eye rays (section 6:
    /// the paper chose each grid by measurement).
    Fastest,
}

impl GridChoice {
    /// Builds the grid over `scene`: the grid, the density its resolution came
    /// from, and how it was chosen, in words.
    pub fn build(self, scene: &Scene) -> Result<(Grid, Option<f32>, String), GridError> {
        let g = scene.view();
        Ok(match self {
            GridChoice::Cells(r) => (grid::build(&g, Resolution::Cells(r))?, None, "as given".to_string()),
            GridChoice::Density(k) => {
                (grid::build(&g, Resolution::Density(k))?, Some(k), format!("density K = {k}"))
            }
            GridChoice::Fastest => {
                let rays = eye_rays(&camera_of(scene), 64);
                let (grid, k) = grid::best(&g, &rays, &DENSITIES)?;
                let how = format!("fastest density K = {k} of {DENSITIES:?} on {} eye rays", rays.len());
                (grid, Some(k), how)
            }
        })
    }
}

/// Every structure of Table 2, built over one scene.
pub struct Methods {
    a: Bsp,
    b: Bsp,
    b_ropes: Bsp,
    c: Bsp,
    bc: Bsp,
    cc: Bsp,
    g: Grid,
    gc: Grid,
    /// References removed by cleaning B and G.
    removed: (usize, usize),
    /// How the grid was chosen.
    grid_choice: String,
    /// Build times (s) of A, B, G.
    times: [f64; 3],
}

impl Methods {
    /// Builds them all with the paper's termination.
    pub fn build(scene: &Scene, build: &BuildArgs, grid_args: &GridArgs) -> Result<Methods, Box<dyn Error>> {
        let g = scene.view();
        let t = Instant::now();
        let a = median::build(&g, &median::MedianOptions::default());
        let ta = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let b = sah::build(&g, &build.sah(Termination::Paper));
        let tb = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let choice = match (grid_args.grid_res, grid_args.grid_density) {
            (Some(r), _) => GridChoice::Cells(r),
            (None, Some(k)) => GridChoice::Density(k),
            (None, None) => GridChoice::Fastest,
        };
        let (grid, _, grid_choice) = choice.build(scene)?;
        let tg = t.elapsed().as_secs_f64();
        let mut bc = b.clone();
        let removed_b = clean_bsp(&mut bc, &g);
        let mut gc = grid.clone();
        let removed_g = clean_grid(&mut gc, &g);
        let with = |base: &Bsp, mode| {
            let mut t = base.clone();
            add_ropes(&mut t, mode);
            t
        };
        Ok(Methods {
            b_ropes: with(&b, RopeMode::Ropes),
            c: with(&b, RopeMode::Trees),
            cc: with(&bc, RopeMode::Trees),
            a,
            b,
            bc,
            g: grid,
            gc,
            removed: (removed_b, removed_g),
            grid_choice,
            times: [ta, tb, tg],
        })
    }

    /// The tracers: each method plain, then with each kind of mailbox.
    pub fn tracers<'a>(&'a self, scene: &'a Scene) -> Vec<(&'static str, Box<dyn Tracer + 'a>)> {
        let g = scene.view();
        let mut out: Vec<(&'static str, Box<dyn Tracer + 'a>)> = Vec::new();
        macro_rules! each {
            ($method:expr, $t:expr) => {
                out.push(($method, Box::new($t)));
                for kind in [MailboxKind::Hashed, MailboxKind::Stamps] {
                    out.push(($method, Box::new(Mailboxed::new($t, kind))));
                }
            };
        }
        each!("A", StackTracer(self.a.view(g)));
        each!("B", StackTracer(self.b.view(g)));
        each!("BC", StackTracer(self.bc.view(g)));
        each!("R", RopeTracer(self.b_ropes.view(g)));
        each!("C", RopeTracer(self.c.view(g)));
        each!("CC", RopeTracer(self.cc.view(g)));
        each!("G", GridTracer(self.g.view(g)));
        each!("GC", GridTracer(self.gc.view(g)));
        out
    }
}

/// `bspc check`, the methods of Table 2: casts every ray of `work` with every
/// tracer and prints a table; `true` when some method disagrees with brute force.
pub fn check_all(
    scene: &Scene,
    work: &Workload,
    build: &BuildArgs,
    grid_args: &GridArgs,
) -> Result<bool, Box<dyn Error>> {
    let m = Methods::build(scene, build, grid_args)?;
    let r = m.g.header.resolution;
    println!(
        "methods of Table 2 (paper termination): grid {}x{}x{} ({}); cleaning removed {} BSP and {} grid references",
        r[0], r[1], r[2], m.grid_choice, m.removed.0, m.removed.1
    );
    print_header();
    let mut failed = false;
    for (method, tracer) in m.tracers(scene) {
        failed |= report(tracer.as_ref(), method, work);
    }
    Ok(failed)
}

/// `bspc stats --all-methods`: the structure part of Table 2 for every method.
pub fn print_stats(scene: &Scene, build: &BuildArgs, grid_args: &GridArgs) -> Outcome {
    let m = Methods::build(scene, build, grid_args)?;
    let n = scene.len();
    let cost = build.cost(Termination::Paper);
    let tree = |b: &Bsp| CellStats::from(&TreeStats::of(b, n, &cost));
    let c = TreeStats::of(&m.c, n, &cost);
    let r = m.g.header.resolution;
    println!(
        "build: A {:.1} ms, B {:.1} ms, G {:.1} ms (grid {}x{}x{}, {})",
        m.times[0] * 1e3,
        m.times[1] * 1e3,
        m.times[2] * 1e3,
        r[0],
        r[1],
        r[2],
        m.grid_choice
    );
    println!(
        "{:<6} {:>9} {:>7} {:>7} {:>8} {:>8} {:>9} {:>8}",
        "method", "NC", "RETNC", "REVWV", "NADC", "NAOIFC", "removed", "x_neigh"
    );
    let rows = [
        ("A", tree(&m.a), 0, None),
        ("B", tree(&m.b), 0, None),
        ("BC", tree(&m.bc), m.removed.0, None),
        ("C", tree(&m.c), 0, c.neighbours()),
        ("CC", tree(&m.cc), m.removed.0, TreeStats::of(&m.cc, n, &cost).neighbours()),
        ("G", CellStats::of_grid(&m.g.view(scene.view())), 0, None),
        ("GC", CellStats::of_grid(&m.gc.view(scene.view())), m.removed.1, None),
    ];
    for (name, s, removed, x) in rows {
        println!(
            "{:<6} {:>9} {:>7.1} {:>7.1} {:>8.3} {:>8.2} {:>9} {:>8}",
            name,
            s.cells,
            s.retnc(),
            s.revwv(),
            s.nadc(),
            s.naoifc(),
            removed,
            x.map_or("-".to_string(), |x| format!("{x:.2}"))
        );
    }
    Ok(ExitCode::SUCCESS)
}
