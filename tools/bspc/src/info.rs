//! `bspc info`: what a `.bsp` file holds and how it was made (`format/SPEC.md`).

use crate::options::{
    Outcome, built_cost, describe_geometry, describe_grid, json_string, open_bsp, per_primitive,
};
use clap::Args as ClapArgs;
use ropebsp::build::stats::{CellStats, TreeStats};
use ropebsp::file::{BspFile, SectionKind};
use ropebsp::layout::BuildRecord;
use ropebsp::view::RopeMode;
use std::fmt::Write;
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
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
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
        let mut o = Json::default();
        o.str("file", &a.file.display().to_string());
        o.raw("version", format!("\"{}.{}\"", h.major, h.minor));
        o.raw("bytes", f.bytes().len().to_string());
        o.raw("flags", h.flags.to_string());
        o.raw("cleaned", f.cleaned().to_string());
        o.raw("primitives", g.len().to_string());
        o.raw("triangles", g.triangles.len().to_string());
        o.raw("polygons", g.polygons.len().to_string());
        o.raw("spheres", g.spheres.len().to_string());
        o.raw("cones", g.cones.len().to_string());
        o.raw("lights", f.lights().len().to_string());
        o.raw("materials", f.materials().len().to_string());
        o.raw("camera", f.camera().is_some().to_string());
        o.raw("bounds", format!("[{:?}, {:?}]", tree.bounds.min, tree.bounds.max));
        let rope_mode = f.tree().map_or(RopeMode::None, |v| v.rope_mode);
        o.str("rope_mode", &format!("{rope_mode:?}").to_lowercase());
        if let Some(b) = build {
            let mut r = Json::default();
            r.str("method", b.method_name());
            r.str("termination", b.termination_name());
            r.raw("cost_traversal", number(b.cost_traversal));
            r.raw("cost_intersection", number(b.cost_intersection));
            r.raw("cost_parent", number(b.cost_parent));
            r.raw("max_depth", b.max_depth.to_string());
            r.raw("leaf_size", b.leaf_size.to_string());
            r.raw("primitives", b.primitives.to_string());
            if let Some((res, density)) = b.grid_parameters() {
                r.raw("grid_resolution", format!("{res:?}"));
                r.raw("grid_density", density.map_or("null".into(), number));
            }
            r.str("tool", &b.tool_name());
            o.raw("build", r.finish());
        }
        let sections: Vec<String> = f
            .sections()
            .map(|e| {
                let mut j = Json::default();
                j.raw("kind", e.kind.to_string());
                j.str("name", SectionKind(e.kind).name());
                j.raw("count", e.count.to_string());
                j.raw("offset", e.offset.to_string());
                j.raw("bytes", e.length.to_string());
                j.finish()
            })
            .collect();
        o.raw("sections", format!("[{}]", sections.join(", ")));
        let tree_json = tree_stats.as_ref().map_or("null".into(), |s| {
            let mut t = Json::default();
            t.raw("nodes", s.nodes.to_string());
            t.raw("leaves", s.leaves.to_string());
            t.raw("empty_leaves", s.empty_leaves.to_string());
            t.raw("depth", s.depth.to_string());
            t.raw("references", s.refs.to_string());
            t.raw("sah_cost", format!("{:.6}", s.sah_cost));
            t.raw("neighbours_per_face", s.neighbours().map_or("null".into(), |x| format!("{x:.6}")));
            t.raw("rope_tree_interior", s.rope_tree_interior.to_string());
            t.finish()
        });
        o.raw("tree", tree_json);
        let grid_json = grid.as_ref().map_or("null".into(), |v| {
            let h = v.header;
            let s = CellStats::of_grid(v);
            let mut j = Json::default();
            j.raw("resolution", format!("{:?}", h.resolution));
            j.raw("min", format!("{:?}", h.min));
            j.raw("max", format!("{:?}", h.max));
            j.raw("cell_size", format!("{:?}", h.cell_size));
            j.raw("cells", s.cells.to_string());
            j.raw("empty_cells", s.empty_cells.to_string());
            j.raw("references", s.refs.to_string());
            j.finish()
        });
        o.raw("grid", grid_json);
        o.raw("open_seconds", format!("{open_s:.6}"));
        if let Some(r) = &verified {
            o.raw("checksums_ok", r.is_ok().to_string());
            if let Err(e) = r {
                o.str("checksum_error", &e.to_string());
            }
            o.raw("verify_gb_per_s", format!("{:.3}", gbps(verify_s)));
        }
        println!("{}", o.finish());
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

/// A JSON number, or `null` for a value JSON cannot hold.
fn number(x: f32) -> String {
    if x.is_finite() { x.to_string() } else { "null".into() }
}

/// A JSON object written by hand, one member at a time.
#[derive(Default)]
struct Json(String);

impl Json {
    /// A member whose value is already JSON.
    fn raw(&mut self, key: &str, value: String) {
        let sep = if self.0.is_empty() { "" } else { ", " };
        let _ = write!(self.0, "{sep}\"{key}\": {value}");
    }

    /// A string member.
    fn str(&mut self, key: &str, value: &str) {
        self.raw(key, json_string(value));
    }

    fn finish(self) -> String {
        format!("{{{}}}", self.0)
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
