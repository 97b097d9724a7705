//! `spd:balls`: balls.c, the sphereflake.

use super::{builder, matte};
use crate::layout::{Material, Sphere};
use crate::scene::SceneBuilder;
use glam::DVec3;

/// The sphereflake: a sphere of radius 0.5 carries 9 spheres of a third of its
/// radius, each of those 9 more, `size` levels deep, on a 24 × 24 floor at z = −0.5.
///
/// A sphere's children lie around the axis `w` from its parent to it (the z axis
/// for the first sphere): three at 54.74° above the equator (the direction
/// (1, 1, 2) / √6) and six on it, at azimuths 45° and 15°, 75° plus multiples of
/// 120°. Azimuths are measured from the image of the x axis under the shortest
/// rotation taking the z axis to `w`; for `w = −z`, the half turn about y.
pub(super) fn balls(size: u32) -> SceneBuilder {
    let mut b = builder(
        [2.1, 1.3, 1.7],
        [0.0; 3],
        [0.0, 0.0, 1.0],
        &[[4.0, 3.0, 2.0], [1.0, -4.0, 4.0], [-3.0, 1.0, 5.0]],
    );
    b.materials.push(matte([1.0, 0.75, 0.33], 0.8, 1.0));
    b.materials.push(Material {
        color: [1.0, 0.9, 0.7],
        kd: 0.5,
        ks: 0.5,
        shine: 3.0827,
        transmittance: 0.0,
        ior: 1.0,
    });
    b.polygon(&[[12.0, 12.0, -0.5], [-12.0, 12.0, -0.5], [-12.0, -12.0, -0.5], [12.0, -12.0, -0.5]], 0);

    let top = DVec3::new(1.0, 1.0, 2.0) / 6f64.sqrt();
    let mut local = Vec::with_capacity(9);
    for turn in 0..3 {
        let (s, c) = (f64::from(turn) * 120f64.to_radians()).sin_cos();
        let rotate = |d: DVec3| DVec3::new(c * d.x - s * d.y, s * d.x + c * d.y, d.z);
        local.push(rotate(top));
        for az in [15f64, 75.0] {
            let (s, c) = az.to_radians().sin_cos();
            local.push(rotate(DVec3::new(c, s, 0.0)));
        }
    }
    fn flake(b: &mut SceneBuilder, local: &[DVec3], center: DVec3, radius: f64, w: DVec3, depth: u32) {
        b.sphere(Sphere { center: center.as_vec3().to_array(), radius: radius as f32 }, 1);
        if depth == 0 {
            return;
        }
        let (u, v) = if w.z > -1.0 + 1e-9 {
            let k = 1.0 + w.z;
            (
                DVec3::new(1.0 - w.x * w.x / k, -w.x * w.y / k, -w.x),
                DVec3::new(-w.x * w.y / k, 1.0 - w.y * w.y / k, -w.y),
            )
        } else {
            (DVec3::NEG_X, DVec3::Y)
        };
        let r = radius / 3.0;
        for d in local {
            let dir = u * d.x + v * d.y + w * d.z;
            flake(b, local, center + dir * (radius + r), r, dir, depth - 1);
        }
    }
    flake(&mut b, &local, DVec3::ZERO, 0.5, DVec3::Z, size);
    b
}
