//! `bspc measure`: the <Λ,Δ> measure of Table 2 for each scene and method, with the
//! paper's row beside each one, the TTR ratios the paper discusses, and the check
//! that every method casts the same rays.

use crate::methods::GridChoice;
use crate::options::{BuildArgs, OneTermination, Outcome, at_least_one, json_string, load_scene};
use crate::render::print_counts;
use clap::{Args as ClapArgs, ValueEnum};
use ropebsp::build::clean::clean_bsp;
use ropebsp::build::grid::{self, Grid, Resolution};
use ropebsp::build::stats::TreeStats;
use ropebsp::build::{Bsp, CostModel, median, ropes::add_ropes, sah};
use ropebsp::geom::GeometryView;
use ropebsp::measure::{CellStats, Measure, PaperRow, RATIOS, count, paper_row, paper_rows, replay};
use ropebsp::render::{Cast, RayCounts, RenderOptions};
use ropebsp::scene::Scene;
use ropebsp::trace::{GridTracer, MailboxKind, Mailboxed, RopeTracer, StackTracer, Tracer};
use ropebsp::view::RopeMode;
use std::error::Error;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `bspc measure`.
#[derive(ClapArgs)]
pub struct Args {
    /// Scenes: .nff or .obj files, or built-in generators such as spd:balls:4.
    scenes: Vec<String>,
    /// Methods, comma-separated, by the paper's letters where it has them (see
    /// `--list-methods`).
    #[arg(long, value_delimiter = ',', default_value = "A,B,BC,C,CC,G")]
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
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=ropebsp::render::MAX_DEPTH as i64))]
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

/// What a method built: it hands out its tracer and its cells.
trait Structure {
    /// The traversal over the structure.
    fn tracer(&self) -> Box<dyn Tracer + '_>;
    /// The numbers of the structure, and the x of C(x) for rope methods.
    fn cells(&self) -> (CellStats, Option<f64>);
}

/// A method of Table 2: its name and how to build its structure.
struct Method {
    /// The paper's letter, or a name of our own for methods it does not have.
    name: &'static str,
    /// One line about it.
    about: &'static str,
    /// Builds the structure over the scene's primitives. TCB is timed from the
    /// `Instant` given; a builder that prepares untimed first sets it anew.
    build: for<'a> fn(&'a Scene, &Settings, &mut Instant) -> Built<'a>,
}

/// The methods `--methods` can name. A new method is one more entry here.
/// As in the paper, every method casts with a mailbox (`--mailbox`).
const METHODS: &[Method] = &[
    Method {
        name: "A",
        about: "Kaplan's spatial-median BSP tree, recursive (stack) traversal",
        build: median_stack,
    },
    Method { name: "B", about: "SAH BSP tree, recursive (stack) traversal", build: sah_stack },
    Method { name: "BC", about: "B, cleaned up (section 5)", build: sah_stack_clean },
    Method { name: "C", about: "SAH BSP tree, rope-tree traversal", build: sah_rope_trees },
    Method { name: "CC", about: "C, cleaned up (section 5)", build: sah_rope_trees_clean },
    Method { name: "R", about: "SAH BSP tree, plain ropes (not in the paper)", build: sah_ropes },
    Method {
        name: "G",
        about: "uniform grid, 3D-DDA, the fastest density on the scene's eye rays",
        build: uniform_grid,
    },
];

/// A built structure, or why it could not be built.
type Built<'a> = Result<Box<dyn Structure + 'a>, Box<dyn Error>>;

/// What every builder gets.
struct Settings {
    build: BuildArgs,
    termination: ropebsp::build::Termination,
    mailbox: MailboxKind,
}

/// A BSP tree with the traversal that a method uses on it.
struct Tree<'a> {
    bsp: Bsp,
    geometry: GeometryView<'a>,
    /// The cost model of its SAH cost.
    cost: CostModel,
    mailbox: MailboxKind,
}

impl Structure for Tree<'_> {
    fn tracer(&self) -> Box<dyn Tracer + '_> {
        let v = self.bsp.view(self.geometry);
        match self.bsp.rope_mode {
            RopeMode::None => Box::new(Mailboxed::new(StackTracer(v), self.mailbox)),
            _ => Box::new(Mailboxed::new(RopeTracer(v), self.mailbox)),
        }
    }
    fn cells(&self) -> (CellStats, Option<f64>) {
        let stats = TreeStats::of(&self.bsp, self.geometry.len(), &self.cost);
        (CellStats::from(&stats), stats.neighbours())
    }
}

/// A tree from `bsp`, cleaned if asked, with ropes of `mode`.
fn tree<'a>(scene: &'a Scene, s: &Settings, mut bsp: Bsp, clean: bool, mode: RopeMode) -> Built<'a> {
    let g = scene.view();
    if clean {
        clean_bsp(&mut bsp, &g);
    }
    add_ropes(&mut bsp, mode);
    Ok(Box::new(Tree { bsp, geometry: g, cost: s.build.cost(s.termination), mailbox: s.mailbox }))
}

fn sah_tree<'a>(scene: &'a Scene, s: &Settings, clean: bool, mode: RopeMode) -> Built<'a> {
    tree(scene, s, sah::build(&scene.view(), &s.build.sah(s.termination)), clean, mode)
}

fn median_stack<'a>(scene: &'a Scene, s: &Settings, _: &mut Instant) -> Built<'a> {
    tree(scene, s, median::build(&scene.view(), &median::MedianOptions::default()), false, RopeMode::None)
}

fn sah_stack<'a>(scene: &'a Scene, s: &Settings, _: &mut Instant) -> Built<'a> {
    sah_tree(scene, s, false, RopeMode::None)
}

fn sah_stack_clean<'a>(scene: &'a Scene, s: &Settings, _: &mut Instant) -> Built<'a> {
    sah_tree(scene, s, true, RopeMode::None)
}

fn sah_ropes<'a>(scene: &'a Scene, s: &Settings, _: &mut Instant) -> Built<'a> {
    sah_tree(scene, s, false, RopeMode::Ropes)
}

fn sah_rope_trees<'a>(scene: &'a Scene, s: &Settings, _: &mut Instant) -> Built<'a> {
    sah_tree(scene, s, false, RopeMode::Trees)
}

fn sah_rope_trees_clean<'a>(scene: &'a Scene, s: &Settings, _: &mut Instant) -> Built<'a> {
    sah_tree(scene, s, true, RopeMode::Trees)
}

/// A uniform grid with its 3D-DDA traversal.
struct UniformGrid<'a> {
    grid: Grid,
    geometry: GeometryView<'a>,
    mailbox: MailboxKind,
}

impl Structure for UniformGrid<'_> {
    fn tracer(&self) -> Box<dyn Tracer + '_> {
        Box::new(Mailboxed::new(GridTracer(self.grid.view(self.geometry)), self.mailbox))
    }
    fn cells(&self) -> (CellStats, Option<f64>) {
        (CellStats::of_grid(&self.grid.view(self.geometry)), None)
    }
}

/// Method G: the density that traces the scene's eye rays fastest
/// ([`GridChoice::Fastest`], as `check`, `stats` and `build --grid-best` choose
/// it), as the paper chose each scene's grid by measurement before timing it. TCB
/// is one build at that density, not the search.
fn uniform_grid<'a>(scene: &'a Scene, s: &Settings, start: &mut Instant) -> Built<'a> {
    let (_, density, _) = GridChoice::Fastest.build(scene)?;
    let density = density.ok_or("the fastest grid has no density")?;
    let g = scene.view();
    *start = Instant::now();
    let grid = grid::build(&g, Resolution::Density(density))?;
    Ok(Box::new(UniformGrid { grid, geometry: g, mailbox: s.mailbox }))
}

/// The six SPD scenes of the paper.
const SPD: [&str; 6] = ["balls", "gears", "mount", "rings", "tetra", "tree"];

/// One measured row.
struct Row {
    scene: String,
    method: &'static str,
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
    let methods = a
        .methods
        .iter()
        .map(|name| {
            METHODS.iter().find(|m| m.name.eq_ignore_ascii_case(name.trim())).ok_or_else(|| {
                let known: Vec<_> = METHODS.iter().map(|m| m.name).collect();
                format!("unknown method '{name}' (known: {})", known.join(", "))
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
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
    let settings = Settings { build: a.build.clone(), termination, mailbox };
    let opts = RenderOptions { size: a.size, depth: a.depth, ..RenderOptions::default() };
    let paper = paper_rows();
    let text = !a.tsv && !a.json;
    let mut rows = Vec::new();
    let mut mismatches = Vec::new();
    let mut all_ratios = Vec::new();
    if a.tsv {
        println!("source\tscene\tmethod\tx\tNC\tRETNC\tREVWV\tNADC\tNAOIFC\tNRPRT\tNAT\tTCB\tTTR");
    }
    for spec in &scenes {
        let scene = load_scene(spec)?;
        let name = scene.name.clone();
        if text {
            println!("{name}: {} objects, {} × {} eye rays", scene.len(), a.size + 1, a.size + 1);
            println!("{}", header());
        }
        // Every method built and counted; then the rays of each cast again in
        // alternation, round after round, the fastest of each kept, so that the
        // machine's drift falls on all methods alike.
        let counted =
            methods.iter().map(|m| count_one(&scene, m, &settings, &opts)).collect::<Result<Vec<_>, _>>()?;
        let mut measures: Vec<Measure> = counted.iter().map(|c| c.1.clone()).collect();
        for _ in 0..a.reps {
            for ((structure, _, casts), m) in counted.iter().zip(&mut measures) {
                m.ttr = m.ttr.min(replay(structure.tracer().as_ref(), casts, m.counts.hits())?);
            }
        }
        let mut first: Option<(&str, RayCounts)> = None;
        for (m, row) in methods.iter().zip(measures) {
            match first {
                None => first = Some((m.name, row.counts)),
                Some((other, counts)) if counts != row.counts => {
                    mismatches.push(format!(
                        "{name}: methods {other} and {} cast different rays:\n  {other}: {counts:?}\n  {}: {:?}",
                        m.name, m.name, row.counts
                    ));
                }
                Some(_) => {}
            }
            let ours = Row { scene: name.clone(), method: m.name, measure: row };
            let theirs = paper_row(&paper, &name, m.name);
            if a.tsv {
                println!("{}", tsv("ours", &ours.scene, ours.method, &ours.measure));
                if let Some(p) = theirs {
                    println!("{}", tsv("paper", &p.scene, &p.method, &p.measure));
                }
            } else if text {
                println!("{}", line(m.name, &ours.measure));
                if let Some(p) = theirs {
                    println!("{}", line("paper", &p.measure));
                }
            }
            rows.push(ours);
        }
        let ratios = ratios(&rows, &paper, &name);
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
        all_ratios
            .extend(ratios.into_iter().map(|(label, ours, theirs)| (name.clone(), label, ours, theirs)));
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

/// A method's structure, its measure but TTR, and the rays its rendering cast.
type Counted<'a> = (Box<dyn Structure + 'a>, Measure, Vec<Cast>);

/// Builds one method on one scene and makes its counted rendering.
fn count_one<'a>(
    scene: &'a Scene,
    m: &Method,
    s: &Settings,
    opts: &RenderOptions,
) -> Result<Counted<'a>, Box<dyn Error>> {
    let mut t = Instant::now();
    let structure = (m.build)(scene, s, &mut t)?;
    let tcb = t.elapsed().as_secs_f64();
    let (cells, x) = structure.cells();
    let (measure, casts) = count(scene, structure.tracer().as_ref(), &cells, x, tcb, opts)?;
    Ok((structure, measure, casts))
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

/// The TTR ratios of `scene` whose two methods were measured: ours and the paper's.
fn ratios(rows: &[Row], paper: &[PaperRow], scene: &str) -> Vec<(String, f64, Option<f64>)> {
    let ours = |m: &str| rows.iter().find(|r| r.scene == scene && r.method == m).map(|r| r.measure.ttr);
    let theirs = |m: &str| paper_row(paper, scene, m).map(|r| r.measure.ttr);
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
/// and the TTR ratios.
fn json(rows: &[Row], paper: &[PaperRow], ratios: &[(String, String, f64, Option<f64>)]) -> String {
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
                "  {{\"scene\": {}, \"method\": {}, \"ours\": {}, \"paper\": {}, \"rays\": {{\"eye\": {}, \"eye_hits\": {}, \"shadow\": {}, \"shadow_blocked\": {}, \"reflected\": {}, \"refracted\": {}, \"secondary_hits\": {}}}}}",
                json_string(&r.scene),
                json_string(r.method),
                tuple(&r.measure),
                paper_row(paper, &r.scene, r.method).map_or("null".into(), |p| tuple(&p.measure)),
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
        .map(|(scene, label, ours, theirs)| {
            format!(
                "  {{\"scene\": {}, \"ratio\": {}, \"ours\": {}, \"paper\": {}}}",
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
