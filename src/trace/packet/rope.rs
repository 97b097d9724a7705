//! The rope walk of a packet (Popov, Günther et al. 2007, on the ropes of section
//! 3): each lane walks its own chain of cells, as the one-ray walk
//! ([`crate::trace::rope`]) does, and the lanes in the same leaf are tested
//! together. The packet's entry point is found once (Reshetov et al. 2005): the
//! descent from the root goes as far as every lane's entry point lies clearly on
//! one side of each plane, and each lane locates its own leaf from there.

#[cfg(target_arch = "x86_64")]
use super::quad;
use super::{Best, Lanes, Mask, lanes, mask, prims_any, prims_closest};
use crate::geom::Ray;
use crate::layout::MAX_DEPTH;
use crate::layout::{ROPE_INDIRECT, Rope};
use crate::trace::rope::{Entry, entry_from, entry_point, indirect_nodes, locate, step_limit};
use crate::trace::{NoCounters, TraceError, Traced, near_enough, stack};
use crate::view::BspView;

/// How a lane's walk ended.
#[derive(Clone, Copy)]
enum End {
    /// It is still walking.
    Walking,
    /// It missed the scene box.
    Missed,
    /// It ended in leaf `last`, having started in `entry`.
    Done { entry: u32, last: u32 },
    /// It meets cells on both sides of a plane: the stack traversal answers it.
    InPlane,
}

/// The state of a packet's walks, lane by lane (structure of arrays).
struct Walks<const N: usize> {
    leaf: [u32; N],
    first: [u32; N],
    /// Does lane `i` go up on axis `a` (`+0` included): its exit face there is
    /// the cell's maximum. All ones for yes, zero for no (a vector mask).
    up: [[u32; N]; 3],
    /// The rounding of a point of the ray at `t`: `err_o + err_d · |t|`.
    err_o: [[f32; N]; 3],
    err_d: [[f32; N]; 3],
    /// Where lane `i` entered its current leaf (its previous cell's exit).
    t_in: [f32; N],
    end: [End; N],
    walking: Mask,
}

impl<const N: usize> Walks<N> {
    /// Each lane's first leaf, `starts` as for the one-ray walk (empty, or one
    /// per ray).
    #[inline(always)]
    fn new(bsp: &BspView<'_>, rays: &[Ray], l: &Lanes<N>, starts: &[Option<u32>]) -> Walks<N> {
        let start = |i: usize| starts.get(i).copied().flatten();
        let from = common_node(bsp, rays);
        let (up, err_o, err_d) = faces_and_rounding(l);
        let mut w = Walks {
            leaf: [0; N],
            first: [0; N],
            up,
            err_o,
            err_d,
            t_in: [f32::NEG_INFINITY; N],
            end: [End::Walking; N],
            walking: 0,
        };
        // A lane without a start leaf tries the one the lane before it entered.
        let mut beside = None;
        for (i, ray) in rays.iter().enumerate() {
            match entry_from(bsp, ray, start(i), beside, from, &mut NoCounters) {
                Entry::Missed => w.end[i] = End::Missed,
                Entry::InPlane => w.end[i] = End::InPlane,
                Entry::Leaf(leaf) => {
                    (w.leaf[i], w.first[i]) = (leaf, leaf);
                    w.walking |= 1 << i;
                    beside = Some(leaf);
                }
            }
        }
        w
    }

    /// Walks the lanes until each has ended, `v` testing a leaf for the lanes in
    /// it. The lanes in one leaf find their exits together, in vector lanes, by
    /// the operations of the one-ray walk's `Walker`, so that each takes the
    /// same steps.
    #[inline(always)]
    fn run<const AVX: bool>(
        &mut self,
        bsp: &BspView<'_>,
        rays: &[Ray],
        l: &Lanes<N>,
        v: &mut impl Visit<N>,
    ) -> Result<(), TraceError> {
        let indirect = indirect_nodes(bsp)?;
        let limit = step_limit(bsp);
        let mut steps = 0;
        while self.walking != 0 {
            // Every step moves at least one lane on, and each lane takes at most
            // `limit` steps.
            steps += 1;
            if steps > limit * N {
                return Err(TraceError::StepLimit { limit });
            }
            let leaf = self.leaf[self.behind()];
            let here = self.walking & mask::<N>(|i| self.leaf[i] == leaf);
            let ropes = bsp.ropes[leaf as usize];
            let cell = &bsp.leaf_boxes[leaf as usize];
            let Exits { t_exit, axis, exit, tol, near, before } =
                exits::<N, AVX>(&self.up, &self.err_o, &self.err_d, l, cell.min, cell.max, here);
            let tested = here & !before;
            let done = v.visit(bsp, leaf, rays, l, tested, &t_exit) & tested;
            for i in lanes(here) {
                let a = axis[i];
                let next = if done >> i & 1 == 1 || t_exit[i] >= l.t_max[i] || a == 3 {
                    Next::End
                } else if near >> i & 1 == 1 {
                    Next::InPlane
                } else {
                    match ropes[2 * a + (self.up[a][i] & 1) as usize] {
                        Rope::NONE => Next::End,
                        rope if rope.0 & ROPE_INDIRECT == 0 => Next::Leaf(rope.0),
                        rope => {
                            let p = [exit[0][i], exit[1][i], exit[2][i]];
                            let tol = [tol[0][i], tol[1][i], tol[2][i]];
                            match locate(indirect, rope.0 & !ROPE_INDIRECT, p, tol, &mut NoCounters) {
                                Some(l) => Next::Leaf(l),
                                None => Next::InPlane,
                            }
                        }
                    }
                };
                match next {
                    Next::Leaf(l) => (self.leaf[i], self.t_in[i]) = (l, t_exit[i]),
                    Next::End => self.stop(i, End::Done { entry: self.first[i], last: leaf }),
                    Next::InPlane => self.stop(i, End::InPlane),
                }
            }
        }
        Ok(())
    }

    /// The walking lane that entered its leaf first (the lowest of a tie): its
    /// leaf is visited next, so that the lanes behind catch up with the lanes
    /// ahead and meet them in the leaves their paths share. A walking lane's
    /// `t_in` is −∞ or an exit it took, never NaN nor +∞ (a lane with no exit
    /// face ends), so one lane holds the least.
    #[inline(always)]
    fn behind(&self) -> usize {
        let mut t = [f32::INFINITY; N];
        for (i, t) in t.iter_mut().enumerate() {
            if self.walking >> i & 1 == 1 {
                *t = self.t_in[i];
            }
        }
        let least = t.iter().fold(f32::INFINITY, |a, &b| if b < a { b } else { a });
        (self.walking & mask::<N>(|i| t[i] == least)).trailing_zeros() as usize
    }

    #[inline(always)]
    fn stop(&mut self, i: usize, end: End) {
        self.end[i] = end;
        self.walking &= !(1 << i);
    }
}

/// A value for each axis and lane.
type ByAxis<T, const N: usize> = [[T; N]; 3];

/// Each lane's exit faces ([`Walks::up`]) and the rounding of its points
/// ([`Walks::err_o`], [`Walks::err_d`]).
#[inline(always)]
fn faces_and_rounding<const N: usize>(l: &Lanes<N>) -> (ByAxis<u32, N>, ByAxis<f32, N>, ByAxis<f32, N>) {
    let (mut up, mut err_o, mut err_d) = ([[0; N]; 3], [[0.0; N]; 3], [[0.0; N]; 3]);
    for a in 0..3 {
        for i in 0..N {
            up[a][i] = if l.d[a][i].is_sign_positive() { u32::MAX } else { 0 };
            err_o[a][i] = l.o[a][i].abs() * (4.0 * f32::EPSILON) + f32::MIN_POSITIVE;
            err_d[a][i] = l.d[a][i].abs() * (4.0 * f32::EPSILON);
        }
    }
    (up, err_o, err_d)
}

/// Each lane's exit from a cell, as the one-ray walk's `Walker` finds it.
struct Exits<const N: usize> {
    /// The parameter of the exit.
    t_exit: [f32; N],
    /// The axis of the exit face; 3 where no face is met (NaN never wins).
    axis: [usize; N],
    /// The exit point, on the exit face's plane exactly.
    exit: [[f32; N]; 3],
    /// The rounding of the exit point.
    tol: [[f32; N]; 3],
    /// The lanes whose exit point lies within rounding of an edge of the face:
    /// they touch the cells across that edge too.
    near: Mask,
    /// The lanes that leave the cell before their interval begins.
    before: Mask,
}

/// The exits of the lanes of `here` from the cell `lo..hi`: the first axis of the
/// smallest parameter (the other lanes' are left unset).
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn exits<const N: usize, const AVX: bool>(
    up: &[[u32; N]; 3],
    err_o: &[[f32; N]; 3],
    err_d: &[[f32; N]; 3],
    l: &Lanes<N>,
    lo: [f32; 3],
    hi: [f32; 3],
    here: Mask,
) -> Exits<N> {
    let mut plane = [[0.0; N]; 3];
    let (mut t_exit, mut axis) = ([f32::INFINITY; N], [3usize; N]);
    let (mut exit, mut tol) = ([[0.0; N]; 3], [[0.0; N]; 3]);
    let mut near = [false; N];
    for i in lanes(here) {
        for a in 0..3 {
            plane[a][i] = if up[a][i] != 0 { hi[a] } else { lo[a] };
            let t = (plane[a][i] - l.o[a][i]) * l.inv[a][i];
            if t < t_exit[i] {
                (t_exit[i], axis[i]) = (t, a);
            }
        }
        for a in 0..3 {
            let on_face = axis[i] == a;
            exit[a][i] = if on_face { plane[a][i] } else { l.o[a][i] + l.d[a][i] * t_exit[i] };
            tol[a][i] = err_o[a][i] + err_d[a][i] * t_exit[i].abs();
            let edge = (exit[a][i] - lo[a] <= tol[a][i]) | (hi[a] - exit[a][i] <= tol[a][i]);
            near[i] |= edge & !on_face;
        }
    }
    let before = mask::<N>(|i| t_exit[i] + t_exit[i].abs() * (8.0 * f32::EPSILON) < l.t_min[i]);
    Exits { t_exit, axis, exit, tol, near: mask::<N>(|i| near[i]), before }
}

/// [`exits`] four lanes to an SSE register, the same operations in the same
/// order, each comparison's choice made by its mask; a register none of whose
/// lanes is `here` is skipped. Where `AVX` says the code is the AVX2 clone's and
/// both halves of a packet of eight are `here`, eight lanes to an AVX register,
/// with the same results bit for bit (the sign of a NaN aside).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn exits<const N: usize, const AVX: bool>(
    up: &[[u32; N]; 3],
    err_o: &[[f32; N]; 3],
    err_d: &[[f32; N]; 3],
    l: &Lanes<N>,
    lo: [f32; 3],
    hi: [f32; 3],
    here: Mask,
) -> Exits<N> {
    use std::arch::x86_64::*;
    let mut x =
        Exits { t_exit: [0.0; N], axis: [0; N], exit: [[0.0; N]; 3], tol: [[0.0; N]; 3], near: 0, before: 0 };
    if AVX && N == 8 && here & 0xF != 0 && here & 0xF0 != 0 {
        // SAFETY: `AVX` is set in the AVX2 clones of the packet entry points
        // alone; the loads and stores are of whole arrays of eight.
        unsafe {
            let load = |v: &[f32; N]| _mm256_loadu_ps(v.as_ptr());
            let store = |to: &mut [f32; N], v: __m256| _mm256_storeu_ps(to.as_mut_ptr(), v);
            let (mut t_exit, mut axis) = (_mm256_set1_ps(f32::INFINITY), _mm256_set1_ps(3.0));
            let mut plane = [_mm256_setzero_ps(); 3];
            for a in 0..3 {
                let up = _mm256_castsi256_ps(_mm256_loadu_si256(up[a].as_ptr().cast()));
                plane[a] = _mm256_blendv_ps(_mm256_set1_ps(lo[a]), _mm256_set1_ps(hi[a]), up);
                let t = _mm256_mul_ps(_mm256_sub_ps(plane[a], load(&l.o[a])), load(&l.inv[a]));
                let first = _mm256_cmp_ps::<_CMP_LT_OQ>(t, t_exit);
                t_exit = _mm256_blendv_ps(t_exit, t, first);
                axis = _mm256_blendv_ps(axis, _mm256_set1_ps(a as f32), first);
            }
            let abs = _mm256_andnot_ps(_mm256_set1_ps(-0.0), t_exit);
            let start = _mm256_add_ps(t_exit, _mm256_mul_ps(abs, _mm256_set1_ps(8.0 * f32::EPSILON)));
            x.before = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(start, load(&l.t_min))) as Mask;
            let mut near = _mm256_setzero_ps();
            for a in 0..3 {
                let on_face = _mm256_cmp_ps::<_CMP_EQ_OQ>(axis, _mm256_set1_ps(a as f32));
                let along = _mm256_add_ps(load(&l.o[a]), _mm256_mul_ps(load(&l.d[a]), t_exit));
                let exit = _mm256_blendv_ps(along, plane[a], on_face);
                let tol = _mm256_add_ps(load(&err_o[a]), _mm256_mul_ps(load(&err_d[a]), abs));
                let edge = _mm256_or_ps(
                    _mm256_cmp_ps::<_CMP_LE_OQ>(_mm256_sub_ps(exit, _mm256_set1_ps(lo[a])), tol),
                    _mm256_cmp_ps::<_CMP_LE_OQ>(_mm256_sub_ps(_mm256_set1_ps(hi[a]), exit), tol),
                );
                near = _mm256_or_ps(near, _mm256_andnot_ps(on_face, edge));
                store(&mut x.exit[a], exit);
                store(&mut x.tol[a], tol);
            }
            x.near = _mm256_movemask_ps(near) as Mask;
            store(&mut x.t_exit, t_exit);
            let axis: [i32; 8] = bytemuck::cast(_mm256_cvttps_epi32(axis));
            for (to, a) in x.axis.iter_mut().zip(axis) {
                *to = a as usize;
            }
        }
        return x;
    }
    // SAFETY: SSE and SSE2 are part of every x86-64.
    unsafe {
        let pick = |m: __m128, yes: __m128, no: __m128| _mm_or_ps(_mm_and_ps(m, yes), _mm_andnot_ps(m, no));
        for k in (0..N).step_by(4).filter(|&k| here >> k & 0xF != 0) {
            let (mut t_exit, mut axis) = (_mm_set1_ps(f32::INFINITY), _mm_set1_ps(3.0));
            let mut plane = [_mm_setzero_ps(); 3];
            for a in 0..3 {
                let up: __m128 = bytemuck::cast(<[u32; 4]>::try_from(&up[a][k..k + 4]).expect("four lanes"));
                plane[a] = pick(up, _mm_set1_ps(hi[a]), _mm_set1_ps(lo[a]));
                let t = _mm_mul_ps(_mm_sub_ps(plane[a], quad(&l.o[a], k)), quad(&l.inv[a], k));
                let first = _mm_cmplt_ps(t, t_exit);
                (t_exit, axis) = (pick(first, t, t_exit), pick(first, _mm_set1_ps(a as f32), axis));
            }
            let abs = _mm_andnot_ps(_mm_set1_ps(-0.0), t_exit);
            let start = _mm_add_ps(t_exit, _mm_mul_ps(abs, _mm_set1_ps(8.0 * f32::EPSILON)));
            x.before |= (_mm_movemask_ps(_mm_cmplt_ps(start, quad(&l.t_min, k))) as Mask) << k;
            let mut near = _mm_setzero_ps();
            for a in 0..3 {
                let on_face = _mm_cmpeq_ps(axis, _mm_set1_ps(a as f32));
                let along = _mm_add_ps(quad(&l.o[a], k), _mm_mul_ps(quad(&l.d[a], k), t_exit));
                let exit = pick(on_face, plane[a], along);
                let tol = _mm_add_ps(quad(&err_o[a], k), _mm_mul_ps(quad(&err_d[a], k), abs));
                let edge = _mm_or_ps(
                    _mm_cmple_ps(_mm_sub_ps(exit, _mm_set1_ps(lo[a])), tol),
                    _mm_cmple_ps(_mm_sub_ps(_mm_set1_ps(hi[a]), exit), tol),
                );
                near = _mm_or_ps(near, _mm_andnot_ps(on_face, edge));
                x.exit[a][k..k + 4].copy_from_slice(&bytemuck::cast::<__m128, [f32; 4]>(exit));
                x.tol[a][k..k + 4].copy_from_slice(&bytemuck::cast::<__m128, [f32; 4]>(tol));
            }
            x.near |= (_mm_movemask_ps(near) as Mask) << k;
            x.t_exit[k..k + 4].copy_from_slice(&bytemuck::cast::<__m128, [f32; 4]>(t_exit));
            let axis: [i32; 4] = bytemuck::cast(_mm_cvttps_epi32(axis));
            for (to, a) in x.axis[k..k + 4].iter_mut().zip(axis) {
                *to = a as usize;
            }
        }
    }
    x
}

/// The step after a cell.
enum Next {
    Leaf(u32),
    End,
    InPlane,
}

/// What a walk does in a leaf: tests its primitives for the lanes of `m`, and
/// returns the lanes that are done there, each lane `i` leaving the cell at
/// `t_exit[i]`. A trait rather than a closure, so that it is compiled inline, for
/// the vector width of the walk.
trait Visit<const N: usize> {
    fn visit(
        &mut self,
        bsp: &BspView<'_>,
        leaf: u32,
        rays: &[Ray],
        l: &Lanes<N>,
        m: Mask,
        t_exit: &[f32; N],
    ) -> Mask;
}

/// The closest-hit search.
struct Closest<const N: usize> {
    best: Best<N>,
}

impl<const N: usize> Visit<N> for Closest<N> {
    #[inline(always)]
    fn visit(
        &mut self,
        bsp: &BspView<'_>,
        leaf: u32,
        rays: &[Ray],
        l: &Lanes<N>,
        m: Mask,
        t_exit: &[f32; N],
    ) -> Mask {
        let best = &mut self.best;
        prims_closest(&bsp.geometry, bsp.leaf_refs(leaf), rays, l, m, best);
        mask::<N>(|i| best.t[i] != f32::INFINITY && near_enough(best.t[i], t_exit[i]))
    }
}

/// The any-hit search.
struct Any {
    blocked: Mask,
}

impl<const N: usize> Visit<N> for Any {
    #[inline(always)]
    fn visit(
        &mut self,
        bsp: &BspView<'_>,
        leaf: u32,
        rays: &[Ray],
        l: &Lanes<N>,
        m: Mask,
        _: &[f32; N],
    ) -> Mask {
        let b = prims_any(&bsp.geometry, bsp.leaf_refs(leaf), rays, l, m);
        self.blocked |= b;
        b
    }
}

/// The deepest node on the path from the root whose cell holds every ray's entry
/// point clearly (farther than its rounding from each plane on the way): from it,
/// the point location of each finds the leaf that a location from the root finds.
#[inline(always)]
fn common_node(bsp: &BspView<'_>, rays: &[Ray]) -> u32 {
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for ray in rays {
        let Some((t0, _)) = bsp.bounds.clip(ray) else { continue };
        let (p, tol) = entry_point(bsp, ray, t0);
        for a in 0..3 {
            lo[a] = lo[a].min(p[a] - tol[a]);
            hi[a] = hi[a].max(p[a] + tol[a]);
        }
    }
    let mut node = 0u32;
    for _ in 0..MAX_DEPTH {
        let n = bsp.nodes[node as usize];
        if n.is_leaf() {
            break;
        }
        let a = n.axis();
        // Strictly on one side, with a margin for the rounding of `p ± tol`.
        if hi[a] < n.split && hi[a] + hi[a].abs() * f32::EPSILON < n.split {
            node += 1;
        } else if lo[a] > n.split && lo[a] - lo[a].abs() * f32::EPSILON > n.split {
            node = n.index();
        } else {
            break;
        }
    }
    node
}

/// The closest hit of each ray (at most `N`), with its leaves as the one-ray walk
/// gives them, into `out`.
#[inline(always)]
pub(crate) fn closest<const N: usize, const AVX: bool>(
    bsp: &BspView<'_>,
    rays: &[Ray],
    starts: &[Option<u32>],
    out: &mut [Traced],
) -> Result<(), TraceError> {
    let l = Lanes::<N>::new(rays);
    let mut search = Closest { best: Best::<N>::none() };
    let mut w = Walks::<N>::new(bsp, rays, &l, starts);
    w.run::<AVX>(bsp, rays, &l, &mut search)?;
    for (i, o) in out.iter_mut().enumerate().take(rays.len()) {
        let hit = search.best.hit(i);
        *o = match w.end[i] {
            End::Done { entry, last } => Traced { hit, leaf: hit.and(Some(last)), entry: Some(entry) },
            End::InPlane => Traced::without_leaves(stack::closest(bsp, &rays[i], &mut NoCounters)),
            End::Missed | End::Walking => Traced::without_leaves(None),
        };
    }
    Ok(())
}

/// Whether each ray's interval is blocked (at most `N` rays), into `out`.
#[inline(always)]
pub(crate) fn occluded<const N: usize, const AVX: bool>(
    bsp: &BspView<'_>,
    rays: &[Ray],
    starts: &[Option<u32>],
    out: &mut [bool],
) -> Result<(), TraceError> {
    let l = Lanes::<N>::new(rays);
    let mut any = Any { blocked: 0 };
    let mut w = Walks::<N>::new(bsp, rays, &l, starts);
    w.run::<AVX>(bsp, rays, &l, &mut any)?;
    for (i, o) in out.iter_mut().enumerate().take(rays.len()) {
        *o = match w.end[i] {
            End::InPlane => stack::occluded(bsp, &rays[i], &mut NoCounters),
            _ => any.blocked >> i & 1 == 1,
        };
    }
    Ok(())
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::rays::Rng;

    /// The AVX register's exits are the SSE registers', lane for lane, on cells
    /// and rays of every kind: rays from inside and outside the cell, with zero
    /// components of either sign, and through its edges.
    #[test]
    fn exits_eight_to_a_register_are_those_four_to_a_register() {
        if !is_x86_feature_detected!("avx2") {
            println!("skipped: the processor has no AVX2");
            return;
        }
        #[target_feature(enable = "avx2")]
        fn avx(l: &Lanes<8>, lo: [f32; 3], hi: [f32; 3], here: Mask) -> Exits<8> {
            let (up, err_o, err_d) = faces_and_rounding(l);
            exits::<8, true>(&up, &err_o, &err_d, l, lo, hi, here)
        }
        let mut rng = Rng::new(11);
        let (mut near, mut before) = (0, 0);
        for k in 0..20_000 {
            let lo = [rng.range(-2.0, 0.0), rng.range(-2.0, 0.0), rng.range(-2.0, 0.0)];
            let hi = lo.map(|x| x + rng.range(0.01, 3.0));
            let rays: Vec<Ray> = (0..8)
                .map(|i| {
                    let mut o =
                        glam::Vec3::new(rng.range(-3.0, 2.0), rng.range(-3.0, 2.0), rng.range(-3.0, 2.0));
                    let mut d = rng.unit_vector();
                    match (k + i) % 6 {
                        1 => d[i % 3] = if k % 2 == 0 { 0.0 } else { -0.0 },
                        2 => o[i % 3] = if k % 2 == 0 { lo[i % 3] } else { hi[i % 3] },
                        // Aimed at an edge of the cell.
                        3 => d = glam::Vec3::new(hi[0], hi[1], (lo[2] + hi[2]) / 2.0) - o,
                        _ => {}
                    }
                    Ray::segment(o, d, rng.range(-1.0, 2.0), f32::INFINITY)
                })
                .collect();
            let here = (rng.next_u64() as Mask & 0xFF) | 0x11;
            let mut l = Lanes::<8>::new(&rays);
            if k % 2 == 1 {
                // Intervals that begin within a few ulps of the exit, either side.
                let (up, err_o, err_d) = faces_and_rounding(&l);
                let first = exits::<8, false>(&up, &err_o, &err_d, &l, lo, hi, here);
                for i in 0..8 {
                    let ulps = [-9.0, -6.0, -3.0, 0.0, 3.0, 6.0, 9.0, 12.0][(k / 2 + i) % 8];
                    l.t_min[i] = first.t_exit[i] + first.t_exit[i].abs() * (ulps * f32::EPSILON);
                }
            }
            let (up, err_o, err_d) = faces_and_rounding(&l);
            let sse = exits::<8, false>(&up, &err_o, &err_d, &l, lo, hi, here);
            // SAFETY: the processor has AVX2.
            let avx = unsafe { avx(&l, lo, hi, here) };
            let bits = |x: f32| if x.is_nan() { f32::NAN.to_bits() } else { x.to_bits() };
            for i in lanes(here) {
                assert_eq!(avx.t_exit[i].to_bits(), sse.t_exit[i].to_bits(), "case {k} lane {i}");
                assert_eq!(avx.axis[i], sse.axis[i], "case {k} lane {i}");
                for a in 0..3 {
                    assert_eq!(bits(avx.exit[a][i]), bits(sse.exit[a][i]), "case {k} lane {i}");
                    assert_eq!(bits(avx.tol[a][i]), bits(sse.tol[a][i]), "case {k} lane {i}");
                }
            }
            assert_eq!(
                (avx.near & here, avx.before & here),
                (sse.near & here, sse.before & here),
                "case {k}"
            );
            (near, before) =
                (near + (sse.near & here).count_ones(), before + (sse.before & here).count_ones());
        }
        assert!(near > 1000 && before > 1000, "{near} lanes near an edge, {before} before their interval");
    }
}
