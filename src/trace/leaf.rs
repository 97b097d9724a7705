//! A leaf's triangles tested eight at a time, from the tree's [`TriangleBlock`]s.
//!
//! The lanes compute Möller–Trumbore as [`intersect_triangle`](crate::geom::intersect_triangle)
//! does, operation for operation in the same order (glam's `cross` and `dot`), so
//! every lane gives the scalar test's answer bit for bit: Rust never fuses a
//! multiply and an add on its own. The kernel is written over `[f32; 8]` lanes and
//! compiled three times by `multiversion`, for AVX2, for SSE4.1 and for the
//! baseline target (SSE2 on x86-64, the portable code elsewhere), the best one
//! chosen at run time on the first call.

use crate::geom::triangle::grazing;
use crate::geom::{Hit, Ray, intersect_triangle};
use crate::layout::{LANES, Triangle, TriangleBlock};
use multiversion::multiversion;
use std::ops::Range;

/// The lanes of block `b` that hold references in `range`, as a bit mask.
#[inline(always)]
fn lane_mask(b: usize, range: &Range<usize>) -> u32 {
    let first = b * LANES;
    let start = range.start.saturating_sub(first).min(LANES);
    let end = (range.end - first).min(LANES);
    ((1u32 << end) - 1) & !((1u32 << start) - 1)
}

/// The lanes of `block` that `mask` selects whose triangle the ray hits in its
/// interval, as a bit mask, and the ray parameter of each lane; the lanes whose
/// triangle the ray grazes are left out, and their triangle tested alone, as
/// [`intersect_triangle`](crate::geom::intersect_triangle) tests it (in `f64`),
/// by [`grazing_hits`].
#[inline(always)]
pub(crate) fn block_hits(block: &TriangleBlock, ray: &Ray, mask: u32) -> (u32, u32, [f32; LANES]) {
    let [ox, oy, oz] = ray.origin.to_array();
    let [dx, dy, dz] = ray.dir.to_array();
    let [v0x, v0y, v0z] = &block.v0;
    let [e1x, e1y, e1z] = &block.e1;
    let [e2x, e2y, e2z] = &block.e2;
    let mut t = [0.0f32; LANES];
    let mut ok = [0u32; LANES];
    let mut graze = [0u32; LANES];
    for i in 0..LANES {
        // p = dir × e2, det = e1 · p.
        let px = dy * e2z[i] - e2y[i] * dz;
        let py = dz * e2x[i] - e2z[i] * dx;
        let pz = dx * e2y[i] - e2x[i] * dy;
        let det = e1x[i] * px + e1y[i] * py + e1z[i] * pz;
        let grazes = grazing(det, (e1x[i] * px).abs() + (e1y[i] * py).abs() + (e1z[i] * pz).abs());
        let inv = 1.0 / det;
        // s = origin − v0, u = (s · p) / det.
        let (sx, sy, sz) = (ox - v0x[i], oy - v0y[i], oz - v0z[i]);
        let u = (sx * px + sy * py + sz * pz) * inv;
        // q = s × e1, v = (dir · q) / det, t = (e2 · q) / det.
        let qx = sy * e1z[i] - e1y[i] * sz;
        let qy = sz * e1x[i] - e1z[i] * sx;
        let qz = sx * e1y[i] - e1x[i] * sy;
        let v = (dx * qx + dy * qy + dz * qz) * inv;
        t[i] = (e2x[i] * qx + e2y[i] * qy + e2z[i] * qz) * inv;
        // `&` on every lane, not `&&`: no branch, so the loop stays in vector lanes.
        #[allow(clippy::manual_range_contains)]
        let hit = !grazes
            & (u >= 0.0)
            & (u <= 1.0)
            & (v >= 0.0)
            & (u + v <= 1.0)
            & (t[i] > ray.t_min)
            & (t[i] < ray.t_max);
        ok[i] = hit as u32;
        graze[i] = grazes as u32;
    }
    let bits = |v: &[u32; LANES]| v.iter().enumerate().fold(0, |m, (i, &h)| m | (h << i));
    (bits(&ok) & mask, bits(&graze) & mask, t)
}

/// The lanes of `graze` (of block `b`) whose triangle the ray hits, tested alone,
/// and their parameters written into `t`.
#[inline(always)]
fn grazing_hits(
    triangles: &[Triangle],
    refs: &[u32],
    b: usize,
    ray: &Ray,
    mut graze: u32,
    t: &mut [f32; LANES],
) -> u32 {
    let mut hits = 0;
    while graze != 0 {
        let i = graze.trailing_zeros() as usize;
        graze &= graze - 1;
        if let Some(ti) = intersect_triangle(&triangles[refs[b * LANES + i] as usize], ray) {
            t[i] = ti;
            hits |= 1 << i;
        }
    }
    hits
}

/// The closer of `best` and the closest hit on the triangles of references
/// `range` (non-empty, all triangles), ties by the smaller primitive index.
#[inline(always)]
pub(crate) fn closest_lanes(
    blocks: &[TriangleBlock],
    triangles: &[Triangle],
    refs: &[u32],
    range: Range<usize>,
    ray: &Ray,
    mut best: Option<Hit>,
) -> Option<Hit> {
    for b in range.start / LANES..range.end.div_ceil(LANES) {
        let (mut hits, graze, mut t) = block_hits(&blocks[b], ray, lane_mask(b, &range));
        if graze != 0 {
            hits |= grazing_hits(triangles, refs, b, ray, graze, &mut t);
        }
        while hits != 0 {
            let i = hits.trailing_zeros() as usize;
            hits &= hits - 1;
            best = Hit::closest(best, Some(Hit { t: t[i], prim: refs[b * LANES + i] }));
        }
    }
    best
}

/// The first of references `range` (non-empty, all triangles) whose triangle
/// the ray hits in its interval.
#[inline(always)]
pub(crate) fn first_hit_lanes(
    blocks: &[TriangleBlock],
    triangles: &[Triangle],
    refs: &[u32],
    ray: &Ray,
    range: Range<usize>,
) -> Option<usize> {
    (range.start / LANES..range.end.div_ceil(LANES)).find_map(|b| {
        let (mut hits, graze, mut t) = block_hits(&blocks[b], ray, lane_mask(b, &range));
        if graze != 0 {
            hits |= grazing_hits(triangles, refs, b, ray, graze, &mut t);
        }
        (hits != 0).then(|| b * LANES + hits.trailing_zeros() as usize)
    })
}

/// [`closest_lanes`], compiled for the best instruction set this processor has.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
pub(crate) fn closest(
    blocks: &[TriangleBlock],
    triangles: &[Triangle],
    refs: &[u32],
    range: Range<usize>,
    ray: &Ray,
    best: Option<Hit>,
) -> Option<Hit> {
    closest_lanes(blocks, triangles, refs, range, ray, best)
}

/// [`first_hit_lanes`], compiled for the best instruction set this processor has.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
pub(crate) fn first_hit(
    blocks: &[TriangleBlock],
    triangles: &[Triangle],
    refs: &[u32],
    ray: &Ray,
    range: Range<usize>,
) -> Option<usize> {
    first_hit_lanes(blocks, triangles, refs, ray, range)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::build::triangle_blocks;
    use crate::geom::intersect_triangle;
    use crate::layout::Triangle;
    use crate::rays::Rng;
    use glam::Vec3;

    /// Small triangles in the unit cube, some degenerate, a few sharing a
    /// plane (so hits tie), and rays through the cube, some as segments.
    fn scene(rng: &mut Rng) -> (Vec<Triangle>, Vec<Ray>) {
        let point = |rng: &mut Rng| [rng.f32(), rng.f32(), rng.f32()];
        let mut tris: Vec<Triangle> = (0..200)
            .map(|_| {
                let a = point(rng);
                let b = a.map(|x| x + rng.range(-0.3, 0.3));
                let c = a.map(|x| x + rng.range(-0.3, 0.3));
                Triangle { v: [a, b, c] }
            })
            .collect();
        tris.push(Triangle { v: [[0.0, 0.0, 0.5], [1.0, 0.0, 0.5], [0.0, 1.0, 0.5]] });
        tris.push(Triangle { v: [[1.0, 1.0, 0.5], [1.0, 0.0, 0.5], [0.0, 1.0, 0.5]] });
        tris.push(Triangle { v: [[0.2, 0.2, 0.2]; 3] });
        let rays = (0..2000)
            .map(|k| {
                let o = Vec3::from(point(rng)) * 3.0 - Vec3::ONE;
                let d = Vec3::from(point(rng)) - o;
                if k % 3 == 0 { Ray::segment(o, d, 0.1, 0.8) } else { Ray::new(o, d) }
            })
            .collect();
        (tris, rays)
    }

    /// The reference: each triangle by the scalar test, in reference order.
    fn scalar(tris: &[Triangle], refs: &[u32], range: Range<usize>, ray: &Ray) -> Option<Hit> {
        refs[range].iter().fold(None, |best, &p| {
            let hit = intersect_triangle(&tris[p as usize], ray).map(|t| Hit { t, prim: p });
            Hit::closest(best, hit)
        })
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn avx2(b: &[TriangleBlock], t: &[Triangle], refs: &[u32], r: Range<usize>, ray: &Ray) -> Answers {
        (closest_lanes(b, t, refs, r.clone(), ray, None), first_hit_lanes(b, t, refs, ray, r))
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "sse4.1")]
    fn sse41(b: &[TriangleBlock], t: &[Triangle], refs: &[u32], r: Range<usize>, ray: &Ray) -> Answers {
        (closest_lanes(b, t, refs, r.clone(), ray, None), first_hit_lanes(b, t, refs, ray, r))
    }

    /// The closest hit and the first reference hit.
    #[cfg(target_arch = "x86_64")]
    type Answers = (Option<Hit>, Option<usize>);

    /// Every instruction set's kernel, and the dispatched one, gives the scalar
    /// test's hit bit for bit, over leaves of every length and lane offset.
    #[test]
    fn every_dispatch_level_answers_as_the_scalar_test() {
        let mut rng = Rng::new(27);
        let (tris, rays) = scene(&mut rng);
        let refs: Vec<u32> = (0..tris.len() as u32).collect();
        let blocks = triangle_blocks(&refs, &tris);
        let mut hits = 0;
        for (k, ray) in rays.iter().enumerate() {
            let start = k % 40;
            let range = start..(start + 1 + k % 23).min(refs.len());
            let want = scalar(&tris, &refs, range.clone(), ray);
            let first = range.clone().find(|&i| intersect_triangle(&tris[refs[i] as usize], ray).is_some());
            hits += want.is_some() as usize;
            let same = |(hit, at): (Option<Hit>, Option<usize>), level: &str| {
                let bits = |h: Option<Hit>| h.map(|h| (h.t.to_bits(), h.prim));
                assert_eq!(bits(hit), bits(want), "{level}: ray {k}, references {range:?}");
                assert_eq!(at, first, "{level}: ray {k}, references {range:?}");
            };
            let baseline = (closest_lanes(&blocks, &tris, &refs, range.clone(), ray, None), {
                first_hit_lanes(&blocks, &tris, &refs, ray, range.clone())
            });
            same(baseline, "baseline");
            let dispatched = (closest(&blocks, &tris, &refs, range.clone(), ray, None), {
                first_hit(&blocks, &tris, &refs, ray, range.clone())
            });
            same(dispatched, "dispatched");
            #[cfg(target_arch = "x86_64")]
            {
                if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
                    // SAFETY: the processor has the features the function is compiled for.
                    same(unsafe { avx2(&blocks, &tris, &refs, range.clone(), ray) }, "AVX2");
                }
                if is_x86_feature_detected!("sse4.1") {
                    // SAFETY: as above.
                    same(unsafe { sse41(&blocks, &tris, &refs, range.clone(), ray) }, "SSE4.1");
                }
            }
        }
        assert!(hits > 100, "only {hits} rays hit: the test says little");
    }

    /// A best hit handed in is kept unless a lane's hit comes before it.
    #[test]
    fn the_best_hit_so_far_is_kept_or_beaten_by_t_then_index() {
        let tris = [Triangle { v: [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0]] }; 3];
        let refs = [0, 1, 2];
        let blocks = triangle_blocks(&refs, &tris);
        let ray = Ray::new(Vec3::new(0.25, 0.25, 0.0), Vec3::Z);
        let hit = |t, prim| Some(Hit { t, prim });
        assert_eq!(closest(&blocks, &tris, &refs, 0..3, &ray, None), hit(1.0, 0));
        assert_eq!(closest(&blocks, &tris, &refs, 1..3, &ray, hit(1.0, 0)), hit(1.0, 0));
        assert_eq!(closest(&blocks, &tris, &refs, 1..3, &ray, hit(1.0, 7)), hit(1.0, 1));
        assert_eq!(closest(&blocks, &tris, &refs, 2..3, &ray, hit(0.5, 7)), hit(0.5, 7));
        assert_eq!(first_hit(&blocks, &tris, &refs, &ray, 1..3), Some(1));
    }
}
