//! The textbook 3D-DDA of Amanatides and Woo (1987), plain: the entry cell by
//! `floor`, then `tMax`/`tDelta` stepping to the neighbour across whichever cell
//! plane comes first, until a hit lies within the current cell. A baseline beside
//! our 3D-DDA ([`crate::trace::grid`], method G of section 6) over the same
//! [`GridView`], to tell the cost of a step from the cost of our robustness.
//!
//! None of our robustness extras: one cell at a time (no neighbours tested where
//! two planes are crossed within rounding), `tMax` accumulated by adding `tDelta`
//! (rounding adds up along the ray), the cells on one side only of a cell plane a
//! ray lies in, and a stop at a hit at or before the cell's exit, which a
//! primitive of the next cell could tie. Over our grids, whose closed cells
//! reference every primitive whose box touches them, it still agrees with brute
//! force ray for ray on the SPD scenes and on the lattice's rays through cell
//! planes, edges and corners (tested); that is measured, not proved.

use crate::geom::{Aabb, Hit, Ray};
use crate::trace::{
    Counters, NoCounters, NoMailbox, Stats, TraceError, Traced, Tracer, prims_any, prims_closest,
};
use crate::view::GridView;
use glam::Vec3;

/// A grid traversed by the textbook 3D-DDA.
pub struct TextbookDda<'a>(pub GridView<'a>);

/// The walk's state, per axis as in the paper: the cell `X`, `stepX`, `tMaxX`,
/// `tDeltaX`.
struct Walk {
    cell: [i32; 3],
    step: [i32; 3],
    t_max: [f32; 3],
    t_delta: [f32; 3],
    /// The index one past the grid in the direction of `step` (`justOutX`).
    just_out: [i32; 3],
}

impl Walk {
    /// The entry cell (the origin's, or that of the point where the ray enters the
    /// grid's box), or `None` when the ray misses the box.
    fn new(g: &GridView<'_>, ray: &Ray) -> Option<Walk> {
        let h = g.header;
        if g.refs.is_empty() {
            return None;
        }
        let (t0, _) = Aabb::new(Vec3::from_array(h.min), Vec3::from_array(h.max)).clip(ray)?;
        let p = ray.at(t0);
        let mut w = Walk {
            cell: [0; 3],
            step: [0; 3],
            t_max: [f32::INFINITY; 3],
            t_delta: [0.0; 3],
            just_out: [0; 3],
        };
        for a in 0..3 {
            let n = h.resolution[a] as i32;
            let size = h.cell_size[a];
            let x = if size > 0.0 { ((p[a] - h.min[a]) / size).floor() as i32 } else { 0 };
            w.cell[a] = x.clamp(0, n - 1);
            let (d, inv) = (ray.dir[a], ray.inv_dir[a]);
            if d > 0.0 {
                w.step[a] = 1;
                w.just_out[a] = n;
                w.t_max[a] = (h.plane(a, w.cell[a] as u32 + 1) - ray.origin[a]) * inv;
                w.t_delta[a] = size * inv;
            } else if d < 0.0 {
                w.step[a] = -1;
                w.just_out[a] = -1;
                w.t_max[a] = (h.plane(a, w.cell[a] as u32) - ray.origin[a]) * inv;
                w.t_delta[a] = -size * inv;
            }
        }
        Some(w)
    }

    /// The current cell's index.
    #[inline(always)]
    fn index(&self, g: &GridView<'_>) -> usize {
        g.header.cell_index(self.cell.map(|i| i as u32))
    }

    /// Where the ray leaves the current cell.
    #[inline(always)]
    fn t_exit(&self) -> f32 {
        self.t_max[0].min(self.t_max[1]).min(self.t_max[2])
    }

    /// Steps to the next cell; `false` when the ray leaves the grid or its interval.
    #[inline(always)]
    fn advance<C: Counters>(&mut self, ray: &Ray, c: &mut C) -> bool {
        let t = &self.t_max;
        let a = if t[0] < t[1] {
            if t[0] < t[2] { 0 } else { 2 }
        } else if t[1] < t[2] {
            1
        } else {
            2
        };
        if self.t_max[a] >= ray.t_max {
            return false;
        }
        self.cell[a] += self.step[a];
        if self.cell[a] == self.just_out[a] {
            return false;
        }
        c.traversal_step();
        self.t_max[a] += self.t_delta[a];
        true
    }
}

/// The closest hit of `ray`, ties broken by the smaller primitive index.
pub fn closest<C: Counters>(g: &GridView<'_>, ray: &Ray, c: &mut C) -> Option<Hit> {
    let mut best = None;
    let mut w = Walk::new(g, ray)?;
    loop {
        c.leaf_visited();
        best = prims_closest(&g.geometry, g.cell_refs(w.index(g)), ray, best, &mut NoMailbox, c);
        if best.is_some_and(|h| h.t <= w.t_exit()) || !w.advance(ray, c) {
            return best;
        }
    }
}

/// Does anything block `ray` in its interval?
pub fn occluded<C: Counters>(g: &GridView<'_>, ray: &Ray, c: &mut C) -> bool {
    let Some(mut w) = Walk::new(g, ray) else { return false };
    loop {
        c.leaf_visited();
        if prims_any(&g.geometry, g.cell_refs(w.index(g)), ray, &mut NoMailbox, c) {
            return true;
        }
        if !w.advance(ray, c) {
            return false;
        }
    }
}

impl Tracer for TextbookDda<'_> {
    fn name(&self) -> &str {
        "textbook-dda"
    }
    fn closest(&self, ray: &Ray, _: Option<u32>, stats: Option<&mut Stats>) -> Result<Traced, TraceError> {
        Ok(Traced::without_leaves(match stats {
            Some(s) => closest(&self.0, ray, s),
            None => closest(&self.0, ray, &mut NoCounters),
        }))
    }
    fn occluded(&self, ray: &Ray, _: Option<u32>, stats: Option<&mut Stats>) -> Result<bool, TraceError> {
        Ok(match stats {
            Some(s) => occluded(&self.0, ray, s),
            None => occluded(&self.0, ray, &mut NoCounters),
        })
    }
}
