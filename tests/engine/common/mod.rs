//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod agrees;

use ropebsp::geom::Ray;
use ropebsp::lab::check::Workload;
use ropebsp::layout::{Camera, Cone, Light, Material, Sphere};
use ropebsp::rays::{Rng, random_rays};
use ropebsp::scene::{DEFAULT_MATERIAL, Scene, SceneBuilder, load};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The reference data folder `../shared` beside the checkout (or `$ROPEBSP_SHARED`).
///
/// When it is absent the calling test is skipped with a printed reason, unless
/// `ROPEBSP_REQUIRE_SHARED=1`, when the test fails.
pub fn shared_dir(test: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("ROPEBSP_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared"));
    let missing: Vec<String> = ["spd", "models"]
        .iter()
        .map(|d| dir.join(d))
        .filter(|d| !d.is_dir())
        .map(|d| d.display().to_string())
        .collect();
    if missing.is_empty() {
        return Some(dir);
    }
    let reason = format!("{test}: skipped, reference data not found: {}", missing.join(", "));
    if std::env::var("ROPEBSP_REQUIRE_SHARED").as_deref() == Ok("1") {
        panic!("{reason} and ROPEBSP_REQUIRE_SHARED=1");
    }
    // Written to the process's stderr, not through `eprintln!`, which the test
    // harness captures and shows only for a test that fails.
    let _ = writeln!(std::io::stderr(), "{reason}");
    None
}

/// The agreement workload of `scene` (`Workload::new`), checked to exercise every
/// kind of ray: eye rays that hit, random rays, and the shadow rays, segments and
/// reflection rays of their hits, so that agreeing on it says something.
pub fn workload(scene: &Scene, size: u32, random: usize, seed: u64) -> Workload {
    let work = Workload::new(&scene.view(), size, random, seed);
    let eye_hits = work.eye.iter().filter(|(_, h)| h.is_some()).count();
    assert!(eye_hits > 0, "{}: no eye ray of {} hits", scene.name, work.eye.len());
    let kinds = [work.random.len(), work.shadow.len(), work.segment.len(), work.reflection.len()];
    assert!(!kinds.contains(&0), "{}: random, shadow, segment, reflection rays: {kinds:?}", scene.name);
    work
}

/// Of the occlusion rays of `work` (shadow rays and segments), how many the
/// oracle finds blocked, and how many there are.
pub fn blocked(work: &Workload) -> (usize, usize) {
    let rays = || work.shadow.iter().chain(&work.segment);
    (rays().filter(|r| r.2).count(), rays().count())
}

/// A lattice of unit-spaced triangles and spheres, so that splitting planes and
/// grid cell planes fall on coordinates that rays can hit exactly; one material.
pub fn lattice() -> Scene {
    let mut b = SceneBuilder::default();
    b.materials = vec![DEFAULT_MATERIAL];
    for x in 0..6 {
        for y in 0..6 {
            for z in 0..3 {
                let (fx, fy, fz) = (x as f32, y as f32, z as f32);
                if (x + y + z) % 3 == 0 {
                    b.sphere(Sphere { center: [fx + 0.5, fy + 0.5, fz + 0.5], radius: 0.5 }, 0);
                } else {
                    b.triangle([[fx, fy, fz], [fx + 1.0, fy, fz + 1.0], [fx, fy + 1.0, fz + 0.5]], 0);
                }
            }
        }
    }
    b.finish("lattice")
}

/// Two triangles, a square, a sphere and a cylinder, two materials, a light, a camera.
pub fn every_kind() -> Scene {
    let mut b = SceneBuilder::default();
    b.materials = vec![DEFAULT_MATERIAL, Material { color: [1.0, 0.2, 0.1], ..DEFAULT_MATERIAL }];
    b.triangle([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 0.0, 4.0]], 0);
    b.triangle([[4.0, 0.0, 0.0], [4.0, 0.0, 4.0], [0.0, 0.0, 4.0]], 0);
    b.polygon(&[[0.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 4.0, 4.0], [0.0, 0.0, 4.0]], 1);
    b.sphere(Sphere { center: [2.0, 1.0, 2.0], radius: 1.0 }, 1);
    b.cone(Cone { base: [3.0, 0.0, 1.0], base_radius: 0.5, apex: [3.0, 3.0, 1.0], apex_radius: 0.25 }, 0);
    b.lights = vec![Light { position: [5.0, 5.0, 5.0], color: [1.0; 3] }];
    b.camera = Some(Camera {
        from: [8.0, 6.0, 9.0],
        at: [2.0, 1.0, 2.0],
        up: [0.0, 1.0, 0.0],
        angle: 40.0,
        resolution: [64, 64],
    });
    b.background = [0.1, 0.2, 0.3];
    b.finish("golden")
}

/// The SPD scene `name` (balls, gears, …) from the reference data folder `dir`.
pub fn spd_scene(dir: &Path, name: &str) -> Scene {
    load(dir.join("spd").join(format!("{name}.nff")).to_str().unwrap()).unwrap()
}

/// `n` random rays about `scene` from `seed`, every third cut to a segment, and
/// 1,000 more from far outside, half pointing at the scene and half away.
pub fn mixed_rays(scene: &Scene, n: usize, seed: u64) -> Vec<Ray> {
    let mut rays = random_rays(&scene.bounds(), n, seed);
    let mut rng = Rng::new(5);
    for r in rays.iter_mut().step_by(3) {
        *r = Ray::segment(r.origin, r.dir, rng.range(0.0, 1.0), rng.range(1.0, 8.0));
    }
    let c = scene.bounds().center();
    for _ in 0..500 {
        let o = c + rng.unit_vector() * 100.0;
        rays.push(Ray::new(o, c - o + rng.unit_vector()));
        rays.push(Ray::new(o, o - c));
    }
    rays
}
