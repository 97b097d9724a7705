use super::{Aabb, Ray, next_up, v3};
use crate::layout::Polygon;

/// The ray parameter of the hit on a planar polygon, convex or concave, if it lies
/// in the ray's interval: the plane hit, then an even-odd crossing test in the
/// projection that drops the normal's dominant axis (so the gears' concave
/// 144-gons are exact, with no triangle fan).
#[inline]
pub fn intersect_polygon(poly: &Polygon, vertices: &[[f32; 3]], ray: &Ray) -> Option<f32> {
    let n = v3(poly.normal);
    let denom = n.dot(ray.dir);
    if denom == 0.0 {
        return None;
    }
    let t = (poly.offset - n.dot(ray.origin)) / denom;
    if !ray.accepts(t) {
        return None;
    }
    // An array, not a `Vec3`: indexing a `Vec3` by a run-time axis is a jump table.
    let p = ray.at(t).to_array();
    let (i, j) = [(1, 2), (2, 0), (0, 1)][n.abs().max_position()];
    let verts = &vertices[poly.first as usize..][..poly.count as usize];
    inside(verts, (i, j), (p[i], p[j])).then_some(t)
}

/// The even-odd crossing test of the point `(pi, pj)` against the polygon
/// `verts` projected onto the axes `(i, j)`.
#[inline(always)]
pub(crate) fn inside(verts: &[[f32; 3]], (i, j): (usize, usize), (pi, pj): (f32, f32)) -> bool {
    let mut inside = false;
    let mut a = verts[verts.len() - 1];
    // Which side of `pj` each vertex lies on, carried from one edge to the next.
    let mut a_above = a[j] > pj;
    for &b in verts {
        let b_above = b[j] > pj;
        if a_above != b_above && pi < (b[i] - a[i]) * (pj - a[j]) / (b[j] - a[j]) + a[i] {
            inside = !inside;
        }
        (a, a_above) = (b, b_above);
    }
    inside
}

/// The polygon's bounding box: that of its vertices, and of the points of its
/// plane over them where these lie off the vertices by more than rounding (16
/// ulps): [`intersect_polygon`] finds its hits in the plane, and a polygon whose
/// vertices leave its plane has hits outside their box. The plane's points over
/// the polygon lie within the box of those over its vertices (the dropped
/// coordinate is affine in the other two); solved in `f64`, rounded outward.
pub fn polygon_bounds(poly: &Polygon, vertices: &[[f32; 3]]) -> Aabb {
    let verts = &vertices[poly.first as usize..][..poly.count as usize];
    let n = v3(poly.normal).as_dvec3();
    let drop = v3(poly.normal).abs().max_position();
    let off_plane = verts.iter().flat_map(|&p| {
        let mut q = v3(p).as_dvec3();
        let at = q[drop];
        q[drop] = 0.0;
        let x = (poly.offset as f64 - n.dot(q)) / n[drop];
        let rounding = 16.0 * f32::EPSILON as f64 * q.abs().max_element().max(at.abs()).max(1e-30);
        // The nearest `f32` on each side of `x`.
        let (lo, hi) = (-next_up(-(x as f32)), next_up(x as f32));
        let (mut lo_p, mut hi_p) = (p, p);
        (lo_p[drop], hi_p[drop]) = (lo, hi);
        let off = x.is_finite() && (x - at).abs() > rounding;
        off.then(|| [v3(lo_p), v3(hi_p)]).into_iter().flatten()
    });
    Aabb::from_points(verts.iter().map(|&p| v3(p)).chain(off_plane))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// A star-like concave polygon in z = 0.5: a square with a notch cut into
    /// its top edge, down to y = 0.2.
    fn notched() -> (Polygon, Vec<[f32; 3]>) {
        let v = vec![
            [0.0, 0.0, 0.5],
            [1.0, 0.0, 0.5],
            [1.0, 1.0, 0.5],
            [0.6, 1.0, 0.5],
            [0.5, 0.2, 0.5],
            [0.4, 1.0, 0.5],
            [0.0, 1.0, 0.5],
        ];
        (Polygon { normal: [0.0, 0.0, 1.0], offset: 0.5, first: 0, count: 7 }, v)
    }

    fn down(x: f32, y: f32) -> Ray {
        Ray::new(Vec3::new(x, y, 2.0), Vec3::new(0.0, 0.0, -1.0))
    }

    #[test]
    fn concave_notch_is_outside() {
        let (p, v) = notched();
        assert_eq!(intersect_polygon(&p, &v, &down(0.5, 0.9)), None, "inside the notch");
        assert_eq!(intersect_polygon(&p, &v, &down(0.5, 0.1)), Some(1.5), "below the notch");
        assert_eq!(intersect_polygon(&p, &v, &down(0.2, 0.9)), Some(1.5), "left prong");
        assert_eq!(intersect_polygon(&p, &v, &down(0.8, 0.9)), Some(1.5), "right prong");
        assert_eq!(intersect_polygon(&p, &v, &down(1.2, 0.5)), None, "outside");
    }

    #[test]
    fn parallel_rays_miss() {
        let (p, v) = notched();
        let r = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X);
        assert_eq!(intersect_polygon(&p, &v, &r), None);
    }

    #[test]
    fn bounds_cover_vertices() {
        let (p, v) = notched();
        let b = polygon_bounds(&p, &v);
        assert_eq!(b, Aabb::new(Vec3::new(0.0, 0.0, 0.5), Vec3::new(1.0, 1.0, 0.5)));
    }
}
