//! Any bytes: `BspFile::from_bytes` either refuses them or accepts a file whose tree
//! and grid every traversal, the statistics and `verify` handle without panicking or
//! hanging.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ropebsp::build::{CostModel, stats::CellStats, stats::TreeStats};
use ropebsp::file::BspFile;
use ropebsp::geom::Aabb;
use ropebsp::rays::random_rays;
use ropebsp::trace::mailbox::StampMailbox;
use ropebsp::trace::{NoCounters, grid, rope, stack};

fuzz_target!(|data: &[u8]| {
    let Ok(f) = BspFile::from_bytes(data) else { return };
    let b = Aabb::from(f.tree_record().bounds);
    let bounds = if b.is_empty() { Aabb::new(glam::Vec3::splat(-1.0), glam::Vec3::ONE) } else { b };
    let rays = random_rays(&bounds, 300, 1);
    if let Some(v) = f.tree() {
        for r in &rays {
            let c = &mut NoCounters;
            stack::closest(&v, r, c);
            stack::occluded(&v, r, c);
            let _ = rope::closest(&v, r, Some(0), c);
            let _ = rope::occluded(&v, r, None, c);
        }
        TreeStats::of_view(&v, v.geometry.len(), &CostModel::AUTO);
    }
    if let Some(g) = f.grid() {
        let mut stamps = StampMailbox::new(g.geometry.len());
        for r in &rays {
            let c = &mut NoCounters;
            grid::closest(&g, r, c);
            grid::occluded(&g, r, c);
            grid::closest_in(&g, r, &mut stamps, c);
        }
        CellStats::of_grid(&g);
    }
    let _ = f.verify();
});
