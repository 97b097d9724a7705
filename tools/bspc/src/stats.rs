//! `bspc stats`: the numbers of a tree.

use crate::info::print_sections;
use crate::json::{self, Num, Section};
use crate::options::{
    BuildArgs, GridArgs, Outcome, TerminationArg, built_cost, describe, describe_geometry, is_bsp,
    load_scene, open_bsp, refuse_build_flags_for_file, usage_error,
};
use clap::Args as ClapArgs;
use ropebsp::SceneView;
use ropebsp::build::Termination;
use ropebsp::build::stats::{CellStats, TreeStats};
use ropebsp::build::{ropes::set_ropes, sah};
use ropebsp::method::{GridChoice, METHODS, Method, build_all};
use ropebsp::view::{GridView, RopeMode};
use serde::Serialize;
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `bspc stats`.
#[derive(ClapArgs)]
pub struct Args {
    /// The scene: a .nff or .obj file, or a built-in generator such as spd:balls:4.
    scene: String,
    /// When a node becomes a leaf [default: paper].
    #[arg(long, value_enum)]
    termination: Option<TerminationArg>,
    /// Print the structure part of Table 2 for every method (Table 2's A, B, BC,
    /// C, CC, G, and R and GC; the trees in the paper's termination) instead of
    /// the SAH tree's numbers.
    #[arg(long)]
    all_methods: bool,
    /// Print one JSON object instead of text (docs/json.md).
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    build: BuildArgs,
    #[command(flatten)]
    grid: GridArgs,
}

pub fn run(a: Args) -> Outcome {
    if let Some(flag) = a.grid.given().filter(|_| !a.all_methods) {
        usage_error("stats", format!("{flag} sets the grid of --all-methods, which was not given"));
    }
    refuse_build_flags_for_file("stats", &a.scene, a.termination.is_some(), Some(&a.build));
    if a.termination.is_some() && a.all_methods {
        usage_error(
            "stats",
            "--termination sets the SAH tree's; --all-methods builds every tree in the paper's",
        );
    }
    a.build.init_threads()?;
    if is_bsp(&a.scene) {
        if a.all_methods {
            usage_error("stats", "--all-methods builds every method from a scene, not from a .bsp file");
        }
        let f = open_bsp(&a.scene)?;
        if a.json {
            let tree = f.tree().map(|v| StatsTree {
                termination: None,
                rope_mode: json::rope_mode(v.rope_mode),
                build_ms: None,
                ropes_ms: None,
                numbers: (&TreeStats::of_view(&v, v.geometry.len(), &built_cost(&f))).into(),
                bytes_without_ropes: None,
                bytes: v.arrays().iter().map(|x| x.1).sum(),
                arrays: v.arrays().to_vec(),
            });
            json::print(&Stats {
                scene: &a.scene,
                primitives: f.geometry().len(),
                trees: tree.into_iter().collect(),
                grid: f.grid().as_ref().map(json::Grid::of),
                sections: Some(Section::all(&f)),
                all_methods: None,
            })?;
            return Ok(ExitCode::SUCCESS);
        }
        println!("{}", describe_geometry(&a.scene, &f.geometry()));
        if let Some(v) = f.tree() {
            let s = TreeStats::of_view(&v, v.geometry.len(), &built_cost(&f));
            println!("file ({:?} ropes):", v.rope_mode);
            print_stats(&s);
        }
        if let Some(g) = f.grid() {
            print_grid_stats(&g);
        }
        print_sections(&f);
        return Ok(ExitCode::SUCCESS);
    }
    let scene = load_scene(&a.scene)?;
    if !a.json {
        println!("{}", describe(&scene.name, &scene.view()));
    }
    if a.all_methods {
        return print_all_methods(&scene.name, &scene.view(), &a.build, &a.grid, a.json);
    }
    let g = scene.geometry.view();
    let mut trees = Vec::new();
    for termination in a.termination.unwrap_or(TerminationArg::Paper).modes() {
        let t = Instant::now();
        let mut bsp = sah::build(&g, &a.build.sah(termination));
        let built = t.elapsed().as_secs_f64();
        let bare = bsp.bytes();
        let t = Instant::now();
        set_ropes(&mut bsp, RopeMode::Trees);
        let roped = t.elapsed().as_secs_f64();
        let s = TreeStats::of(&bsp, scene.len(), &a.build.cost(termination));
        if a.json {
            trees.push(StatsTree {
                termination: Some(format!("{termination:?}").to_lowercase()),
                rope_mode: json::rope_mode(RopeMode::Trees),
                build_ms: Some(Num(built * 1e3)),
                ropes_ms: Some(Num(roped * 1e3)),
                numbers: (&s).into(),
                bytes_without_ropes: Some(bare),
                bytes: bsp.bytes(),
                arrays: bsp.arrays().to_vec(),
            });
            continue;
        }
        println!("termination {termination:?}:");
        println!("  build            {:.1} ms (+ {:.1} ms ropes and rope trees)", built * 1e3, roped * 1e3);
        print_stats(&s);
        let all = bsp.bytes();
        println!(
            "  bytes            {bare} without ropes, {all} with rope trees ({:.2}×)",
            all as f64 / bare.max(1) as f64
        );
        for (name, b) in bsp.arrays() {
            println!("    {name:<14} {b:>10} bytes");
        }
    }
    if a.json {
        json::print(&Stats {
            scene: &scene.name,
            primitives: scene.len(),
            trees,
            grid: None,
            sections: None,
            all_methods: None,
        })?;
    }
    Ok(ExitCode::SUCCESS)
}

/// `bspc stats --json`.
#[derive(Serialize)]
struct Stats<'a> {
    scene: &'a str,
    primitives: usize,
    /// A file's tree, or the tree built in each termination mode.
    trees: Vec<StatsTree>,
    /// A file's grid.
    grid: Option<json::Grid>,
    /// A file's section table.
    sections: Option<Vec<Section>>,
    all_methods: Option<AllMethods<'a>>,
}

/// One tree's numbers and bytes.
#[derive(Serialize)]
struct StatsTree {
    /// `None` for a file's tree.
    termination: Option<String>,
    rope_mode: String,
    build_ms: Option<Num<f64>>,
    ropes_ms: Option<Num<f64>>,
    #[serde(flatten)]
    numbers: json::Tree,
    bytes_without_ropes: Option<usize>,
    bytes: usize,
    #[serde(serialize_with = "json::pairs")]
    arrays: Vec<(&'static str, usize)>,
}

/// `--all-methods`: the structure part of Table 2.
#[derive(Serialize)]
struct AllMethods<'a> {
    grid: Option<&'a str>,
    methods: Vec<MethodRow>,
}

/// One method's structure numbers.
#[derive(Serialize)]
struct MethodRow {
    method: &'static str,
    tcb_ms: Num<f64>,
    #[serde(rename = "NC")]
    nc: usize,
    #[serde(rename = "RETNC")]
    retnc: Num<f64>,
    #[serde(rename = "REVWV")]
    revwv: Num<f64>,
    #[serde(rename = "NADC")]
    nadc: Num<f64>,
    #[serde(rename = "NAOIFC")]
    naoifc: Num<f64>,
    removed: usize,
    x: Option<Num<f64>>,
}

/// The structure numbers of a tree.
fn print_stats(s: &TreeStats) {
    println!("  nodes            {} ({} interior)", s.nodes, s.nodes - s.leaves);
    println!(
        "  leaves (NC)      {} ({} empty, {:.1}%; {:.1}% of the volume)",
        s.leaves,
        s.empty_leaves,
        100.0 * s.empty_leaves as f64 / s.leaves.max(1) as f64,
        100.0 * s.empty_volume
    );
    println!("  depth            {}", s.depth);
    println!("  references       {} ({:.3} per primitive)", s.refs, s.refs_per_primitive());
    println!("  SAH cost         {:.3}", s.sah_cost);
    match s.neighbours() {
        Some(x) => println!("  neighbours/face  {x:.3} (C(x) of Table 2)"),
        None if s.rope_faces > 0 => {
            println!("  neighbours/face  not counted: the ropes do not describe the tree")
        }
        None => println!("  neighbours/face  - (no ropes)"),
    }
    println!(
        "  rope-tree nodes  {} interior over all faces' trees, {:.3} per interior BSP node",
        s.rope_tree_interior,
        s.rope_tree_ratio()
    );
}

/// The structure numbers of a grid (method G), as the columns of Table 2.
fn print_grid_stats(g: &GridView<'_>) {
    let h = g.header;
    let s = CellStats::of_grid(g);
    println!("file (uniform grid):");
    println!("  resolution       {}x{}x{}", h.resolution[0], h.resolution[1], h.resolution[2]);
    println!("  cell size        {} x {} x {}", h.cell_size[0], h.cell_size[1], h.cell_size[2]);
    println!("  box              {:?} .. {:?}", h.min, h.max);
    println!("  cells (NC)       {} ({} empty, {:.1}%)", s.cells, s.empty_cells, s.retnc());
    println!(
        "  references       {} ({:.3} per primitive)",
        s.refs,
        s.refs as f64 / s.primitives.max(1) as f64
    );
    println!("  per full cell    {:.2} primitives (NAOIFC)", s.naoifc());
}

/// `bspc stats --all-methods`: the structure part of Table 2 for every method.
fn print_all_methods(
    name: &str,
    scene: &SceneView<'_>,
    build: &BuildArgs,
    grid: &GridArgs,
    json: bool,
) -> Outcome {
    let all: Vec<&'static Method> = METHODS.iter().collect();
    let settings = build.settings(Termination::Paper, grid.choice(GridChoice::LeastCost));
    let m = build_all(scene, &all, &settings)?;
    let cost = settings.cost();
    if json {
        let methods = m
            .built
            .iter()
            .map(|b| {
                let (s, x) = b.structure.accel(scene.geometry).cells(&cost);
                MethodRow {
                    method: b.method.name,
                    tcb_ms: Num(b.tcb * 1e3),
                    nc: s.cells,
                    retnc: Num(s.retnc()),
                    revwv: Num(s.revwv()),
                    nadc: Num(s.nadc()),
                    naoifc: Num(s.naoifc()),
                    removed: b.removed,
                    x: x.map(Num),
                }
            })
            .collect();
        json::print(&Stats {
            scene: name,
            primitives: scene.len(),
            trees: Vec::new(),
            grid: None,
            sections: None,
            all_methods: Some(AllMethods { grid: m.grid.as_deref(), methods }),
        })?;
        return Ok(ExitCode::SUCCESS);
    }
    let times: Vec<String> =
        m.built.iter().map(|b| format!("{} {:.1} ms", b.method.name, b.tcb * 1e3)).collect();
    println!("build: {}; grid {}", times.join(", "), m.grid.as_deref().unwrap_or("-"));
    println!(
        "{:<6} {:>9} {:>7} {:>7} {:>8} {:>8} {:>9} {:>8}",
        "method", "NC", "RETNC", "REVWV", "NADC", "NAOIFC", "removed", "x_neigh"
    );
    for b in &m.built {
        let (s, x) = b.structure.accel(scene.geometry).cells(&cost);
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
