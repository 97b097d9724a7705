use super::Ray;
use crate::layout::PackedAabb;
use glam::{Vec3, Vec3A};

/// An axis-aligned box, closed on all sides. The empty box has `min > max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Minimum corner.
    pub min: Vec3,
    /// Maximum corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box: the identity of [`Aabb::union`].
    pub const EMPTY: Aabb = Aabb { min: Vec3::INFINITY, max: Vec3::NEG_INFINITY };

    /// The box from `min` to `max`.
    pub fn new(min: Vec3, max: Vec3) -> Aabb {
        Aabb { min, max }
    }

    /// The smallest box holding all `points`.
    pub fn from_points(points: impl IntoIterator<Item = Vec3>) -> Aabb {
        points.into_iter().fold(Aabb::EMPTY, |b, p| b.grow(p))
    }

    /// The box grown to hold `p`.
    pub fn grow(self, p: Vec3) -> Aabb {
        Aabb { min: self.min.min(p), max: self.max.max(p) }
    }

    /// The smallest box holding both.
    pub fn union(self, o: Aabb) -> Aabb {
        Aabb { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    /// The common part of both (empty if they do not overlap).
    pub fn intersection(self, o: Aabb) -> Aabb {
        Aabb { min: self.min.max(o.min), max: self.max.min(o.max) }
    }

    /// Are both corners finite?
    pub fn is_finite(&self) -> bool {
        self.min.is_finite() && self.max.is_finite()
    }

    /// Is the box empty?
    pub fn is_empty(&self) -> bool {
        !(self.min.cmple(self.max).all())
    }

    /// Side lengths (zero for an empty box).
    pub fn extent(&self) -> Vec3 {
        (self.max - self.min).max(Vec3::ZERO)
    }

    /// Centre.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Surface area `2(xy + xz + yz)`, formula 1 of the paper.
    pub fn surface_area(&self) -> f32 {
        let e = self.extent();
        2.0 * (e.x * e.y + e.x * e.z + e.y * e.z)
    }

    /// Volume.
    pub fn volume(&self) -> f32 {
        let e = self.extent();
        e.x * e.y * e.z
    }

    /// Does the closed box hold `p`?
    pub fn contains(&self, p: Vec3) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// The parameter interval `[t0, t1]` of the ray inside the closed box, clipped
    /// to `[ray.t_min, ray.t_max]`, or `None` when it is empty.
    ///
    /// Slab test in the lanes of a `Vec3A`, conservative under rounding: a zero
    /// direction component gives ±∞ per slab; NaN (`0 · ∞`, an origin in a face
    /// plane moving parallel to it) leaves that slab unbounded, which is right
    /// because such a ray lies in the closed slab.
    #[inline(always)]
    pub fn clip(&self, ray: &Ray) -> Option<(f32, f32)> {
        let origin = Vec3A::from(ray.origin);
        let inv_dir = Vec3A::from(ray.inv_dir);
        let lo = (Vec3A::from(self.min) - origin) * inv_dir;
        let hi = (Vec3A::from(self.max) - origin) * inv_dir;
        let unbounded = lo.is_nan_mask() | hi.is_nan_mask();
        let near = Vec3A::select(unbounded, Vec3A::NEG_INFINITY, lo.min(hi));
        let far = Vec3A::select(unbounded, Vec3A::INFINITY, lo.max(hi));
        let t0 = ray.t_min.max(near.max_element());
        let t1 = ray.t_max.min(far.min_element());
        // Widened by 2γ₃ (Ize 2013), so rounding never loses a ray that touches the box.
        let t1 = t1 + t1.abs() * (3.0 * f32::EPSILON);
        (t0 <= t1).then_some((t0, t1))
    }
}

impl From<PackedAabb> for Aabb {
    fn from(b: PackedAabb) -> Aabb {
        Aabb { min: Vec3::from_array(b.min), max: Vec3::from_array(b.max) }
    }
}

impl From<Aabb> for PackedAabb {
    fn from(b: Aabb) -> PackedAabb {
        PackedAabb { min: b.min.to_array(), max: b.max.to_array() }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The interval, with the far end rounded to three decimals (it is widened by
    /// a few ulps).
    fn clip(b: &Aabb, r: &Ray) -> Option<(f32, f32)> {
        b.clip(r).map(|(t0, t1)| (t0, (t1 * 1000.0).round() / 1000.0))
    }

    #[test]
    fn clip_handles_zero_direction_components() {
        let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
        for zero in [0.0f32, -0.0] {
            // Inside the x slab, moving along y only.
            let r = Ray::new(Vec3::new(0.5, -1.0, 0.5), Vec3::new(zero, 1.0, zero));
            assert_eq!(clip(&b, &r), Some((1.0, 2.0)));
            // Outside the x slab: never enters.
            let r = Ray::new(Vec3::new(1.5, -1.0, 0.5), Vec3::new(zero, 1.0, zero));
            assert_eq!(clip(&b, &r), None);
            // In the face plane x = 0: the closed box holds it.
            let r = Ray::new(Vec3::new(0.0, -1.0, 0.5), Vec3::new(zero, 1.0, zero));
            assert_eq!(clip(&b, &r), Some((1.0, 2.0)));
        }
    }

    /// The slab test one axis at a time: a NaN slab (`0 · ∞`) is skipped.
    fn clip_by_axis(b: &Aabb, r: &Ray) -> Option<(f32, f32)> {
        let (mut t0, mut t1) = (r.t_min, r.t_max);
        for a in 0..3 {
            let lo = (b.min[a] - r.origin[a]) * r.inv_dir[a];
            let hi = (b.max[a] - r.origin[a]) * r.inv_dir[a];
            if !(lo.is_nan() || hi.is_nan()) {
                t0 = t0.max(lo.min(hi));
                t1 = t1.min(lo.max(hi));
            }
        }
        let t1 = t1 + t1.abs() * (3.0 * f32::EPSILON);
        (t0 <= t1).then_some((t0, t1))
    }

    /// `n` rays about `b`: origins inside, outside and on its face planes;
    /// directions general, with zero components (either sign), and along an axis;
    /// some intervals short.
    pub(crate) fn rays_about(b: &Aabb, n: usize) -> Vec<Ray> {
        let mut rng = crate::rays::Rng::new(7);
        let (lo, hi) = (b.min - b.extent(), b.max + b.extent());
        (0..n)
            .map(|i| {
                let mut o = Vec3::new(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y), rng.range(lo.z, hi.z));
                let mut d = rng.unit_vector();
                let a = i % 3;
                match i % 5 {
                    1 => o[a] = if rng.f32() < 0.5 { b.min[a] } else { b.max[a] },
                    2 => d[a] = if rng.f32() < 0.5 { 0.0 } else { -0.0 },
                    3 => {
                        o[a] = b.min[a];
                        d[a] = 0.0;
                    }
                    4 => d = Vec3::ZERO.with_x(1.0 - 2.0 * (i % 2) as f32),
                    _ => {}
                }
                let t_max = if i % 7 == 0 { rng.range(0.0, 4.0) } else { f32::INFINITY };
                Ray::segment(o, d, rng.range(0.0, 0.5), t_max)
            })
            .collect()
    }

    #[test]
    fn clip_in_lanes_matches_the_slab_test_by_axis() {
        let b = Aabb::new(Vec3::new(-1.0, -2.0, 0.0), Vec3::new(1.0, 0.5, 3.0));
        let mut entered = 0;
        for r in rays_about(&b, 20_000) {
            let (ours, by_axis) = (b.clip(&r), clip_by_axis(&b, &r));
            assert_eq!(ours, by_axis, "ray {r:?}");
            entered += usize::from(ours.is_some());
        }
        assert!(entered > 2_000, "only {entered} rays entered the box");
    }

    #[test]
    fn surface_area_and_volume() {
        let b = Aabb::new(Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(b.surface_area(), 22.0);
        assert_eq!(b.volume(), 6.0);
        assert!(Aabb::EMPTY.is_empty());
        assert_eq!(Aabb::EMPTY.surface_area(), 0.0);
    }
}
