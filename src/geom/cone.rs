use super::{Aabb, Ray, v3};
use crate::layout::Cone;
use glam::Vec3;

/// The ray parameter of the nearer hit on an open truncated cone or cylinder
/// (no caps, two-sided) that lies in the ray's interval.
///
/// With the unit axis `w` from base `b` to apex, height `z = (p − b)·w` in `[0, h]`
/// and radius `r(z) = r_b + k z`, `k = (r_a − r_b) / h`, a surface point satisfies
/// `|(p − b)⊥|² = r(z)²`; along the ray this is a quadratic in `t`.
///
/// The quadratic is solved from the ray's point closest to the cone's axis, within
/// its height, so that neither a distant origin nor a long cone loses precision
/// to cancellation.
#[inline]
pub fn intersect_cone(c: &Cone, ray: &Ray) -> Option<f32> {
    let base = v3(c.base);
    let axis = v3(c.apex) - base;
    let h = axis.length();
    let w = axis / h;
    let k = (c.apex_radius - c.base_radius) / h;
    // The height where the ray passes the axis closest, kept within the cone (by
    // `max` and `min`: `clamp` panics on the NaN height of a broken file's cone),
    // and the ray's point closest to the axis there.
    let o = ray.origin - base;
    let (zo, zd) = (o.dot(w), ray.dir.dot(w));
    let dp = ray.dir - w * zd;
    let dp2 = dp.length_squared();
    let along = if dp2 > 0.0 { -(o - w * zo).dot(dp) / dp2 } else { 0.0 };
    let z = (zo + along * zd).max(0.0).min(h);
    let t_c = -(o - w * z).dot(ray.dir) / ray.dir.length_squared();
    let oc = ray.origin + ray.dir * t_c - base;
    let zo = oc.dot(w);
    let op = oc - w * zo;
    let ro = c.base_radius + k * zo;
    let a = dp2 - k * k * zd * zd;
    let b = op.dot(dp) - k * ro * zd;
    let cc = op.length_squared() - ro * ro;
    let on_surface = |s: f32| {
        let z = zo + s * zd;
        ray.accepts(t_c + s) && (0.0..=h).contains(&z)
    };
    let (near, far) = if a == 0.0 {
        // One root: the ray is parallel to a generating line (or to a cylinder's axis).
        if b == 0.0 {
            return None;
        }
        let s = -cc / (2.0 * b);
        (s, s)
    } else {
        let disc = b * b - a * cc;
        if disc.is_nan() || disc < 0.0 {
            return None;
        }
        let root = disc.sqrt();
        let (s1, s2) = ((-b - root) / a, (-b + root) / a);
        if s1 <= s2 { (s1, s2) } else { (s2, s1) }
    };
    if on_surface(near) { Some(t_c + near) } else { on_surface(far).then_some(t_c + far) }
}

/// The exact bounding box of an open cone: the union of the boxes of its two end
/// circles, which on axis `i` reach `center_i ± |r| √(1 − w_i²)` (the wall is
/// linear in the height along each generating line, whatever the radii's signs).
/// `1 − w_i²` is taken as the other two axis components' share of the squared
/// length, which does not cancel for a nearly axis-parallel cone.
pub fn cone_bounds(c: &Cone) -> Aabb {
    let (base, apex) = (v3(c.base), v3(c.apex));
    let axis = apex - base;
    let sq = axis * axis;
    let spread = Vec3::new(sq.y + sq.z, sq.x + sq.z, sq.x + sq.y) / axis.length_squared();
    let s = Vec3::new(spread.x.sqrt(), spread.y.sqrt(), spread.z.sqrt());
    let circle = |p: Vec3, r: f32| Aabb::new(p - s * r.abs(), p + s * r.abs());
    circle(base, c.base_radius).union(circle(apex, c.apex_radius))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cylinder() -> Cone {
        Cone { base: [0.0, 0.0, 0.0], base_radius: 1.0, apex: [0.0, 0.0, 2.0], apex_radius: 1.0 }
    }

    fn cone() -> Cone {
        Cone { base: [0.0, 0.0, 0.0], base_radius: 2.0, apex: [0.0, 0.0, 2.0], apex_radius: 1.0 }
    }

    #[test]
    fn cylinder_side_hits_and_open_ends() {
        let side = Ray::new(Vec3::new(-3.0, 0.0, 1.0), Vec3::X);
        assert_eq!(intersect_cone(&cylinder(), &side), Some(2.0));
        // Through the open end, along the axis: no cap, no wall.
        let axial = Ray::new(Vec3::new(0.0, 0.0, -1.0), Vec3::Z);
        assert_eq!(intersect_cone(&cylinder(), &axial), None);
        // Parallel to the axis inside the wall: never meets it.
        let inner = Ray::new(Vec3::new(0.5, 0.0, -1.0), Vec3::Z);
        assert_eq!(intersect_cone(&cylinder(), &inner), None);
        // Above the apex end: misses the finite cylinder.
        let above = Ray::new(Vec3::new(-3.0, 0.0, 2.5), Vec3::X);
        assert_eq!(intersect_cone(&cylinder(), &above), None);
        // From inside, the far wall.
        let from_inside = Ray::new(Vec3::new(0.0, 0.0, 1.0), Vec3::X);
        assert_eq!(intersect_cone(&cylinder(), &from_inside), Some(1.0));
    }

    #[test]
    fn cone_radius_varies_with_height() {
        // At z = 1 the radius is 1.5.
        let r = Ray::new(Vec3::new(-3.0, 0.0, 1.0), Vec3::X);
        assert!((intersect_cone(&cone(), &r).unwrap() - 1.5).abs() < 1e-6);
        // Parallel to the axis, at x = 1.75: meets the wall where r(z) = 1.75, z = 0.5.
        let r = Ray::new(Vec3::new(1.75, 0.0, -1.0), Vec3::Z);
        assert!((intersect_cone(&cone(), &r).unwrap() - 1.5).abs() < 1e-6);
        // Parallel to the axis outside the base radius: miss.
        let r = Ray::new(Vec3::new(2.5, 0.0, -1.0), Vec3::Z);
        assert_eq!(intersect_cone(&cone(), &r), None);
    }

    #[test]
    fn a_long_cylinder_is_hit_where_the_ray_passes_it() {
        // 10⁵ long: the point nearest its centre lies far from where a ray passes.
        let long =
            Cone { base: [1.0, 1.0, 0.0], base_radius: 0.25, apex: [1.0, 1.0, 1e5], apex_radius: 0.25 };
        let near_end = Ray::new(Vec3::new(-3.0, 1.0, 10.0), Vec3::X);
        assert!((intersect_cone(&long, &near_end).unwrap() - 3.75).abs() < 1e-5);
        let midway = Ray::new(Vec3::new(1.0, -5.0, 5e4), Vec3::Y);
        assert!((intersect_cone(&long, &midway).unwrap() - 5.75).abs() < 1e-5);
        // Passing it 0.69 off its axis, below its base: a miss, not a root at the origin.
        let past = Ray::new(Vec3::new(0.0, -5.0, 1.0), Vec3::new(0.2572655, 0.89966404, -0.6006994));
        assert_eq!(intersect_cone(&long, &past), None);
        let down = Ray::new(
            Vec3::new(-2.0814078, -1.8424885, 88933.75),
            Vec3::new(-0.8118819, -0.26097912, -0.522243),
        );
        assert_eq!(intersect_cone(&long, &down), None);
    }

    #[test]
    fn a_cone_without_a_finite_height_is_never_hit() {
        let r = Ray::new(Vec3::new(-3.0, 0.0, 0.5), Vec3::X);
        for apex in [[f32::NAN, 0.0, 1.0], [0.0, 0.0, f32::INFINITY]] {
            let broken = Cone { base: [0.0; 3], base_radius: 1.0, apex, apex_radius: 1.0 };
            assert_eq!(intersect_cone(&broken, &r), None, "{apex:?}");
        }
    }

    #[test]
    fn tangent_to_cylinder() {
        let r = Ray::new(Vec3::new(-3.0, 1.0, 1.0), Vec3::X);
        assert_eq!(intersect_cone(&cylinder(), &r), Some(3.0));
    }

    #[test]
    fn bounds_are_exact_for_tilted_cones() {
        let b = cone_bounds(&cone());
        assert_eq!(b, Aabb::new(Vec3::new(-2.0, -2.0, 0.0), Vec3::new(2.0, 2.0, 2.0)));
        let tilted = Cone { base: [0.0; 3], base_radius: 1.0, apex: [1.0, 0.0, 0.0], apex_radius: 1.0 };
        let b = cone_bounds(&tilted);
        assert_eq!(b, Aabb::new(Vec3::new(0.0, -1.0, -1.0), Vec3::new(1.0, 1.0, 1.0)));
        // Nearly along z: its rims reach ±1e-4 in z, where `1 − w_z²` rounds to 0.
        let steep = Cone { base: [0.0; 3], base_radius: 1.0, apex: [1e-4, 0.0, 1.0], apex_radius: 1.0 };
        let b = cone_bounds(&steep);
        assert!(b.min.z < -0.99e-4 && b.max.z > 1.0 + 0.99e-4, "{b:?}");
        // Radii of either sign: the larger magnitude at each end.
        let hourglass = Cone { base: [0.0; 3], base_radius: 0.5, apex: [0.0, 0.0, 2.0], apex_radius: -1.0 };
        assert_eq!(cone_bounds(&hourglass), Aabb::new(Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 2.0)));
    }
}
