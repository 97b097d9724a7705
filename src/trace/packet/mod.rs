//! Packets: up to eight rays traced together through one tree, each lane's answer
//! the one its own traversal gives (the same primitive, the same `t`).
//!
//! The stack traversal of a packet is Wald, Slusallek et al.'s ("Interactive
//! Rendering with Coherent Ray Tracing", 2001): the rays of a packet share the
//! signs of their directions, so that one front-to-back order of the children
//! holds for all, and each lane keeps its own interval and drops out of a subtree
//! it does not enter. The rope walk of a packet follows Popov, Günther et al.
//! ("Stackless KD-Tree Traversal", 2007): the lanes in one leaf are tested
//! together and each then follows its own rope; the packet's entry point is found
//! once, as Reshetov, Soupikov and Hurley's entry-point search (2005) does, by
//! descending from the root while the rays' entry points lie on one side of every
//! plane. A leaf's primitive, of every kind, is tested against all its lanes in
//! the lanes of one vector register (`triangle`, `polygon`, `sphere`, `cone`), in
//! the order of operations of the one-ray test, so that its `t` is the same to
//! the bit; a leaf with one lane in it is tested by the one-ray test.
//!
//! The vector width is picked at run time (the `multiversion` crate): AVX2 where the
//! processor has it, SSE2 (every x86-64) otherwise, and the architecture's own
//! elsewhere.

pub(crate) mod rope;
pub(crate) mod stack;
pub(crate) mod stream;

use super::{TraceError, Traced};
use crate::geom::cone::AXIS_DISTANCE_ROUNDING;
use crate::geom::sphere::sphere_hit;
use crate::geom::{GeometryView, Hit, PrimKind, Ray};
use crate::layout::{Cone, Polygon, Sphere, Triangle};
use crate::view::BspView;
use multiversion::multiversion;
use multiversion::target::target_cfg_f;

/// The widest packet.
pub const MAX_LANES: usize = 8;

/// A set of lanes, bit `i` for lane `i`.
pub(crate) type Mask = u32;

/// The rays of a packet, each axis in its own array (structure of arrays). Lanes
/// past the packet's rays hold the first ray again, and are masked off.
pub(crate) struct Lanes<const N: usize> {
    pub o: [[f32; N]; 3],
    pub d: [[f32; N]; 3],
    pub inv: [[f32; N]; 3],
    pub t_min: [f32; N],
    pub t_max: [f32; N],
}

impl<const N: usize> Lanes<N> {
    /// The lanes of `rays` (at most `N`, at least one).
    #[inline(always)]
    pub fn new(rays: &[Ray]) -> Lanes<N> {
        const { assert!(N >= 1 && N <= MAX_LANES) };
        let mut l = Lanes {
            o: [[0.0; N]; 3],
            d: [[0.0; N]; 3],
            inv: [[0.0; N]; 3],
            t_min: [0.0; N],
            t_max: [0.0; N],
        };
        let mut i = 0;
        #[cfg(target_arch = "x86_64")]
        while i + 4 <= rays.len().min(N) {
            l.transpose4(i, &rays[i..i + 4]);
            i += 4;
        }
        while i < N {
            let r = &rays[if i < rays.len() { i } else { 0 }];
            for a in 0..3 {
                (l.o[a][i], l.d[a][i], l.inv[a][i]) = (r.origin[a], r.dir[a], r.inv_dir[a]);
            }
            (l.t_min[i], l.t_max[i]) = (r.t_min, r.t_max);
            i += 1;
        }
        l
    }

    /// Lanes `k..k + 4` from four rays: each ray's eleven numbers read as three
    /// quadruples (numbers 0–3, 4–7 and 7–10) and transposed in SSE registers.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn transpose4(&mut self, k: usize, rays: &[Ray]) {
        use std::arch::x86_64::*;
        assert!(rays.len() >= 4);
        for first in [0, 4, 7] {
            // SAFETY: a `Ray` is eleven `f32` (`repr(C)`), so numbers `first..first
            // + 4` lie in it; the four rays are in the slice; SSE is part of every
            // x86-64.
            let cols = unsafe {
                let row = |r: usize| _mm_loadu_ps((&rays[r] as *const Ray as *const f32).add(first));
                let (a, b) = (_mm_unpacklo_ps(row(0), row(1)), _mm_unpacklo_ps(row(2), row(3)));
                let (c, d) = (_mm_unpackhi_ps(row(0), row(1)), _mm_unpackhi_ps(row(2), row(3)));
                [_mm_movelh_ps(a, b), _mm_movehl_ps(b, a), _mm_movelh_ps(c, d), _mm_movehl_ps(d, c)]
            };
            for (j, col) in cols.into_iter().enumerate() {
                let to = match first + j {
                    n @ 0..3 => &mut self.o[n],
                    n @ 3..6 => &mut self.d[n - 3],
                    n @ 6..9 => &mut self.inv[n - 6],
                    9 => &mut self.t_min,
                    _ => &mut self.t_max,
                };
                to[k..k + 4].copy_from_slice(&bytemuck::cast::<__m128, [f32; 4]>(col));
            }
        }
    }
}

/// The mask of the lanes where `f` holds.
#[inline(always)]
pub(crate) fn mask<const N: usize>(f: impl Fn(usize) -> bool) -> Mask {
    // Each lane's bit in a lane of its own, then or-ed together: a form the
    // compiler turns into vector shifts and one reduction.
    let mut bits = [0; N];
    for (i, b) in bits.iter_mut().enumerate() {
        *b = (f(i) as Mask) << i;
    }
    bits.iter().fold(0, |m, b| m | b)
}

/// Lanes `k..k + 4` of `x` in an SSE register.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) fn quad<const N: usize>(x: &[f32; N], k: usize) -> std::arch::x86_64::__m128 {
    bytemuck::cast::<[f32; 4], _>(x[k..k + 4].try_into().expect("four lanes"))
}

/// The lanes of a mask, one flag per lane.
#[inline(always)]
pub(crate) fn flags<const N: usize>(m: Mask) -> [bool; N] {
    let mut f = [false; N];
    for (i, x) in f.iter_mut().enumerate() {
        *x = m >> i & 1 == 1;
    }
    f
}

/// The lanes of a mask, lowest first.
#[inline(always)]
pub(crate) fn lanes(mut m: Mask) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (m != 0).then(|| {
            let i = m.trailing_zeros() as usize;
            m &= m - 1;
            i
        })
    })
}

/// The octant of a direction: bit `a` set where component `a` has a positive sign
/// (`+0` included), which tells the order in which the ray meets the two sides of
/// a plane across axis `a`.
#[inline(always)]
pub(crate) fn octant(ray: &Ray) -> u32 {
    let d = ray.dir.to_array();
    (0..3).map(|a| (d[a].is_sign_positive() as u32) << a).sum()
}

/// The closest hit of each lane so far: `t` is +∞ where there is none.
pub(crate) struct Best<const N: usize> {
    pub t: [f32; N],
    pub prim: [u32; N],
}

impl<const N: usize> Best<N> {
    pub fn none() -> Best<N> {
        Best { t: [f32::INFINITY; N], prim: [u32::MAX; N] }
    }

    /// Lane `i`'s hit.
    #[inline(always)]
    pub fn hit(&self, i: usize) -> Option<Hit> {
        (self.t[i] != f32::INFINITY).then(|| Hit { t: self.t[i], prim: self.prim[i] })
    }

    /// Keeps lane `i`'s `hit` if it comes before the best so far.
    #[inline(always)]
    fn offer(&mut self, i: usize, hit: Option<Hit>) {
        if let Some(h) = Hit::closest(self.hit(i), hit) {
            (self.t[i], self.prim[i]) = (h.t, h.prim);
        }
    }
}

/// The lanes whose ray hits the triangle, and the parameter of each hit:
/// Möller–Trumbore as [`crate::geom::intersect_triangle`] computes it, operation
/// for operation (no fused multiply-add), so that each lane's `t` is that test's;
/// a lane whose ray grazes the triangle's plane is tested in `f64` afterwards, as
/// that test does.
#[inline(always)]
pub(crate) fn triangle<const N: usize>(tri: &Triangle, l: &Lanes<N>) -> ([bool; N], [f32; N]) {
    let v0 = tri.v[0];
    let [v1, v2] = [tri.v[1], tri.v[2]];
    let e1 = [v1[0] - v0[0], v1[1] - v0[1], v1[2] - v0[2]];
    let e2 = [v2[0] - v0[0], v2[1] - v0[1], v2[2] - v0[2]];
    let mut t = [0.0; N];
    let mut hit = [false; N];
    let mut grazing = [false; N];
    for i in 0..N {
        let (dx, dy, dz) = (l.d[0][i], l.d[1][i], l.d[2][i]);
        // p = dir × e2
        let (px, py, pz) = (dy * e2[2] - e2[1] * dz, dz * e2[0] - e2[2] * dx, dx * e2[1] - e2[0] * dy);
        let det = (e1[0] * px) + (e1[1] * py) + (e1[2] * pz);
        grazing[i] =
            crate::geom::triangle::grazing(det, (e1[0] * px).abs() + (e1[1] * py).abs() + (e1[2] * pz).abs());
        let inv = 1.0 / det;
        let (sx, sy, sz) = (l.o[0][i] - v0[0], l.o[1][i] - v0[1], l.o[2][i] - v0[2]);
        let u = ((sx * px) + (sy * py) + (sz * pz)) * inv;
        // q = s × e1
        let (qx, qy, qz) = (sy * e1[2] - e1[1] * sz, sz * e1[0] - e1[2] * sx, sx * e1[1] - e1[0] * sy);
        let v = ((dx * qx) + (dy * qy) + (dz * qz)) * inv;
        t[i] = ((e2[0] * qx) + (e2[1] * qy) + (e2[2] * qz)) * inv;
        // `&`, not `&&`: every lane computes every test, in vector lanes.
        hit[i] = !grazing[i]
            & (0.0..=1.0).contains(&u)
            & (v >= 0.0)
            & (u + v <= 1.0)
            & (t[i] > l.t_min[i])
            & (t[i] < l.t_max[i]);
    }
    if grazing.contains(&true) {
        for i in (0..N).filter(|&i| grazing[i]) {
            let (o, d) = ([l.o[0][i], l.o[1][i], l.o[2][i]], [l.d[0][i], l.d[1][i], l.d[2][i]]);
            let ti = crate::geom::triangle::intersect_triangle_f64(tri, o, d);
            hit[i] = ti.is_some_and(|ti| ti > l.t_min[i] && ti < l.t_max[i]);
            t[i] = ti.unwrap_or(t[i]);
        }
    }
    (hit, t)
}

/// The lanes whose ray hits the sphere in its interval, and the parameter of each
/// hit ([`crate::geom::intersect_sphere`]'s, to the bit).
#[inline(always)]
pub(crate) fn sphere<const N: usize>(s: &Sphere, l: &Lanes<N>) -> ([bool; N], [f32; N]) {
    let (mut hit, mut t) = ([false; N], [0.0; N]);
    for i in 0..N {
        let (o, d) = ([l.o[0][i], l.o[1][i], l.o[2][i]], [l.d[0][i], l.d[1][i], l.d[2][i]]);
        (hit[i], t[i]) = sphere_hit(o, d, s.center, s.radius, l.t_min[i], l.t_max[i]);
    }
    (hit, t)
}

/// The lanes whose ray hits the open cone in its interval, and the parameter of
/// each hit: [`crate::geom::intersect_cone`] operation for operation (in its
/// axis frame, both roots' cases computed and the one-ray test's chosen), so that
/// each lane's `t` is that test's.
#[inline(always)]
pub(crate) fn cone<const N: usize>(c: &Cone, l: &Lanes<N>) -> ([bool; N], [f32; N]) {
    let dot = |a: [f32; 3], b: [f32; 3]| ((a[0] * b[0]) + (a[1] * b[1])) + (a[2] * b[2]);
    let axpy = |a: [f32; 3], s: f32, b: [f32; 3]| [a[0] + b[0] * s, a[1] + b[1] * s, a[2] + b[2] * s];
    let b0 = c.base;
    let axis = [c.apex[0] - b0[0], c.apex[1] - b0[1], c.apex[2] - b0[2]];
    let neg_axis = axis.map(|x| -x);
    let inv_a2 = 1.0 / dot(axis, axis);
    let dr = c.apex_radius - c.base_radius;
    let wide_r = c.base_radius.abs().max(c.apex_radius.abs());
    let (mut hit, mut t) = ([false; N], [0.0; N]);
    for i in 0..N {
        let o = [l.o[0][i] - b0[0], l.o[1][i] - b0[1], l.o[2][i] - b0[2]];
        let d = [l.d[0][i], l.d[1][i], l.d[2][i]];
        let (uo, ud) = (dot(o, axis) * inv_a2, dot(d, axis) * inv_a2);
        let (po, dp) = ([o[0] - axis[0] * uo, o[1] - axis[1] * uo, o[2] - axis[2] * uo], {
            [d[0] - axis[0] * ud, d[1] - axis[1] * ud, d[2] - axis[2] * ud]
        });
        let dp2 = dot(dp, dp);
        let along = if dp2 > 0.0 { -dot(po, dp) / dp2 } else { 0.0 };
        let d2 = dot(d, d);
        let wide = wide_r + AXIS_DISTANCE_ROUNDING * ((o[0].abs() + o[1].abs()) + o[2].abs());
        let closest = axpy(po, along, dp);
        let passes_wide = (64.0 * dp2 >= d2) & (dot(closest, closest) > wide * wide);
        let u = (uo + along * ud).clamp(0.0, 1.0);
        let t_c = -dot(axpy(o, u, neg_axis), d) / d2;
        let oc = axpy(o, t_c, d);
        let uc = dot(oc, axis) * inv_a2;
        let op = axpy(oc, uc, neg_axis);
        let (ro, kd) = (c.base_radius + dr * uc, dr * ud);
        let a = dp2 - kd * kd;
        let b = dot(op, dp) - ro * kd;
        let cc = dot(op, op) - ro * ro;
        // One root where the ray is parallel to a generating line, else two.
        let one = -cc / (2.0 * b);
        let disc = b * b - a * cc;
        let root = disc.sqrt();
        let (s1, s2) = ((-b - root) / a, (-b + root) / a);
        let (near, far, solved) = if a == 0.0 {
            (one, one, b != 0.0)
        } else if s1 <= s2 {
            (s1, s2, disc >= 0.0)
        } else {
            (s2, s1, disc >= 0.0)
        };
        let on_surface = |s: f32| {
            let (ts, us) = (t_c + s, uc + s * ud);
            (ts > l.t_min[i]) & (ts < l.t_max[i]) & (0.0..=1.0).contains(&us)
        };
        let near_on = on_surface(near);
        t[i] = t_c + if near_on { near } else { far };
        hit[i] = !passes_wide & solved & (near_on | on_surface(far));
    }
    (hit, t)
}

/// The most lanes whose polygon edges are walked one lane at a time: the one-ray
/// walk computes an edge's crossing only where the edge straddles the lane's
/// point, the vector walk every crossing of every lane.
const FEW_LANES: usize = 2;

/// The lanes of `m` whose ray hits the planar polygon in its interval no farther
/// than `bound` (a tie at `bound` kept), and the parameter of each hit:
/// [`crate::geom::intersect_polygon`]'s plane hit and even-odd crossing test, edge
/// by edge for all lanes at once, so that each lane's `t` and answer are that
/// test's. The edges are not walked when no lane meets the plane in time, and
/// are walked lane by lane, by the one-ray code, for at most [`FEW_LANES`].
#[inline(always)]
pub(crate) fn polygon<const N: usize>(
    p: &Polygon,
    vertices: &[[f32; 3]],
    l: &Lanes<N>,
    m: Mask,
    bound: &[f32; N],
) -> ([bool; N], [f32; N]) {
    let n = p.normal;
    let (mut live, mut t) = ([false; N], [0.0; N]);
    for k in 0..N {
        let denom = ((n[0] * l.d[0][k]) + (n[1] * l.d[1][k])) + (n[2] * l.d[2][k]);
        let at = ((n[0] * l.o[0][k]) + (n[1] * l.o[1][k])) + (n[2] * l.o[2][k]);
        t[k] = (p.offset - at) / denom;
        live[k] = (m >> k & 1 == 1)
            & (denom != 0.0)
            & (t[k] > l.t_min[k])
            & (t[k] < l.t_max[k])
            & (t[k] <= bound[k]);
    }
    if !live.contains(&true) {
        return ([false; N], t);
    }
    let (i, j) = [(1, 2), (2, 0), (0, 1)][crate::geom::v3(n).abs().max_position()];
    let (mut pi, mut pj) = ([0.0; N], [0.0; N]);
    for k in 0..N {
        pi[k] = l.o[i][k] + l.d[i][k] * t[k];
        pj[k] = l.o[j][k] + l.d[j][k] * t[k];
    }
    let verts = &vertices[p.first as usize..][..p.count as usize];
    let mut inside = [false; N];
    if live.iter().filter(|&&x| x).count() <= FEW_LANES {
        for k in (0..N).filter(|&k| live[k]) {
            inside[k] = crate::geom::polygon::inside(verts, (i, j), (pi[k], pj[k]));
        }
        return (inside, t);
    }
    let mut a = verts[verts.len() - 1];
    let mut a_above = pj.map(|y| a[j] > y);
    for &b in verts {
        for k in 0..N {
            let b_above = b[j] > pj[k];
            // The crossing of `geom::polygon::inside`, written out: through a
            // shared function this loop ran slower (gears' eye packets 1.38 →
            // 0.88 `rtcIntersect8`).
            let x = (b[i] - a[i]) * (pj[k] - a[j]) / (b[j] - a[j]) + a[i];
            inside[k] ^= (a_above[k] != b_above) & (pi[k] < x);
            a_above[k] = b_above;
        }
        a = b;
    }
    (std::array::from_fn(|k| live[k] & inside[k]), t)
}

/// Tests `prims` against the lanes of `m` and keeps each lane's closest hit.
#[inline(always)]
pub(crate) fn prims_closest<const N: usize>(
    g: &GeometryView<'_>,
    prims: &[u32],
    rays: &[Ray],
    l: &Lanes<N>,
    m: Mask,
    best: &mut Best<N>,
) {
    if m.count_ones() == 1 {
        // One lane: the one-ray test, which the vector test would only widen.
        let i = m.trailing_zeros() as usize;
        let mut hit = best.hit(i);
        for &prim in prims {
            hit = Hit::closest(hit, g.hit_before(prim, &rays[i], hit));
        }
        best.offer(i, hit);
        return;
    }
    let on = flags::<N>(m);
    for &prim in prims {
        let (hit, t) = vector_test(g, prim, l, m, &best.t);
        let any = mask::<N>(|i| on[i] & hit[i]);
        for i in lanes(any) {
            // Before the best by (t, prim), as `Hit::before` orders them.
            if t[i] < best.t[i] || (t[i] == best.t[i] && prim < best.prim[i]) {
                (best.t[i], best.prim[i]) = (t[i], prim);
            }
        }
    }
}

/// The test of primitive `prim` against every lane, each lane's answer the one-ray
/// test's; a polygon is tested for the lanes of `m` alone, up to their `bound`.
#[inline(always)]
fn vector_test<const N: usize>(
    g: &GeometryView<'_>,
    prim: u32,
    l: &Lanes<N>,
    m: Mask,
    bound: &[f32; N],
) -> ([bool; N], [f32; N]) {
    match g.locate(prim) {
        (PrimKind::Triangle, k) => triangle(&g.triangles[k], l),
        (PrimKind::Polygon, k) => polygon(&g.polygons[k], g.polygon_vertices, l, m, bound),
        (PrimKind::Sphere, k) => sphere(&g.spheres[k], l),
        (PrimKind::Cone, k) => cone(&g.cones[k], l),
    }
}

/// The lanes of `m` whose interval one of `prims` blocks.
#[inline(always)]
pub(crate) fn prims_any<const N: usize>(
    g: &GeometryView<'_>,
    prims: &[u32],
    rays: &[Ray],
    l: &Lanes<N>,
    mut m: Mask,
) -> Mask {
    if m.count_ones() == 1 {
        let i = m.trailing_zeros() as usize;
        return if prims.iter().any(|&p| g.intersect(p, &rays[i]).is_some()) { m } else { 0 };
    }
    let mut blocked = 0;
    for &prim in prims {
        let (hit, _) = vector_test(g, prim, l, m, &l.t_max);
        let hits = mask::<N>(|i| hit[i]) & m;
        blocked |= hits;
        m &= !hits;
        if m == 0 {
            break;
        }
    }
    blocked
}

// The entry points, one per vector width: each compiled for AVX2 and for the
// baseline, the choice made at run time.

/// The stack traversal of a packet of at most `N` rays: closest hits.
#[multiversion(targets("x86_64+avx2"))]
pub(crate) fn stack_closest<const N: usize>(bsp: &BspView<'_>, rays: &[Ray], out: &mut [Traced]) {
    let mut best = Best::<N>::none();
    stack::closest::<N, { target_cfg_f!(target_feature = "avx2") }>(bsp, rays, &mut best);
    for (i, o) in out.iter_mut().enumerate().take(rays.len()) {
        *o = Traced::without_leaves(best.hit(i));
    }
}

/// The stack traversal of a packet of at most `N` rays: occlusion.
#[multiversion(targets("x86_64+avx2"))]
pub(crate) fn stack_occluded<const N: usize>(bsp: &BspView<'_>, rays: &[Ray], out: &mut [bool]) {
    let blocked = stack::occluded::<N, { target_cfg_f!(target_feature = "avx2") }>(bsp, rays);
    for (i, o) in out.iter_mut().enumerate().take(rays.len()) {
        *o = blocked >> i & 1 == 1;
    }
}

/// The rope walk of a packet of at most `N` rays: closest hits and leaves.
#[multiversion(targets("x86_64+avx2"))]
pub(crate) fn rope_closest<const N: usize>(
    bsp: &BspView<'_>,
    rays: &[Ray],
    starts: &[Option<u32>],
    out: &mut [Traced],
) -> Result<(), TraceError> {
    rope::closest::<N, { target_cfg_f!(target_feature = "avx2") }>(bsp, rays, starts, out)
}

/// The rope walk of a packet of at most `N` rays: occlusion.
#[multiversion(targets("x86_64+avx2"))]
pub(crate) fn rope_occluded<const N: usize>(
    bsp: &BspView<'_>,
    rays: &[Ray],
    starts: &[Option<u32>],
    out: &mut [bool],
) -> Result<(), TraceError> {
    rope::occluded::<N, { target_cfg_f!(target_feature = "avx2") }>(bsp, rays, starts, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::build::{Termination, ropes::set_ropes, sah};
    use crate::rays::random_rays;
    use crate::trace::{NoCounters, rope as one_rope, stack as one_stack};
    use crate::view::RopeMode;

    /// The vector width picked at run time (AVX2 on a processor that has it) and
    /// the baseline's (the walks called directly, compiled for SSE2 on x86-64)
    /// give the one-ray answers, on rays of every octant in packets of eight.
    #[test]
    fn every_vector_width_gives_the_one_ray_answers() {
        let scene = crate::scene::load("spd:tetra:4").unwrap();
        let g = scene.geometry.view();
        let mut tree =
            sah::build(&g, &sah::SahOptions { termination: Termination::Auto, ..Default::default() });
        set_ropes(&mut tree, RopeMode::Trees);
        let bsp = tree.view(g);
        let rays = random_rays(&scene.bounds(), 4000, 3);
        for p in rays.chunks(MAX_LANES) {
            let one: Vec<Traced> =
                p.iter().map(|r| one_rope::closest(&bsp, r, None, &mut NoCounters).unwrap()).collect();
            let hits: Vec<_> = p.iter().map(|r| one_stack::closest(&bsp, r, &mut NoCounters)).collect();
            let (mut a, mut b) = ([Traced::default(); MAX_LANES], [Traced::default(); MAX_LANES]);
            rope_closest::<MAX_LANES>(&bsp, p, &[], &mut a[..p.len()]).unwrap();
            rope::closest::<MAX_LANES, false>(&bsp, p, &[], &mut b[..p.len()]).unwrap();
            assert_eq!(a[..p.len()], one[..]);
            assert_eq!(b[..p.len()], one[..]);
            let mut best = Best::<MAX_LANES>::none();
            stack::closest::<MAX_LANES, false>(&bsp, p, &mut best);
            stack_closest::<MAX_LANES>(&bsp, p, &mut a[..p.len()]);
            for i in 0..p.len() {
                assert_eq!((best.hit(i), a[i].hit), (hits[i], hits[i]));
            }
            let blocked: Vec<bool> =
                p.iter().map(|r| one_stack::occluded(&bsp, r, &mut NoCounters)).collect();
            let mut o = [false; MAX_LANES];
            stack_occluded::<MAX_LANES>(&bsp, p, &mut o[..p.len()]);
            assert_eq!(o[..p.len()], blocked[..]);
            let m = stack::occluded::<MAX_LANES, false>(&bsp, p);
            assert!((0..p.len()).all(|i| (m >> i & 1 == 1) == blocked[i]));
            rope::occluded::<MAX_LANES, false>(&bsp, p, &[], &mut o[..p.len()]).unwrap();
            assert_eq!(o[..p.len()], blocked[..]);
        }
    }

    /// A polygon's lanes answer as [`crate::geom::intersect_polygon`], to the bit,
    /// on the gears' concave 144-gons and quadrilaterals, for rays from all around
    /// aimed at points of the polygon's box; each lane cut at no bound, at its own
    /// hit (a tie, kept), just before it, at 0.5 or off, in a pattern that shifts
    /// from polygon to polygon, so that none, one, two and more lanes meet it and
    /// both the vector walk of the edges and the one-lane walk answer.
    #[test]
    fn polygon_lanes_answer_as_the_one_ray_test() {
        let scene = crate::scene::load("spd:gears:2").unwrap();
        let g = scene.geometry.view();
        let mut rng = crate::rays::Rng::new(9);
        let (mut hits, mut ties) = (0, 0);
        let mut live_counts = [0usize; MAX_LANES + 1];
        for (k, p) in g.polygons.iter().enumerate() {
            let b = crate::geom::polygon_bounds(p, g.polygon_vertices);
            let rays: Vec<Ray> = (0..MAX_LANES)
                .map(|_| {
                    let at = b.min + (b.max - b.min) * glam::Vec3::new(rng.f32(), rng.f32(), rng.f32());
                    let o = at
                        + glam::Vec3::new(rng.range(-5.0, 5.0), rng.range(-5.0, 5.0), rng.range(-5.0, 5.0));
                    Ray::new(o, at - o)
                })
                .collect();
            let one: Vec<Option<f32>> =
                rays.iter().map(|r| crate::geom::intersect_polygon(p, g.polygon_vertices, r)).collect();
            // Every third polygon with at most three lanes on.
            let cut: [f32; MAX_LANES] = std::array::from_fn(|i| match ((k + i) % 5, one[i]) {
                _ if k % 3 == 0 && i >= k / 3 % 4 => f32::NEG_INFINITY,
                (1, Some(t)) => t,
                (2, Some(t)) => -crate::geom::next_up(-t),
                (3, _) => 0.5,
                _ => f32::INFINITY,
            });
            let l = Lanes::<MAX_LANES>::new(&rays);
            let on = mask::<MAX_LANES>(|i| cut[i] != f32::NEG_INFINITY);
            let (hit, t) = polygon(p, g.polygon_vertices, &l, on, &cut);
            let mut live = 0;
            for i in 0..MAX_LANES {
                let want = one[i].filter(|&t| t <= cut[i]);
                assert_eq!(hit[i].then_some(t[i].to_bits()), want.map(f32::to_bits), "polygon {k} lane {i}");
                hits += want.is_some() as usize;
                ties += (want.is_some() && want == Some(cut[i])) as usize;
                live += want.is_some() as usize;
            }
            live_counts[live] += 1;
        }
        assert!(hits > g.polygons.len() && ties > 10, "only {hits} hits, {ties} ties");
        assert!(live_counts[..4].iter().all(|&c| c > 0), "lanes hit per polygon: {live_counts:?}");
    }
}
