//! Ray traversal: every method answers the closest-hit and any-hit queries over a
//! borrowed view, generic over a [`Counters`] type.

pub mod brute;
mod counters;
pub mod rope;
pub mod stack;
mod tracer;

pub use counters::{Counters, NoCounters, Stats};
pub use rope::{TraceError, Traced};
pub use tracer::{BruteTracer, RopeTracer, StackTracer, Tracer, Traverse};

use crate::geom::{Hit, Ray};
use crate::view::BspView;

/// Tests the primitives of `leaf` and returns the closer of `best` and their
/// closest hit. A hit beyond the leaf's exit is kept all the same: the primitive
/// reaches into a later cell, where the search will stop at it.
#[inline(always)]
pub(crate) fn leaf_closest<C: Counters>(
    bsp: &BspView<'_>,
    leaf: u32,
    ray: &Ray,
    mut best: Option<Hit>,
    c: &mut C,
) -> Option<Hit> {
    for &prim in bsp.leaf_refs(leaf) {
        c.intersection_test();
        if let Some(t) = bsp.geometry.intersect(prim, ray) {
            best = Hit::closest(best, Some(Hit { t, prim }));
        }
    }
    best
}

/// Can the search stop at a hit at `t` once the cell it is in has been left at
/// `t_exit`? Only when the hit is clearly before the exit: a hit on the exit face
/// itself may tie with a primitive of the next cell, and rounding may put a later
/// cell's hit a hair before the exit, so such hits wait for the next cell.
#[inline(always)]
pub(crate) fn near_enough(t: f32, t_exit: f32) -> bool {
    t < t_exit - t_exit.abs() * 1e-5
}
