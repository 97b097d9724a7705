//! Any bytes: `BspFile::from_bytes` either refuses them or accepts a file that every
//! traversal, the statistics and `verify` handle without panicking or hanging.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ropebsp::build::{CostModel, stats::TreeStats};
use ropebsp::file::BspFile;
use ropebsp::geom::Aabb;
use ropebsp::rays::random_rays;
use ropebsp::trace::{NoCounters, rope, stack};

fuzz_target!(|data: &[u8]| {
    let Ok(f) = BspFile::from_bytes(data) else { return };
    let v = f.view();
    let bounds = if v.bounds.is_empty() { Aabb::new(glam::Vec3::splat(-1.0), glam::Vec3::ONE) } else { v.bounds };
    for r in random_rays(&bounds, 300, 1) {
        let c = &mut NoCounters;
        stack::closest(&v, &r, c);
        stack::occluded(&v, &r, c);
        let _ = rope::closest(&v, &r, Some(0), c);
        let _ = rope::occluded(&v, &r, None, c);
    }
    TreeStats::of_view(&v, v.geometry.len(), &CostModel::default());
    let _ = f.verify();
});
