//! The recursive front-to-back traversal (Jansen; Havran's TA_B^rec), in the
//! iterative form with a stack of `(node, t_min, t_max)`.

use super::{Counters, leaf_closest, near_enough};
use crate::build::MAX_DEPTH;
use crate::geom::{Hit, Ray};
use crate::view::BspView;

/// The closest hit of `ray`, ties broken by the smaller primitive index.
pub fn closest<C: Counters>(bsp: &BspView<'_>, ray: &Ray, c: &mut C) -> Option<Hit> {
    let mut best = None;
    walk(bsp, ray, c, |leaf, t_exit, c| {
        best = leaf_closest(bsp, leaf, ray, best, c);
        best.is_some_and(|h| near_enough(h.t, t_exit))
    });
    best
}

/// Does anything block `ray` in its interval?
pub fn occluded<C: Counters>(bsp: &BspView<'_>, ray: &Ray, c: &mut C) -> bool {
    let mut hit = false;
    walk(bsp, ray, c, |leaf, _, c| {
        hit = bsp.leaf_refs(leaf).iter().any(|&p| {
            c.intersection_test();
            bsp.geometry.intersect(p, ray).is_some()
        });
        hit
    });
    hit
}

/// Visits the leaves the ray pierces, front to back, calling `visit(leaf, t_exit)`
/// until it returns `true`. A ray lying in a splitting plane belongs to the cells
/// on both sides, and visits both.
#[inline(always)]
fn walk<C: Counters>(
    bsp: &BspView<'_>,
    ray: &Ray,
    c: &mut C,
    mut visit: impl FnMut(u32, f32, &mut C) -> bool,
) {
    let Some((mut t0, mut t1)) = bsp.bounds.clip(ray) else { return };
    let mut stack = [(0u32, 0f32, 0f32); MAX_DEPTH];
    let mut top = 0;
    let mut node = 0u32;
    loop {
        let n = bsp.nodes[node as usize];
        if n.is_leaf() {
            c.leaf_visited();
            if visit(n.index(), t1, c) || top == 0 {
                return;
            }
            top -= 1;
            (node, t0, t1) = stack[top];
            continue;
        }
        c.traversal_step();
        let axis = n.axis();
        let (o, d) = (ray.origin[axis], ray.dir[axis]);
        let below_first = o < n.split || (o == n.split && d <= 0.0);
        let (first, second) =
            if below_first { (node + 1, n.index()) } else { (n.index(), node + 1) };
        if o == n.split && d == 0.0 {
            stack[top] = (second, t0, t1);
            top += 1;
            node = first;
            continue;
        }
        let t_split = (n.split - o) * ray.inv_dir[axis];
        if t_split > t1 || t_split <= 0.0 {
            node = first;
        } else if t_split < t0 {
            node = second;
        } else {
            stack[top] = (second, t_split, t1);
            top += 1;
            node = first;
            t1 = t_split;
        }
    }
}
