use super::{Aabb, Ray, v3};
use crate::layout::Triangle;
use glam::Vec3;

/// The ray parameter of the hit on a triangle (Möller–Trumbore, two-sided, edges
/// included), if it lies in the ray's interval. A ray that grazes the triangle's
/// plane (`grazing`) is tested in `f64` instead (`intersect_triangle_f64`): in
/// `f32` its crossing point is lost to rounding, and a hit could be reported far
/// outside the triangle (and its box).
#[inline(always)]
pub fn intersect_triangle(tri: &Triangle, ray: &Ray) -> Option<f32> {
    let [v0, e1, e2] = triangle_edges(tri);
    let p = ray.dir.cross(e2);
    let det = e1.dot(p);
    if grazing(det, (e1 * p).abs().element_sum()) {
        let t = intersect_triangle_f64(tri, ray.origin.to_array(), ray.dir.to_array())?;
        return ray.accepts(t).then_some(t);
    }
    let inv = 1.0 / det;
    let s = ray.origin - v0;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = ray.dir.dot(q) * inv;
    if !(v >= 0.0 && u + v <= 1.0) {
        return None;
    }
    let t = e2.dot(q) * inv;
    ray.accepts(t).then_some(t)
}

/// A triangle's first vertex and its edges from it, `v1 − v0` and `v2 − v0`, as
/// [`intersect_triangle`] computes them (and a [`TriangleBlock`](crate::layout::TriangleBlock)
/// stores them).
#[inline(always)]
pub fn triangle_edges(tri: &Triangle) -> [Vec3; 3] {
    let v0 = v3(tri.v[0]);
    [v0, v3(tri.v[1]) - v0, v3(tri.v[2]) - v0]
}

/// The lane of a [`TriangleBlock`](crate::layout::TriangleBlock) for a reference to primitive `prim`: `v0`,
/// `e1`, `e2` ([`triangle_edges`]) of a triangle, zero for any other primitive.
pub fn block_lane(triangles: &[Triangle], prim: u32) -> [[f32; 3]; 3] {
    triangles.get(prim as usize).map_or([[0.0; 3]; 3], |t| triangle_edges(t).map(|v| v.to_array()))
}

/// Is the `f32` determinant `det = e1 · (dir × e2)` too small beside the sum of
/// the magnitudes of its terms, `scale`, to be trusted (the ray within about
/// 2⁻⁸ radians of the triangle's plane, or in it, or the triangle degenerate)?
#[inline(always)]
pub(crate) fn grazing(det: f32, scale: f32) -> bool {
    // A NaN is tested in `f64` as well.
    det.is_nan() || det.abs() <= scale * (1.0 / 256.0)
}

/// The parameter of the ray's crossing of the triangle, edges included, computed
/// in `f64` from the `f32` data (whose products are exact in `f64`), rounded to
/// `f32`; `None` if it misses, lies in the triangle's plane, or the triangle is
/// degenerate. The ray's interval is left to the caller.
#[cold]
#[inline(never)]
pub(crate) fn intersect_triangle_f64(tri: &Triangle, origin: [f32; 3], dir: [f32; 3]) -> Option<f32> {
    let v = tri.v.map(|p| v3(p).as_dvec3());
    let (o, d) = (v3(origin).as_dvec3(), v3(dir).as_dvec3());
    let (e1, e2) = (v[1] - v[0], v[2] - v[0]);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let s = o - v[0];
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let w = d.dot(q) / det;
    if !((0.0..=1.0).contains(&u) && w >= 0.0 && u + w <= 1.0) {
        return None;
    }
    Some((e2.dot(q) / det) as f32)
}

/// The triangle's bounding box.
pub fn triangle_bounds(tri: &Triangle) -> Aabb {
    Aabb::from_points(tri.v.iter().map(|&p| v3(p)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> Triangle {
        Triangle { v: [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] }
    }

    fn down(x: f32, y: f32) -> Ray {
        Ray::new(Vec3::new(x, y, 1.0), Vec3::new(0.0, 0.0, -1.0))
    }

    #[test]
    fn hits_inside_and_from_behind() {
        assert_eq!(intersect_triangle(&tri(), &down(0.25, 0.25)), Some(1.0));
        let up = Ray::new(Vec3::new(0.25, 0.25, -2.0), Vec3::Z);
        assert_eq!(intersect_triangle(&tri(), &up), Some(2.0));
    }

    #[test]
    fn misses_outside_and_respects_interval() {
        assert_eq!(intersect_triangle(&tri(), &down(0.6, 0.6)), None);
        assert_eq!(intersect_triangle(&tri(), &down(-0.01, 0.5)), None);
        let short = Ray::segment(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z, 0.0, 1.0);
        assert_eq!(intersect_triangle(&tri(), &short), None);
        let away = Ray::new(Vec3::new(0.2, 0.2, 1.0), Vec3::Z);
        assert_eq!(intersect_triangle(&tri(), &away), None);
    }

    #[test]
    fn edges_and_vertices_are_inside() {
        for (x, y) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5)] {
            assert_eq!(intersect_triangle(&tri(), &down(x, y)), Some(1.0), "at ({x}, {y})");
        }
    }

    #[test]
    fn rays_in_the_plane_or_along_an_edge_miss() {
        // Lying in the triangle's plane: parallel, no single hit point.
        let along_edge = Ray::new(Vec3::new(-1.0, 0.0, 0.0), Vec3::X);
        assert_eq!(intersect_triangle(&tri(), &along_edge), None);
        let in_plane = Ray::new(Vec3::new(-1.0, 0.2, 0.0), Vec3::X);
        assert_eq!(intersect_triangle(&tri(), &in_plane), None);
    }

    #[test]
    fn degenerate_triangle_never_hits() {
        let flat = Triangle { v: [[0.0; 3], [1.0, 1.0, 0.0], [2.0, 2.0, 0.0]] };
        assert_eq!(intersect_triangle(&flat, &down(0.5, 0.5)), None);
        let point = Triangle { v: [[0.0; 3]; 3] };
        assert_eq!(intersect_triangle(&point, &down(0.0, 0.0)), None);
    }
}
