//! The surface-area-heuristic BSP tree (method B): the split that minimises the
//! cost of formula 3 over candidate planes on all three axes, found in O(N log N)
//! by sorting the split events once and keeping them sorted as cells divide
//! (Wald and Havran 2006). Every primitive-box boundary is a candidate, where
//! section 2 samples a few planes between the spatial and the object median: the
//! split found is at least as cheap. [`SahOptions::sampled_planes`] evaluates
//! section 2's samples instead, a variant of the configuration.

use super::tree::{Layout, Tree};
use super::{Boxes, Bsp, CostModel, Termination};
use crate::geom::{Aabb, GeometryView, overlap};

/// How to build a SAH tree.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SahOptions {
    /// The constants of formula 3.
    pub cost: CostModel,
    /// When a node becomes a leaf.
    pub termination: Termination,
    /// Cells with at least this many primitives build their two halves in
    /// parallel. The tree does not depend on it, nor on the thread count.
    pub parallel_above: usize,
    /// "Perfect splits" (Wald and Havran 2006): a primitive that straddles a
    /// splitting plane is clipped to each half, which then counts it by the box of
    /// its part inside and leaves it out where it does not meet the half at all.
    /// Without them (the paper's method B), every cell counts whole boxes.
    pub perfect_splits: bool,
    /// Section 2's sampling instead of every boundary: on each axis, this many
    /// planes evenly spaced from the spatial median (the cell's centre) to the
    /// object median (the middle of the primitives' box centres), both included;
    /// `None`, every box boundary (the default).
    pub sampled_planes: Option<u32>,
}

impl SahOptions {
    /// The paper's method B: its termination and costs, whole boxes.
    pub fn paper() -> SahOptions {
        let termination = Termination::Paper;
        SahOptions { cost: termination.cost(), termination, perfect_splits: false, ..SahOptions::default() }
    }
}

impl Default for SahOptions {
    fn default() -> Self {
        SahOptions {
            cost: CostModel::AUTO,
            termination: Termination::Auto,
            parallel_above: 4096,
            perfect_splits: true,
            sampled_planes: None,
        }
    }
}

/// A split event: where a primitive's box starts, ends, or lies flat on one axis.
#[derive(Clone, Copy, Debug)]
struct Event {
    pos: f32,
    /// The event kind in the top two bits, the primitive's index in its cell below.
    key: u32,
}

const END: u32 = 0;
const PLANAR: u32 = 1;
const START: u32 = 2;
const PRIM_MASK: u32 = (1 << 30) - 1;

impl Event {
    fn new(pos: f32, kind: u32, prim: usize) -> Event {
        Event { pos, key: kind << 30 | prim as u32 }
    }
    fn kind(self) -> u32 {
        self.key >> 30
    }
    fn prim(self) -> usize {
        (self.key & PRIM_MASK) as usize
    }
}

/// A cell to subdivide: its box, its primitives (cell index → global index) and the
/// events of their boxes on each axis, sorted by position, ends before flat boxes
/// before starts.
struct Cell {
    bounds: Aabb,
    prims: Vec<u32>,
    events: [Vec<Event>; 3],
}

/// The best split of a cell.
#[derive(Clone, Copy, Debug)]
struct Split {
    axis: usize,
    pos: f32,
    cost: f32,
    /// Primitives lying flat in the plane go to the cell below.
    flat_below: bool,
}

/// Builds the SAH tree over `geometry`. Primitives whose box is not finite are
/// left out.
pub fn build(geometry: &GeometryView<'_>, opts: &SahOptions) -> Bsp {
    let Boxes { boxes, prims, bounds } = Boxes::of(geometry);
    let events = std::array::from_fn(|axis| {
        let mut ev = Vec::with_capacity(2 * prims.len());
        for (i, &id) in prims.iter().enumerate() {
            push_events(&mut ev, &boxes[id as usize], axis, i);
        }
        sort_events(&mut ev);
        ev
    });
    let builder =
        Builder { opts: *opts, max_depth: opts.termination.max_depth(prims.len()), geometry: *geometry };
    let tree = builder.subdivide(Cell { bounds, prims, events }, 0);
    Layout::bsp(tree, bounds)
}

/// The events of box `b` of the cell's primitive `i` on `axis`.
fn push_events(ev: &mut Vec<Event>, b: &Aabb, axis: usize, i: usize) {
    if b.min[axis] == b.max[axis] {
        ev.push(Event::new(b.min[axis], PLANAR, i));
    } else {
        ev.push(Event::new(b.min[axis], START, i));
        ev.push(Event::new(b.max[axis], END, i));
    }
}

/// The order of events: by position, then ends before flat boxes before starts.
fn event_order(a: &Event, b: &Event) -> std::cmp::Ordering {
    a.pos.total_cmp(&b.pos).then(a.kind().cmp(&b.kind()))
}

fn sort_events(ev: &mut [Event]) {
    ev.sort_by(event_order);
}

struct Builder<'g> {
    opts: SahOptions,
    max_depth: usize,
    geometry: GeometryView<'g>,
}

impl Builder<'_> {
    fn subdivide(&self, cell: Cell, depth: usize) -> Tree {
        let n = cell.prims.len();
        if n <= self.opts.termination.leaf_size() || depth >= self.max_depth {
            return leaf(cell);
        }
        let split = match self.best_split(&cell) {
            Some(s) if s.cost < self.opts.cost.leaf(n) => s,
            _ => return leaf(cell),
        };
        let [below, above] = divide(cell, split, self.opts.perfect_splits.then_some(&self.geometry));
        let children = if n >= self.opts.parallel_above {
            let (b, a) =
                rayon::join(|| self.subdivide(below, depth + 1), || self.subdivide(above, depth + 1));
            [b, a]
        } else {
            [self.subdivide(below, depth + 1), self.subdivide(above, depth + 1)]
        };
        Tree::Interior { axis: split.axis, pos: split.pos, children: Box::new(children) }
    }

    /// Sweeps the sorted events of each axis once, counting the primitives below
    /// and above every candidate plane strictly inside the cell: every event's
    /// position, or the sampled planes of [`SahOptions::sampled_planes`].
    fn best_split(&self, cell: &Cell) -> Option<Split> {
        let area = cell.bounds.surface_area();
        if area.is_nan() || area <= 0.0 {
            return None;
        }
        let n = cell.prims.len();
        let mut best: Option<Split> = None;
        for (axis, events) in cell.events.iter().enumerate() {
            let (lo, hi) = (cell.bounds.min[axis], cell.bounds.max[axis]);
            let mut consider = |pos: f32, n_below: usize, n_above: usize, flat: usize| {
                if pos > lo && pos < hi {
                    let (b, a) = halves(cell.bounds, axis, pos);
                    let (s_b, s_a) = (b.surface_area(), a.surface_area());
                    let cost_b = self.opts.cost.split(area, s_b, n_below + flat, s_a, n_above);
                    let cost_a = self.opts.cost.split(area, s_b, n_below, s_a, n_above + flat);
                    let (cost, flat_below) = if cost_b <= cost_a { (cost_b, true) } else { (cost_a, false) };
                    if best.is_none_or(|s| cost < s.cost) {
                        best = Some(Split { axis, pos, cost, flat_below });
                    }
                }
            };
            let samples = self.opts.sampled_planes.map(|k| sampled_planes(&cell.bounds, axis, events, n, k));
            let mut next = 0;
            let (mut n_below, mut n_above) = (0, n);
            let mut i = 0;
            while i < events.len() {
                let pos = events[i].pos;
                // Samples before this position: no box starts, ends or lies there.
                while let Some(&p) = samples.as_ref().and_then(|s| s.get(next)).filter(|&&p| p < pos) {
                    consider(p, n_below, n_above, 0);
                    next += 1;
                }
                let mut count = [0usize; 3];
                while i < events.len() && events[i].pos == pos {
                    count[events[i].kind() as usize] += 1;
                    i += 1;
                }
                let flat = count[PLANAR as usize];
                n_above -= count[END as usize] + flat;
                let sampled = samples.as_ref().is_some_and(|s| s.get(next) == Some(&pos));
                if samples.is_none() || sampled {
                    consider(pos, n_below, n_above, flat);
                }
                next += usize::from(sampled);
                n_below += count[START as usize] + flat;
            }
            for &p in samples.iter().flatten().skip(next) {
                consider(p, n_below, n_above, 0);
            }
        }
        best
    }
}

/// Section 2's `k` candidate planes on `axis` of the cell `bounds` holding `n`
/// primitives with these sorted `events`: evenly spaced from the spatial median to
/// the object median, both included, in increasing order, each once.
fn sampled_planes(bounds: &Aabb, axis: usize, events: &[Event], n: usize, k: u32) -> Vec<f32> {
    let mut lo = vec![f32::NAN; n];
    let mut hi = vec![f32::NAN; n];
    for e in events {
        match e.kind() {
            START => lo[e.prim()] = e.pos,
            END => hi[e.prim()] = e.pos,
            _ => (lo[e.prim()], hi[e.prim()]) = (e.pos, e.pos),
        }
    }
    let mut centres: Vec<f32> = lo.iter().zip(&hi).map(|(a, b)| 0.5 * (a + b)).collect();
    let spatial = 0.5 * (bounds.min[axis] + bounds.max[axis]);
    let object = if centres.is_empty() {
        spatial
    } else {
        let mid = centres.len() / 2;
        *centres.select_nth_unstable_by(mid, f32::total_cmp).1
    };
    let k = k.max(2);
    let mut planes: Vec<f32> =
        (0..k).map(|j| spatial + (object - spatial) * j as f32 / (k - 1) as f32).collect();
    planes.sort_by(f32::total_cmp);
    planes.dedup();
    planes
}

/// The two halves of `b` split by the plane `x[axis] = pos`.
pub(crate) fn halves(b: Aabb, axis: usize, pos: f32) -> (Aabb, Aabb) {
    let (mut below, mut above) = (b, b);
    below.max[axis] = pos;
    above.min[axis] = pos;
    (below, above)
}

fn leaf(cell: Cell) -> Tree {
    let mut prims = cell.prims;
    prims.sort_unstable();
    Tree::Leaf(prims)
}

const BELOW: u8 = 1;
const ABOVE: u8 = 2;
const BOTH: u8 = BELOW | ABOVE;

/// Classifies the primitives by the split and divides the cell, keeping each
/// event list sorted: a box that ends at the plane lies below it, one that starts
/// there lies above, one that crosses it goes to both halves — clipped to each
/// half, with new events merged in, when `clip` gives the geometry.
fn divide(cell: Cell, s: Split, clip: Option<&GeometryView<'_>>) -> [Cell; 2] {
    let n = cell.prims.len();
    let mut side = vec![BOTH; n];
    for e in &cell.events[s.axis] {
        let p = e.prim();
        match e.kind() {
            END if e.pos <= s.pos => side[p] = BELOW,
            START if e.pos >= s.pos => side[p] = ABOVE,
            PLANAR if e.pos < s.pos || (e.pos == s.pos && s.flat_below) => side[p] = BELOW,
            PLANAR => side[p] = ABOVE,
            _ => {}
        }
    }
    let (b, a) = halves(cell.bounds, s.axis, s.pos);
    let mut out = [b, a].map(|bounds| Cell { bounds, prims: Vec::new(), events: Default::default() });
    let mut index = [vec![u32::MAX; n], vec![u32::MAX; n]];
    // The clipped boxes of the straddlers in each half, by index in that half.
    let mut clipped: [Vec<(u32, Aabb)>; 2] = Default::default();
    for (p, &sd) in side.iter().enumerate() {
        for (h, half) in [BELOW, ABOVE].into_iter().enumerate() {
            if sd & half == 0 {
                continue;
            }
            let id = cell.prims[p];
            if sd == BOTH
                && let Some(g) = clip
            {
                let Some(b) = overlap::clipped_bounds(g, id, &out[h].bounds) else { continue };
                clipped[h].push((out[h].prims.len() as u32, b));
                // Its old events are left out below; new ones come from `b`.
                index[h][p] = CLIPPED;
                out[h].prims.push(id);
                continue;
            }
            index[h][p] = out[h].prims.len() as u32;
            out[h].prims.push(id);
        }
    }
    for axis in 0..3 {
        for h in 0..2 {
            let kept = cell.events[axis].iter().filter_map(|e| {
                let i = index[h][e.prim()];
                (i < CLIPPED).then(|| Event::new(e.pos, e.kind(), i as usize))
            });
            out[h].events[axis] = if clipped[h].is_empty() {
                kept.collect()
            } else {
                let mut new = Vec::with_capacity(2 * clipped[h].len());
                for (i, b) in &clipped[h] {
                    push_events(&mut new, b, axis, *i as usize);
                }
                sort_events(&mut new);
                merge(kept, new)
            };
        }
    }
    out
}

/// An index that marks a clipped primitive, whose old events are dropped.
const CLIPPED: u32 = u32::MAX - 1;

/// Merges two event sequences sorted by [`event_order`]; on ties, `a` first.
fn merge(a: impl Iterator<Item = Event>, b: Vec<Event>) -> Vec<Event> {
    let mut out = Vec::with_capacity(b.len() * 2);
    let mut b = b.into_iter().peekable();
    for e in a {
        while let Some(x) = b.next_if(|x| event_order(x, &e).is_lt()) {
            out.push(x);
        }
        out.push(e);
    }
    out.extend(b);
    out
}
