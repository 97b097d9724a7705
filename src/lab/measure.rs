//! The <Λ,Δ> measure (Table 1 of the paper, after its reference \[12\]) of one method
//! on one scene, and the paper's own Table 2 for comparison.
//!
//! The structure part comes from whatever the method built ([`CellStats`], e.g.
//! from [`TreeStats`](crate::build::stats::TreeStats)); the rest from a rendering by the SPD rules
//! ([`crate::render`]) with any [`Tracer`]:
//!
//! - NRPRT: intersection tests performed over the minimum needed, which is taken to
//!   be one test for every ray that finds an object (eye and secondary rays that
//!   hit, shadow rays that are blocked) and none for a ray that finds nothing: what
//!   an oracle that knew the answer would test.
//! - NAT: traversal steps (the tracer's [`crate::trace::Counters`]) per ray, over all
//!   rays of the rendering: interior nodes passed and ropes followed. Section 3
//!   counts "traversed interior nodes and leaves", and the same group's grid
//!   statistics count cells: `nat_paper` counts so.
//! - TTR: the time of intersections and traversals only. The rendering is done once
//!   with counting and every ray it casts kept (without its inverse direction, which
//!   the replay computes again: one reciprocal per ray, alike for every method); the
//!   same rays, with the same start leaves, are then cast again with the tracer's
//!   uncounted methods, timed, with no shading in between.

use crate::render::{Cast, CastKind, RayCounts, Record, RenderError, RenderOptions, cast_all, render};
use crate::scene::SceneView;
use crate::trace::{Stats, TraceError, Tracer};
use std::time::Instant;

pub use crate::build::stats::CellStats;

/// One row of Table 2: the <Λ,Δ> n-tuple.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Measure {
    /// x of C(x): neighbour leaves per leaf face (rope methods).
    pub x: Option<f64>,
    /// NC: cells.
    pub nc: usize,
    /// RETNC: empty cells over all cells, percent.
    pub retnc: f64,
    /// REVWV: volume of the empty cells over the scene box, percent.
    pub revwv: f64,
    /// NADC: references over objects, minus 1.
    pub nadc: f64,
    /// NAOIFC: objects per non-empty cell.
    pub naoifc: f64,
    /// NRPRT: intersection tests over the minimum (one per ray that finds an object).
    pub nrprt: f64,
    /// NAT: traversal steps per ray.
    pub nat: f64,
    /// NAT in the paper's convention: interior nodes, ropes and leaves per ray for
    /// a tree, cells per ray for a grid.
    pub nat_paper: f64,
    /// NRPRT with the tests a mailbox saved counted too.
    pub nrprt_unmailboxed: f64,
    /// TCB: build time, seconds.
    pub tcb: f64,
    /// TTR: time of the rendering's traversals and intersections, seconds.
    pub ttr: f64,
    /// The rays of the rendering by kind.
    pub counts: RayCounts,
    /// The traversal counts of the rendering.
    pub stats: Stats,
}

/// Why a measure failed.
#[derive(Debug, thiserror::Error)]
pub enum MeasureError {
    /// The rendering failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// Casting the rays again failed.
    #[error(transparent)]
    Trace(#[from] TraceError),
    /// The uncounted methods answered the same rays differently from the counted ones.
    #[error("the uncounted traversal found {got} hits where the counted one found {expected}")]
    Replay {
        /// Hits of the counted rendering.
        expected: u64,
        /// Hits of the timed pass.
        got: u64,
    },
}

/// A counted rendering: the measure, and what it kept of the rays it cast.
pub struct Counted {
    /// The measure, all but TTR (left at +∞, for [`replay`] to set).
    pub measure: Measure,
    /// The rays cast ([`Record::Casts`]).
    pub casts: Vec<Cast>,
    /// Their start leaves ([`Record::Starts`]).
    pub starts: Vec<u32>,
    /// The rays' fingerprint ([`crate::render::Rendered::fingerprint`]).
    pub fingerprint: u64,
}

/// Measures `tracer` on `scene`, all but TTR, keeping what `opts.record` asks of
/// the rays the rendering cast. `cells`, `x` (the neighbour leaves per face of a
/// rope method) and `build_seconds` are what its structure reports, `grid` whether
/// it is a grid; `opts.size` and `opts.depth` set the rendering (the paper: 513 ×
/// 513 eye rays, size 512, and "maximal ray-recursion depth 4", read as 5 levels:
/// the eye ray and 4 bounces).
pub fn count(
    scene: &SceneView<'_>,
    tracer: &dyn Tracer,
    cells: &CellStats,
    x: Option<f64>,
    build_seconds: f64,
    grid: bool,
    opts: &RenderOptions,
) -> Result<Counted, MeasureError> {
    let record = if opts.record == Record::Nothing { Record::Casts } else { opts.record };
    let opts = RenderOptions { count: true, record, ..*opts };
    let out = render(scene, tracer, &opts, &|| {})?;
    let rays = out.counts.total().max(1) as f64;
    let s = out.stats;
    let paper_steps = if grid { s.leaves_visited } else { s.traversal_steps + s.leaves_visited };
    let m = Measure {
        x,
        nc: cells.cells,
        retnc: cells.retnc(),
        revwv: cells.revwv(),
        nadc: cells.nadc(),
        naoifc: cells.naoifc(),
        nrprt: s.intersection_tests as f64 / out.counts.hits().max(1) as f64,
        nrprt_unmailboxed: (s.intersection_tests + s.mailbox_hits) as f64 / out.counts.hits().max(1) as f64,
        nat: s.traversal_steps as f64 / rays,
        nat_paper: paper_steps as f64 / rays,
        tcb: build_seconds,
        ttr: f64::INFINITY,
        counts: out.counts,
        stats: out.stats,
    };
    Ok(Counted { measure: m, casts: out.casts, starts: out.starts, fingerprint: out.fingerprint })
}

/// One timed cast of `casts` (from `starts`, if given) with the tracer's
/// uncounted methods: TTR, in seconds. Fails when they find other than `hits`
/// hits. On a shared machine, replays of several methods in alternation compare
/// best.
pub fn replay(
    tracer: &dyn Tracer,
    casts: &[Cast],
    starts: Option<&[u32]>,
    hits: u64,
) -> Result<f64, MeasureError> {
    let t = Instant::now();
    let got = cast_all(tracer, casts, starts)?;
    let seconds = t.elapsed().as_secs_f64();
    if got != hits {
        return Err(MeasureError::Replay { expected: hits, got });
    }
    Ok(seconds)
}

/// A row of the paper's Table 2 (`data/table2.tsv`).
#[derive(Clone, Debug, PartialEq)]
pub struct PaperRow {
    /// The SPD scene.
    pub scene: String,
    /// Its objects, counted as the paper counts them (one per NFF entity).
    pub objects: usize,
    /// The method: A, B, BC, C, CC or G.
    pub method: String,
    /// The grid's cells per axis (method G).
    pub grid_res: Option<[u32; 3]>,
    /// The n-tuple (its counts and `counts`/`stats` left zero).
    pub measure: Measure,
}

/// The paper's Table 2, transcribed.
const TABLE2: &str = include_str!("../../data/table2.tsv");

/// The rows of the paper's Table 2.
pub fn paper_rows() -> Vec<PaperRow> {
    TABLE2
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("scene\t"))
        .filter_map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            let num = |i: usize| f.get(i).and_then(|s| s.parse::<f64>().ok());
            let res: Option<Vec<u32>> =
                f.get(5).map(|r| r.split('x').filter_map(|n| n.parse().ok()).collect());
            Some(PaperRow {
                scene: f.first()?.to_string(),
                objects: f.get(1)?.parse().ok()?,
                method: f.get(3)?.to_string(),
                grid_res: res.and_then(|r| r.try_into().ok()),
                measure: Measure {
                    x: num(4),
                    nc: f.get(6)?.parse().ok()?,
                    retnc: num(7)?,
                    revwv: num(8)?,
                    nadc: num(9)?,
                    naoifc: num(10)?,
                    nrprt: num(11)?,
                    nat: num(12)?,
                    nat_paper: num(12)?,
                    nrprt_unmailboxed: f64::NAN,
                    tcb: num(13)?,
                    ttr: num(14)?,
                    ..Default::default()
                },
            })
        })
        .collect()
}

/// The paper's row of `method` for a scene called `scene` of `objects` objects:
/// one of the SPD scenes, told by its name and its count (a file of the same name
/// holding another scene has no row).
pub fn paper_row<'a>(
    rows: &'a [PaperRow],
    scene: &str,
    objects: usize,
    method: &str,
) -> Option<&'a PaperRow> {
    rows.iter().find(|r| r.scene == scene && r.objects == objects && r.method == method)
}

/// The TTR ratios the paper discusses (section 6), as `(numerator, denominator)`:
/// the SAH over the median, cleaning up, rope trees (on the trees as built and as
/// cleaned), and the grid; then the same with the variants of the configuration
/// (the median tree over the ε-box, the SAH on sampled planes, the fastest grid),
/// and the null control, B against an identical copy of itself.
pub const RATIOS: [(&str, &str); 9] = [
    ("B", "A"),
    ("BC", "B"),
    ("C", "B"),
    ("CC", "BC"),
    ("G", "B"),
    ("B", "Ae"),
    ("Bs", "A"),
    ("GF", "B"),
    ("B'", "B"),
];

/// The casts of a rendering sorted by kind, each kind one range, so that each
/// kind's rays can be timed apart.
pub struct ByKind {
    /// The casts, eye rays first, then shadow rays, then secondary rays, each kind
    /// in the order cast.
    pub casts: Vec<Cast>,
    /// Each kind's range of `casts`, in the order of [`CastKind::ALL`].
    pub ranges: [std::ops::Range<usize>; 3],
    /// Where each sorted cast was in the rendering's order.
    order: Vec<u32>,
}

impl ByKind {
    /// Sorts `casts` by kind, in place: no second copy of the rays.
    pub fn new(mut casts: Vec<Cast>) -> ByKind {
        let mut order: Vec<u32> = (0..casts.len() as u32).collect();
        order.sort_by_key(|&i| casts[i as usize].kind);
        // Position j takes the cast at order[j]: follow each cycle once.
        let mut done = vec![false; casts.len()];
        for start in 0..casts.len() {
            if done[start] {
                continue;
            }
            let first = casts[start];
            let mut j = start;
            loop {
                done[j] = true;
                let from = order[j] as usize;
                if from == start {
                    casts[j] = first;
                    break;
                }
                casts[j] = casts[from];
                j = from;
            }
        }
        let end = |k: CastKind| casts.partition_point(|c| c.kind <= k);
        let (e, s) = (end(CastKind::Eye), end(CastKind::Shadow));
        ByKind { ranges: [0..e, e..s, s..casts.len()], casts, order }
    }

    /// Start leaves of another rendering of the same rays ([`Record::Starts`]),
    /// in the sorted order.
    pub fn starts(&self, starts: &[u32]) -> Vec<u32> {
        self.order.iter().map(|&i| starts[i as usize]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table2_has_six_methods_for_six_scenes() {
        let rows = paper_rows();
        assert_eq!(rows.len(), 36);
        let c = paper_row(&rows, "balls", 7382, "C").unwrap();
        assert_eq!((c.measure.x, c.measure.nc, c.measure.ttr), (Some(2.02), 8950, 56.7));
        assert_eq!(paper_row(&rows, "tree", 8191, "G").unwrap().measure.nrprt, 8916.0);
        assert_eq!(paper_row(&rows, "tetra", 4096, "B").unwrap().measure.x, None);
        // Another scene of the same name is not the paper's.
        assert_eq!(paper_row(&rows, "tetra", 64, "B"), None);
        assert_eq!(paper_row(&rows, "rings", 8401, "G").unwrap().grid_res, Some([61, 59, 61]));
    }

    #[test]
    fn casts_sorted_by_kind_keep_their_order_and_their_start_leaves() {
        use crate::geom::Ray;
        use glam::Vec3;
        let kinds = [CastKind::Shadow, CastKind::Eye, CastKind::Secondary, CastKind::Eye, CastKind::Shadow];
        let casts: Vec<Cast> = kinds
            .iter()
            .enumerate()
            .map(|(i, &kind)| Cast::new(&Ray::new(Vec3::splat(i as f32), Vec3::X), Some(i as u32), kind))
            .collect();
        let by = ByKind::new(casts.clone());
        let order: Vec<u32> = by.casts.iter().map(|c| c.start().unwrap()).collect();
        assert_eq!(order, [1, 3, 0, 4, 2]);
        assert_eq!(by.ranges, [0..2, 2..4, 4..5]);
        // Another rendering's start leaves follow the same order.
        assert_eq!(by.starts(&[10, 11, 12, 13, 14]), [11, 13, 10, 14, 12]);
    }
}
