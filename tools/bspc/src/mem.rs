//! `bspc mem`: the memory footprint of every structure on one scene (or of those
//! in a `.bsp` file), array by array, total and per primitive, beside the
//! baselines, with the most heap memory each build had in use.

use crate::alloc::peak_of;
use crate::json::{self, Num};
use crate::options::{BuildArgs, Outcome, describe_geometry, is_bsp, load_scene, open_bsp};
use clap::Args as ClapArgs;
use ropebsp::build::grid::{self, Resolution};
use ropebsp::build::{Termination, median, ropes::set_ropes, sah};
use ropebsp::geom::GeometryView;
use ropebsp::view::RopeMode;
use serde::Serialize;
use std::process::ExitCode;

/// Arguments of `bspc mem`.
#[derive(ClapArgs)]
pub struct Args {
    /// The scene: a .nff or .obj file, a built-in generator such as spd:balls:4,
    /// or a .bsp file (its structures, and the baselines over its primitives).
    scene: String,
    /// Print one JSON object instead of a table (docs/json.md).
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    build: BuildArgs,
}

/// `bspc mem --json`.
#[derive(Serialize)]
struct Mem<'a> {
    scene: &'a str,
    primitives: usize,
    structures: Vec<Structure<'a>>,
}

/// One structure's row.
#[derive(Serialize)]
struct Structure<'a> {
    name: &'a str,
    bytes: usize,
    bytes_per_primitive: Option<Num<f64>>,
    peak_build_bytes: Option<usize>,
    #[serde(serialize_with = "json::pairs")]
    arrays: &'a [(&'static str, usize)],
}

/// One structure's footprint.
struct Row {
    name: String,
    arrays: Vec<(&'static str, usize)>,
    /// The most heap bytes its build had in use (`None`: not built here).
    peak: Option<usize>,
}

impl Row {
    /// A row of the arrays that hold anything.
    fn new(
        name: impl Into<String>,
        arrays: impl IntoIterator<Item = (&'static str, usize)>,
        peak: Option<usize>,
    ) -> Row {
        Row { name: name.into(), arrays: arrays.into_iter().filter(|x| x.1 > 0).collect(), peak }
    }

    fn total(&self) -> usize {
        self.arrays.iter().map(|x| x.1).sum()
    }
}

/// A tree's name by what its ropes are.
fn tree_name(mode: RopeMode) -> &'static str {
    match mode {
        RopeMode::None => "kd-tree",
        RopeMode::Ropes => "kd-tree + ropes",
        RopeMode::Trees => "kd-tree + rope trees",
    }
}

pub fn run(a: Args) -> Outcome {
    a.build.init_threads()?;
    if is_bsp(&a.scene) {
        let f = open_bsp(&a.scene)?;
        let g = f.geometry();
        let mut rows = vec![Row::new("geometry", g.arrays(), None)];
        if let Some(v) = f.tree() {
            rows.push(Row::new(format!("{} (file)", tree_name(v.rope_mode)), v.arrays(), None));
        }
        if let Some(v) = f.grid() {
            let [x, y, z] = v.header.resolution;
            rows.push(Row::new(format!("grid {x}x{y}x{z} (file)"), v.arrays(), None));
        }
        rows.push(Row::new("whole file", [("bytes on disk", f.bytes().len())], None));
        baselines(&g, &mut rows);
        print(&a.scene, &g, &rows, a.json)?;
        return Ok(ExitCode::SUCCESS);
    }
    let scene = load_scene(&a.scene)?;
    let g = scene.geometry.view();
    let opts = a.build.sah(Termination::Auto);
    let mut rows = vec![Row::new("geometry", g.arrays(), None)];
    for mode in [RopeMode::None, RopeMode::Ropes, RopeMode::Trees] {
        let (bsp, peak) = peak_of(|| {
            let mut b = sah::build(&g, &opts);
            set_ropes(&mut b, mode);
            b.add_triangle_blocks(g.triangles);
            b
        });
        rows.push(Row::new(tree_name(mode), bsp.arrays(), Some(peak)));
    }
    let (median, peak) = peak_of(|| {
        let mut b = median::build(&g, &median::MedianOptions::default());
        b.add_triangle_blocks(g.triangles);
        b
    });
    rows.push(Row::new("median kd-tree (method A)", median.arrays(), Some(peak)));
    match peak_of(|| grid::build(&g, Resolution::Density(grid::DEFAULT_DENSITY))) {
        (Ok(grid), peak) => {
            let [x, y, z] = grid.header.resolution;
            rows.push(Row::new(format!("grid {x}x{y}x{z} (method G)"), grid.view(g).arrays(), Some(peak)));
        }
        (Err(e), _) => left_out("the grid", &e),
    }
    baselines(&g, &mut rows);
    print(&scene.name, &g, &rows, a.json)?;
    Ok(ExitCode::SUCCESS)
}

/// Says on standard error why a structure has no row.
fn left_out(what: &str, e: &dyn std::fmt::Display) {
    eprintln!("bspc: warning: {what} left out: {e}");
}

/// The rows as a table, or as one JSON object; bytes per primitive are left
/// blank (`null`) for a scene without primitives.
fn print(name: &str, g: &GeometryView<'_>, rows: &[Row], json: bool) -> Result<(), serde_json::Error> {
    let per_prim = |bytes: usize| (!g.is_empty()).then(|| bytes as f64 / g.len() as f64);
    if json {
        let structures = rows
            .iter()
            .map(|r| Structure {
                name: &r.name,
                bytes: r.total(),
                bytes_per_primitive: per_prim(r.total()).map(Num),
                peak_build_bytes: r.peak,
                arrays: &r.arrays,
            })
            .collect();
        return json::print(&Mem { scene: name, primitives: g.len(), structures });
    }
    println!("{}", describe_geometry(name, g));
    println!("{:<28} {:>12} {:>10} {:>15}", "structure / array", "bytes", "B/prim", "peak build KiB");
    for r in rows {
        let peak = r.peak.map_or("-".into(), |p| p.div_ceil(1024).to_string());
        let per = |bytes| per_prim(bytes).map_or("-".into(), |x| format!("{x:.2}"));
        println!("{:<28} {:>12} {:>10} {:>15}", r.name, r.total(), per(r.total()), peak);
        for (k, v) in &r.arrays {
            println!("  {:<26} {:>12} {:>10}", k, v, per(*v));
        }
    }
    per_triangle(g, rows);
    Ok(())
}

/// The triangle blocks' bytes per triangle in each tree (`format/SPEC.md`,
/// "`TriangleBlock`"), beside the bytes per triangle of Embree's structures.
fn per_triangle(g: &GeometryView<'_>, rows: &[Row]) {
    let triangles = g.triangles.len();
    if triangles == 0 {
        return;
    }
    let per = |bytes: usize| bytes as f64 / triangles as f64;
    let blocks = |r: &Row| r.arrays.iter().find(|a| a.0 == "triangle blocks").map(|a| a.1);
    let embree: Vec<String> = rows
        .iter()
        .filter(|r| r.name.starts_with("embree"))
        .filter_map(|r| {
            Some(format!("{} {:.1}", r.name, per(r.arrays.iter().find(|a| a.0 == "structure")?.1)))
        })
        .collect();
    for r in rows {
        if let Some(b) = blocks(r) {
            let beside = if embree.is_empty() {
                String::new()
            } else {
                format!("; Embree's structures: {}", embree.join(", "))
            };
            println!(
                "triangle blocks of {}: {:.1} bytes per triangle (36 per reference){beside}",
                r.name,
                per(b)
            );
        }
    }
}

/// The baselines this bspc was built with.
fn baselines(g: &GeometryView<'_>, rows: &mut Vec<Row>) {
    let _ = (g, &rows);
    #[cfg(feature = "obvhs")]
    {
        use ropebsp::Tracer;
        use ropebsp::lab::baseline::obvhs::{ObvhsBvh2, ObvhsCwBvh, ObvhsPreset};
        for p in ObvhsPreset::ALL {
            match peak_of(|| ObvhsBvh2::build(g, p)) {
                (Ok(b), peak) => rows.push(Row::new(b.name(), [("structure", b.bytes())], Some(peak))),
                (Err(e), _) => left_out("the obvhs BVH2", &e),
            }
            match peak_of(|| ObvhsCwBvh::build(g, p)) {
                (Ok(b), peak) => rows.push(Row::new(b.name(), [("structure", b.bytes())], Some(peak))),
                (Err(e), _) => left_out("the obvhs CWBVH", &e),
            }
        }
    }
    #[cfg(feature = "embree")]
    {
        use ropebsp::Tracer;
        use ropebsp::lab::baseline::embree::{Embree, EmbreeOptions};
        for o in EmbreeOptions::ALL {
            // Embree allocates through its own allocator: its device's peak is added
            // (the two peaks need not coincide, so the sum is an upper bound). Its
            // bytes are its memory monitor's: the structure, and its copy of the
            // primitives (in place of our geometry arrays).
            match peak_of(|| Embree::build(g, o)) {
                (Ok(b), peak) => {
                    let arrays =
                        [("structure", b.structure_bytes()), ("vertex, index buffers", b.buffer_bytes())];
                    rows.push(Row::new(b.name(), arrays, Some(peak + b.peak_bytes())))
                }
                (Err(e), _) => left_out("Embree", &e),
            }
        }
    }
}
