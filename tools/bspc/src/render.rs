//! `bspc render`: a Whitted rendering by the SPD rules to a PNG, or a heatmap of its
//! traversal steps or intersection tests per pixel.

use crate::options::{BuildArgs, OneTermination, Outcome, check_output, check_sources, describe, load_scene};
use clap::{Args as ClapArgs, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use ropebsp::build::{ropes::add_ropes, sah};
use ropebsp::file;
use ropebsp::render::{RayCounts, RenderOptions, heatmap::heatmap, render};
use ropebsp::trace::{RopeTracer, StackTracer, Tracer};
use ropebsp::view::RopeMode;
use std::error::Error;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `bspc render`.
#[derive(ClapArgs)]
pub struct Args {
    /// The scene: a .nff or .obj file, or a built-in generator such as spd:balls:4.
    scene: String,
    /// The PNG to write, replaced atomically (written beside it, then renamed); a
    /// symbolic link is followed and the file it points to replaced.
    #[arg(short, long)]
    output: PathBuf,
    /// The traversal.
    #[arg(long, value_enum, default_value = "rope-trees")]
    method: Method,
    /// An N × N image from (N + 1)² eye rays through the pixel corners.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=ropebsp::render::MAX_SIZE as i64))]
    size: u32,
    /// Levels of the ray tree, the eye ray being level 1.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=ropebsp::render::MAX_DEPTH as i64))]
    depth: u32,
    /// Write a false-colour picture of traversal steps or intersection tests per
    /// pixel (the mean over its four corner rays' whole ray trees) instead.
    #[arg(long, value_enum)]
    heatmap: Option<Heat>,
    /// When a node becomes a leaf.
    #[arg(long, value_enum, default_value = "paper")]
    termination: OneTermination,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    build: BuildArgs,
}

/// The traversals `bspc render` offers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Method {
    /// The recursive stack traversal.
    Stack,
    /// Ropes to neighbour nodes.
    Ropes,
    /// Rope trees.
    RopeTrees,
}

/// What a heatmap shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Heat {
    /// Traversal steps.
    Steps,
    /// Ray–primitive intersection tests.
    Tests,
}

pub fn run(a: Args) -> Outcome {
    check_output("render", &a.scene, &a.output);
    a.build.init_threads()?;
    let scene = load_scene(&a.scene)?;
    check_sources("render", &scene, &a.output);
    println!("{}", describe(&scene));
    let termination = a.termination.mode();
    let g = scene.view();
    let t = Instant::now();
    let mut bsp = sah::build(&g, &a.build.sah(termination));
    match a.method {
        Method::Stack => {}
        Method::Ropes => add_ropes(&mut bsp, RopeMode::Ropes),
        Method::RopeTrees => add_ropes(&mut bsp, RopeMode::Trees),
    }
    let built = t.elapsed().as_secs_f64();
    let tracer: Box<dyn Tracer + '_> = match a.method {
        Method::Stack => Box::new(StackTracer(bsp.view(g))),
        _ => Box::new(RopeTracer(bsp.view(g))),
    };
    println!("tree: {} nodes, {} leaves, built in {:.1} ms", bsp.nodes.len(), bsp.leaf_count(), built * 1e3);
    let opts = RenderOptions { size: a.size, depth: a.depth, count: a.heatmap.is_some(), record: false };
    let pb = if a.quiet { ProgressBar::hidden() } else { ProgressBar::new(u64::from(a.size) + 1) };
    pb.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} rows {elapsed}")
            .unwrap_or(ProgressStyle::default_bar()),
    );
    let t = Instant::now();
    let out = render(&scene, tracer.as_ref(), &opts, &|| pb.inc(1))?;
    let seconds = t.elapsed().as_secs_f64();
    pb.finish_and_clear();
    print_counts(&out.counts);
    println!("rendered with {} in {seconds:.2} s", tracer.name());
    match a.heatmap {
        None => write_png(&a.output, out.size, out.size, &out.rgb8())?,
        Some(heat) => {
            let (what, values) = match heat {
                Heat::Steps => ("traversal steps", out.pixel_counts(|s| s.traversal_steps)),
                Heat::Tests => ("intersection tests", out.pixel_counts(|s| s.intersection_tests)),
            };
            let h = heatmap(&values, out.size);
            println!(
                "heatmap of {what} per pixel: colour bar {:.1} .. {:.1} (99.5th percentile), largest {:.1}",
                h.low, h.high, h.max
            );
            println!(
                "totals: {} traversal steps, {} intersection tests",
                out.stats.traversal_steps, out.stats.intersection_tests
            );
            write_png(&a.output, h.width, h.height, &h.rgb)?;
        }
    }
    println!("wrote {}", a.output.display());
    Ok(ExitCode::SUCCESS)
}

/// Prints the ray counts by kind.
pub fn print_counts(c: &RayCounts) {
    println!(
        "rays: {} eye ({} hit), {} shadow ({} blocked), {} reflected, {} refracted ({} secondary hit), {} in all",
        c.eye,
        c.eye_hits,
        c.shadow,
        c.shadow_blocked,
        c.reflected,
        c.refracted,
        c.secondary_hits,
        c.total()
    );
}

/// Writes an 8-bit RGB PNG, atomically, as `.bsp` files are written.
fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<(), Box<dyn Error>> {
    let written = file::write_atomically(path, |w| {
        let mut enc = png::Encoder::new(w, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Best);
        let mut w = enc.write_header().map_err(std::io::Error::other)?;
        w.write_image_data(rgb).map_err(std::io::Error::other)?;
        w.finish().map_err(std::io::Error::other)
    });
    written.map_err(|e| format!("{}: {e}", path.display()).into())
}
