//! `spd:mount`: mountain.c, a fractal mountain with four glass spheres.

use super::{builder, matte};
use crate::layout::{Material, Sphere};
use crate::scene::SceneBuilder;
use glam::{DMat3, DVec3};
use std::f64::consts::{PI, SQRT_2};

/// The seed offset that picks mountain.c's mountain.
const MOUNTAIN_NO: u64 = 21;
/// The fractal dimension, which sets how rough the mountain is (between 2 and 3).
const FRACTAL_DIMENSION: f64 = 2.2;

/// The mountain of mountain.c: a height field over [−1, 1]² of `2^size × 2^size`
/// cells, two triangles each, grown by Carpenter's midpoint displacement from
/// corners at height 0; and a pyramid of four glass spheres of radius 0.17
/// about (−0.8, 0.8, 1).
///
/// A square of `w` cells is split into four: each edge's midpoint is raised by a
/// Gaussian deviate times `w/2 · 2/2^size · roughness` above its ends' mean, the
/// centre by √2 times that above the four corners' mean. The deviate at a
/// grid point comes from [`gauss`], seeded by mountain.c's hash of the point
/// (the program's original one, which repeats itself, as the reference images
/// were made with it). The squares are visited lower left, lower right, upper
/// right, upper left; a cell gives the triangles (ll, lr, ur) and (ur, ul, ll).
pub(super) fn mount(size: u32) -> SceneBuilder {
    let mut b = builder([-1.6, 1.6, 1.7], [0.0; 3], [0.0, 0.0, 1.0], &[[-100.0, -100.0, 100.0]]);
    // Clear glass with a highlight spread of 6.7°: Phong exponent log ½ / log cos 6.7°.
    b.materials.push(Material {
        color: [1.0; 3],
        kd: 0.1,
        ks: 0.1,
        shine: 101.148,
        transmittance: 0.9,
        ior: 1.5,
    });
    spheres(&mut b, DVec3::new(-0.8, 0.8, 1.0), 0.17);
    b.materials.push(matte([0.5, 0.45, 0.35], 1.0, 0.0));
    let ratio = 2.0 / (2f64.ln() / (FRACTAL_DIMENSION - 1.0)).exp();
    let mountain = Mountain { size, cells: 1 << size, roughness: (ratio * ratio - 1.0).sqrt() };
    mountain.grow(&mut b, mountain.cells, [0, 0], [0.0; 4]);
    b
}

/// mountain.c's `create_spheres`: one sphere on top, its centre `radius · √(3/2)`
/// above `centre`, and three around `centre`, the top one's centre turned about
/// (1, 1, 0) by the tetrahedral angle acos(−1/3) and then about z by thirds of a
/// turn.
fn spheres(b: &mut SceneBuilder, centre: DVec3, radius: f64) {
    let top = DVec3::new(0.0, 0.0, radius * 1.5f64.sqrt());
    let side = DMat3::from_axis_angle(DVec3::new(1.0, 1.0, 0.0).normalize(), (-1.0f64 / 3.0).acos()) * top;
    let around = (0..3).map(|i| DMat3::from_rotation_z(f64::from(i) * 2.0 * PI / 3.0) * side);
    for c in std::iter::once(top).chain(around) {
        b.sphere(Sphere { center: (centre + c).as_vec3().to_array(), radius: radius as f32 }, 0);
    }
}

/// The height field being grown.
struct Mountain {
    size: u32,
    /// Cells along a side, `2^size`.
    cells: u32,
    roughness: f64,
}

impl Mountain {
    /// mountain.c's `grow_mountain`: the square of `width` cells with its lower
    /// left corner at grid point `ll` and corner heights `z` (lower left, lower
    /// right, upper right, upper left).
    fn grow(&self, b: &mut SceneBuilder, width: u32, ll: [u32; 2], z: [f64; 4]) {
        let [x, y] = ll;
        let [ll_z, lr_z, ur_z, ul_z] = z;
        if width == 1 {
            let at = |k: u32| -1.0 + f64::from(k) * 2.0 / f64::from(self.cells);
            let corner = |dx: u32, dy: u32, z: f64| [at(x + dx) as f32, at(y + dy) as f32, z as f32];
            let (ll, lr, ur, ul) =
                (corner(0, 0, ll_z), corner(1, 0, lr_z), corner(1, 1, ur_z), corner(0, 1, ul_z));
            b.triangle([ll, lr, ur], 1);
            b.triangle([ur, ul, ll], 1);
            return;
        }
        let half = width / 2;
        let rise = f64::from(half) * 2.0 / f64::from(self.cells) * self.roughness;
        let deviate = |px: u32, py: u32| gauss(MOUNTAIN_NO + hash(px, py, self.size));
        let lower = (ll_z + lr_z) / 2.0 + rise * deviate(x + half, y);
        let right = (lr_z + ur_z) / 2.0 + rise * deviate(x + width, y + half);
        let upper = (ur_z + ul_z) / 2.0 + rise * deviate(x + half, y + width);
        let left = (ul_z + ll_z) / 2.0 + rise * deviate(x, y + half);
        let middle = (ll_z + lr_z + ur_z + ul_z) / 4.0 + SQRT_2 * rise * deviate(x + half, y + half);
        self.grow(b, half, [x, y], [ll_z, lower, middle, left]);
        self.grow(b, half, [x + half, y], [lower, lr_z, right, middle]);
        self.grow(b, half, [x + half, y + half], [middle, right, ur_z, upper]);
        self.grow(b, half, [x, y + half], [left, middle, upper, ul_z]);
    }
}

/// mountain.c's original `hash_rand` of grid point (a, b) at size c:
/// `((a << (23 − c)) + (b << (15 − c)) + (a << (7 − c))) & 0xffff`.
///
/// Above size 7 the last shift count is negative, which C leaves undefined; the
/// machines it runs on shift by the count modulo the word size, which puts the
/// term above the 16 bits kept, so it drops out.
fn hash(a: u32, b: u32, c: u32) -> u64 {
    let term = |v: u32, shift: u32| shift.checked_sub(c).map_or(0, |s| u64::from(v) << s);
    (term(a, 23) + term(b, 15) + term(a, 7)) & 0xffff
}

/// The SPD library's portable Gaussian deviate, `lib_gauss_rand` (Numerical
/// Recipes' `gasdev` by the polar method), drawn from the linear congruential
/// generator `i ← (28411 + 8121 i) mod 134456` seeded with `seed`.
fn gauss(seed: u64) -> f64 {
    const M: u64 = 134456;
    let next = |i: u64| (28411 + i * 8121) % M;
    let uniform = |i: u64| (i as f64 * 2.0) / M as f64 - 1.0;
    let mut i2 = seed;
    loop {
        let i1 = next(i2);
        i2 = next(i1);
        let (v1, v2) = (uniform(i1), uniform(i2));
        let r = v1 * v1 + v2 * v2;
        if r < 1.0 {
            return v1 * (-2.0 * r.ln() / r).sqrt();
        }
    }
}
