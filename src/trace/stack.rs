//! The recursive front-to-back traversal (Jansen; Havran's TA_B^rec), in the
//! iterative form with a stack of `(node, t_min, t_max)`.

use super::{Counters, Mailbox, NoMailbox, leaf_any, leaf_closest, near_enough};
use crate::geom::{Hit, Ray};
use crate::layout::MAX_DEPTH;
use crate::layout::Node;
use crate::view::BspView;
use std::mem::MaybeUninit;

/// The closest hit of `ray`, ties broken by the smaller primitive index.
pub fn closest<C: Counters>(bsp: &BspView<'_>, ray: &Ray, c: &mut C) -> Option<Hit> {
    closest_in(bsp, ray, &mut NoMailbox, c)
}

/// [`closest`], each primitive tested at most once.
pub fn closest_in<C: Counters, M: Mailbox>(
    bsp: &BspView<'_>,
    ray: &Ray,
    mb: &mut M,
    c: &mut C,
) -> Option<Hit> {
    mb.begin();
    let mut best: Option<Hit> = None;
    walk(bsp, ray, c, |leaf, c| {
        best = leaf_closest(bsp, bsp.node_range(leaf), ray, best, mb, c);
        best.map_or(f32::INFINITY, |h| h.t)
    });
    best
}

/// Does anything block `ray` in its interval?
pub fn occluded<C: Counters>(bsp: &BspView<'_>, ray: &Ray, c: &mut C) -> bool {
    occluded_in(bsp, ray, &mut NoMailbox, c)
}

/// [`occluded`], each primitive tested at most once.
pub fn occluded_in<C: Counters, M: Mailbox>(bsp: &BspView<'_>, ray: &Ray, mb: &mut M, c: &mut C) -> bool {
    mb.begin();
    let mut hit = false;
    walk(bsp, ray, c, |leaf, c| {
        hit = leaf_any(bsp, bsp.node_range(leaf), ray, mb, c);
        if hit { f32::NEG_INFINITY } else { f32::INFINITY }
    });
    hit
}

/// Visits the leaves the ray pierces, front to back, calling `visit(leaf node)`, which
/// returns the parameter of the best hit so far (−∞ to stop at once); a subtree
/// the ray enters clearly after it is skipped. A ray lying in a splitting plane
/// belongs to the cells on both sides, and visits both over the same interval.
#[inline(always)]
fn walk<C: Counters>(bsp: &BspView<'_>, ray: &Ray, c: &mut C, mut visit: impl FnMut(Node, &mut C) -> f32) {
    let Some((mut t0, mut t1)) = bsp.bounds.clip(ray) else { return };
    // Arrays, not `Vec3`: indexing a `Vec3` by a run-time axis is a jump table.
    let (origin, dir, inv_dir) = (ray.origin.to_array(), ray.dir.to_array(), ray.inv_dir.to_array());
    // Left uninitialised: zeroing it would cost more than many a short ray.
    let mut stack = [MaybeUninit::<(u32, f32, f32)>::uninit(); MAX_DEPTH];
    let mut top = 0;
    let mut node = 0u32;
    loop {
        let n = bsp.nodes[node as usize];
        if n.is_leaf() {
            c.leaf_visited();
            let best = visit(n, c);
            loop {
                if top == 0 {
                    return;
                }
                top -= 1;
                // SAFETY: every entry below `top` was written when `top` passed it.
                (node, t0, t1) = unsafe { stack[top].assume_init() };
                if !near_enough(best, t0) {
                    break;
                }
            }
            continue;
        }
        c.traversal_step();
        let axis = n.axis();
        let (o, d) = (origin[axis], dir[axis]);
        // The child the ray starts in comes first; from a point on the plane, the
        // one it leaves (touched at that point only).
        let below_first = o < n.split || (o == n.split && d > 0.0);
        let (first, second) = if below_first { (node + 1, n.index()) } else { (n.index(), node + 1) };
        // Inclusive, and widened by the rounding of `t_split`: a child the ray
        // touches at one point, or within rounding of one, is visited. A ray in
        // the plane (`0 · ∞`: NaN) fails every test and visits both children over
        // the same interval, since the selects below pass a NaN bound over (as
        // `f32::max` would, in one instruction instead of four).
        let t_split = (n.split - o) * inv_dir[axis];
        let slack = (t_split.abs() * (8.0 * f32::EPSILON)).min(f32::MAX);
        let (enter, leave) = (t_split - slack, t_split + slack);
        if enter > t1 || leave < 0.0 {
            node = first;
        } else if leave < t0 {
            node = second;
        } else {
            stack[top] = MaybeUninit::new((second, if enter > t0 { enter } else { t0 }, t1));
            top += 1;
            node = first;
            t1 = if leave < t1 { leave } else { t1 };
        }
    }
}
