//! What every accepted file must survive: every traversal of its tree and grid, their
//! statistics and `verify`, without a panic or a hang. Shared by `tests/file_bad.rs`
//! and the fuzz target `open_and_trace`.

use ropebsp::build::{CostModel, stats::CellStats, stats::TreeStats};
use ropebsp::file::BspFile;
use ropebsp::geom::Ray;
use ropebsp::trace::mailbox::StampMailbox;
use ropebsp::trace::{NoCounters, grid, rope, stack};

/// Traces `rays` through the file's tree and grid, answers ignored.
pub fn exercise(f: &BspFile, rays: &[Ray]) {
    if let Some(v) = f.tree() {
        for r in rays {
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
        for r in rays {
            let c = &mut NoCounters;
            grid::closest(&g, r, c);
            grid::occluded(&g, r, c);
            grid::closest_in(&g, r, &mut stamps, c);
        }
        CellStats::of_grid(&g);
    }
    let _ = f.verify();
}
