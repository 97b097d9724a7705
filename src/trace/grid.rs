//! The 3D-DDA of Amanatides and Woo over a uniform grid (method G): from the cell
//! where the ray enters, step to the neighbour across whichever cell plane the ray
//! crosses first.
//!
//! Robust as the BSP traversals are: the best hit is kept beyond the current
//! cell's exit, and the walk stops only when it is clearly before that exit
//! (`near_enough`). Where the ray passes within rounding of a cell edge or corner
//! (two planes crossed at nearly the same `t`), the cells it might pass through
//! instead are tested too; a ray lying in a cell plane (a zero direction component)
//! tests the cells on both sides; the entry cell on a moving axis is the one the
//! ray could be in first. Cells are closed, so every point of the ray lies in a
//! tested cell, and every primitive whose box holds it is referenced there.
//!
//! Each step moves one cell along one axis, never back, so a walk takes fewer than
//! `nx + ny + nz` steps, and a step budget of that size stops it in any case: over
//! a built grid or one that `file::open` accepted, it always ends.

use super::{Counters, Mailbox, NoMailbox, near_enough, prims_any, prims_closest};
use crate::geom::{Aabb, Hit, Ray};
use crate::layout::GridHeader;
use crate::view::GridView;
use glam::Vec3;

/// The closest hit of `ray`, ties broken by the smaller primitive index.
pub fn closest<C: Counters>(g: &GridView<'_>, ray: &Ray, c: &mut C) -> Option<Hit> {
    closest_in(g, ray, &mut NoMailbox, c)
}

/// [`closest`], each primitive tested at most once.
pub fn closest_in<C: Counters, M: Mailbox>(
    g: &GridView<'_>,
    ray: &Ray,
    mb: &mut M,
    c: &mut C,
) -> Option<Hit> {
    mb.begin();
    let mut best: Option<Hit> = None;
    let mut dda = Dda::new(g, ray)?;
    loop {
        dda.for_each_cell(|cell| {
            c.leaf_visited();
            best = prims_closest(&g.geometry, g.cell_refs(cell), ray, best, mb, c);
        });
        if best.is_some_and(|h| near_enough(h.t, dda.t_exit())) || !dda.advance(c) {
            return best;
        }
    }
}

/// Does anything block `ray` in its interval?
pub fn occluded<C: Counters>(g: &GridView<'_>, ray: &Ray, c: &mut C) -> bool {
    occluded_in(g, ray, &mut NoMailbox, c)
}

/// [`occluded`], each primitive tested at most once.
pub fn occluded_in<C: Counters, M: Mailbox>(g: &GridView<'_>, ray: &Ray, mb: &mut M, c: &mut C) -> bool {
    mb.begin();
    let Some(mut dda) = Dda::new(g, ray) else { return false };
    loop {
        let mut hit = false;
        dda.for_each_cell(|cell| {
            if !hit {
                c.leaf_visited();
                hit = prims_any(&g.geometry, g.cell_refs(cell), ray, mb, c);
            }
        });
        if hit {
            return true;
        }
        if !dda.advance(c) {
            return false;
        }
    }
}

/// The state of the walk.
struct Dda {
    header: GridHeader,
    /// The current cell.
    cell: [u32; 3],
    /// +1 or −1 on an axis the ray moves along, 0 on one it does not.
    step: [i32; 3],
    /// Where the ray crosses the next cell plane on each moving axis (∞ otherwise).
    t_next: [f32; 3],
    /// On an axis the ray does not move along: the cells it lies in (two when it
    /// lies in a cell plane).
    layers: [(u32, u32); 3],
    /// The end of the ray's interval inside the grid.
    t_end: f32,
    /// Origin and inverse direction.
    /// Arrays, not `Vec3`: indexing a `Vec3` by a run-time axis is a jump table.
    origin: [f32; 3],
    inv_dir: [f32; 3],
    /// Steps left: a walk crosses at most every cell plane once.
    steps_left: u32,
}

impl Dda {
    /// The entry cell, or `None` when the ray misses the grid or the grid is empty.
    fn new(g: &GridView<'_>, ray: &Ray) -> Option<Dda> {
        if g.refs.is_empty() {
            return None;
        }
        let h = g.header;
        let bounds = Aabb::new(Vec3::from_array(h.min), Vec3::from_array(h.max));
        let (t0, t1) = bounds.clip(ray)?;
        let entry = ray.at(t0).clamp(bounds.min, bounds.max);
        let tol = ray.rounding(t0);
        let end = if t1.is_finite() { ray.at(t1) } else { entry };
        let mut dda = Dda {
            header: h,
            cell: [0; 3],
            step: [0; 3],
            t_next: [f32::INFINITY; 3],
            layers: [(0, 0); 3],
            t_end: t1,
            origin: ray.origin.to_array(),
            inv_dir: ray.inv_dir.to_array(),
            steps_left: h.resolution.iter().sum::<u32>() + 3,
        };
        for a in 0..3 {
            let (lo, hi) = (entry[a] - tol[a], entry[a] + tol[a]);
            if !ray.inv_dir[a].is_finite() {
                // Not moving (or too little to cross a plane within the grid): every
                // cell it lies in, from entry to exit.
                let tol_end = ray.rounding(if t1.is_finite() { t1 } else { t0 });
                dda.layers[a] = h.cell_range(a, lo.min(end[a] - tol_end[a]), hi.max(end[a] + tol_end[a]));
            } else if ray.dir[a] > 0.0 {
                dda.step[a] = 1;
                dda.cell[a] = h.cell_range(a, lo, lo).0;
                dda.t_next[a] = dda.crossing(a);
            } else {
                dda.step[a] = -1;
                dda.cell[a] = h.cell_range(a, hi, hi).1;
                dda.t_next[a] = dda.crossing(a);
            }
        }
        Some(dda)
    }

    /// Where the ray leaves the current cell on moving axis `a`.
    #[inline(always)]
    fn crossing(&self, a: usize) -> f32 {
        let i = if self.step[a] > 0 { self.cell[a] + 1 } else { self.cell[a] };
        (self.header.plane(a, i) - self.origin[a]) * self.inv_dir[a]
    }

    /// The axis whose plane the ray crosses first.
    #[inline(always)]
    fn exit_axis(&self) -> usize {
        let t = &self.t_next;
        if t[0] <= t[1] && t[0] <= t[2] {
            0
        } else if t[1] <= t[2] {
            1
        } else {
            2
        }
    }

    /// Where the ray leaves the current cell.
    #[inline(always)]
    fn t_exit(&self) -> f32 {
        self.t_next[self.exit_axis()]
    }

    /// Calls `f` with the index of the current cell, of every cell the ray might
    /// pass through instead where it crosses two or three planes within rounding of
    /// each other (the next cell excepted: it comes next), and of their layers on
    /// the axes the ray does not move along.
    #[inline(always)]
    fn for_each_cell(&self, mut f: impl FnMut(usize)) {
        let exit = self.exit_axis();
        let t = self.t_next[exit];
        let near = t + t.abs() * (8.0 * f32::EPSILON);
        let ties: u32 = (0..3).filter(|&a| self.step[a] != 0 && self.t_next[a] <= near).map(|a| 1 << a).sum();
        let n = self.header.resolution;
        for mask in 0..8u32 {
            if mask & !ties != 0 || (mask != 0 && mask == 1 << exit) {
                continue;
            }
            let mut range = [(0u32, 0u32); 3];
            let mut inside = true;
            for a in 0..3 {
                range[a] = if self.step[a] == 0 {
                    self.layers[a]
                } else {
                    let i = self.cell[a] as i64 + if mask & (1 << a) != 0 { self.step[a] as i64 } else { 0 };
                    inside &= (0..n[a] as i64).contains(&i);
                    (i as u32, i as u32)
                };
            }
            if !inside {
                continue;
            }
            for k in range[2].0..=range[2].1 {
                for j in range[1].0..=range[1].1 {
                    for i in range[0].0..=range[0].1 {
                        f(self.header.cell_index([i, j, k]));
                    }
                }
            }
        }
    }

    /// Steps to the next cell; `false` when the ray leaves the grid or its interval.
    #[inline(always)]
    fn advance<C: Counters>(&mut self, c: &mut C) -> bool {
        let a = self.exit_axis();
        if self.t_next[a] >= self.t_end || self.steps_left == 0 {
            return false;
        }
        let next = self.cell[a] as i64 + self.step[a] as i64;
        if !(0..self.header.resolution[a] as i64).contains(&next) {
            return false;
        }
        c.traversal_step();
        self.steps_left -= 1;
        self.cell[a] = next as u32;
        self.t_next[a] = self.crossing(a);
        true
    }
}
