use super::{Aabb, Ray, v3};
use crate::layout::Cone;
use glam::{Vec3, Vec3A};

/// The bound of the rounding of a ray's computed distance to a cone's axis line,
/// in units of the L1 length of the origin's offset from the base, for a ray at
/// least 1/8 radian off the axis direction (the tests of this module measure the
/// error below a hundredth of it).
pub(crate) const AXIS_DISTANCE_ROUNDING: f32 = 512.0 * f32::EPSILON;

/// A ray in the frame of a cone's axis `a`, from its base.
struct AxisFrame {
    /// The axis, base to apex, and `1 / a·a`.
    axis: Vec3A,
    inv_a2: f32,
    /// The origin, from the base.
    o: Vec3A,
    /// The direction.
    d: Vec3A,
    /// The origin's height, as a fraction of the cone's.
    uo: f32,
    /// The height's rate along the ray.
    ud: f32,
    /// The origin's part across the axis.
    po: Vec3A,
    /// The direction's part across the axis, and its squared length.
    dp: Vec3A,
    dp2: f32,
    /// The ray parameter where the ray passes the axis line closest.
    along: f32,
}

impl AxisFrame {
    #[inline(always)]
    fn new(c: &Cone, ray: &Ray) -> AxisFrame {
        let base = Vec3A::from_array(c.base);
        let axis = Vec3A::from_array(c.apex) - base;
        let inv_a2 = 1.0 / axis.length_squared();
        let (o, d) = (Vec3A::from(ray.origin) - base, Vec3A::from(ray.dir));
        let (uo, ud) = (o.dot(axis) * inv_a2, d.dot(axis) * inv_a2);
        let (po, dp) = (o - axis * uo, d - axis * ud);
        let dp2 = dp.length_squared();
        let along = if dp2 > 0.0 { -po.dot(dp) / dp2 } else { 0.0 };
        AxisFrame { axis, inv_a2, o, d, uo, ud, po, dp, dp2, along }
    }

    /// Does the ray pass the axis line farther than the cone's wider radius, beyond
    /// rounding? Then it misses the cone. Told only for rays at least 1/8 radian off
    /// the axis direction, where the distance is well conditioned.
    #[inline(always)]
    fn passes_wide(&self, c: &Cone) -> bool {
        let wide = c.base_radius.abs().max(c.apex_radius.abs())
            + AXIS_DISTANCE_ROUNDING * self.o.abs().element_sum();
        64.0 * self.dp2 >= self.d.length_squared()
            && (self.po + self.dp * self.along).length_squared() > wide * wide
    }
}

/// The ray parameter of the nearer hit on an open truncated cone or cylinder
/// (no caps, two-sided) that lies in the ray's interval.
///
/// With the axis `a` from base `b` to apex, a point `p` lies at the fraction
/// `u = (p − b)·a / a·a` of the height, `u` in `[0, 1]`, where the radius is
/// `r(u) = r_b + (r_a − r_b) u`; a surface point satisfies `|(p − b)⊥|² = r(u)²`,
/// along the ray a quadratic in `t`. No square root or division normalises the
/// axis: one reciprocal of `a·a` serves every height. A ray that passes the axis
/// line clearly wider than both radii is rejected before the quadratic.
///
/// The quadratic is solved from the ray's point closest to the cone's axis, within
/// its height, so that neither a distant origin nor a long cone loses precision
/// to cancellation.
#[inline]
pub fn intersect_cone(c: &Cone, ray: &Ray) -> Option<f32> {
    let f = AxisFrame::new(c, ray);
    if f.passes_wide(c) {
        return None;
    }
    // The height where the ray passes the axis closest, kept within the cone, and
    // the ray's point closest to the axis there.
    let u = (f.uo + f.along * f.ud).clamp(0.0, 1.0);
    let t_c = -(f.o - f.axis * u).dot(f.d) / f.d.length_squared();
    let oc = f.o + f.d * t_c;
    let uc = oc.dot(f.axis) * f.inv_a2;
    let op = oc - f.axis * uc;
    let dr = c.apex_radius - c.base_radius;
    let (ro, kd) = (c.base_radius + dr * uc, dr * f.ud);
    let a = f.dp2 - kd * kd;
    let b = op.dot(f.dp) - ro * kd;
    let cc = op.length_squared() - ro * ro;
    let on_surface = |s: f32| ray.accepts(t_c + s) && (0.0..=1.0).contains(&(uc + s * f.ud));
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

    /// The exact distance between the ray's line and the cone's axis line, in f64.
    fn axis_distance(c: &Cone, ray: &Ray) -> f64 {
        let f64v = |v: [f32; 3]| glam::DVec3::from_array(v.map(f64::from));
        let (base, axis) = (f64v(c.base), f64v(c.apex) - f64v(c.base));
        let across = |v: glam::DVec3| v - axis * (v.dot(axis) / axis.length_squared());
        let (po, dp) = (across(f64v(ray.origin.to_array()) - base), across(f64v(ray.dir.to_array())));
        (po - dp * (po.dot(dp) / dp.length_squared())).length()
    }

    #[test]
    fn the_axis_distance_rejects_no_ray_that_comes_within_the_radius() {
        let mut rng = crate::rays::Rng::new(7);
        let (mut told, mut worst) = (0, 0.0f64);
        for _ in 0..100_000 {
            let base =
                Vec3::new(rng.range(-100.0, 100.0), rng.range(-100.0, 100.0), rng.range(-100.0, 100.0));
            let axis = rng.unit_vector() * 10f32.powf(rng.range(-2.0, 3.0));
            let (rb, ra) = (rng.range(0.01, 2.0), if rng.f32() < 0.5 { rng.range(-2.0, 2.0) } else { 0.0 });
            let c = Cone {
                base: base.to_array(),
                base_radius: rb,
                apex: (base + axis).to_array(),
                apex_radius: ra,
            };
            // A line tangent to the wall's circle at a random surface point: its
            // distance to the axis is that circle's radius.
            let u = rng.f32();
            let (w, v) = (axis.normalize(), rng.unit_vector());
            let radial = (v - w * v.dot(w)).normalize();
            let p = base + axis * u + radial * (rb + (ra - rb) * u);
            let tangent = (rng.unit_vector() - radial * rng.unit_vector().dot(radial)).normalize();
            let dir = if rng.f32() < 0.5 { tangent } else { rng.unit_vector() };
            let ray = Ray::new(p - dir * 10f32.powf(rng.range(-1.0, 4.0)), dir);
            let f = AxisFrame::new(&c, &ray);
            if 64.0 * f.dp2 < f.d.length_squared() {
                continue;
            }
            told += 1;
            let exact = axis_distance(&c, &ray);
            let computed = f64::from((f.po + f.dp * f.along).length());
            let scale = f64::from(AXIS_DISTANCE_ROUNDING * f.o.abs().element_sum());
            worst = worst.max((computed - exact).abs() / scale);
            if exact <= f64::from(rb.abs().max(ra.abs())) {
                assert!(!f.passes_wide(&c), "{c:?} {ray:?}: {exact} from the axis");
            }
        }
        assert!(told > 50_000, "{told} rays told");
        assert!(worst < 0.01, "the distance's rounding reaches {worst} of the bound");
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
