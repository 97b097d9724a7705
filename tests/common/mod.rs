//! Helpers shared by the integration tests.
#![allow(dead_code)]

use ropebsp::layout::Sphere;
use ropebsp::scene::{Scene, SceneBuilder};
use std::path::PathBuf;

/// The reference data folder `../shared` beside the checkout (or `$ROPEBSP_SHARED`).
///
/// When it is absent the calling test is skipped with a printed reason, unless
/// `ROPEBSP_REQUIRE_SHARED=1`, when the test fails.
pub fn shared_dir(test: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("ROPEBSP_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared"));
    if dir.join("spd").is_dir() {
        return Some(dir);
    }
    let reason = format!("{test}: skipped, reference data not found at {}", dir.display());
    if std::env::var("ROPEBSP_REQUIRE_SHARED").as_deref() == Ok("1") {
        panic!("{reason} and ROPEBSP_REQUIRE_SHARED=1");
    }
    eprintln!("{reason}");
    None
}

/// A lattice of unit-spaced triangles and spheres, so that splitting planes and
/// grid cell planes fall on coordinates that rays can hit exactly.
pub fn lattice() -> Scene {
    let mut b = SceneBuilder::default();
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
