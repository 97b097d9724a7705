//! The stack traversal of a packet (Wald, Slusallek et al. 2001): the lanes share
//! their directions' signs, so one front-to-back order of the children holds for
//! all; each lane keeps its own interval, narrowed and widened as the one-ray
//! traversal ([`crate::trace::stack`]) does it, and leaves a subtree it does not
//! enter. A lane visits every leaf its own traversal visits, and stops where it
//! would.

use super::{Best, Lanes, Mask, mask, octant, prims_any, prims_closest};
use crate::geom::Ray;
use crate::layout::{MAX_DEPTH, Node};
use crate::trace::near_enough;
use crate::view::BspView;
use std::mem::MaybeUninit;

/// The closest hit of each ray (at most `N`).
#[inline(always)]
pub(crate) fn closest<const N: usize>(bsp: &BspView<'_>, rays: &[Ray], best: &mut Best<N>) {
    let l = Lanes::<N>::new(rays);
    by_octant::<N>(bsp, rays, |m, t0, t1| {
        walk::<N>(bsp, &l, m, t0, t1, octant(&rays[m.trailing_zeros() as usize]), |leaf, m| {
            prims_closest(&bsp.geometry, bsp.node_refs(leaf), rays, &l, m, best);
            best.t
        })
    });
}

/// The lanes whose ray's interval is blocked.
#[inline(always)]
pub(crate) fn occluded<const N: usize>(bsp: &BspView<'_>, rays: &[Ray]) -> Mask {
    let l = Lanes::<N>::new(rays);
    let mut blocked = 0;
    by_octant::<N>(bsp, rays, |m, t0, t1| {
        walk::<N>(bsp, &l, m, t0, t1, octant(&rays[m.trailing_zeros() as usize]), |leaf, m| {
            blocked |= prims_any(&bsp.geometry, bsp.node_refs(leaf), rays, &l, m);
            std::array::from_fn(|i| if blocked >> i & 1 == 1 { f32::NEG_INFINITY } else { f32::INFINITY })
        })
    });
    blocked
}

/// Clips the rays to the scene box and calls `each(lanes, t0, t1)` once per
/// octant of directions among the rays that meet it.
#[inline(always)]
fn by_octant<const N: usize>(
    bsp: &BspView<'_>,
    rays: &[Ray],
    mut each: impl FnMut(Mask, [f32; N], [f32; N]),
) {
    let (mut t0, mut t1) = ([0.0; N], [0.0; N]);
    let mut todo: Mask = 0;
    for (i, ray) in rays.iter().enumerate() {
        if let Some((a, b)) = bsp.bounds.clip(ray) {
            (t0[i], t1[i]) = (a, b);
            todo |= 1 << i;
        }
    }
    while todo != 0 {
        let o = octant(&rays[todo.trailing_zeros() as usize]);
        let m = todo & mask::<N>(|i| i < rays.len() && octant(&rays[i]) == o);
        each(m, t0, t1);
        todo &= !m;
    }
}

/// A subtree still to visit, with the lanes that enter it and their intervals.
type Entry<const N: usize> = (u32, Mask, [f32; N], [f32; N]);

/// Visits the leaves the lanes of `m` pierce, front to back, calling
/// `visit(leaf node, lanes)`, which returns each lane's best hit so far (−∞ for a
/// lane that is done); a lane leaves the subtrees it enters clearly after it.
#[inline(always)]
fn walk<const N: usize>(
    bsp: &BspView<'_>,
    l: &Lanes<N>,
    mut m: Mask,
    mut t0: [f32; N],
    mut t1: [f32; N],
    octant: u32,
    mut visit: impl FnMut(Node, Mask) -> [f32; N],
) {
    let mut stack = [const { MaybeUninit::<Entry<N>>::uninit() }; MAX_DEPTH];
    let mut top = 0;
    let mut node = 0u32;
    loop {
        let n = bsp.nodes[node as usize];
        if n.is_leaf() {
            let best = visit(n, m);
            loop {
                if top == 0 {
                    return;
                }
                top -= 1;
                // SAFETY: every entry below `top` was written when `top` passed it.
                (node, m, t0, t1) = unsafe { stack[top].assume_init() };
                m &= mask::<N>(|i| !near_enough(best[i], t0[i]));
                if m != 0 {
                    break;
                }
            }
            continue;
        }
        let a = n.axis();
        // The side the lanes meet first: below the plane where they go up.
        let (near, far) = if octant >> a & 1 == 1 { (node + 1, n.index()) } else { (n.index(), node + 1) };
        // Inclusive and widened by the rounding of `t_split`, as in the one-ray
        // traversal; a lane in the plane (NaN) enters both sides over its interval.
        let (mut enter, mut leave) = ([0.0; N], [0.0; N]);
        for i in 0..N {
            let t_split = (n.split - l.o[a][i]) * l.inv[a][i];
            let slack = (t_split.abs() * (8.0 * f32::EPSILON)).min(f32::MAX);
            (enter[i], leave[i]) = (t_split - slack, t_split + slack);
        }
        let near_m = m & mask::<N>(|i| !(leave[i] < t0[i]));
        let far_m = m & mask::<N>(|i| !(enter[i] > t1[i]));
        let far_t0: [f32; N] = std::array::from_fn(|i| if enter[i] > t0[i] { enter[i] } else { t0[i] });
        let near_t1: [f32; N] = std::array::from_fn(|i| if leave[i] < t1[i] { leave[i] } else { t1[i] });
        if near_m == 0 {
            (node, m, t0) = (far, far_m, far_t0);
        } else {
            if far_m != 0 {
                stack[top] = MaybeUninit::new((far, far_m, far_t0, t1));
                top += 1;
            }
            (node, m, t1) = (near, near_m, near_t1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::lanes;

    #[test]
    fn lanes_of_a_mask_come_lowest_first() {
        assert_eq!(lanes(0b1010_0110).collect::<Vec<_>>(), [1, 2, 5, 7]);
        assert_eq!(lanes(0).count(), 0);
    }
}
