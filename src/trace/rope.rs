//! Rope traversal (section 4, figure 5): from the entry leaf, leaf to leaf through
//! the exit faces, following ropes; where a rope is indirect, the exit point is
//! located by descending the BSP subtree it points to (plain ropes) or its rope
//! tree (rope trees), whichever the view holds.
//!
//! A ray that lies in a splitting plane, or passes exactly through the edge or
//! corner where cells meet, touches cells on both sides of a plane, but a rope
//! walk follows one chain of cells. Such a ray (told by a point location that
//! lands exactly on a plane) is answered by the stack traversal instead, which
//! visits every cell the ray touches.

use super::{
    Counters, Mailbox, NoMailbox, TraceError, Traced, keep_branch, leaf_any, leaf_closest, near_enough, stack,
};
use crate::geom::{Aabb, Ray};
use crate::layout::MAX_DEPTH;
use crate::layout::{Node, ROPE_INDIRECT, Rope};
use crate::view::{BspView, LeafRopes, RopeMode};
use glam::{BVec3A, Vec3, Vec3A};

/// The lanes of each axis.
const AXES: [BVec3A; 3] =
    [BVec3A::new(true, false, false), BVec3A::new(false, true, false), BVec3A::new(false, false, true)];

/// The closest hit of `ray`, ties broken by the smaller primitive index. `start`
/// is a leaf whose cell should hold the ray's origin (the leaf where the parent ray
/// terminated) or, for a ray from outside it, the point where the ray enters the
/// scene box (the entry leaf of a neighbouring eye ray); when it does not, the
/// walk starts from the root.
pub fn closest<C: Counters>(
    bsp: &BspView<'_>,
    ray: &Ray,
    start: Option<u32>,
    c: &mut C,
) -> Result<Traced, TraceError> {
    closest_in(bsp, ray, start, &mut NoMailbox, c)
}

/// [`closest`], each primitive tested at most once.
pub fn closest_in<C: Counters, M: Mailbox>(
    bsp: &BspView<'_>,
    ray: &Ray,
    start: Option<u32>,
    mb: &mut M,
    c: &mut C,
) -> Result<Traced, TraceError> {
    mb.begin();
    let mut best = None;
    let end = walk(bsp, ray, start, c, |leaf, t_exit, c| {
        best = leaf_closest(bsp, bsp.leaf_range(leaf), ray, best, mb, c);
        best.is_some_and(|h| near_enough(h.t, t_exit))
    })?;
    Ok(match end {
        Walk::Missed => Traced::without_leaves(None),
        Walk::Done { entry, last } => Traced { hit: best, leaf: best.and(Some(last)), entry: Some(entry) },
        // The stack traversal starts afresh, with a fresh mailbox.
        Walk::InPlane => {
            c.stack_fallback();
            Traced::without_leaves(stack::closest_in(bsp, ray, mb, c))
        }
    })
}

/// Does anything block `ray` in its interval? `start` as for [`closest`].
pub fn occluded<C: Counters>(
    bsp: &BspView<'_>,
    ray: &Ray,
    start: Option<u32>,
    c: &mut C,
) -> Result<bool, TraceError> {
    occluded_in(bsp, ray, start, &mut NoMailbox, c)
}

/// [`occluded`], each primitive tested at most once.
pub fn occluded_in<C: Counters, M: Mailbox>(
    bsp: &BspView<'_>,
    ray: &Ray,
    start: Option<u32>,
    mb: &mut M,
    c: &mut C,
) -> Result<bool, TraceError> {
    mb.begin();
    let mut hit = false;
    let end = walk(bsp, ray, start, c, |leaf, _, c| {
        hit = leaf_any(bsp, bsp.leaf_range(leaf), ray, mb, c);
        hit
    })?;
    Ok(match end {
        Walk::Missed | Walk::Done { .. } => hit,
        Walk::InPlane => {
            c.stack_fallback();
            stack::occluded_in(bsp, ray, mb, c)
        }
    })
}

/// How a walk ended.
enum Walk {
    /// The ray misses the scene box.
    Missed,
    /// Normally: started in leaf `entry`, ended in leaf `last`.
    Done {
        /// The first leaf.
        entry: u32,
        /// The last leaf.
        last: u32,
    },
    /// The ray touches cells on both sides of a splitting plane.
    InPlane,
}

/// Visits the leaves the ray pierces, front to back, calling `visit(leaf, t_exit)`
/// until it returns `true`.
#[inline(always)]
fn walk<C: Counters>(
    bsp: &BspView<'_>,
    ray: &Ray,
    start: Option<u32>,
    c: &mut C,
    mut visit: impl FnMut(u32, f32, &mut C) -> bool,
) -> Result<Walk, TraceError> {
    let indirect = indirect_nodes(bsp)?;
    let mut leaf = match entry(bsp, ray, start, c) {
        Entry::Missed => return Ok(Walk::Missed),
        Entry::InPlane => return Ok(Walk::InPlane),
        Entry::Leaf(l) => l,
    };
    let first = leaf;
    let walker = Walker::new(ray);
    let limit = step_limit(bsp);
    for _ in 0..limit {
        let cell = walker.cell(bsp, leaf);
        if !cell.before(ray) {
            c.leaf_visited();
            if visit(leaf, cell.t_exit, c) {
                return Ok(Walk::Done { entry: first, last: leaf });
            }
        }
        match walker.next(indirect, &cell, ray, c) {
            Next::Leaf(l) => leaf = l,
            Next::End => return Ok(Walk::Done { entry: first, last: leaf }),
            Next::InPlane => return Ok(Walk::InPlane),
        }
    }
    Err(TraceError::StepLimit { limit })
}

/// The nodes indirect ropes point into: the BSP tree's (plain ropes) or the rope
/// trees'.
#[inline(always)]
pub(crate) fn indirect_nodes<'a>(bsp: &BspView<'a>) -> Result<&'a [Node], TraceError> {
    match bsp.rope_mode {
        RopeMode::None => Err(TraceError::NoRopes),
        RopeMode::Ropes => Ok(bsp.nodes),
        RopeMode::Trees => Ok(bsp.rope_nodes),
    }
}

/// The most steps a walk takes: `2 × leaves + 2`; more means corrupt ropes.
#[inline(always)]
pub(crate) fn step_limit(bsp: &BspView<'_>) -> usize {
    2 * bsp.leaves.len() + 2
}

/// Where a walk starts.
pub(crate) enum Entry {
    /// The ray misses the scene box.
    Missed,
    /// In this leaf.
    Leaf(u32),
    /// Nowhere: its origin or entry point lies within rounding of a splitting plane.
    InPlane,
}

/// The leaf a walk starts in: `start` if its cell holds the origin, or holds the
/// entry point clearly; else the entry point located from `from` (the root, or a
/// node whose cell holds the entry point clearly).
#[inline(always)]
pub(crate) fn entry<C: Counters>(bsp: &BspView<'_>, ray: &Ray, start: Option<u32>, c: &mut C) -> Entry {
    entry_from(bsp, ray, start, None, 0, c)
}

/// [`entry`], trying the leaf `beside` too for an entry point held clearly (that
/// of a ray beside this one: the same answer, no point location), and locating
/// from node `from`.
#[inline(always)]
pub(crate) fn entry_from<C: Counters>(
    bsp: &BspView<'_>,
    ray: &Ray,
    start: Option<u32>,
    beside: Option<u32>,
    from: u32,
    c: &mut C,
) -> Entry {
    // The interval outside the scene box holds no hit, wherever the ray starts.
    let Some((t0, _)) = bsp.bounds.clip(ray) else { return Entry::Missed };
    let known = start
        .filter(|&l| bsp.leaf_boxes.get(l as usize).is_some_and(|b| Aabb::from(*b).contains(ray.origin)));
    if let Some(l) = known {
        return if lies_in_face(&Aabb::from(bsp.leaf_boxes[l as usize]), ray) {
            Entry::InPlane
        } else {
            Entry::Leaf(l)
        };
    }
    let (p, tol) = entry_point(bsp, ray, t0);
    let found = (start.or(beside))
        .filter(|&l| holds_clearly(bsp, l, p, tol))
        .or_else(|| locate(bsp.nodes, from, p.to_array(), tol.to_array(), c));
    found.map_or(Entry::InPlane, Entry::Leaf)
}

/// Where the ray enters the scene box at `t0`, clamped into it, and its rounding.
#[inline(always)]
pub(crate) fn entry_point(bsp: &BspView<'_>, ray: &Ray, t0: f32) -> (Vec3, Vec3) {
    (ray.at(t0).clamp(bsp.bounds.min, bsp.bounds.max), ray.rounding(t0))
}

/// What a rope walk computes once per ray, in the lanes of a `Vec3A`.
struct Walker {
    /// The exit face of each axis is the cell's maximum where the ray goes up. For
    /// a zero component, the face whose plane gives t = +∞ (or NaN, on it), which
    /// never comes first.
    up: BVec3A,
    up_bits: usize,
    origin: Vec3A,
    dir: Vec3A,
    inv_dir: Vec3A,
    /// `ray.rounding(t)` as `err_o + err_d · |t|`.
    err_o: Vec3A,
    err_d: Vec3A,
}

/// A cell of the walk: where the ray leaves it, and its ropes.
struct Cell {
    /// The ray parameter of the exit.
    t_exit: f32,
    /// The exit axis, `usize::MAX` if the ray never leaves (it cannot: a guard).
    axis: usize,
    planes: Vec3A,
    lo: Vec3A,
    hi: Vec3A,
    ropes: LeafRopes,
}

impl Cell {
    /// Does the ray leave the cell clearly before its interval starts (a segment
    /// from a point on a face, outward)? Then it holds no hit and is skipped, as
    /// the stack traversal skips it.
    #[inline(always)]
    fn before(&self, ray: &Ray) -> bool {
        self.t_exit + self.t_exit.abs() * (8.0 * f32::EPSILON) < ray.t_min
    }
}

/// The step after a cell.
enum Next {
    /// On into this leaf.
    Leaf(u32),
    /// The walk is over: the ray's interval ends, or it leaves the scene.
    End,
    /// The ray passes within rounding of an edge of the exit face.
    InPlane,
}

impl Walker {
    #[inline(always)]
    fn new(ray: &Ray) -> Walker {
        let up = BVec3A::from(ray.dir.to_array().map(f32::is_sign_positive));
        let (origin, dir) = (Vec3A::from(ray.origin), Vec3A::from(ray.dir));
        Walker {
            up,
            up_bits: up.bitmask() as usize,
            origin,
            dir,
            inv_dir: Vec3A::from(ray.inv_dir),
            err_o: origin.abs() * (4.0 * f32::EPSILON) + Vec3A::splat(f32::MIN_POSITIVE),
            err_d: dir.abs() * (4.0 * f32::EPSILON),
        }
    }

    /// The exit of cell `leaf`. Its six ropes are loaded with the box, before the
    /// exit face is known.
    #[inline(always)]
    fn cell(&self, bsp: &BspView<'_>, leaf: u32) -> Cell {
        let ropes = bsp.ropes[leaf as usize];
        let cell = &bsp.leaf_boxes[leaf as usize];
        let (lo, hi) = (Vec3A::from_array(cell.min), Vec3A::from_array(cell.max));
        let planes = Vec3A::select(self.up, hi, lo);
        let [tx, ty, tz] = ((planes - self.origin) * self.inv_dir).to_array();
        // The first axis of the smallest; NaN (a ray in a face plane) never wins.
        let (mut t_exit, mut axis) = (f32::INFINITY, usize::MAX);
        for (a, t) in [tx, ty, tz].into_iter().enumerate() {
            if t < t_exit {
                (t_exit, axis) = (t, a);
            }
        }
        Cell { t_exit, axis, planes, lo, hi, ropes }
    }

    /// The leaf after `cell`, through its exit face: by a rope, and where the
    /// rope is indirect, by locating the exit point in `indirect`.
    #[inline(always)]
    fn next<C: Counters>(&self, indirect: &[Node], cell: &Cell, ray: &Ray, c: &mut C) -> Next {
        let (t_exit, axis) = (cell.t_exit, cell.axis);
        if t_exit >= ray.t_max || axis == usize::MAX {
            return Next::End;
        }
        // The exit point, on the exit face's plane exactly; within rounding of an
        // edge of the face, the ray touches the cells across that edge too.
        let on_face = AXES[axis];
        let exit = Vec3A::select(on_face, cell.planes, self.origin + self.dir * t_exit);
        let tol = self.err_o + self.err_d * t_exit.abs();
        let near = (exit - cell.lo).cmple(tol) | (cell.hi - exit).cmple(tol);
        if near.bitmask() & !on_face.bitmask() != 0 {
            return Next::InPlane;
        }
        let rope = cell.ropes[2 * axis + (self.up_bits >> axis & 1)];
        if rope == Rope::NONE {
            return Next::End;
        }
        c.traversal_step();
        if rope.0 & ROPE_INDIRECT == 0 {
            return Next::Leaf(rope.0);
        }
        match locate(indirect, rope.0 & !ROPE_INDIRECT, exit.to_array(), tol.to_array(), c) {
            Some(l) => Next::Leaf(l),
            None => Next::InPlane,
        }
    }
}

/// The leaf whose cell holds `p`, from which rays with origin `p` can start: `None`
/// outside the scene box, or within rounding of a splitting plane.
pub fn leaf_at(bsp: &BspView<'_>, p: Vec3) -> Option<u32> {
    if bsp.rope_mode == RopeMode::None || bsp.nodes.is_empty() || !bsp.bounds.contains(p) {
        return None;
    }
    let tol = p.abs() * (4.0 * f32::EPSILON) + Vec3::splat(f32::MIN_POSITIVE);
    locate(bsp.nodes, 0, p.to_array(), tol.to_array(), &mut super::NoCounters)
}

/// Point location: the leaf of the subtree of `node` whose cell holds `p`.
///
/// `None` when `p` lies within `tol` of a splitting plane: then the ray passes
/// through (or lies in) the boundary of two cells and touches both, which one
/// chain of cells cannot follow. `None` too past [`MAX_DEPTH`] levels, which no
/// tree that `file::open` accepts has, nor any rope tree, a pruned subtree of it;
/// `open` does not hold a file's rope trees to that depth, and for such a file
/// the stack traversal answers.
#[inline(always)]
pub fn locate<C: Counters>(
    nodes: &[Node],
    mut node: u32,
    p: [f32; 3],
    tol: [f32; 3],
    c: &mut C,
) -> Option<u32> {
    for _ in 0..MAX_DEPTH + 1 {
        let n = nodes[node as usize];
        if n.is_leaf() {
            return Some(n.index());
        }
        c.traversal_step();
        let a = n.axis();
        if (p[a] - n.split).abs() <= tol[a] {
            return None;
        }
        // A branch, not a conditional move: the next node is fetched ahead.
        if p[a] < n.split {
            node += 1;
        } else {
            keep_branch();
            node = n.index();
        }
    }
    None
}

/// Does the cell of `leaf` hold `p` farther than `tol` from each of its faces that
/// have a neighbour (those on the scene boundary have none)? Then the point
/// location of `p` from the root finds `leaf`, and within no splitting plane's
/// tolerance: every plane it passes lies beyond one of those faces.
pub(crate) fn holds_clearly(bsp: &BspView<'_>, leaf: u32, p: Vec3, tol: Vec3) -> bool {
    let (Some(cell), Some(ropes)) = (bsp.leaf_boxes.get(leaf as usize), bsp.ropes.get(leaf as usize)) else {
        return false;
    };
    let (lo, hi) = (Vec3A::from_array(cell.min), Vec3A::from_array(cell.max));
    let (p, tol) = (Vec3A::from(p), Vec3A::from(tol));
    let open = |f: usize| {
        BVec3A::new(ropes[f] == Rope::NONE, ropes[f + 2] == Rope::NONE, ropes[f + 4] == Rope::NONE)
    };
    let below = (p - lo).cmpgt(tol) | (open(0) & p.cmpge(lo));
    let above = (hi - p).cmpgt(tol) | (open(1) & p.cmple(hi));
    (below & above).all()
}

/// Does the ray lie in a face plane of `cell`, moving parallel to it?
fn lies_in_face(cell: &Aabb, ray: &Ray) -> bool {
    (0..3).any(|a| ray.dir[a] == 0.0 && (ray.origin[a] == cell.min[a] || ray.origin[a] == cell.max[a]))
}
