//! Shading by the SPD rules: Phong from the NFF `f` fields, an ambient term, and the
//! directions of reflected and refracted rays.
//!
//! The SPD rules leave light intensities and the ambient term open; this uses the
//! formula the SPD `Readme.txt` suggests, `sqrt(lights) / (2 · lights)` for each light
//! and for the ambient term.

use glam::Vec3;

/// The relative intensity of each light and of the ambient term for a scene with
/// `lights` lights (SPD `Readme.txt`: `sqrt(# lights) / (# lights * 2)`).
pub fn light_intensity(lights: usize) -> f32 {
    let n = lights.max(1) as f32;
    n.sqrt() / (2.0 * n)
}

/// The mirror direction of `d` about the unit normal `n`.
#[inline]
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - n * (2.0 * d.dot(n))
}

/// The refracted direction of the unit direction `d` through a surface whose unit
/// normal `n` faces against `d`, with `eta` the ratio of the indices of refraction
/// (from over to); `None` on total internal reflection (Snell's law, SPD rule 9).
#[inline]
pub fn refract(d: Vec3, n: Vec3, eta: f32) -> Option<Vec3> {
    let cos_i = -d.dot(n);
    let k = 1.0 - eta * eta * (1.0 - cos_i * cos_i);
    (k >= 0.0).then(|| (d * eta + n * (eta * cos_i - k.sqrt())).normalize())
}

/// The Phong highlight factor `(R · V)^shine` of a light in unit direction `l` seen
/// along the unit view direction `d` at a surface with unit normal `n`.
#[inline]
pub fn highlight(d: Vec3, n: Vec3, l: Vec3, shine: f32) -> f32 {
    let r = reflect(l, n);
    let c = r.dot(d);
    if c > 0.0 { c.powf(shine) } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn intensity_follows_the_spd_formula() {
        assert!((light_intensity(1) - 0.5).abs() < 1e-6);
        assert!((light_intensity(4) - 0.25).abs() < 1e-6);
        assert!((light_intensity(0) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn straight_through_without_index_change() {
        let d = Vec3::new(0.6, -0.8, 0.0);
        let t = refract(d, Vec3::Y, 1.0).unwrap();
        assert!((t - d).length() < 1e-6);
        assert!((reflect(d, Vec3::Y) - Vec3::new(0.6, 0.8, 0.0)).length() < 1e-6);
    }

    #[test]
    fn total_internal_reflection_past_the_critical_angle() {
        // Leaving glass (eta = 1.5) at 60° from the normal: sin 60° · 1.5 > 1.
        let d = Vec3::new(60f32.to_radians().sin(), -60f32.to_radians().cos(), 0.0);
        assert!(refract(d, Vec3::Y, 1.5).is_none());
        assert!(refract(d, Vec3::Y, 1.0 / 1.5).is_some());
    }
}
