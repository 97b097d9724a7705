//! `bspc measure`: the <Λ,Δ> measure of Table 2 for each scene and method, with the
//! paper's row beside each one, the TTR ratios the paper discusses, and the check
//! that every method casts the same rays.

use crate::options::{BuildArgs, OneTermination, Outcome, at_least_one, json_string};
use crate::render::print_counts;
use crate::source::Source;
use clap::{Args as ClapArgs, ValueEnum};
use ropebsp::lab::measure::{Measure, PaperRow, RATIOS, count, paper_row, paper_rows, replay};
use ropebsp::method::{GridChoice, METHODS, build_all, find};
use ropebsp::render::{Cast, RayCounts, RenderOptions};
use ropebsp::trace::{MailboxKind, Tracer};
use ropebsp::{Accel, SceneView};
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
    /// JSON output.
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
    /// The scene as named on the command line.
    source: String,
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
    let mut all_ratios = Vec::new();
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
            let ours = Row {
                source: spec.clone(),
                scene: name.clone(),
                objects: scene.len(),
                method: label.clone(),
                measure: row,
            };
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
        all_ratios.extend(
            ratios.into_iter().map(|(label, ours, theirs)| (spec.clone(), name.clone(), label, ours, theirs)),
        );
    }
    if a.json {
        println!("{}", json(&rows, &paper, &all_ratios));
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

/// The measure as JSON: one object per measured row, with the paper's beside it,
/// and the TTR ratios (each with the scene as named on the command line, its
/// `source`).
fn json(rows: &[Row], paper: &[PaperRow], ratios: &[(String, String, String, f64, Option<f64>)]) -> String {
    let tuple = |m: &Measure| {
        format!(
            "{{\"x\": {}, \"NC\": {}, \"RETNC\": {}, \"REVWV\": {}, \"NADC\": {}, \"NAOIFC\": {}, \"NRPRT\": {}, \"NAT\": {}, \"TCB\": {}, \"TTR\": {}}}",
            m.x.map_or("null".into(), num),
            m.nc,
            num(m.retnc),
            num(m.revwv),
            num(m.nadc),
            num(m.naoifc),
            num(m.nrprt),
            num(m.nat),
            num(m.tcb),
            num(m.ttr)
        )
    };
    let items: Vec<String> = rows
        .iter()
        .map(|r| {
            let c = &r.measure.counts;
            format!(
                "  {{\"source\": {}, \"scene\": {}, \"method\": {}, \"ours\": {}, \"paper\": {}, \"rays\": {{\"eye\": {}, \"eye_hits\": {}, \"shadow\": {}, \"shadow_blocked\": {}, \"reflected\": {}, \"refracted\": {}, \"secondary_hits\": {}}}}}",
                json_string(&r.source),
                json_string(&r.scene),
                json_string(&r.method),
                tuple(&r.measure),
                paper_row(paper, &r.scene, r.objects, &r.method).map_or("null".into(), |p| tuple(&p.measure)),
                c.eye,
                c.eye_hits,
                c.shadow,
                c.shadow_blocked,
                c.reflected,
                c.refracted,
                c.secondary_hits
            )
        })
        .collect();
    let ratios: Vec<String> = ratios
        .iter()
        .map(|(source, scene, label, ours, theirs)| {
            format!(
                "  {{\"source\": {}, \"scene\": {}, \"ratio\": {}, \"ours\": {}, \"paper\": {}}}",
                json_string(source),
                json_string(scene),
                json_string(label),
                num(*ours),
                theirs.map_or("null".into(), num)
            )
        })
        .collect();
    format!("{{\"rows\": [\n{}\n], \"ratios\": [\n{}\n]}}", items.join(",\n"), ratios.join(",\n"))
}

/// A JSON number (`null` for NaN and infinities).
fn num(x: f64) -> String {
    if x.is_finite() { format!("{x}") } else { "null".into() }
}
