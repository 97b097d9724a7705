//! Any bytes: `BspFile::from_bytes` either refuses them or accepts a file whose tree
//! and grid every traversal, the statistics and `verify` handle without panicking or
//! hanging.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ropebsp::file::BspFile;
use ropebsp::geom::Aabb;
use ropebsp::rays::random_rays;

#[path = "../../tests/engine/common/exercise.rs"]
mod exercise;

fuzz_target!(|data: &[u8]| {
    let Ok(f) = BspFile::from_bytes(data) else { return };
    let b = Aabb::from(f.tree_record().bounds);
    let bounds = if b.is_empty() { Aabb::new(glam::Vec3::splat(-1.0), glam::Vec3::ONE) } else { b };
    exercise::exercise(&f, &random_rays(&bounds, 300, 1));
});
