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
use crate::view::{BspView, RopeMode};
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
    let indirect: &[Node] = match bsp.rope_mode {
        RopeMode::None => return Err(TraceError::NoRopes),
        RopeMode::Ropes => bsp.nodes,
        RopeMode::Trees => bsp.rope_nodes,
    };
    // The interval outside the scene box holds no hit, wherever the ray starts.
    let Some((t0, _)) = bsp.bounds.clip(ray) else { return Ok(Walk::Missed) };
    let known = start
        .filter(|&l| bsp.leaf_boxes.get(l as usize).is_some_and(|b| Aabb::from(*b).contains(ray.origin)));
    let mut leaf = match known {
        Some(l) => {
            if lies_in_face(&Aabb::from(bsp.leaf_boxes[l as usize]), ray) {
                return Ok(Walk::InPlane);
            }
            l
        }
        None => {
            let entry = ray.at(t0).clamp(bsp.bounds.min, bsp.bounds.max);
            let tol = ray.rounding(t0);
            let found = start
                .filter(|&l| holds_clearly(bsp, l, entry, tol))
                .or_else(|| locate(bsp.nodes, 0, entry.to_array(), tol.to_array(), c));
            match found {
                Some(l) => l,
                None => return Ok(Walk::InPlane),
            }
        }
    };
    let first = leaf;
    // The exit face of each axis is the cell's maximum where the ray goes up. For a
    // zero component, the face whose plane gives t = +∞ (or NaN, on it), which
    // never comes first. The per-axis work runs in the lanes of a `Vec3A`.
    let up = BVec3A::from(ray.dir.to_array().map(f32::is_sign_positive));
    let up_bits = up.bitmask() as usize;
    let (origin, dir, inv_dir) = (Vec3A::from(ray.origin), Vec3A::from(ray.dir), Vec3A::from(ray.inv_dir));
    // `ray.rounding(t)` as `err_o + err_d · |t|`.
    let err_o = origin.abs() * (4.0 * f32::EPSILON) + Vec3A::splat(f32::MIN_POSITIVE);
    let err_d = dir.abs() * (4.0 * f32::EPSILON);
    let limit = 2 * bsp.leaves.len() + 2;
    for _ in 0..limit {
        // The six ropes are loaded with the box, before the exit face is known.
        let ropes = bsp.ropes[leaf as usize];
        let cell = &bsp.leaf_boxes[leaf as usize];
        let (lo, hi) = (Vec3A::from_array(cell.min), Vec3A::from_array(cell.max));
        let planes = Vec3A::select(up, hi, lo);
        let [tx, ty, tz] = ((planes - origin) * inv_dir).to_array();
        // The first axis of the smallest; NaN (a ray in a face plane) never wins.
        let (mut t_exit, mut axis) = (f32::INFINITY, usize::MAX);
        for (a, t) in [tx, ty, tz].into_iter().enumerate() {
            if t < t_exit {
                (t_exit, axis) = (t, a);
            }
        }
        // A cell the ray leaves clearly before its interval starts (a segment from a
        // point on a face, outward) holds no hit: skipped, as the stack skips it.
        let before = t_exit + t_exit.abs() * (8.0 * f32::EPSILON) < ray.t_min;
        if !before {
            c.leaf_visited();
            if visit(leaf, t_exit, c) {
                return Ok(Walk::Done { entry: first, last: leaf });
            }
        }
        if t_exit >= ray.t_max || axis == usize::MAX {
            return Ok(Walk::Done { entry: first, last: leaf });
        }
        // The exit point, on the exit face's plane exactly; within rounding of an
        // edge of the face, the ray touches the cells across that edge too.
        let on_face = AXES[axis];
        let exit = Vec3A::select(on_face, planes, origin + dir * t_exit);
        let tol = err_o + err_d * t_exit.abs();
        let near = (exit - lo).cmple(tol) | (hi - exit).cmple(tol);
        if near.bitmask() & !on_face.bitmask() != 0 {
            return Ok(Walk::InPlane);
        }
        let face = 2 * axis + (up_bits >> axis & 1);
        let rope = ropes[face];
        if rope == Rope::NONE {
            return Ok(Walk::Done { entry: first, last: leaf });
        }
        c.traversal_step();
        leaf = if rope.0 & ROPE_INDIRECT == 0 {
            rope.0
        } else {
            match locate(indirect, rope.0 & !ROPE_INDIRECT, exit.to_array(), tol.to_array(), c) {
                Some(l) => l,
                None => return Ok(Walk::InPlane),
            }
        };
    }
    Err(TraceError::StepLimit { limit })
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
    for _ in 0..=MAX_DEPTH {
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
fn holds_clearly(bsp: &BspView<'_>, leaf: u32, p: Vec3, tol: Vec3) -> bool {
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
