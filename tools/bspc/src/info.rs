//! `bspc info`: what a `.bsp` file holds and how it was made (`format/SPEC.md`).

use crate::json::{self, Num, Section, num3};
use crate::options::{Outcome, built_cost, describe_geometry, describe_grid, open_bsp, per_primitive};
use clap::Args as ClapArgs;
use ropebsp::build::stats::TreeStats;
use ropebsp::file::{BspFile, SectionKind};
use ropebsp::layout::BuildRecord;
use ropebsp::view::RopeMode;
use serde::Serialize;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `bspc info`.
#[derive(ClapArgs)]
pub struct Args {
    /// The .bsp file.
    file: PathBuf,
    /// Also check the checksums of the header and of every section.
    #[arg(long)]
    verify: bool,
    /// Print one JSON object instead of text (docs/json.md).
    #[arg(long)]
    json: bool,
}

/// `bspc info --json`.
#[derive(Serialize)]
struct Info {
    file: String,
    version: String,
    bytes: usize,
    flags: u32,
    cleaned: bool,
    primitives: usize,
    triangles: usize,
    polygons: usize,
    spheres: usize,
    cones: usize,
    lights: usize,
    materials: usize,
    camera: bool,
    /// The scene box, min and max; `None` without primitives.
    bounds: Option<[[Num<f32>; 3]; 2]>,
    rope_mode: String,
    build: Option<Build>,
    sections: Vec<Section>,
    tree: Option<json::Tree>,
    grid: Option<json::Grid>,
    open_seconds: Num<f64>,
    checksums_ok: Option<bool>,
    checksum_error: Option<String>,
    verify_gb_per_s: Option<Num<f64>>,
}

/// The build record.
#[derive(Serialize)]
struct Build {
    method: &'static str,
    termination: &'static str,
    cost_traversal: Num<f32>,
    cost_intersection: Num<f32>,
    cost_parent: Num<f32>,
    max_depth: u32,
    leaf_size: u32,
    primitives: u32,
    grid_resolution: Option<[u32; 3]>,
    grid_density: Option<Num<f32>>,
    tool: String,
}

pub fn run(a: Args) -> Outcome {
    let t = Instant::now();
    let f = open_bsp(&a.file)?;
    let open_s = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let verified = a.verify.then(|| f.verify());
    let verify_s = t.elapsed().as_secs_f64();
    let h = f.header();
    let g = f.geometry();
    let tree = f.tree_record();
    let build = f.build_record();
    let cost = built_cost(&f);
    let tree_stats = f.tree().map(|v| TreeStats::of_view(&v, g.len(), &cost));
    let grid = f.grid();
    let gbps = |secs: f64| f.bytes().len() as f64 / secs.max(1e-9) / 1e9;
    if a.json {
        json::print(&Info {
            file: a.file.display().to_string(),
            version: format!("{}.{}", h.major, h.minor),
            bytes: f.bytes().len(),
            flags: h.flags,
            cleaned: f.cleaned(),
            primitives: g.len(),
            triangles: g.triangles.len(),
            polygons: g.polygons.len(),
            spheres: g.spheres.len(),
            cones: g.cones.len(),
            lights: f.lights().len(),
            materials: f.materials().len(),
            camera: f.camera().is_some(),
            bounds: (!g.is_empty()).then(|| [num3(tree.bounds.min), num3(tree.bounds.max)]),
            rope_mode: json::rope_mode(f.tree().map_or(RopeMode::None, |v| v.rope_mode)),
            build: build.map(|b| Build {
                method: b.method_name(),
                termination: b.termination_name(),
                cost_traversal: Num(b.cost_traversal),
                cost_intersection: Num(b.cost_intersection),
                cost_parent: Num(b.cost_parent),
                max_depth: b.max_depth,
                leaf_size: b.leaf_size,
                primitives: b.primitives,
                grid_resolution: b.grid_parameters().map(|g| g.0),
                grid_density: b.grid_parameters().and_then(|g| g.1).map(Num),
                tool: b.tool_name(),
            }),
            sections: Section::all(&f),
            tree: tree_stats.as_ref().map(json::Tree::from),
            grid: grid.as_ref().map(json::Grid::of),
            open_seconds: Num(open_s),
            checksums_ok: verified.as_ref().map(Result::is_ok),
            checksum_error: verified.as_ref().and_then(|r| r.as_ref().err()).map(ToString::to_string),
            verify_gb_per_s: verified.is_some().then(|| Num(gbps(verify_s))),
        })?;
    } else {
        println!(
            "{}: format {}.{}, {} bytes, {} sections, flags {:#x}; opened and checked in {:.2} ms ({:.2} GB/s)",
            a.file.display(),
            h.major,
            h.minor,
            f.bytes().len(),
            h.section_count,
            h.flags,
            open_s * 1e3,
            gbps(open_s)
        );
        let name = a.file.file_stem().map_or("file".into(), |s| s.to_string_lossy().into_owned());
        println!("{}", describe_geometry(&name, &g));
        println!(
            "scene: {} materials, {} lights, {}",
            f.materials().len(),
            f.lights().len(),
            if f.camera().is_some() { "a camera" } else { "no camera" }
        );
        match build {
            Some(b) => {
                let mut line = format!("built by {}: method {}", printable(&b.tool_name()), b.method_name());
                if b.method != BuildRecord::GRID {
                    line += &format!(
                        ", termination {} (depth bound {}, leaf size {})",
                        b.termination_name(),
                        b.max_depth,
                        b.leaf_size
                    );
                }
                if b.method == BuildRecord::SAH || b.method == BuildRecord::SAH_PERFECT_SPLITS {
                    line += &format!(
                        ", T_T {} T_i {} T_P {}",
                        b.cost_traversal, b.cost_intersection, b.cost_parent
                    );
                }
                if let Some((r, density)) = b.grid_parameters() {
                    line += &format!(", grid resolution {},{},{}", r[0], r[1], r[2]);
                    if let Some(k) = density {
                        line += &format!(" from density K = {k}");
                    }
                }
                let cleaned = if f.cleaned() { ", cleaned up" } else { "" };
                println!("{line}{cleaned}, {} primitives", b.primitives);
            }
            None => println!("no build record"),
        }
        if let (Some(s), Some(v)) = (&tree_stats, f.tree()) {
            println!("{}", describe_tree(s, v.rope_mode));
        }
        if let Some(v) = &grid {
            let h = v.header;
            println!("{}", describe_grid(v));
            println!(
                "grid box ({:.4}, {:.4}, {:.4}) .. ({:.4}, {:.4}, {:.4})",
                h.min[0], h.min[1], h.min[2], h.max[0], h.max[1], h.max[2]
            );
        }
        print_sections(&f);
        if let Some(r) = &verified {
            match r {
                Ok(()) => println!("checksums: all match ({:.2} GB/s)", gbps(verify_s)),
                Err(e) => println!("checksums: FAILED: {e}"),
            }
        }
    }
    Ok(match verified {
        Some(Err(e)) => {
            eprintln!("bspc: {}: checksums do not match: {e}", a.file.display());
            ExitCode::FAILURE
        }
        _ => ExitCode::SUCCESS,
    })
}

/// The section table: kind, name, elements, bytes and bytes per primitive.
pub fn print_sections(f: &BspFile) {
    let prims = f.geometry().len();
    println!("  {:>4}  {:<22} {:>10} {:>12} {:>10}", "kind", "section", "elements", "bytes", "B/prim");
    for e in f.sections() {
        println!(
            "  {:>4}  {:<22} {:>10} {:>12} {:>10}",
            e.kind,
            SectionKind(e.kind).name(),
            e.count,
            e.length,
            per_primitive(e.length as usize, prims)
        );
    }
}

/// One line about a tree: nodes, leaves, depth, references, cost and ropes.
pub fn describe_tree(s: &TreeStats, mode: RopeMode) -> String {
    format!(
        "tree: {} nodes ({} interior), {} leaves ({} empty), depth {}, {} references ({:.3} per primitive), \
         SAH cost {:.3}, {mode:?} ropes, {} neighbours per face, {} interior rope-tree nodes over all faces' trees",
        s.nodes,
        s.nodes - s.leaves,
        s.leaves,
        s.empty_leaves,
        s.depth,
        s.refs,
        s.refs_per_primitive(),
        s.sah_cost,
        s.neighbours().map_or("-".into(), |x| format!("{x:.3}")),
        s.rope_tree_interior
    )
}

/// `s` with its control characters escaped (`\u{1b}`), so that a name read from a
/// file cannot drive the terminal.
fn printable(s: &str) -> String {
    s.chars().map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() }).collect()
}
