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

    #[test]
    fn unnormalised_direction_scales_t() {
        let r = Ray::new(Vec3::new(0.0, 0.0, -3.0), Vec3::new(0.0, 0.0, 2.0));
        assert_eq!(intersect_sphere(&unit(), &r), Some(1.0));
    }
}
