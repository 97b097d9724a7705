//! `bspc measure`: the <Λ,Δ> measure of Table 2 for each scene and method, with the
//! paper's row beside each one, the TTR ratios the paper discusses, and the check
//! that every method casts the same rays.

use crate::json::{self, Num};
use crate::options::{BuildArgs, OneTermination, Outcome, at_least_one};
use crate::render::print_counts;
use crate::source::Source;
use clap::{Args as ClapArgs, ValueEnum};
use ropebsp::lab::measure::{Measure, PaperRow, RATIOS, count, paper_row, paper_rows, replay};
use ropebsp::method::{GridChoice, METHODS, build_all, find};
use ropebsp::render::{Cast, RayCounts, RenderOptions};
use ropebsp::trace::{MailboxKind, Tracer};
use ropebsp::{Accel, SceneView};
use serde::Serialize;
use std::error::Error;
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `bspc measure`.
#[derive(ClapArgs)]
pub struct Args {
    /// Scenes: .nff or .obj files, or built-in generators such as spd:balls:4.
    scenes: Vec<String>,
    /// Methods, comma-separated, by the paper's letters where it has them (see
    /// `--list-methods`) [default: those of the paper's Table 2, A,B,BC,C,CC,G].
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
    /// Rounds of casting every method's rays again in alternation; TTR is the
    /// fastest of each method's.
    #[arg(long, default_value_t = 3, value_parser = at_least_one)]
    reps: usize,
    /// When a node becomes a leaf (the paper's: depth 18, 2 primitives).
    #[arg(long, value_enum, default_value = "paper")]
    termination: OneTermination,
    /// The mailbox every method casts with.
    #[arg(long, value_enum, default_value = "hashed")]
    mailbox: MailboxArg,
    #[command(flatten)]
    build: BuildArgs,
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
    measure: Measure,
}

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
        METHODS.iter().filter(|m| paper.iter().any(|r| r.method == m.name)).collect()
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
    // Method G takes the density that traces the scene's eye rays fastest, as
    // the paper chose each scene's grid by measurement before timing it.
    let settings = a.build.settings(termination, GridChoice::Fastest);
    let opts = RenderOptions { size: a.size, depth: a.depth, ..RenderOptions::default() };
    let text = !a.tsv && !a.json;
    let mut rows = Vec::new();
    let mut mismatches = Vec::new();
    if a.tsv {
        println!("source\tscene\tmethod\tx\tNC\tRETNC\tREVWV\tNADC\tNAOIFC\tNRPRT\tNAT\tTCB\tTTR");
    }
    for spec in &scenes {
        let source = Source::open(spec)?;
        let scene = source.view();
        let name = source.name().to_string();
        if text {
            println!("{name}: {} objects, {} × {} eye rays", scene.len(), a.size + 1, a.size + 1);
        }
        // Every method built (or the file's structures mapped) and counted; then
        // the rays of each cast again in alternation, round after round, the
        // fastest of each kept, so that the machine's drift falls on all methods
        // alike.
        let built = match source.file() {
            Some(_) => None,
            None => Some(build_all(&scene, &methods, &settings)?),
        };
        // Each method's name, structure and TCB; a file's structures by their names.
        let subjects: Vec<(String, Accel<'_>, f64)> = match (&built, source.file()) {
            (Some(m), _) => m
                .built
                .iter()
                .map(|b| (b.method.name.to_string(), b.structure.accel(scene.geometry), b.tcb))
                .collect(),
            (None, Some(f)) => f.accels().into_iter().map(|x| (x.name().to_string(), x, 0.0)).collect(),
            (None, None) => unreachable!("a scene is built, a file is mapped"),
        };
        let cost = source.file().map_or(settings.cost(), crate::options::built_cost);
        if text {
            if let Some(grid) = built.as_ref().and_then(|b| b.grid.as_ref()) {
                println!("grid {grid}");
            }
            println!("{}", header());
        }
        let counted = subjects
            .iter()
            .map(|&(_, accel, tcb)| count_one(&scene, accel.with_mailbox(mailbox), tcb, &cost, &opts))
            .collect::<Result<Vec<_>, _>>()?;
        let mut measures: Vec<Measure> = counted.iter().map(|c| c.0.clone()).collect();
        for _ in 0..a.reps {
            for (((_, accel, _), (_, casts)), m) in subjects.iter().zip(&counted).zip(&mut measures) {
                m.ttr = m.ttr.min(replay(&accel.with_mailbox(mailbox), casts, m.counts.hits())?);
            }
        }
        let mut first: Option<(&str, RayCounts)> = None;
        let scene_rows = rows.len();
        for ((label, _, _), row) in subjects.iter().zip(measures) {
            match first {
                None => first = Some((label, row.counts)),
                Some((other, counts)) if counts != row.counts => {
                    mismatches.push(format!(
                        "{name}: methods {other} and {label} cast different rays:\n  {other}: {counts:?}\n  {label}: {:?}",
                        row.counts
                    ));
                }
                Some(_) => {}
            }
            let ours = Row { scene: name.clone(), objects: scene.len(), method: label.clone(), measure: row };
            let theirs = paper_row(&paper, &name, scene.len(), label);
            if a.tsv {
                println!("{}", tsv("ours", &ours.scene, &ours.method, &ours.measure));
                if let Some(p) = theirs {
                    println!("{}", tsv("paper", &p.scene, &p.method, &p.measure));
                }
            } else if text {
                println!("{}", line(label, &ours.measure));
                if let Some(p) = theirs {
                    println!("{}", line("paper", &p.measure));
                }
            }
            rows.push(ours);
        }
        let ratios = ratios(&rows[scene_rows..], &paper);
        if text {
            if let Some((_, counts)) = first {
                print_counts(&counts);
            }
            for (label, ours, theirs) in &ratios {
                let theirs = theirs.map_or("-".into(), |p| format!("{p:.3}"));
                println!("TTR {label}: {ours:.3} (paper {theirs})");
            }
            println!();
        } else if a.tsv {
            for (label, ours, theirs) in &ratios {
                println!("ratio\t{name}\t{label}\t\t\t\t\t\t\t\t\t\t{ours:.4}");
                if let Some(p) = theirs {
                    println!("paper-ratio\t{name}\t{label}\t\t\t\t\t\t\t\t\t\t{p:.4}");
                }
            }
        }
        if a.json {
            print_json((spec, &name, scene.len()), &rows[scene_rows..], &paper, &ratios)?;
        }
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

/// Makes a built method's counted rendering: its measure but TTR, and the rays
/// it cast.
fn count_one(
    scene: &SceneView<'_>,
    accel: Accel<'_>,
    tcb: f64,
    cost: &ropebsp::build::CostModel,
    opts: &RenderOptions,
) -> Result<(Measure, Vec<Cast>), Box<dyn Error>> {
    let (cells, x) = accel.cells(cost);
    Ok(count(scene, &accel, &cells, x, tcb, opts)?)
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
/// were measured: ours and, where it is one of the paper's scenes, the paper's.
fn ratios(rows: &[Row], paper: &[PaperRow]) -> Vec<(String, f64, Option<f64>)> {
    let ours = |m: &str| rows.iter().find(|r| r.method == m).map(|r| r.measure.ttr);
    let theirs =
        |m: &str| rows.first().and_then(|r| paper_row(paper, &r.scene, r.objects, m)).map(|r| r.measure.ttr);
    RATIOS
        .iter()
        .filter_map(|&(n, d)| {
            let r = ours(n)? / ours(d)?;
            Some((format!("{n}/{d}"), r, theirs(n).zip(theirs(d)).map(|(a, b)| a / b)))
        })
        .collect()
}

fn header() -> String {
    format!(
        "{:<6} {:>5} {:>7} {:>6} {:>6} {:>6} {:>6} {:>7} {:>6} {:>6} {:>8}",
        "method", "x", "NC", "RETNC", "REVWV", "NADC", "NAOIFC", "NRPRT", "NAT", "TCB", "TTR"
    )
}

fn opt(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{x:.2}"))
}

fn line(label: &str, m: &Measure) -> String {
    format!(
        "{:<6} {:>5} {:>7} {:>6.1} {:>6.1} {:>6.3} {:>6.2} {:>7.2} {:>6.2} {:>6.3} {:>8.3}",
        label,
        opt(m.x),
        m.nc,
        m.retnc,
        m.revwv,
        m.nadc,
        m.naoifc,
        m.nrprt,
        m.nat,
        m.tcb,
        m.ttr
    )
}

fn tsv(source: &str, scene: &str, method: &str, m: &Measure) -> String {
    format!(
        "{source}\t{scene}\t{method}\t{}\t{}\t{:.2}\t{:.2}\t{:.4}\t{:.4}\t{:.4}\t{:.4}\t{:.4}\t{:.4}",
        m.x.map_or(String::new(), |x| format!("{x:.3}")),
        m.nc,
        m.retnc,
        m.revwv,
        m.nadc,
        m.naoifc,
        m.nrprt,
        m.nat,
        m.tcb,
        m.ttr
    )
}

/// `bspc measure --json`: one scene.
#[derive(Serialize)]
struct SceneJson<'a> {
    source: &'a str,
    scene: &'a str,
    objects: usize,
    methods: Vec<MethodJson<'a>>,
    ratios: Vec<RatioJson<'a>>,
}

/// One method's row, with the paper's.
#[derive(Serialize)]
struct MethodJson<'a> {
    method: &'a str,
    ours: MeasureJson,
    paper: Option<MeasureJson>,
    rays: RaysJson,
}

/// The <Λ,Δ> measure.
#[derive(Serialize)]
#[serde(rename_all = "UPPERCASE")]
struct MeasureJson {
    #[serde(rename = "x")]
    x: Option<Num<f64>>,
    nc: usize,
    retnc: Num<f64>,
    revwv: Num<f64>,
    nadc: Num<f64>,
    naoifc: Num<f64>,
    nrprt: Num<f64>,
    nat: Num<f64>,
    tcb: Num<f64>,
    ttr: Num<f64>,
}

impl From<&Measure> for MeasureJson {
    fn from(m: &Measure) -> MeasureJson {
        MeasureJson {
            x: m.x.map(Num),
            nc: m.nc,
            retnc: Num(m.retnc),
            revwv: Num(m.revwv),
            nadc: Num(m.nadc),
            naoifc: Num(m.naoifc),
            nrprt: Num(m.nrprt),
            nat: Num(m.nat),
            tcb: Num(m.tcb),
            ttr: Num(m.ttr),
        }
    }
}

/// The rays of the rendering by kind.
#[derive(Serialize)]
struct RaysJson {
    eye: u64,
    eye_hits: u64,
    shadow: u64,
    shadow_blocked: u64,
    reflected: u64,
    refracted: u64,
    secondary_hits: u64,
}

/// One TTR ratio, ours and the paper's.
#[derive(Serialize)]
struct RatioJson<'a> {
    ratio: &'a str,
    ours: Num<f64>,
    paper: Option<Num<f64>>,
}

/// Prints one scene's rows and TTR ratios as one line of JSON; `source` is the
/// scene as named on the command line.
fn print_json(
    (source, scene, objects): (&str, &str, usize),
    rows: &[Row],
    paper: &[PaperRow],
    ratios: &[(String, f64, Option<f64>)],
) -> Result<(), serde_json::Error> {
    let methods = rows
        .iter()
        .map(|r| {
            let c = &r.measure.counts;
            MethodJson {
                method: &r.method,
                ours: (&r.measure).into(),
                paper: paper_row(paper, &r.scene, r.objects, &r.method).map(|p| (&p.measure).into()),
                rays: RaysJson {
                    eye: c.eye,
                    eye_hits: c.eye_hits,
                    shadow: c.shadow,
                    shadow_blocked: c.shadow_blocked,
                    reflected: c.reflected,
                    refracted: c.refracted,
                    secondary_hits: c.secondary_hits,
                },
            }
        })
        .collect();
    let ratios = ratios
        .iter()
        .map(|(label, ours, theirs)| RatioJson { ratio: label, ours: Num(*ours), paper: theirs.map(Num) })
        .collect();
    json::print(&SceneJson { source, scene, objects, methods, ratios })
}
