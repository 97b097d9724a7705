//! `spd:rings`: rings.c, a pyramid of dodecahedral rings before a wall.

use super::{builder, matte, printed};
use crate::layout::{Cone, Material, Sphere};
use crate::scene::SceneBuilder;
use glam::{DMat3, DVec3};
use std::f64::consts::PI;

/// The radius of every cylinder and sphere.
const RADIUS: f64 = 0.07412;

/// The rings of rings.c: `size` layers of ring objects, layer `d` (from 0) a
/// `(d+1) × (d+1)` square of them in the plane y = `(d+1) / sin(π/8)`, 2 apart
/// in x and z, centred on the y axis; behind the last a white wall at
/// y = `(size+1) / sin(π/8)` that just fills the 45° view (plus 1%), seen from
/// (−1, −1 / sin(π/8), 0.5) along +y.
///
/// A ring object is six pentagons of cylinders that interlock like the faces of
/// a dodecahedron (see [`dodecahedron`]), each pentagon with its own surface,
/// red, green, blue, cyan, magenta and yellow in turn. Each of its five corners
/// gives the cylinder back to the corner before it, then a sphere on the corner.
/// That makes `size (size+1) (2 size+1) / 6` objects of 30 cylinders and 30
/// spheres each, and the wall.
pub(super) fn rings(size: u32) -> SceneBuilder {
    let spread = 1.0 / (PI / 8.0).sin();
    let from = DVec3::new(-1.0, -spread, 0.5);
    let view = |p: [f64; 3]| p.map(printed);
    let lights = [[3.0, -spread, 3.0], [-4.0, -spread, 1.0], [2.0, -spread, -4.0]].map(view);
    let (eye, at) = (view(from.to_array()), view((from + DVec3::Y).to_array()));
    let mut b = builder(eye, at, [0.0, 0.0, 1.0], &lights);

    b.materials.push(matte([1.0; 3], 1.0, 0.0));
    let wall_y = spread * f64::from(size + 1);
    let half = 1.01 * (wall_y - from.y) * (PI / 8.0).tan();
    let wall = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
        .map(|(x, z)| DVec3::new(from.x + x * half, wall_y, from.z + z * half).as_vec3().to_array());
    b.polygon(&wall, 0);

    let colors = [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 0.0],
    ];
    let corners = dodecahedron();
    for depth in 0..size {
        let y = spread * f64::from(depth + 1);
        let across = |k: u32| f64::from(2 * k) - f64::from(depth);
        for kz in 0..=depth {
            for kx in 0..=depth {
                let offset = DVec3::new(across(kx), y, across(kz));
                for (pentagon, color) in corners.chunks(5).zip(colors) {
                    let m = b.materials.len() as u32;
                    // A highlight spread of 37°: Phong exponent log ½ / log cos 37°.
                    b.materials.push(Material {
                        color,
                        kd: 0.5,
                        ks: 0.2,
                        shine: 3.0827,
                        transmittance: 0.0,
                        ior: 0.0,
                    });
                    let radius = RADIUS as f32;
                    for k in 0..5 {
                        let base = (pentagon[k] + offset).as_vec3().to_array();
                        let apex = (pentagon[(k + 4) % 5] + offset).as_vec3().to_array();
                        b.cone(Cone { base, base_radius: radius, apex, apex_radius: radius }, m);
                        b.sphere(Sphere { center: base, radius }, m);
                    }
                }
            }
        }
    }
    b
}

/// The 30 corners of a ring object, as rings.c's `create_dodec` makes them: a
/// regular pentagon of radius `1 / (1 + RADIUS)` in the xy plane with a corner on
/// +x, then five copies turned about x by the angle between two faces of a
/// dodecahedron, `2 acos(cos(π/3) / sin(π/5))`, and about z by `(2k+1) π/5`.
fn dodecahedron() -> [DVec3; 30] {
    let scale = 1.0 / (1.0 + RADIUS);
    let mut corners = [DVec3::ZERO; 30];
    for (k, c) in corners[..5].iter_mut().enumerate() {
        let (s, cos) = (k as f64 * 2.0 * PI / 5.0).sin_cos();
        *c = DVec3::new(scale * cos, scale * s, 0.0);
    }
    let tilt = DMat3::from_rotation_x(2.0 * ((PI / 3.0).cos() / (PI / 5.0).sin()).acos());
    for p in 1..6 {
        let turn = DMat3::from_rotation_z(PI * (2.0 * (p - 1) as f64 + 1.0) / 5.0) * tilt;
        for k in 0..5 {
            corners[5 * p + k] = turn * corners[k];
        }
    }
    corners
}
