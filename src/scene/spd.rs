//! Built-in generators of scenes from Eric Haines' Standard Procedural Databases
//! (SPD): the same objects, view, lights, background and surfaces as the NFF files
//! the SPD programs write at the same size.

use super::{Scene, SceneBuilder, SceneError};
use crate::layout::{Camera, Light, Material, Sphere};
use glam::DVec3;

/// A built-in scene generator.
#[derive(Clone, Copy, Debug)]
pub struct Generator {
    /// The name used in `spd:NAME:SIZE`.
    pub name: &'static str,
    /// What it makes, and how the size counts.
    pub about: &'static str,
    /// The size of the paper's scene, used when none is given.
    pub default_size: u32,
    /// The smallest size.
    pub min_size: u32,
    /// The largest size (about a million primitives).
    pub max_size: u32,
    make: fn(u32) -> SceneBuilder,
}

/// The generators, by name.
pub const GENERATORS: &[Generator] = &[
    Generator {
        name: "tetra",
        about: "Sierpinski tetrahedron of 4^size triangles",
        default_size: 6,
        min_size: 1,
        max_size: 10,
        make: tetra,
    },
    Generator {
        name: "balls",
        about: "sphereflake of (9^(size+1) - 1) / 8 spheres on a floor quad",
        default_size: 4,
        min_size: 0,
        max_size: 6,
        make: balls,
    },
];

/// Generates scene `name` at `size`, named `NAME-SIZE`.
pub fn generate(name: &str, size: u32) -> Result<Scene, SceneError> {
    let g = find(name)?;
    if !(g.min_size..=g.max_size).contains(&size) {
        return Err(SceneError::Spec(format!(
            "SPD generator '{name}' takes sizes {} to {}, not {size}",
            g.min_size, g.max_size
        )));
    }
    Ok((g.make)(size).finish(format!("{name}-{size}")))
}

/// The default size of generator `name`.
pub fn default_size(name: &str) -> Result<u32, SceneError> {
    find(name).map(|g| g.default_size)
}

pub(super) fn find(name: &str) -> Result<&'static Generator, SceneError> {
    GENERATORS
        .iter()
        .find(|g| g.name == name)
        .ok_or_else(|| SceneError::Spec(format!("unknown SPD generator '{name}'; known: {}", known())))
}

/// The generators with their sizes, for messages.
pub(super) fn known() -> String {
    let list: Vec<String> = GENERATORS
        .iter()
        .map(|g| {
            format!(
                "{} ({}; sizes {} to {}, default {})",
                g.name, g.about, g.min_size, g.max_size, g.default_size
            )
        })
        .collect();
    list.join(", ")
}

/// The background of every SPD scene.
const BACKGROUND: [f32; 3] = [0.078, 0.361, 0.753];

/// A builder with the SPD background and a view at 45 degrees, 512 × 512.
fn builder(from: [f32; 3], at: [f32; 3], up: [f32; 3], lights: &[[f32; 3]]) -> SceneBuilder {
    SceneBuilder {
        background: BACKGROUND,
        camera: Some(Camera { from, at, up, angle: 45.0, resolution: [512, 512] }),
        lights: lights.iter().map(|&position| Light { position, color: [1.0; 3] }).collect(),
        ..SceneBuilder::default()
    }
}

/// A matte surface (SPD's `Ks 0`, `Shine 100000`).
fn matte(color: [f32; 3], kd: f32, ior: f32) -> Material {
    Material { color, kd, ks: 0.0, shine: 100000.0, transmittance: 0.0, ior }
}

/// The Sierpinski tetrahedron in the cube `[-1, 1]³`: the tetrahedron with corners
/// A, B, C, D is replaced by four half-size copies, one at each corner, `size - 1`
/// times; each of the `4^(size-1)` small tetrahedra gives its four outward faces.
fn tetra(size: u32) -> SceneBuilder {
    let mut b = builder(
        [1.02285, -3.17715, -2.17451],
        [-0.004103, -0.004103, 0.216539],
        [-0.816497, -0.816497, 0.816497],
        &[[2.0, -18.0, -5.0]],
    );
    b.materials.push(matte([1.0, 0.2, 0.2], 1.0, 0.0));
    // The coordinates are dyadic fractions: exact in f32 at every size offered.
    let corners = [[-1.0, -1.0, 1.0], [1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0f32]];
    let edges = corners.map(|p| glam::Vec3::from_array(p) - glam::Vec3::from_array(corners[0]));
    fn split(b: &mut SceneBuilder, edges: &[glam::Vec3; 4], a: glam::Vec3, scale: f32, depth: u32) {
        if depth == 0 {
            let [a, bb, c, d] = edges.map(|e| (a + e * scale).to_array());
            for face in [[a, d, c], [bb, c, d], [c, bb, a], [d, a, bb]] {
                b.triangle(face, 0);
            }
            return;
        }
        // The copies at A, D, C, B, in the order the SPD program writes them.
        for k in [0, 3, 2, 1] {
            split(b, edges, a + edges[k] * (scale / 2.0), scale / 2.0, depth - 1);
        }
    }
    split(&mut b, &edges, glam::Vec3::from_array(corners[0]), 1.0, size - 1);
    b
}

/// The sphereflake: a sphere of radius 0.5 carries 9 spheres of a third of its
/// radius, each of those 9 more, `size` levels deep, on a 24 × 24 floor at z = −0.5.
///
/// A sphere's children lie around the axis `w` from its parent to it (the z axis
/// for the first sphere): three at 54.74° above the equator (the direction
/// (1, 1, 2) / √6) and six on it, at azimuths 45° and 15°, 75° plus multiples of
/// 120°. Azimuths are measured from the image of the x axis under the shortest
/// rotation taking the z axis to `w`; for `w = −z`, the half turn about y.
fn balls(size: u32) -> SceneBuilder {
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
