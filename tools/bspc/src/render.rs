//! `bspc render`: a Whitted rendering by the SPD rules to a PNG, or a heatmap of its
//! traversal steps or intersection tests per pixel.

use crate::alloc::peak_of;
use crate::options::{
    BuildArgs, OneTermination, Outcome, check_output, check_sources, describe, fits,
    refuse_build_flags_for_file,
};
use crate::source::Source;
use clap::{Args as ClapArgs, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use ropebsp::build::{ropes::set_ropes, sah};
use ropebsp::file;
use ropebsp::render::{RayCounts, RenderOptions, heatmap::heatmap, render};
use ropebsp::trace::Tracer;
use ropebsp::view::RopeMode;
use ropebsp::{Accel, BspFile};
use std::error::Error;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `bspc render`.
#[derive(ClapArgs)]
pub struct Args {
    /// The scene: a .nff or .obj file, a built-in generator such as spd:balls:4,
    /// or a .bsp file, which is rendered in place from its mapping (a mapped file
    /// must not be truncated while it is read: replace it by renaming a new one
    /// over it, as `bspc build` does).
    scene: String,
    /// The PNG to write, replaced atomically (written beside it, then renamed); a
    /// symbolic link is followed and the file it points to replaced.
    #[arg(short, long)]
    output: PathBuf,
    /// The traversal [default: rope-trees; for a .bsp file, the one its ropes
    /// call for].
    #[arg(long, value_enum)]
    traversal: Option<Traversal>,
    /// An N × N image from (N + 1)² eye rays through the pixel corners.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=ropebsp::render::MAX_SIZE as i64))]
    size: u32,
    /// Levels of the ray tree, the eye ray being level 1.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=ropebsp::render::MAX_RAY_DEPTH as i64))]
    depth: u32,
    /// Write a false-colour picture of traversal steps or intersection tests per
    /// pixel (the mean over its four corner rays' whole ray trees) instead.
    #[arg(long, value_enum)]
    heatmap: Option<Heat>,
    /// When a node becomes a leaf (a scene's tree; a file's is built already).
    #[arg(long, value_enum)]
    termination: Option<OneTermination>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    #[command(flatten)]
    build: BuildArgs,
}

/// The traversals `bspc render` offers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Traversal {
    /// The recursive stack traversal.
    Stack,
    /// Ropes to neighbour nodes.
    Ropes,
    /// Rope trees.
    RopeTrees,
}

impl Traversal {
    fn ropes(self) -> RopeMode {
        match self {
            Traversal::Stack => RopeMode::None,
            Traversal::Ropes => RopeMode::Ropes,
            Traversal::RopeTrees => RopeMode::Trees,
        }
    }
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
    refuse_build_flags_for_file("render", &a.scene, a.termination.is_some(), Some(&a.build));
    a.build.init_threads()?;
    let source = Source::open(&a.scene)?;
    if let Source::Scene(s) = &source {
        check_sources("render", s, &a.output);
    }
    let scene = source.view();
    println!("{}", describe(source.name(), &scene));
    // The colours of the pixel corners and the image, and each corner's counts
    // for a heatmap.
    let corners = u64::from(a.size + 1).pow(2);
    let per_corner = 3 * size_of::<glam::Vec3>() as u64 + if a.heatmap.is_some() { 64 } else { 0 };
    fits(corners * per_corner, &format!("a {0} × {0} image", a.size), "give a smaller --size")?;
    let built;
    let accel = match source.file() {
        Some(f) => file_accel(f, a.traversal)?,
        None => {
            let termination = a.termination.unwrap_or(OneTermination::Paper).mode();
            let t = Instant::now();
            let mut bsp = sah::build(&scene.geometry, &a.build.sah(termination));
            set_ropes(&mut bsp, a.traversal.unwrap_or(Traversal::RopeTrees).ropes());
            let ms = t.elapsed().as_secs_f64() * 1e3;
            println!("tree: {} nodes, {} leaves, built in {ms:.1} ms", bsp.nodes.len(), bsp.leaf_count());
            built = bsp;
            Accel::tree(built.view(scene.geometry))
        }
    };
    let opts = RenderOptions {
        size: a.size,
        depth: a.depth,
        count: a.heatmap.is_some(),
        ..RenderOptions::default()
    };
    let pb = if a.quiet { ProgressBar::hidden() } else { ProgressBar::new(u64::from(a.size) + 1) };
    pb.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} rows {elapsed}")
            .unwrap_or(ProgressStyle::default_bar()),
    );
    let t = Instant::now();
    let (out, heap) = peak_of(|| render(&scene, &accel, &opts, &|| pb.inc(1)));
    let out = out?;
    let seconds = t.elapsed().as_secs_f64();
    pb.finish_and_clear();
    print_counts(&out.counts);
    println!("rendered with {} in {seconds:.2} s; heap at most {} while rendering", accel.name(), mib(heap));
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

/// The structure of file `f` with the traversal asked for: the stack traversal
/// fits any tree, ropes and rope trees only a tree that has them.
fn file_accel(f: &BspFile, traversal: Option<Traversal>) -> Result<Accel<'_>, Box<dyn Error>> {
    let Some(traversal) = traversal else { return Ok(f.accel()) };
    let tree = f.tree().ok_or("--traversal: the file holds a grid, not a tree")?;
    match traversal {
        Traversal::Stack => Ok(Accel::stack(tree)),
        t if t.ropes() == tree.rope_mode => Ok(Accel::tree(tree)),
        t => Err(format!("--traversal {t:?}: the file's tree has {:?} ropes", tree.rope_mode).into()),
    }
}

/// Bytes in MiB, to one place.
fn mib(bytes: usize) -> String {
    format!("{:.1} MiB", bytes as f64 / (1 << 20) as f64)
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
