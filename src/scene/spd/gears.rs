//! `spd:gears`: gears.c, a cube of meshing gears on a reflective floor.

use super::{builder, printed};
use crate::layout::Material;
use crate::scene::SceneBuilder;
use glam::DVec3;
use std::f64::consts::PI;

/// Teeth on every gear.
const TEETH: usize = 36;
/// The radius of a tooth's tip over the gear's (short of 1, so that meshing
/// gears do not touch).
const OUTER_EDGE_RATIO: f64 = 0.995;
/// The radius of a tooth's root over the gear's.
const INNER_EDGE_RATIO: f64 = 0.9;

/// The gears of gears.c: `size³` gears in `size` layers of `size × size`, filling
/// the box [−1, 1]² × [0, 1] above a reflective 4 × 4 floor at z = 0.
///
/// A gear of radius `R = 1 / (size − (size − 1) · 0.05)` has 36 teeth, its top
/// face at z = 1 − layer / size and its thickness the lesser of 0.1 and
/// 1 / (2 size); neighbours are 1.9 R apart, and every other one is turned by half
/// a tooth, so that they mesh. Each gear is its top face, a concave 144-gon (four
/// corners a tooth: two at the tip radius 0.995 R, ±0.19 of a tooth's angle about
/// its centre, and two at the root radius 0.9 R, at 0.3 and 0.7), then one side
/// quad down from each edge of that outline, then its bottom face, the outline
/// traced the other way round. Its colour comes from fractions of sevenths of its
/// position, scaled to a largest component of 1; one in five is glass.
pub(super) fn gears(size: u32) -> SceneBuilder {
    let mut b = builder(
        [-1.1, -2.1, 2.6],
        [0.0; 3],
        [0.0, 0.0, 1.0],
        &[[2.0, 4.0, 4.0], [-2.0, 4.0, 3.0], [2.0, -2.5, 2.5], [-1.0, -4.0, 2.0], [-1.111, -2.121, 2.626]],
    );
    // A highlight spread of 37°: Phong exponent log ½ / log cos 37°.
    b.materials.push(Material {
        color: [1.0, 0.85, 0.7],
        kd: 0.3,
        ks: 0.6,
        shine: 3.0827,
        transmittance: 0.0,
        ior: 0.0,
    });
    b.polygon(&[[2.0, 2.0, 0.0], [-2.0, 2.0, 0.0], [-2.0, -2.0, 0.0], [2.0, -2.0, 0.0]], 0);

    let n = f64::from(size);
    let edge = 1.0 - INNER_EDGE_RATIO;
    let radius = 1.0 / (n - (n - 1.0) * edge / 2.0);
    let step = radius * (2.0 - edge);
    let thickness = (1.0 / (2.0 * n)).min(0.1);
    for iz in 0..size {
        for iy in 0..size {
            for ix in 0..size {
                let centre = DVec3::new(
                    -1.0 + radius + f64::from(ix) * step,
                    -1.0 + radius + f64::from(iy) * step,
                    1.0 - f64::from(iz) / n,
                );
                let fraction = |k: u32, sevenths: f64| {
                    let x = f64::from(k + 1) * sevenths / 7.0;
                    0.01 + x.fract()
                };
                let rgb = [
                    fraction(ix * 3 + iy * 2 + iz, 5.0),
                    fraction(iy * 3 + iz * 2 + ix, 3.0),
                    fraction(iz * 3 + ix * 2 + iy, 2.0),
                ];
                let largest = rgb.into_iter().fold(0.0, f64::max);
                let color = rgb.map(|c| printed(c / largest));
                b.materials.push(if (ix * 4 + iy * 2 + iz) % 5 == 0 {
                    Material { color, kd: 0.2, ks: 0.0, shine: 100000.0, transmittance: 0.8, ior: 1.1 }
                } else {
                    Material { color, kd: 1.0, ks: 0.0, shine: 100000.0, transmittance: 0.0, ior: 0.0 }
                });
                let m = b.materials.len() as u32 - 1;
                let turn = PI * f64::from((ix + iy + iz) % 2) / TEETH as f64;
                gear(&mut b, m, centre, turn, radius, thickness);
            }
        }
    }
    b
}

/// One gear of radius `radius` turned by `turn`, its top face centred on
/// `centre`, in material `m`: the top, the side quads, the bottom.
fn gear(b: &mut SceneBuilder, m: u32, centre: DVec3, turn: f64, radius: f64, thickness: f64) {
    let tooth = 2.0 * PI / TEETH as f64;
    // gears.c's `create_tooth`, for the top (`sense` 1) or the bottom (−1).
    let outline = |sense: f64, z: f64| {
        let mut corners = Vec::with_capacity(4 * TEETH);
        for k in 0..TEETH {
            let at = turn + sense * tooth * k as f64;
            for (r, a) in [
                (OUTER_EDGE_RATIO, -0.19),
                (OUTER_EDGE_RATIO, 0.19),
                (INNER_EDGE_RATIO, 0.3),
                (INNER_EDGE_RATIO, 0.7),
            ] {
                let (s, c) = (at + a * sense * tooth).sin_cos();
                corners.push(centre + DVec3::new(r * radius * c, r * radius * s, z));
            }
        }
        corners
    };
    let f32s = |p: DVec3| p.as_vec3().to_array();
    let top = outline(1.0, 0.0);
    b.polygon(&top.iter().copied().map(f32s).collect::<Vec<_>>(), m);
    let down = DVec3::new(0.0, 0.0, thickness);
    for (k, &p) in top.iter().enumerate() {
        let q = top[(k + 1) % top.len()];
        b.polygon(&[p, p - down, q - down, q].map(f32s), m);
    }
    let bottom = outline(-1.0, -thickness);
    b.polygon(&bottom.into_iter().map(f32s).collect::<Vec<_>>(), m);
}
