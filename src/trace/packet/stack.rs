//! The stack traversal of a packet (Wald, Slusallek et al. 2001): the lanes share
//! their directions' signs, so one front-to-back order of the children holds for
//! all; each lane keeps its own interval, narrowed and widened as the one-ray
//! traversal ([`crate::trace::stack`]) does it, and leaves a subtree it does not
//! enter. A lane visits every leaf its own traversal visits, and stops where it
//! would.

#[cfg(target_arch = "x86_64")]
use super::quad;
use super::{Best, Lanes, Mask, mask, prims_any, prims_closest};
use crate::geom::{Aabb, Ray};
use crate::layout::{MAX_DEPTH, Node};
use crate::view::BspView;
use std::mem::MaybeUninit;

/// The closest hit of each ray (at most `N`).
#[inline(always)]
pub(crate) fn closest<const N: usize, const AVX: bool>(bsp: &BspView<'_>, rays: &[Ray], best: &mut Best<N>) {
    let l = Lanes::<N>::new(rays);
    walk_octants::<N, AVX>(bsp, rays, &l, &mut Closest { best });
}

/// The lanes whose ray's interval is blocked.
#[inline(always)]
pub(crate) fn occluded<const N: usize, const AVX: bool>(bsp: &BspView<'_>, rays: &[Ray]) -> Mask {
    let l = Lanes::<N>::new(rays);
    let mut any = Any { blocked: 0 };
    walk_octants::<N, AVX>(bsp, rays, &l, &mut any);
    any.blocked
}

/// What a walk does in a leaf: tests its primitives for the lanes of `m`, and
/// returns each lane's best hit so far (−∞ for a lane that is done). A trait
/// rather than a closure, so that it is compiled inline, for the vector width of
/// the walk.
trait Visit<const N: usize> {
    fn visit(&mut self, bsp: &BspView<'_>, leaf: Node, rays: &[Ray], l: &Lanes<N>, m: Mask) -> [f32; N];
}

/// The closest-hit search.
struct Closest<'b, const N: usize> {
    best: &'b mut Best<N>,
}

impl<const N: usize> Visit<N> for Closest<'_, N> {
    #[inline(always)]
    fn visit(&mut self, bsp: &BspView<'_>, leaf: Node, rays: &[Ray], l: &Lanes<N>, m: Mask) -> [f32; N] {
        prims_closest(&bsp.geometry, bsp.node_refs(leaf), rays, l, m, self.best);
        self.best.t
    }
}

/// The any-hit search.
struct Any {
    blocked: Mask,
}

impl<const N: usize> Visit<N> for Any {
    #[inline(always)]
    fn visit(&mut self, bsp: &BspView<'_>, leaf: Node, rays: &[Ray], l: &Lanes<N>, m: Mask) -> [f32; N] {
        self.blocked |= prims_any(&bsp.geometry, bsp.node_refs(leaf), rays, l, m);
        let mut stop = [f32::INFINITY; N];
        for (i, s) in stop.iter_mut().enumerate() {
            if self.blocked >> i & 1 == 1 {
                *s = f32::NEG_INFINITY;
            }
        }
        stop
    }
}

/// Walks the rays that meet the scene box, one octant of directions at a time.
#[inline(always)]
fn walk_octants<const N: usize, const AVX: bool>(
    bsp: &BspView<'_>,
    rays: &[Ray],
    l: &Lanes<N>,
    v: &mut impl Visit<N>,
) {
    let (t0, t1, mut todo) = clip::<N>(&bsp.bounds, l, rays.len());
    // The lanes going down each axis (negative sign, `-0` included).
    let down: [Mask; 3] = std::array::from_fn(|a| mask::<N>(|i| l.d[a][i].is_sign_negative()));
    while todo != 0 {
        // The octant of the first lane left (as `octant` gives it), and its lanes.
        let first = todo.trailing_zeros();
        let (mut m, mut octant) = (todo, 0);
        for (a, &down) in down.iter().enumerate() {
            if down >> first & 1 == 1 {
                m &= down;
            } else {
                (m, octant) = (m & !down, octant | 1 << a);
            }
        }
        todo &= !m;
        walk::<N, AVX>(bsp, rays, l, m, t0, t1, octant, v);
    }
}

/// Each of the first `len` lanes' interval in the scene box, and the lanes that
/// meet it: [`Aabb::clip`] lane by lane, the same operations (the maximum and
/// minimum over the three slabs are exact, so their order is free; the ray's own
/// interval is applied last, as there, so that a NaN end drops out).
#[inline(always)]
fn clip<const N: usize>(bounds: &Aabb, l: &Lanes<N>, len: usize) -> ([f32; N], [f32; N], Mask) {
    let (lo, hi) = (bounds.min.to_array(), bounds.max.to_array());
    let (mut near, mut far) = ([f32::NEG_INFINITY; N], [f32::INFINITY; N]);
    for a in 0..3 {
        for i in 0..N {
            let t_lo = (lo[a] - l.o[a][i]) * l.inv[a][i];
            let t_hi = (hi[a] - l.o[a][i]) * l.inv[a][i];
            // A NaN slab (`0 · ∞`) leaves the interval unbounded.
            let bounded = !(t_lo.is_nan() | t_hi.is_nan());
            let (enter, leave) = if t_lo < t_hi { (t_lo, t_hi) } else { (t_hi, t_lo) };
            if bounded & (enter > near[i]) {
                near[i] = enter;
            }
            if bounded & (leave < far[i]) {
                far[i] = leave;
            }
        }
    }
    let (mut t0, mut t1) = ([0.0; N], [0.0; N]);
    for i in 0..N {
        t0[i] = l.t_min[i].max(near[i]);
        let t = l.t_max[i].min(far[i]);
        t1[i] = t + t.abs() * (3.0 * f32::EPSILON);
    }
    (t0, t1, mask::<N>(|i| i < len && t0[i] <= t1[i]))
}

/// A subtree still to visit, with the lanes that enter it and their intervals.
type Entry<const N: usize> = (u32, Mask, [f32; N], [f32; N]);

/// Visits the leaves the lanes of `m` pierce, front to back; a lane leaves the
/// subtrees it enters clearly after its best hit.
#[inline(always)]
#[expect(clippy::too_many_arguments, reason = "the walk's state, passed once")]
fn walk<const N: usize, const AVX: bool>(
    bsp: &BspView<'_>,
    rays: &[Ray],
    l: &Lanes<N>,
    mut m: Mask,
    mut t0: [f32; N],
    mut t1: [f32; N],
    octant: u32,
    v: &mut impl Visit<N>,
) {
    let mut stack = [const { MaybeUninit::<Entry<N>>::uninit() }; MAX_DEPTH];
    let mut top = 0;
    let mut node = 0u32;
    loop {
        let n = bsp.nodes[node as usize];
        if n.is_leaf() {
            let best = v.visit(bsp, n, rays, l, m);
            loop {
                if top == 0 {
                    return;
                }
                top -= 1;
                // SAFETY: every entry below `top` was written when `top` passed it.
                (node, m, t0, t1) = unsafe { stack[top].assume_init() };
                m &= !done::<N, AVX>(&best, &t0);
                if m != 0 {
                    break;
                }
            }
            continue;
        }
        let a = n.axis();
        // The side the lanes meet first: below the plane where they go up.
        let (near, far) = if octant >> a & 1 == 1 { (node + 1, n.index()) } else { (n.index(), node + 1) };
        let Split { far_t0, near_t1, near_m, far_m } =
            split::<N, AVX>(n.split, &l.o[a], &l.inv[a], &t0, &t1, m);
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

/// Where the lanes of a node's subtree go at its plane: the far side's entry and
/// the near side's exit of each lane, and the lanes that enter each side.
struct Split<const N: usize> {
    far_t0: [f32; N],
    near_t1: [f32; N],
    near_m: Mask,
    far_m: Mask,
}

/// The lanes of `m` at a plane at `split` across an axis where the rays start at
/// `o` with inverse directions `inv`: each lane's `t_split`, inclusive and
/// widened by its rounding, as in the one-ray traversal; a lane in the plane
/// (NaN) enters both sides over its interval.
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn split<const N: usize, const AVX: bool>(
    split: f32,
    o: &[f32; N],
    inv: &[f32; N],
    t0: &[f32; N],
    t1: &[f32; N],
    m: Mask,
) -> Split<N> {
    let (mut enter, mut leave) = ([0.0; N], [0.0; N]);
    let (mut far_t0, mut near_t1) = (*t0, *t1);
    for i in 0..N {
        let t_split = (split - o[i]) * inv[i];
        let slack = (t_split.abs() * (8.0 * f32::EPSILON)).min(f32::MAX);
        (enter[i], leave[i]) = (t_split - slack, t_split + slack);
        if enter[i] > t0[i] {
            far_t0[i] = enter[i];
        }
        if leave[i] < t1[i] {
            near_t1[i] = leave[i];
        }
    }
    let near_m = m & !mask::<N>(|i| leave[i] < t0[i]);
    let far_m = m & !mask::<N>(|i| enter[i] > t1[i]);
    Split { far_t0, near_t1, near_m, far_m }
}

/// [`split`] eight lanes to an AVX register where `AVX` says the code is the
/// AVX2 clone's, else four lanes to an SSE register: the same operations in the
/// same order (`max` and `min` keep `t0` and `t1` where the other is NaN, as the
/// comparisons do).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn split<const N: usize, const AVX: bool>(
    split: f32,
    o: &[f32; N],
    inv: &[f32; N],
    t0: &[f32; N],
    t1: &[f32; N],
    m: Mask,
) -> Split<N> {
    use std::arch::x86_64::*;
    const { assert!(N.is_multiple_of(4)) };
    let mut s = Split { far_t0: [0.0; N], near_t1: [0.0; N], near_m: 0, far_m: 0 };
    let (mut near_out, mut far_out) = (0, 0);
    if AVX && N == 8 {
        // SAFETY: `AVX` is set in the AVX2 clones of the packet entry points
        // alone; the loads and stores are of whole arrays of eight.
        unsafe {
            let t_split = _mm256_mul_ps(
                _mm256_sub_ps(_mm256_set1_ps(split), _mm256_loadu_ps(o.as_ptr())),
                _mm256_loadu_ps(inv.as_ptr()),
            );
            let abs = _mm256_andnot_ps(_mm256_set1_ps(-0.0), t_split);
            let slack = _mm256_min_ps(
                _mm256_mul_ps(abs, _mm256_set1_ps(8.0 * f32::EPSILON)),
                _mm256_set1_ps(f32::MAX),
            );
            let (enter, leave) = (_mm256_sub_ps(t_split, slack), _mm256_add_ps(t_split, slack));
            let (t0v, t1v) = (_mm256_loadu_ps(t0.as_ptr()), _mm256_loadu_ps(t1.as_ptr()));
            _mm256_storeu_ps(s.far_t0.as_mut_ptr(), _mm256_max_ps(enter, t0v));
            _mm256_storeu_ps(s.near_t1.as_mut_ptr(), _mm256_min_ps(leave, t1v));
            near_out = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(leave, t0v)) as Mask;
            far_out = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(enter, t1v)) as Mask;
        }
        (s.near_m, s.far_m) = (m & !near_out, m & !far_out);
        return s;
    }
    // SAFETY (the `unsafe` blocks): SSE and SSE2 are part of every x86-64.
    for k in (0..N).step_by(4) {
        let (t0k, t1k) = (quad(t0, k), quad(t1, k));
        unsafe {
            let t_split = _mm_mul_ps(_mm_sub_ps(_mm_set1_ps(split), quad(o, k)), quad(inv, k));
            let abs = _mm_andnot_ps(_mm_set1_ps(-0.0), t_split);
            let slack = _mm_min_ps(_mm_mul_ps(abs, _mm_set1_ps(8.0 * f32::EPSILON)), _mm_set1_ps(f32::MAX));
            let (enter, leave) = (_mm_sub_ps(t_split, slack), _mm_add_ps(t_split, slack));
            s.far_t0[k..k + 4].copy_from_slice(&bytemuck::cast::<__m128, [f32; 4]>(_mm_max_ps(enter, t0k)));
            s.near_t1[k..k + 4].copy_from_slice(&bytemuck::cast::<__m128, [f32; 4]>(_mm_min_ps(leave, t1k)));
            near_out |= (_mm_movemask_ps(_mm_cmplt_ps(leave, t0k)) as Mask) << k;
            far_out |= (_mm_movemask_ps(_mm_cmpgt_ps(enter, t1k)) as Mask) << k;
        }
    }
    (s.near_m, s.far_m) = (m & !near_out, m & !far_out);
    s
}

/// The lanes whose best hit lets them stop before a subtree entered at `t0`
/// ([`near_enough`](crate::trace::near_enough)).
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn done<const N: usize, const AVX: bool>(best: &[f32; N], t0: &[f32; N]) -> Mask {
    mask::<N>(|i| crate::trace::near_enough(best[i], t0[i]))
}

/// [`done`] by vector registers as [`split`], as
/// [`near_enough`](crate::trace::near_enough) computes it.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn done<const N: usize, const AVX: bool>(best: &[f32; N], t0: &[f32; N]) -> Mask {
    use std::arch::x86_64::*;
    if AVX && N == 8 {
        // SAFETY: as in `split`.
        unsafe {
            let t = _mm256_loadu_ps(t0.as_ptr());
            let bound = _mm256_sub_ps(
                t,
                _mm256_mul_ps(_mm256_andnot_ps(_mm256_set1_ps(-0.0), t), _mm256_set1_ps(1e-5)),
            );
            let lt = _mm256_cmp_ps::<_CMP_LT_OQ>(_mm256_loadu_ps(best.as_ptr()), bound);
            return _mm256_movemask_ps(lt) as Mask;
        }
    }
    let mut m = 0;
    for k in (0..N).step_by(4) {
        let t = quad(t0, k);
        // SAFETY: SSE is part of every x86-64.
        unsafe {
            let bound = _mm_sub_ps(t, _mm_mul_ps(_mm_andnot_ps(_mm_set1_ps(-0.0), t), _mm_set1_ps(1e-5)));
            m |= (_mm_movemask_ps(_mm_cmplt_ps(quad(best, k), bound)) as Mask) << k;
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::super::{MAX_LANES, lanes};
    use super::*;

    /// The lanes' clip gives each ray's [`Aabb::clip`], in full packets and short
    /// ones, on rays in and along the box's faces, some with a NaN end.
    #[test]
    fn lanes_clip_as_one_ray_does() {
        let b = Aabb::new(glam::Vec3::new(-1.0, -2.0, 0.0), glam::Vec3::new(1.0, 0.5, 3.0));
        let mut rays = crate::geom::aabb_tests::rays_about(&b, 20_000);
        for (i, r) in rays.iter_mut().enumerate() {
            match i % 13 {
                11 => r.t_min = f32::NAN,
                12 => r.t_max = f32::NAN,
                _ => {}
            }
        }
        let mut entered = 0;
        for p in rays.chunks(MAX_LANES).chain(rays.chunks(5)) {
            let (t0, t1, m) = clip::<MAX_LANES>(&b, &Lanes::new(p), p.len());
            assert_eq!(m >> p.len(), 0, "lanes past the rays");
            for (i, r) in p.iter().enumerate() {
                let lanes = (m >> i & 1 == 1).then_some((t0[i], t1[i]));
                assert_eq!(lanes, b.clip(r), "ray {r:?}");
                entered += usize::from(lanes.is_some());
            }
        }
        assert!(entered > 4_000, "only {entered} rays entered the box");
    }

    #[test]
    fn lanes_of_a_mask_come_lowest_first() {
        assert_eq!(lanes(0b1010_0110).collect::<Vec<_>>(), [1, 2, 5, 7]);
        assert_eq!(lanes(0).count(), 0);
    }
}
