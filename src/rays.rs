//! The rays that checks, benchmarks and renders cast: eye rays through the pixel
//! corners of an NFF camera, random rays about a box, and the shadow and
//! reflection rays that the checks and benchmarks spawn at a hit, and the
//! segments between two hits that the checks cast.

use crate::geom::{Aabb, GeometryView, Hit, Ray};
use crate::layout::Camera;
use glam::Vec3;

/// A camera's orthonormal frame, with `up` made orthogonal to the view (Gram–Schmidt).
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// Eye position.
    pub eye: Vec3,
    /// Unit view direction.
    pub forward: Vec3,
    /// Unit right vector, scaled by `tan(angle / 2)`.
    pub right: Vec3,
    /// Unit up vector, scaled by `tan(angle / 2)`.
    pub up: Vec3,
}

impl Frame {
    /// The frame of an NFF view.
    pub fn new(cam: &Camera) -> Frame {
        let eye = Vec3::from_array(cam.from);
        let forward = (Vec3::from_array(cam.at) - eye).normalize();
        let up0 = Vec3::from_array(cam.up);
        let up = (up0 - forward * up0.dot(forward)).normalize();
        let right = forward.cross(up);
        let s = (cam.angle.to_radians() * 0.5).tan();
        Frame { eye, forward, right: right * s, up: up * s }
    }

    /// The eye ray through screen point `(x, y)`, both in `[-1, 1]`, `y` up.
    pub fn ray(&self, x: f32, y: f32) -> Ray {
        Ray::new(self.eye, self.forward + self.right * x + self.up * y)
    }

    /// The eye ray through pixel corner `(i, j)` of an `n × n`-pixel image: screen
    /// point `(2i/n − 1, 1 − 2j/n)`, so corners `0 ..= n` span the full field of view.
    pub fn corner_ray(&self, i: u32, j: u32, n: u32) -> Ray {
        let f = 2.0 / n as f32;
        self.ray(i as f32 * f - 1.0, 1.0 - j as f32 * f)
    }
}

/// The `(n + 1)²` eye rays through the pixel corners of an `n × n` image, row by row.
pub fn eye_rays(cam: &Camera, n: u32) -> Vec<Ray> {
    let frame = Frame::new(cam);
    (0..=n).flat_map(|j| (0..=n).map(move |i| frame.corner_ray(i, j, n))).collect()
}

/// A camera that looks at `bounds` from outside, for scenes that bring none: from
/// the front-right-above diagonal, at a distance that fits the box in a 45° view.
pub fn default_camera(bounds: &Aabb) -> Camera {
    let c = bounds.center();
    let r = (bounds.extent().length() * 0.5).max(1e-3);
    let dir = Vec3::new(0.6, 0.5, 1.0).normalize();
    Camera {
        from: (c + dir * r * 2.8).to_array(),
        at: c.to_array(),
        up: [0.0, 1.0, 0.0],
        angle: 45.0,
        resolution: [512, 512],
    }
}

/// A small deterministic generator (SplitMix64), so that runs repeat exactly.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in `[lo, hi)`.
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }

    /// Uniform on the unit sphere.
    pub fn unit_vector(&mut self) -> Vec3 {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f32::consts::TAU);
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

/// `n` random rays about `bounds`: origins uniform in the box scaled by 1.2 about
/// its centre (so some start inside), directions uniform on the sphere; every
/// eighth ray is exactly axis-parallel, with `+0.0` and `-0.0` in the other
/// components by turns.
pub fn random_rays(bounds: &Aabb, n: usize, seed: u64) -> Vec<Ray> {
    let mut rng = Rng::new(seed);
    let (c, h) = (bounds.center(), bounds.extent() * 0.6);
    (0..n)
        .map(|i| {
            let o = c + Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)) * h;
            let d = if i % 8 == 7 {
                let zero = if i % 16 == 7 { 0.0 } else { -0.0 };
                let mut d = Vec3::splat(zero);
                d[(i / 8) % 3] = if rng.f32() < 0.5 { 1.0 } else { -1.0 };
                d
            } else {
                rng.unit_vector()
            };
            Ray::new(o, d)
        })
        .collect()
}

/// How far the secondary rays of the checks and benchmarks start off the surface
/// they leave: 10⁻⁴ of the diagonal of `bounds` (the box the rays are cast about).
pub fn surface_offset(bounds: &Aabb) -> f32 {
    1e-4 * bounds.extent().length().max(f32::MIN_POSITIVE)
}

/// The shadow rays from the point `p` to each light: segments whose interval
/// starts `eps` off `p` and ends at the light. A light within `eps` of `p` casts
/// none.
pub fn shadow_rays(p: Vec3, lights: &[Vec3], eps: f32) -> impl Iterator<Item = Ray> + '_ {
    lights.iter().filter_map(move |&l| {
        let d = l - p;
        let len = d.length();
        (len > eps).then(|| Ray::segment(p, d, eps / len, 1.0))
    })
}

/// A light beside `bounds` and above (`+y` up): over the middle of the box's
/// `+x`, `+y` edge, moved out diagonally by half the box's diagonal, so that the
/// objects in the box shadow one another and themselves.
pub fn side_light(bounds: &Aabb) -> Vec3 {
    let edge = Vec3::new(bounds.max.x, bounds.max.y, bounds.center().z);
    edge + Vec3::new(1.0, 1.0, 0.0).normalize() * (bounds.extent().length() * 0.5)
}

/// The segment between the surface points `p` and `q`, its interval starting
/// `eps` off `p` and ending `eps` short of `q`; none when they are within `2 eps`.
pub fn segment_ray(p: Vec3, q: Vec3, eps: f32) -> Option<Ray> {
    let d = q - p;
    let len = d.length();
    (len > 2.0 * eps).then(|| Ray::segment(p, d, eps / len, 1.0 - eps / len))
}

/// The mirror reflection of `ray` where it hits `hit`, starting `eps` off the
/// surface.
pub fn reflection_ray(g: &GeometryView<'_>, ray: &Ray, hit: &Hit, eps: f32) -> Ray {
    let p = ray.at(hit.t);
    let n = g.normal(hit.prim, p);
    let d = ray.dir.normalize();
    Ray::segment(p, d - n * 2.0 * d.dot(n), eps, f32::INFINITY)
}
