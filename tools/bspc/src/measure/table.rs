//! The measure's output: the text table beside the paper's rows, TSV, and JSON.

use super::*;

/// Prints one scene's rows, each beside the paper's, and its TTR ratios.
pub(super) fn report(
    spec: &str,
    name: &str,
    rows: &[Row],
    paper: &[PaperRow],
    a: &Args,
) -> Result<(), Box<dyn Error>> {
    let theirs = |r: &Row| paper_row(paper, &r.scene, r.objects, &r.paper);
    for r in rows {
        if a.tsv {
            println!("{}", tsv("ours", &r.scene, &r.method, &r.measure, Some(&r.by_kind)));
            if let Some(p) = theirs(r) {
                println!("{}", tsv("paper", &p.scene, &p.method, &p.measure, None));
            }
        } else if !a.json {
            println!("{}", line(&r.method, &r.measure, Some(&r.by_kind)));
            if let Some(p) = theirs(r) {
                println!("{}", line("paper", &p.measure, None));
            }
        }
    }
    let ratios = ratios(rows, paper);
    if a.json {
        return Ok(print_json((spec, name, rows.first().map_or(0, |r| r.objects)), rows, paper, &ratios)?);
    }
    if a.tsv {
        for (label, ours, theirs) in &ratios {
            println!("ratio\t{name}\t{label}\t{}\t{}\t{}", ours.median, ours.lo, ours.hi);
            if let Some(p) = theirs {
                println!("paper-ratio\t{name}\t{label}\t{p}");
            }
        }
        return Ok(());
    }
    if let Some(r) = rows.first() {
        print_counts(&r.measure.counts);
    }
    for r in rows.iter().filter(|r| r.measure.stats.stack_fallbacks > 0) {
        let rays = r.measure.counts.total().max(1) as f64;
        let n = r.measure.stats.stack_fallbacks;
        println!(
            "{}: the rope walk handed {n} rays ({:.3}%) to the stack traversal",
            r.method,
            100.0 * n as f64 / rays
        );
    }
    for (label, ours, theirs) in &ratios {
        let theirs = theirs.map_or("-".into(), |p| format!("{p:.3}"));
        println!(
            "TTR {label}: {:.3} [{:.3}, {:.3}] over {} rounds (paper {theirs})",
            ours.median, ours.lo, ours.hi, a.runs
        );
    }
    println!();
    Ok(())
}

pub(super) fn header() -> String {
    format!(
        "{:<6} {:>5} {:>7} {:>6} {:>6} {:>6} {:>6} {:>7} {:>7} {:>6} {:>6} {:>6} {:>8} {:>8} {:>8} {:>8}",
        "method",
        "x",
        "NC",
        "RETNC",
        "REVWV",
        "NADC",
        "NAOIFC",
        "NRPRT",
        "NRPRT0",
        "NAT",
        "NATp",
        "TCB",
        "TTR",
        "eye",
        "shadow",
        "second."
    )
}

pub(super) fn opt(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{x:.2}"))
}

/// A row of the text table; `by_kind` the TTR of each kind of ray, ours only.
pub(super) fn line(label: &str, m: &Measure, by_kind: Option<&[f64; 3]>) -> String {
    let f = |x: f64, d: usize| if x.is_finite() { format!("{x:.d$}") } else { "-".into() };
    let kinds = by_kind.map_or(["-".into(), "-".into(), "-".into()], |k| k.map(|t| f(t, 4)));
    format!(
        "{:<6} {:>5} {:>7} {:>6.1} {:>6.1} {:>6.3} {:>6.2} {:>7.2} {:>7} {:>6.2} {:>6} {:>6.3} {:>8.4} {:>8} {:>8} {:>8}",
        label,
        opt(m.x),
        m.nc,
        m.retnc,
        m.revwv,
        m.nadc,
        m.naoifc,
        m.nrprt,
        f(m.nrprt_unmailboxed, 2),
        m.nat,
        f(m.nat_paper, 2),
        m.tcb,
        m.ttr,
        kinds[0],
        kinds[1],
        kinds[2]
    )
}

/// A row of the TSV table; `by_kind` the TTR of each kind of ray, ours only.
pub(super) fn tsv(
    source: &str,
    scene: &str,
    method: &str,
    m: &Measure,
    by_kind: Option<&[f64; 3]>,
) -> String {
    let f = |x: f64| if x.is_finite() { format!("{x:.4}") } else { String::new() };
    let kinds = by_kind.map_or([String::new(), String::new(), String::new()], |k| k.map(f));
    format!(
        "{source}\t{scene}\t{method}\t{}\t{}\t{:.2}\t{:.2}\t{:.4}\t{:.4}\t{:.4}\t{}\t{:.4}\t{}\t{:.4}\t{:.4}\t{}\t{}\t{}",
        m.x.map_or(String::new(), |x| format!("{x:.3}")),
        m.nc,
        m.retnc,
        m.revwv,
        m.nadc,
        m.naoifc,
        m.nrprt,
        f(m.nrprt_unmailboxed),
        m.nat,
        f(m.nat_paper),
        m.tcb,
        m.ttr,
        kinds[0],
        kinds[1],
        kinds[2]
    )
}

/// `bspc measure --json`: one scene.
#[derive(Serialize)]
pub(super) struct SceneJson<'a> {
    source: &'a str,
    scene: &'a str,
    objects: usize,
    methods: Vec<MethodJson<'a>>,
    ratios: Vec<RatioJson<'a>>,
}

/// One method's row, with the paper's.
#[derive(Serialize)]
pub(super) struct MethodJson<'a> {
    method: &'a str,
    /// The paper's method it is compared with.
    compared_with: &'a str,
    ours: MeasureJson,
    paper: Option<MeasureJson>,
    rays: RaysJson,
    /// TTR of each round, seconds.
    ttr_rounds: Vec<Num<f64>>,
    /// TTR of each kind of ray, seconds (the median of the rounds).
    ttr_eye: Num<f64>,
    ttr_shadow: Num<f64>,
    ttr_secondary: Num<f64>,
    /// Rays the rope walk handed to the stack traversal.
    stack_fallbacks: u64,
}

/// The <Λ,Δ> measure.
#[derive(Serialize)]
#[serde(rename_all = "UPPERCASE")]
pub(super) struct MeasureJson {
    #[serde(rename = "x")]
    x: Option<Num<f64>>,
    nc: usize,
    retnc: Num<f64>,
    revwv: Num<f64>,
    nadc: Num<f64>,
    naoifc: Num<f64>,
    nrprt: Num<f64>,
    /// NRPRT with the tests the mailbox saved counted too.
    #[serde(rename = "NRPRT_unmailboxed")]
    nrprt_unmailboxed: Num<f64>,
    nat: Num<f64>,
    /// NAT in the paper's convention: interior nodes and leaves (cells).
    #[serde(rename = "NAT_paper")]
    nat_paper: Num<f64>,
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
            nrprt_unmailboxed: Num(m.nrprt_unmailboxed),
            nat: Num(m.nat),
            nat_paper: Num(m.nat_paper),
            tcb: Num(m.tcb),
            ttr: Num(m.ttr),
        }
    }
}

/// The rays of the rendering by kind.
#[derive(Serialize)]
pub(super) struct RaysJson {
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
pub(super) struct RatioJson<'a> {
    ratio: &'a str,
    /// The median of the rounds' ratios.
    ours: Num<f64>,
    /// Its 95% bootstrap interval.
    ours_lo: Num<f64>,
    ours_hi: Num<f64>,
    paper: Option<Num<f64>>,
}

/// Prints one scene's rows and TTR ratios as one line of JSON; `source` is the
/// scene as named on the command line.
pub(super) fn print_json(
    (source, scene, objects): (&str, &str, usize),
    rows: &[Row],
    paper: &[PaperRow],
    ratios: &[(String, Interval, Option<f64>)],
) -> Result<(), serde_json::Error> {
    let methods = rows
        .iter()
        .map(|r| {
            let c = &r.measure.counts;
            MethodJson {
                method: &r.method,
                compared_with: &r.paper,
                ours: (&r.measure).into(),
                paper: paper_row(paper, &r.scene, r.objects, &r.paper).map(|p| (&p.measure).into()),
                ttr_rounds: r.rounds.iter().map(|&t| Num(t)).collect(),
                ttr_eye: Num(r.by_kind[0]),
                ttr_shadow: Num(r.by_kind[1]),
                ttr_secondary: Num(r.by_kind[2]),
                stack_fallbacks: r.measure.stats.stack_fallbacks,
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
        .map(|(label, ours, theirs)| RatioJson {
            ratio: label,
            ours: Num(ours.median),
            ours_lo: Num(ours.lo),
            ours_hi: Num(ours.hi),
            paper: theirs.map(Num),
        })
        .collect();
    json::print(&SceneJson { source, scene, objects, methods, ratios })
}
