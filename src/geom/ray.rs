use glam::Vec3;

/// A ray `origin + t · dir` for `t` in the open interval `(t_min, t_max)`.
/// Eleven `f32` in the order of the fields (packets read it so, four rays at a
/// time).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Ray {
    /// Origin.
    pub origin: Vec3,
    /// Direction (need not be unit length; never all zero).
    pub dir: Vec3,
    /// `1 / dir` per component: ±∞ where a component is ±0.
    pub inv_dir: Vec3,
    /// Hits at `t <= t_min` are ignored.
    pub t_min: f32,
    /// Hits at `t >= t_max` are ignored.
    pub t_max: f32,
}

impl Ray {
    /// A ray over `(0, ∞)`.
    pub fn new(origin: Vec3, dir: Vec3) -> Ray {
        Ray::segment(origin, dir, 0.0, f32::INFINITY)
    }

    /// A ray over `(t_min, t_max)`.
    pub fn segment(origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Ray {
        Ray { origin, dir, inv_dir: dir.recip(), t_min, t_max }
    }

    /// The point at parameter `t`.
    #[inline(always)]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }

    /// The rounding error bound of the point [`at(t)`](Self::at), per axis.
    #[inline(always)]
    pub fn rounding(&self, t: f32) -> Vec3 {
        (self.origin.abs() + (self.dir * t).abs()) * (4.0 * f32::EPSILON) + Vec3::splat(f32::MIN_POSITIVE)
    }

    /// The ray with its interval ending just past `t` (if that is sooner): it
    /// still accepts a hit at `t` itself.
    #[inline(always)]
    pub fn through(&self, t: f32) -> Ray {
        Ray { t_max: self.t_max.min(next_up(t)), ..*self }
    }

    /// Does `t` lie in the ray's open interval?
    #[inline(always)]
    pub fn accepts(&self, t: f32) -> bool {
        t > self.t_min && t < self.t_max
    }
}

/// The smallest float above `t` (for finite `t`): a `t_max` that still accepts a
/// hit or a box entered exactly at `t`, so that ties at `t` are found.
#[inline(always)]
pub fn next_up(t: f32) -> f32 {
    if t.is_nan() || t == f32::INFINITY {
        t
    } else if t == 0.0 {
        f32::from_bits(1)
    } else if t > 0.0 {
        f32::from_bits(t.to_bits() + 1)
    } else {
        f32::from_bits(t.to_bits() - 1)
    }
}

/// The closest hit of a ray: its parameter and the global primitive index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Global index of the primitive hit.
    pub prim: u32,
}

impl Hit {
    /// Is this hit before `other`? Hits are ordered by `(t, prim)`, so that ties
    /// between primitives at the same `t` resolve the same way in every method.
    #[inline(always)]
    pub fn before(&self, other: &Hit) -> bool {
        self.t < other.t || (self.t == other.t && self.prim < other.prim)
    }

    /// The earlier of two optional hits.
    #[inline(always)]
    pub fn closest(a: Option<Hit>, b: Option<Hit>) -> Option<Hit> {
        match (a, b) {
            (Some(x), Some(y)) => Some(if y.before(&x) { y } else { x }),
            (x, None) => x,
            (None, y) => y,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn next_up_steps_one_ulp() {
        assert_eq!(next_up(1.0), 1.0 + f32::EPSILON);
        assert_eq!(next_up(0.0), f32::from_bits(1));
        assert_eq!(next_up(-0.0), f32::from_bits(1));
        assert_eq!(next_up(-f32::from_bits(1)), -0.0);
        assert!(next_up(-1.0) > -1.0 && next_up(-1.0) < -1.0 + f32::EPSILON);
        assert_eq!(next_up(f32::MAX), f32::INFINITY);
        assert_eq!(next_up(f32::INFINITY), f32::INFINITY);
    }

    #[test]
    fn through_keeps_a_hit_at_t_and_drops_what_lies_beyond() {
        let ray = Ray::segment(Vec3::ZERO, Vec3::X, 0.5, 10.0);
        let cut = ray.through(2.0);
        assert!(cut.accepts(2.0) && !cut.accepts(next_up(2.0)) && cut.accepts(0.75));
        assert_eq!(ray.through(20.0), ray);
    }
}
