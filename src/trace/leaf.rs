//! A leaf's triangles tested eight at a time, from the tree's [`TriangleBlock`]s.
//!
//! The lanes compute Möller–Trumbore as [`intersect_triangle`](crate::geom::intersect_triangle)
//! does, operation for operation in the same order (glam's `cross` and `dot`), so
//! every lane gives the scalar test's answer bit for bit: Rust never fuses a
//! multiply and an add on its own. The kernel is written over `[f32; 8]` lanes and
//! compiled three times by `multiversion`, for AVX2, for SSE4.1 and for the
//! baseline target (SSE2 on x86-64, the portable code elsewhere), the best one
//! chosen at run time on the first call.

use crate::geom::{Hit, Ray};
use crate::layout::{LANES, TriangleBlock};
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
/// interval, as a bit mask, and the ray parameter of each lane.
#[inline(always)]
pub(crate) fn block_hits(block: &TriangleBlock, ray: &Ray, mask: u32) -> (u32, [f32; LANES]) {
    let [ox, oy, oz] = ray.origin.to_array();
    let [dx, dy, dz] = ray.dir.to_array();
    let [v0x, v0y, v0z] = &block.v0;
    let [e1x, e1y, e1z] = &block.e1;
    let [e2x, e2y, e2z] = &block.e2;
    let mut t = [0.0f32; LANES];
    let mut ok = [0u32; LANES];
    for i in 0..LANES {
        // p = dir × e2, det = e1 · p.
        let px = dy * e2z[i] - e2y[i] * dz;
        let py = dz * e2x[i] - e2z[i] * dx;
        let pz = dx * e2y[i] - e2x[i] * dy;
        let det = e1x[i] * px + e1y[i] * py + e1z[i] * pz;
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
        let hit = (det != 0.0)
            & (u >= 0.0)
            & (u <= 1.0)
            & (v >= 0.0)
            & (u + v <= 1.0)
            & (t[i] > ray.t_min)
            & (t[i] < ray.t_max);
        ok[i] = hit as u32;
    }
    let hits = ok.iter().enumerate().fold(0, |m, (i, &h)| m | (h << i));
    (hits & mask, t)
}

/// The closer of `best` and the closest hit on the triangles of references
/// `range` (non-empty, all triangles), ties by the smaller primitive index.
#[inline(always)]
pub(crate) fn closest_lanes(
    blocks: &[TriangleBlock],
    refs: &[u32],
    range: Range<usize>,
    ray: &Ray,
    mut best: Option<Hit>,
) -> Option<Hit> {
    for b in range.start / LANES..=(range.end - 1) / LANES {
        let (mut hits, t) = block_hits(&blocks[b], ray, lane_mask(b, &range));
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
pub(crate) fn first_hit_lanes(blocks: &[TriangleBlock], ray: &Ray, range: Range<usize>) -> Option<usize> {
    (range.start / LANES..=(range.end - 1) / LANES).find_map(|b| {
        let (hits, _) = block_hits(&blocks[b], ray, lane_mask(b, &range));
        (hits != 0).then(|| b * LANES + hits.trailing_zeros() as usize)
    })
}

/// [`closest_lanes`], compiled for the best instruction set this processor has.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
pub(crate) fn closest(
    blocks: &[TriangleBlock],
    refs: &[u32],
    range: Range<usize>,
    ray: &Ray,
    best: Option<Hit>,
) -> Option<Hit> {
    closest_lanes(blocks, refs, range, ray, best)
}

/// [`first_hit_lanes`], compiled for the best instruction set this processor has.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
pub(crate) fn first_hit(blocks: &[TriangleBlock], ray: &Ray, range: Range<usize>) -> Option<usize> {
    first_hit_lanes(blocks, ray, range)
}
