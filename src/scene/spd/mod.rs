//! Built-in generators of scenes from Eric Haines' Standard Procedural Databases
//! (SPD): the same objects, view, lights, background and surfaces as the NFF files
//! the SPD programs write at the same size.

mod balls;
mod gears;
mod mount;
mod rings;
mod tetra;
mod tree;

use super::{Scene, SceneBuilder, SceneError};
use crate::layout::{Camera, Light, Material};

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
        make: tetra::tetra,
    },
    Generator {
        name: "balls",
        about: "sphereflake of (9^(size+1) - 1) / 8 spheres on a floor quad",
        default_size: 4,
        min_size: 0,
        max_size: 6,
        make: balls::balls,
    },
    Generator {
        name: "gears",
        about: "size^3 gears of two 144-gon faces and 144 side quads each, on a floor quad",
        default_size: 4,
        min_size: 1,
        max_size: 19,
        make: gears::gears,
    },
    Generator {
        name: "mount",
        about: "fractal mountain of 2 * 4^size triangles with 4 glass spheres",
        default_size: 6,
        min_size: 0,
        max_size: 9,
        make: mount::mount,
    },
    Generator {
        name: "rings",
        about: "size (size+1) (2 size+1) / 6 rings of 30 cylinders and 30 spheres each, before a wall quad",
        default_size: 7,
        min_size: 1,
        max_size: 37,
        make: rings::rings,
    },
    Generator {
        name: "tree",
        about: "tree of 2^(size+1) - 1 truncated cones and as many spheres, on a field quad",
        default_size: 11,
        min_size: 0,
        max_size: 18,
        make: tree::tree,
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

/// `x` as the SPD programs write it: C's `%g`, six significant digits.
fn printed(x: f64) -> f32 {
    let text = format!("{x:.5e}");
    text.parse::<f64>().expect("Rust parses the floats it formats") as f32
}
