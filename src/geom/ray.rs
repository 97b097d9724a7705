use glam::Vec3;

/// A ray `origin + t · dir` for `t` in the open interval `(t_min, t_max)`.
#[derive(Clone, Copy, Debug, PartialEq)]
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

    /// Does `t` lie in the ray's open interval?
    #[inline(always)]
    pub fn accepts(&self, t: f32) -> bool {
        t > self.t_min && t < self.t_max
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
