//! `bspc measure`: the <Λ,Δ> measure of Table 2 for each scene and method, with the
//! paper's row beside each one, the TTR ratios the paper discusses, and the check
//! that every method casts the same rays.

use crate::alloc::peak_of;
use crate::json::{self, Num};
use crate::options::{BuildArgs, GridArgs, OneTermination, Outcome, at_least_one};
use crate::render::print_counts;
use crate::source::Source;
use clap::{Args as ClapArgs, ValueEnum};
use ropebsp::lab::ci::{Interval, median, paired_ratio};
use ropebsp::lab::measure::{ByKind, Measure, PaperRow, RATIOS, count, paper_row, paper_rows, replay};
use ropebsp::method::{GridChoice, METHODS, Variant, build_all, find};
use ropebsp::rays::Rng;
use ropebsp::render::{RayCounts, Record, RenderOptions, cast_all};
use ropebsp::trace::{MailboxKind, Tracer};
use ropebsp::{Accel, SceneView};
use serde::Serialize;
use std::error::Error;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `bspc measure`.
#[derive(ClapArgs)]
pub struct Args {
    /// Scenes: .nff or .obj files, built-in generators such as spd:balls:4, or
    /// .bsp files (their own structures measured, read in place).
    scenes: Vec<String>,
    /// Methods, comma-separated, by the paper's letters where it has them (see
    /// `--list-methods`) [default: the paper's Table 2, A,B,BC,C,CC,G, then the
    /// variants Ae, Bs, GF and the null control B'].
    #[arg(long, value_delimiter = ',')]
    methods: Vec<String>,
    /// Print the methods known and stop.
    #[arg(long)]
    list_methods: bool,
    /// Add the six SPD scenes from ../shared/spd (or $ROPEBSP_SHARED/spd).
    #[arg(long)]
    spd_all: bool,
    /// Tab-separated output.
    #[arg(long, conflicts_with = "json")]
    tsv: bool,
    /// JSON output: one object per scene, one per line (docs/json.md).
    #[arg(long)]
    json: bool,
    /// Render N × N pixels from (N + 1)² eye rays (the paper: 512).
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=ropebsp::render::MAX_SIZE as i64))]
    size: u32,
    /// Levels of the ray tree, the eye ray being level 1.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=ropebsp::render::MAX_RAY_DEPTH as i64))]
    depth: u32,
    /// Rounds of casting every method's rays again, the methods in a fresh random
    /// order each round; TTR is the median of the rounds, and every TTR ratio the
    /// median of its rounds' ratios with a 95% bootstrap interval.
    #[arg(long, default_value_t = 3, value_parser = at_least_one)]
    runs: usize,
    /// Each round casts a method's rays as many times as takes at least this
    /// long (TTR is the time of one cast).
    #[arg(long, default_value_t = 1.0, value_parser = not_negative)]
    min_seconds: f64,
    /// When a node becomes a leaf (the paper's: depth 18, 2 primitives).
    #[arg(long, value_enum, default_value = "paper")]
    termination: OneTermination,
    /// The mailbox every method casts with.
    #[arg(long, value_enum, default_value = "hashed")]
    mailbox: MailboxArg,
    #[command(flatten)]
    build: BuildArgs,
    /// The grid of G [default: the paper's resolution for its six SPD scenes
    /// (Table 2's G rows), else the density of least counted cost].
    #[command(flatten)]
    grid: GridArgs,
}

/// A time in seconds, zero or more.
fn not_negative(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        Ok(_) => Err("must be a finite number, 0 or more".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// The mailboxes on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum MailboxArg {
    /// 32 entries on the ray's stack, direct-mapped: a primitive whose entry
    /// another took is tested again.
    Hashed,
    /// A stamp per primitive and thread, as the paper's ray number kept with each
    /// object: no primitive is tested twice by one ray.
    Stamps,
}

/// The six SPD scenes of the paper.
const SPD: [&str; 6] = ["balls", "gears", "mount", "rings", "tetra", "tree"];

/// One measured row.
struct Row {
    /// The scene's name.
    scene: String,
    /// Its objects.
    objects: usize,
    method: String,
    /// The paper's method it is compared with.
    paper: String,
    measure: Measure,
    /// TTR of each round, seconds.
    rounds: Vec<f64>,
    /// TTR by kind of ray (eye, shadow, secondary), the median of the rounds.
    by_kind: [f64; 3],
}

/// A structure measured: its label, the paper's method it compares with, its
/// traversal, TCB, and whether it is a grid.
struct Subject<'a> {
    label: String,
    paper: String,
    accel: Accel<'a>,
    tcb: f64,
    grid: bool,
}

mod table;

use table::{header, report};

pub fn run(a: Args) -> Outcome {
    if a.list_methods {
        for m in METHODS {
            println!("{:<4} {}", m.name, m.about);
        }
        return Ok(ExitCode::SUCCESS);
    }
    a.build.init_threads()?;
    let termination = a.termination.mode();
    let paper = paper_rows();
    let methods = if a.methods.is_empty() {
        METHODS.iter().filter(|m| m.in_paper() || m.variant != Variant::AsSet).collect()
    } else {
        a.methods.iter().map(|name| find(name)).collect::<Result<Vec<_>, _>>()?
    };
    let mut scenes = a.scenes.clone();
    if a.spd_all {
        scenes.extend(spd_files()?);
    }
    if scenes.is_empty() {
        return Err("no scene: name one or more, or give --spd-all".into());
    }
    let mailbox = match a.mailbox {
        MailboxArg::Hashed => MailboxKind::Hashed,
        MailboxArg::Stamps => MailboxKind::Stamps,
    };
    let opts = RenderOptions { size: a.size, depth: a.depth, ..RenderOptions::default() };
    let text = !a.tsv && !a.json;
    let mut mismatches = Vec::new();
    if a.tsv {
        println!(
            "source\tscene\tmethod\tx\tNC\tRETNC\tREVWV\tNADC\tNAOIFC\tNRPRT\tNRPRT0\tNAT\tNATp\tTCB\tTTR\tTTR_eye\tTTR_shadow\tTTR_secondary"
        );
    }
    let (measured, peak) = peak_of(|| -> Result<(), Box<dyn Error>> {
        for spec in &scenes {
            let source = Source::open(spec)?;
            let scene = source.view();
            let name = source.name().to_string();
            // The first method's rays are kept, about (1 + lights) per level of
            // the ray tree for every eye ray, and each other method's start leaves.
            let lights = crate::options::light_count(&scene);
            let rays = u64::from(a.size + 1).pow(2) * (1 + lights) * u64::from(a.depth);
            let per_ray = size_of::<ropebsp::render::Cast>() as u64 + 4 * methods.len() as u64;
            crate::options::fits(
                rays * per_ray,
                &format!(
                    "{name}: keeping the rays of {} eye rays' trees to {lights} lights",
                    (a.size + 1).pow(2)
                ),
                "give a smaller --size or --depth, or a scene with fewer lights",
            )?;
            // G at the paper's resolution for its scenes, unless a grid flag says.
            let paper_grid = paper_row(&paper, &name, scene.len(), "G").and_then(|r| r.grid_res);
            let grid = a.grid.choice(paper_grid.map_or(GridChoice::LeastCost, GridChoice::Cells));
            let settings = a.build.settings(termination, grid);
            if text {
                println!("{name}: {} objects, {} × {} eye rays", scene.len(), a.size + 1, a.size + 1);
            }
            let built = match source.file() {
                Some(_) => None,
                None => Some(build_all(&scene, &methods, &settings)?),
            };
            let subjects: Vec<Subject<'_>> = match (&built, source.file()) {
                (Some(m), _) => m
                    .built
                    .iter()
                    .map(|b| {
                        let accel = b.structure.accel(scene.geometry);
                        Subject {
                            label: b.method.name.to_string(),
                            paper: b.method.paper.to_string(),
                            accel,
                            tcb: b.tcb,
                            grid: accel.as_grid().is_some(),
                        }
                    })
                    .collect(),
                (None, Some(f)) => f
                    .accels()
                    .into_iter()
                    .map(|x| Subject {
                        label: x.name().to_string(),
                        paper: String::new(),
                        accel: x,
                        tcb: 0.0,
                        grid: x.as_grid().is_some(),
                    })
                    .collect(),
                (None, None) => unreachable!("a scene is built, a file is mapped"),
            };
            let cost = source.file().map_or(settings.cost(), crate::options::built_cost);
            if text {
                for b in built.iter().flat_map(|m| &m.built) {
                    if let Some(g) = &b.grid {
                        println!("grid of {}: {g}", b.method.name);
                    }
                }
                println!("{}", header());
            }
            let rows = measure_scene(&scene, &name, &subjects, &cost, mailbox, &opts, &a, &mut mismatches)?;
            report(spec, &name, &rows, &paper, &a)?;
        }
        Ok(())
    });
    measured?;
    if text {
        println!("peak heap memory while measuring: {:.1} MiB", peak as f64 / (1 << 20) as f64);
    }
    if mismatches.is_empty() {
        if text && methods.len() > 1 {
            println!("ray counts identical for every method on every scene");
        }
        Ok(ExitCode::SUCCESS)
    } else {
        for m in &mismatches {
            eprintln!("bspc: FAILED: {m}");
        }
        Ok(ExitCode::FAILURE)
    }
}

/// Counts every subject's rendering of `scene` and times its rays: the first
/// subject's rays are kept, the others' start leaves only, their rays checked to
/// be the first's by fingerprint; then `a.runs` rounds, the subjects in a fresh
/// random order each, every subject's rays of each kind cast as many times as
/// take `a.min_seconds`.
#[allow(clippy::too_many_arguments)]
fn measure_scene(
    scene: &SceneView<'_>,
    name: &str,
    subjects: &[Subject<'_>],
    cost: &ropebsp::build::CostModel,
    mailbox: MailboxKind,
    opts: &RenderOptions,
    a: &Args,
    mismatches: &mut Vec<String>,
) -> Result<Vec<Row>, Box<dyn Error>> {
    let mut measures = Vec::new();
    let mut rays: Option<(ByKind, u64, RayCounts)> = None;
    let mut starts: Vec<Option<Vec<u32>>> = Vec::new();
    for s in subjects {
        let (cells, x) = s.accel.cells(cost);
        // The first subject's rays are kept; of the others, the start leaves of
        // those that take them, and of every one the rays' fingerprint.
        let record = match (&rays, s.accel.takes_start()) {
            (None, _) => Record::Casts,
            (Some(_), true) => Record::Starts,
            (Some(_), false) => Record::Fingerprint,
        };
        let opts = RenderOptions { record, ..*opts };
        let c = count(scene, &s.accel.with_mailbox(mailbox), &cells, x, s.tcb, s.grid, &opts)?;
        match &rays {
            None => {
                rays = Some((ByKind::new(c.casts), c.fingerprint, c.measure.counts));
                starts.push(None);
            }
            Some((by_kind, fingerprint, counts)) => {
                if c.fingerprint != *fingerprint || c.measure.counts != *counts {
                    mismatches.push(format!(
                        "{name}: methods {} and {} cast different rays:\n  {}: {counts:?}\n  {}: {:?}",
                        subjects[0].label, s.label, subjects[0].label, s.label, c.measure.counts
                    ));
                }
                starts.push(s.accel.takes_start().then(|| by_kind.starts(&c.starts)));
            }
        }
        measures.push(c.measure);
    }
    let Some((by_kind, _, _)) = rays else { return Ok(Vec::new()) };
    if !mismatches.is_empty() {
        return Err(mismatches.remove(0).into());
    }
    // The hits of each kind, by the first subject: every replay must find them.
    let first = subjects[0].accel.with_mailbox(mailbox);
    let hits: Vec<u64> = by_kind
        .ranges
        .iter()
        .map(|r| cast_all(&first, &by_kind.casts[r.clone()], None))
        .collect::<Result<_, _>>()?;
    let replay_kind = |i: usize, k: usize, times: usize| -> Result<f64, Box<dyn Error>> {
        let r = by_kind.ranges[k].clone();
        let from = starts[i].as_deref().map(|s| &s[r.clone()]);
        let accel = subjects[i].accel.with_mailbox(mailbox);
        let mut total = 0.0;
        for _ in 0..times {
            total += replay(&accel, &by_kind.casts[r.clone()], from, hits[k])?;
        }
        Ok(total / times as f64)
    };
    // One cast of everything, untimed: each subject's repetitions for min_seconds.
    let times: Vec<usize> = (0..subjects.len())
        .map(|i| {
            let once: f64 = (0..3).map(|k| replay_kind(i, k, 1)).sum::<Result<f64, _>>()?;
            Ok(((a.min_seconds / once.max(1e-9)).ceil() as usize).max(1))
        })
        .collect::<Result<_, Box<dyn Error>>>()?;
    // samples[round][subject][kind]: seconds of one cast.
    let mut samples = vec![vec![[0.0; 3]; subjects.len()]; a.runs];
    let mut rng = Rng::new(0x6d65_6173);
    for round in &mut samples {
        let mut order: Vec<usize> = (0..subjects.len()).collect();
        for i in (1..order.len()).rev() {
            order.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
        }
        for &i in &order {
            for (k, sample) in round[i].iter_mut().enumerate() {
                *sample = replay_kind(i, k, times[i])?;
            }
        }
    }
    Ok(subjects
        .iter()
        .zip(measures)
        .enumerate()
        .map(|(i, (s, mut measure))| {
            let rounds: Vec<f64> = samples.iter().map(|r| r[i].iter().sum()).collect();
            measure.ttr = median(&rounds);
            let by_kind =
                std::array::from_fn(|k| median(&samples.iter().map(|r| r[i][k]).collect::<Vec<_>>()));
            Row {
                scene: name.to_string(),
                objects: scene.len(),
                method: s.label.clone(),
                paper: s.paper.clone(),
                measure,
                rounds,
                by_kind,
            }
        })
        .collect())
}

/// The six SPD files, from `$ROPEBSP_SHARED/spd` or `../shared/spd`.
fn spd_files() -> Result<Vec<String>, Box<dyn Error>> {
    let dir = std::env::var_os("ROPEBSP_SHARED")
        .map_or_else(|| PathBuf::from("../shared"), PathBuf::from)
        .join("spd");
    SPD.iter()
        .map(|s| {
            let p = dir.join(format!("{s}.nff"));
            if p.is_file() {
                Ok(p.to_string_lossy().into_owned())
            } else {
                Err(format!(
                    "--spd-all: {} not found (run from beside ../shared, or set ROPEBSP_SHARED to the folder that holds spd/)",
                    p.display()
                )
                .into())
            }
        })
        .collect()
}

/// The TTR ratios between the methods of `rows`, one scene's, whose two methods
/// were measured: ours, the median of the rounds' ratios with its 95% interval,
/// and, where it is one of the paper's scenes, the paper's (of the methods ours
/// are compared with).
fn ratios(rows: &[Row], paper: &[PaperRow]) -> Vec<(String, Interval, Option<f64>)> {
    let row = |m: &str| rows.iter().find(|r| r.method == m);
    let theirs = |m: &str| {
        let r = row(m)?;
        paper_row(paper, &r.scene, r.objects, &r.paper).map(|p| p.measure.ttr)
    };
    RATIOS
        .iter()
        .filter_map(|&(n, d)| {
            let i = paired_ratio(&row(n)?.rounds, &row(d)?.rounds);
            Some((format!("{n}/{d}"), i, theirs(n).zip(theirs(d)).map(|(a, b)| a / b)))
        })
        .collect()
}
