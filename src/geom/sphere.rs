use super::{Aabb, Ray, v3};
use crate::layout::Sphere;
use glam::Vec3;

/// The ray parameter of the nearer hit on a sphere that lies in the ray's interval
/// (two-sided: from inside, the far hit).
///
/// Solved about the ray's point closest to the centre, `t_c`, as `t_c ± h` with
/// the half chord `h` from the distance `l` of that point to the centre: no
/// cancellation for distant origins and small spheres, where `|o − c|² − r²` in
/// `f32` loses the radius entirely (Haines et al., Ray Tracing Gems, ch. 7).
#[inline]
pub fn intersect_sphere(s: &Sphere, ray: &Ray) -> Option<f32> {
    let oc = ray.origin - v3(s.center);
    let a = ray.dir.length_squared();
    let t_c = -oc.dot(ray.dir) / a;
    let l = oc + ray.dir * t_c;
    let disc = s.radius * s.radius - l.length_squared();
    if disc.is_nan() || disc < 0.0 {
        return None;
    }
    let h = (disc / a).sqrt();
    let near = t_c - h;
    if ray.accepts(near) {
        return Some(near);
    }
    let far = t_c + h;
    ray.accepts(far).then_some(far)
}

/// [`intersect_sphere`]'s arithmetic without a branch, for vector lanes (a lane a ray, or a
/// lane a sphere): whether the ray from `o` along `d` hits the sphere at `c` of
/// radius `r` within `(t_min, t_max)`, and where. Every lane computes every
/// operation, so that the compiler keeps the lanes in vector registers.
#[inline(always)]
pub(crate) fn sphere_hit(
    o: [f32; 3],
    d: [f32; 3],
    c: [f32; 3],
    r: f32,
    t_min: f32,
    t_max: f32,
) -> (bool, f32) {
    let dot = |a: [f32; 3], b: [f32; 3]| ((a[0] * b[0]) + (a[1] * b[1])) + (a[2] * b[2]);
    let oc = [o[0] - c[0], o[1] - c[1], o[2] - c[2]];
    let a = dot(d, d);
    let t_c = -dot(oc, d) / a;
    let l = [oc[0] + d[0] * t_c, oc[1] + d[1] * t_c, oc[2] + d[2] * t_c];
    let disc = r * r - dot(l, l);
    let h = (disc / a).sqrt();
    let (near, far) = (t_c - h, t_c + h);
    let accepts = |t: f32| (t > t_min) & (t < t_max);
    let near_in = accepts(near);
    // `disc >= 0` is false for NaN: no hit.
    ((disc >= 0.0) & (near_in | accepts(far)), if near_in { near } else { far })
}

/// The sphere's bounding box: centre ± |radius|.
pub fn sphere_bounds(s: &Sphere) -> Aabb {
    let (c, r) = (v3(s.center), Vec3::splat(s.radius.abs()));
    Aabb::new(c - r, c + r)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit() -> Sphere {
        Sphere { center: [0.0, 0.0, 0.0], radius: 1.0 }
    }

    #[test]
    fn near_and_far_hits() {
        let r = Ray::new(Vec3::new(0.0, 0.0, -3.0), Vec3::Z);
        assert_eq!(intersect_sphere(&unit(), &r), Some(2.0));
        let inside = Ray::new(Vec3::ZERO, Vec3::Z);
        assert_eq!(intersect_sphere(&unit(), &inside), Some(1.0));
        let behind = Ray::new(Vec3::new(0.0, 0.0, 3.0), Vec3::Z);
        assert_eq!(intersect_sphere(&unit(), &behind), None);
    }

    #[test]
    fn tangent_rays_touch_once_and_outside_rays_miss() {
        let tangent = Ray::new(Vec3::new(1.0, 0.0, -3.0), Vec3::Z);
        assert_eq!(intersect_sphere(&unit(), &tangent), Some(3.0));
        let outside = Ray::new(Vec3::new(1.0001, 0.0, -3.0), Vec3::Z);
        assert_eq!(intersect_sphere(&unit(), &outside), None);
    }

    /// The branch-free form gives the branching test's answer to the bit, for rays
    /// from inside, outside and on spheres of every size, segments among them.
    #[test]
    fn the_lane_form_answers_as_the_test() {
        let mut rng = crate::rays::Rng::new(5);
        let mut hits = 0;
        for k in 0..20_000 {
            let s = Sphere { center: [rng.range(-1.0, 1.0), 0.0, 0.0], radius: rng.range(0.01, 2.0) };
            let o = Vec3::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
            let d = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
            let mut ray = Ray::new(o, d);
            if k % 3 == 0 {
                ray.t_max = rng.range(0.0, 4.0);
            }
            let want = intersect_sphere(&s, &ray);
            let (hit, t) = sphere_hit(o.to_array(), d.to_array(), s.center, s.radius, ray.t_min, ray.t_max);
            assert_eq!(hit.then_some(t.to_bits()), want.map(f32::to_bits), "ray {k}");
            hits += want.is_some() as usize;
        }
        assert!(hits > 1000, "only {hits} hits");
    }

    #[test]
    fn unnormalised_direction_scales_t() {
        let r = Ray::new(Vec3::new(0.0, 0.0, -3.0), Vec3::new(0.0, 0.0, 2.0));
        assert_eq!(intersect_sphere(&unit(), &r), Some(1.0));
    }
}
