//! `bspc check`: every traversal against brute force, ray for ray.

use crate::json::{self, Num};
use crate::options::{
    BuildArgs, GridArgs, Outcome, TerminationArg, describe, describe_grid, fits, light_count,
    random_ray_count, refuse_build_flags_for_file, usage_error,
};
use crate::source::Source;
use clap::Args as ClapArgs;
use indicatif::{ProgressBar, ProgressStyle};
use ropebsp::build::Termination;
use ropebsp::lab::check::{Workload, blocked_share, check};
use ropebsp::method::{self, GridChoice, METHODS, Method, Structure, build_all};
use ropebsp::trace::{MailboxKind, Tracer};
use ropebsp::view::RopeMode;
use ropebsp::{Accel, Hit, Ray, SceneView};
use serde::Serialize;
use std::error::Error;
use std::fmt::Display;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Arguments of `bspc check`.
#[derive(ClapArgs)]
pub struct Args {
    /// The scene: a .nff or .obj file, or a built-in generator such as spd:balls:4.
    scene: String,
    /// Random rays besides the eye rays.
    #[arg(long, default_value_t = 100_000, value_parser = random_ray_count)]
    rays: usize,
    /// Seed of the random rays.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Eye rays through the pixel corners of a SIZE × SIZE image: (SIZE + 1)² rays.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=ropebsp::render::MAX_SIZE as i64))]
    size: u32,
    /// Show no progress while working; the summary is printed all the same.
    #[arg(long)]
    quiet: bool,
    /// When a node becomes a leaf [default: both].
    #[arg(long, value_enum)]
    termination: Option<TerminationArg>,
    /// Check only the SAH tree's traversals, not every method of Table 2.
    #[arg(long)]
    sah_only: bool,
    /// Print one JSON object at the end instead of tables (docs/json.md).
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    build: BuildArgs,
    #[command(flatten)]
    grid: GridArgs,
}

pub fn run(a: Args) -> Outcome {
    if let Some(flag) = a.grid.given().filter(|_| a.sah_only) {
        usage_error("check", format!("{flag} sets the grid of Table 2's methods, which --sah-only skips"));
    }
    // Without --sah-only, the methods of Table 2 are built from the file's
    // primitives with the SAH flags.
    refuse_build_flags_for_file("check", &a.scene, a.termination.is_some(), a.sah_only.then_some(&a.build));
    a.build.init_threads()?;
    // A .bsp file is traversed in place, and the oracle tests its primitives there.
    let source = Source::open(&a.scene)?;
    let scene = source.view();
    let mut out = Report { json: a.json, results: Vec::new() };
    out.say(describe(source.name(), &scene));
    let spinner = |msg: &str| {
        let pb = if a.quiet { ProgressBar::hidden() } else { ProgressBar::new_spinner() };
        pb.set_style(
            ProgressStyle::with_template("{spinner} {msg} {elapsed}")
                .unwrap_or(ProgressStyle::default_spinner()),
        );
        pb.set_message(msg.to_string());
        pb.enable_steady_tick(Duration::from_millis(120));
        pb
    };
    let pb = spinner("casting every ray against every primitive (the oracle)");
    let t = Instant::now();
    // Every eye ray, its hit's shadow rays (to each light, and a light beside the
    // scene without lights), reflection and segment, and the random rays, each
    // with the oracle's answer and each traversal's.
    let eye = u64::from(a.size + 1).pow(2);
    let per_eye = 2 * size_of::<(Ray, Option<Hit>)>() as u64 * (3 + light_count(&scene) + 1);
    fits(
        eye * per_eye + a.rays as u64 * 2 * size_of::<(Ray, Option<Hit>)>() as u64,
        &format!(
            "checking {eye} eye rays and the shadow rays of their hits to {} lights",
            light_count(&scene)
        ),
        "give a smaller --size or --rays, or a scene with fewer lights",
    )?;
    let work = Workload::new(&scene, a.size, a.rays, a.seed);
    pb.finish_and_clear();
    let oracle_s = t.elapsed().as_secs_f64();
    out.say(format_args!(
        "oracle: {} eye, {} random, {} shadow, {} segment, {} reflection rays in {oracle_s:.1} s",
        work.eye.len(),
        work.random.len(),
        work.shadow.len(),
        work.segment.len(),
        work.reflection.len(),
    ));
    let (shadow, segment) = (blocked_share(&work.shadow), blocked_share(&work.segment));
    let share = |s: Option<f64>| s.map_or("no rays".to_string(), |s| format!("{:.1}% blocked", s * 100.0));
    out.say(format_args!("occlusion: shadow {}, segment {}", share(shadow), share(segment)));
    let g = scene.geometry;
    let mut failed = false;
    if let Some(f) = source.file() {
        if let Some(v) = f.tree() {
            out.say(format_args!(
                "tree (file): {} nodes, {} leaves, {:?} ropes",
                v.nodes.len(),
                v.leaf_count(),
                v.rope_mode
            ));
            out.header();
            failed |= out.report(&Accel::stack(v), "file", &work);
            if v.rope_mode != RopeMode::None {
                failed |= out.report(&Accel::tree(v), "file", &work);
            }
        }
        if let Some(v) = f.grid() {
            // Method G, without and with each kind of mailbox.
            out.say(format_args!("{} (file)", describe_grid(&v)));
            out.header();
            for accel in with_mailboxes(Accel::grid(v)) {
                failed |= out.report(&accel, "file", &work);
            }
        }
    }
    let modes = if source.file().is_some() {
        Vec::new()
    } else {
        a.termination.unwrap_or(TerminationArg::Both).modes()
    };
    // The stack traversal, plain ropes and rope trees over the SAH tree.
    let sah_methods = ["B", "R", "C"].map(method::find).into_iter().collect::<Result<Vec<_>, _>>()?;
    for termination in modes {
        let settings = a.build.settings(termination, GridChoice::LeastCost);
        let m = build_all(&scene, &sah_methods, &settings).map_err(|e| format!("{}: {e}", a.scene))?;
        if let Structure::Tree(b) = &m.built[0].structure {
            out.say(format_args!(
                "tree ({termination:?}): {} nodes, {} leaves, built in {:.1} ms",
                b.nodes.len(),
                b.leaf_count(),
                m.built[0].tcb * 1e3
            ));
        }
        out.header();
        for b in &m.built {
            let label = format!("{termination:?}").to_lowercase();
            failed |= out.report(&b.structure.accel(g), &label, &work);
        }
    }
    if !a.sah_only {
        failed |=
            check_all(&scene, &work, &a.build, &a.grid, &mut out).map_err(|e| format!("{}: {e}", a.scene))?;
    }
    if failed && source.file().is_some() {
        eprintln!(
            "bspc: {0} answers some rays wrongly; its checksums were not verified: bspc info {0} --verify",
            a.scene
        );
    }
    out.say(if failed {
        "FAILED: some method disagrees with brute force"
    } else {
        "all methods agree with brute force"
    });
    if a.json {
        json::print(&Check {
            scene: source.name(),
            primitives: scene.len(),
            oracle: Oracle {
                eye: work.eye.len(),
                random: work.random.len(),
                shadow: work.shadow.len(),
                segment: work.segment.len(),
                reflection: work.reflection.len(),
                blocked_share: Blocked { shadow: shadow.map(Num), segment: segment.map(Num) },
                seconds: Num(oracle_s),
            },
            results: out.results,
            agree: !failed,
        })?;
    }
    Ok(if failed { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}

/// `accel` without and with each kind of mailbox.
fn with_mailboxes(accel: Accel<'_>) -> [Accel<'_>; 3] {
    [accel, accel.with_mailbox(MailboxKind::Hashed), accel.with_mailbox(MailboxKind::Stamps)]
}

/// Every method of Table 2 with the paper's termination: casts every ray of
/// `work` with every method, without and with each kind of mailbox, and prints a
/// table; `true` when some method disagrees with brute force.
fn check_all(
    scene: &SceneView<'_>,
    work: &Workload,
    build: &BuildArgs,
    grid: &GridArgs,
    out: &mut Report,
) -> Result<bool, Box<dyn Error>> {
    let all: Vec<&'static Method> = METHODS.iter().collect();
    let m = build_all(scene, &all, &build.settings(Termination::Paper, grid.choice(GridChoice::LeastCost)))?;
    let removed = |name| m.built.iter().find(|b| b.method.name == name).map_or(0, |b| b.removed);
    out.say(format_args!(
        "methods of Table 2 (paper termination): grid {}; cleaning removed {} BSP and {} grid references",
        m.grid.as_deref().unwrap_or("-"),
        removed("BC"),
        removed("GC")
    ));
    out.header();
    let mut failed = false;
    for b in &m.built {
        for accel in with_mailboxes(b.structure.accel(scene.geometry)) {
            failed |= out.report(&accel, b.method.name, work);
        }
    }
    Ok(failed)
}

/// What `check` reports: text as it goes, or, with `--json`, the results
/// gathered for one JSON object at the end.
struct Report {
    json: bool,
    results: Vec<CheckRow>,
}

impl Report {
    /// Prints a line of the text report.
    fn say(&self, line: impl Display) {
        if !self.json {
            println!("{line}");
        }
    }

    /// The column heads of [`Report::report`].
    fn header(&self) {
        self.say(format_args!(
            "{:<22} {:<11} {:>9} {:>9} {:>8} {:>7} {:>9}",
            "method", "rays", "count", "hits", "disagree", "errors", "Mrays/s"
        ));
    }

    /// Checks `tracer`, one row per ray kind; `true` if it disagreed or failed.
    fn report(&mut self, tracer: &dyn Tracer, label: &str, work: &Workload) -> bool {
        let mut failed = false;
        for t in check(tracer, work) {
            failed |= t.disagreements > 0 || t.errors > 0;
            let mrays = t.rays as f64 / t.seconds.max(1e-9) / 1e6;
            self.say(format_args!(
                "{:<22} {:<11} {:>9} {:>9} {:>8} {:>7} {:>9.2}",
                format!("{}/{label}", tracer.name()),
                t.kind.name(),
                t.rays,
                t.hits,
                t.disagreements,
                t.errors,
                mrays
            ));
            if let Some(first) = &t.first {
                self.say(format_args!("    first: {first}"));
            }
            if self.json {
                self.results.push(CheckRow {
                    traversal: tracer.name().to_string(),
                    method: label.to_string(),
                    kind: t.kind.name(),
                    rays: t.rays,
                    hits: t.hits,
                    disagreements: t.disagreements,
                    errors: t.errors,
                    mrays_per_s: (t.rays > 0).then_some(Num(mrays)),
                    first_disagreement: t.first,
                });
            }
        }
        failed
    }
}

/// `bspc check --json`.
#[derive(Serialize)]
struct Check<'a> {
    scene: &'a str,
    primitives: usize,
    oracle: Oracle,
    results: Vec<CheckRow>,
    agree: bool,
}

/// The rays cast, by kind, the share of the occlusion rays blocked, and the
/// oracle's time.
#[derive(Serialize)]
struct Oracle {
    eye: usize,
    random: usize,
    shadow: usize,
    segment: usize,
    reflection: usize,
    blocked_share: Blocked,
    seconds: Num<f64>,
}

/// Of the shadow rays and of the segments, the share the oracle finds blocked
/// (`None`: no rays of that kind).
#[derive(Serialize)]
struct Blocked {
    shadow: Option<Num<f64>>,
    segment: Option<Num<f64>>,
}

/// One traversal on one kind of ray.
#[derive(Serialize)]
struct CheckRow {
    traversal: String,
    method: String,
    kind: &'static str,
    rays: usize,
    hits: usize,
    disagreements: usize,
    errors: usize,
    /// `None` for a kind without rays.
    mrays_per_s: Option<Num<f64>>,
    first_disagreement: Option<String>,
}
