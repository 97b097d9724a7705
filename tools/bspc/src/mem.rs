//! `bspc mem`: the memory footprint of every structure on one scene, array by
//! array, total and per primitive, beside the baselines, with the peak resident
//! memory each build adds.

use crate::options::{BuildArgs, Outcome, describe, load_scene};
use clap::Args as ClapArgs;
use ropebsp::build::grid::{self, Resolution};
use ropebsp::build::{Termination, median, ropes::add_ropes, sah};
use ropebsp::view::RopeMode;
use std::mem::size_of_val;
use std::process::ExitCode;

/// Arguments of `bspc mem`.
#[derive(ClapArgs)]
pub struct Args {
    /// The scene: a .nff or .obj file, or a built-in generator such as spd:balls:4.
    scene: String,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    build: BuildArgs,
}

/// One structure's footprint.
struct Row {
    name: String,
    arrays: Vec<(&'static str, usize)>,
    /// Peak resident memory the build added, if the system tells.
    peak: Option<usize>,
}

/// Peak resident memory added while `f` runs, from Linux's `VmHWM` after resetting
/// it through `/proc/self/clear_refs`; `None` elsewhere.
fn peak_of<T>(f: impl FnOnce() -> T) -> (T, Option<usize>) {
    let status = |key: &str| -> Option<usize> {
        let s = std::fs::read_to_string("/proc/self/status").ok()?;
        let line = s.lines().find(|l| l.starts_with(key))?;
        line.split_whitespace().nth(1)?.parse::<usize>().ok().map(|kb| kb * 1024)
    };
    let reset = std::fs::write("/proc/self/clear_refs", "5").is_ok();
    let before = status("VmRSS:");
    let out = f();
    let peak = status("VmHWM:");
    (
        out,
        match (reset, before, peak) {
            (true, Some(b), Some(p)) => Some(p.saturating_sub(b)),
            _ => None,
        },
    )
}

pub fn run(a: Args) -> Outcome {
    a.build.init_threads()?;
    let scene = load_scene(&a.scene)?;
    let g = scene.view();
    let n = scene.len().max(1) as f64;
    let opts = a.build.sah(Termination::Auto);
    let mut rows = vec![Row {
        name: "geometry".into(),
        arrays: g.arrays().into_iter().filter(|x| x.1 > 0).collect(),
        peak: None,
    }];
    for (name, mode) in [
        ("kd-tree", RopeMode::None),
        ("kd-tree + ropes", RopeMode::Ropes),
        ("kd-tree + rope trees", RopeMode::Trees),
    ] {
        let (bsp, peak) = peak_of(|| {
            let mut b = sah::build(&g, &opts);
            add_ropes(&mut b, mode);
            b
        });
        rows.push(Row {
            name: name.into(),
            arrays: bsp.arrays().into_iter().filter(|x| x.1 > 0).collect(),
            peak,
        });
    }
    let (median, peak) = peak_of(|| median::build(&g, &median::MedianOptions::default()));
    rows.push(Row {
        name: "median kd-tree (method A)".into(),
        arrays: median.arrays().into_iter().filter(|x| x.1 > 0).collect(),
        peak,
    });
    let (built, peak) = peak_of(|| grid::build(&g, Resolution::Density(grid::DEFAULT_DENSITY)));
    let grid = built?;
    let [x, y, z] = grid.header.resolution;
    rows.push(Row {
        name: format!("grid {x}x{y}x{z} (method G)"),
        arrays: vec![
            ("header", size_of_val(&grid.header)),
            ("cell starts", size_of_val(&grid.cell_start[..])),
            ("references", size_of_val(&grid.refs[..])),
        ],
        peak,
    });
    baselines(&g, &mut rows);
    if a.json {
        let items: Vec<String> = rows
            .iter()
            .map(|r| {
                let arrays: Vec<String> = r.arrays.iter().map(|(k, v)| format!("{k:?}:{v}")).collect();
                let total: usize = r.arrays.iter().map(|x| x.1).sum();
                format!(
                    "{{\"name\":{:?},\"bytes\":{total},\"bytes_per_primitive\":{:.3},\"peak_build_bytes\":{},\"arrays\":{{{}}}}}",
                    r.name,
                    total as f64 / n,
                    r.peak.map_or("null".into(), |p| p.to_string()),
                    arrays.join(",")
                )
            })
            .collect();
        println!(
            "{{\"scene\":{:?},\"primitives\":{},\"structures\":[{}]}}",
            scene.name,
            scene.len(),
            items.join(",")
        );
        return Ok(ExitCode::SUCCESS);
    }
    println!("{}", describe(&scene));
    println!("{:<28} {:>12} {:>10} {:>14}", "structure / array", "bytes", "B/prim", "peak build MB");
    for r in &rows {
        let total: usize = r.arrays.iter().map(|x| x.1).sum();
        let peak = r.peak.map_or("-".into(), |p| format!("{:.1}", p as f64 / (1 << 20) as f64));
        println!("{:<28} {:>12} {:>10.2} {:>14}", r.name, total, total as f64 / n, peak);
        for (k, v) in &r.arrays {
            println!("  {:<26} {:>12} {:>10.2}", k, v, *v as f64 / n);
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The baselines this bspc was built with.
fn baselines(g: &ropebsp::geom::GeometryView<'_>, rows: &mut Vec<Row>) {
    let _ = (g, &rows);
    #[cfg(feature = "obvhs")]
    {
        use ropebsp::baseline::Baseline;
        use ropebsp::baseline::obvhs::{ObvhsBvh2, ObvhsCwBvh, ObvhsPreset};
        for p in ObvhsPreset::ALL {
            let (b, peak) = peak_of(|| ObvhsBvh2::build(g, p));
            if let Ok(b) = b {
                rows.push(Row { name: b.name().into(), arrays: vec![("structure", b.bytes())], peak });
            }
            let (b, peak) = peak_of(|| ObvhsCwBvh::build(g, p));
            if let Ok(b) = b {
                rows.push(Row { name: b.name().into(), arrays: vec![("structure", b.bytes())], peak });
            }
        }
    }
    #[cfg(feature = "embree")]
    {
        use ropebsp::baseline::Baseline;
        use ropebsp::baseline::embree::{Embree, EmbreeQuality};
        for q in [EmbreeQuality::Medium, EmbreeQuality::High] {
            let (b, peak) = peak_of(|| Embree::build(g, q));
            if let Ok(b) = b {
                rows.push(Row { name: b.name().into(), arrays: vec![("structure", b.bytes())], peak });
            }
        }
    }
}
