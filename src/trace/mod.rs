//! Ray traversal: every method answers the closest-hit and any-hit queries over a
//! borrowed view, generic over a [`Counters`] type and a [`Mailbox`].

pub mod brute;
mod counters;
pub mod grid;
pub mod mailbox;
pub mod rope;
pub mod stack;
mod tracer;

pub use counters::{Counters, NoCounters, Stats};
pub use grid::GridTracer;
pub use mailbox::{Mailbox, MailboxKind, Mailboxed, NoMailbox, TraverseMailbox};
pub use rope::{TraceError, Traced};
pub use tracer::{BruteTracer, RopeTracer, StackTracer, Tracer, Traverse};

use crate::geom::{GeometryView, Hit, Ray};
use crate::view::BspView;

/// Tests the primitives of `leaf` and returns the closer of `best` and their
/// closest hit. A hit beyond the leaf's exit is kept all the same: the primitive
/// reaches into a later cell, where the search will stop at it.
#[inline(always)]
pub(crate) fn leaf_closest<C: Counters, M: Mailbox>(
    bsp: &BspView<'_>,
    leaf: u32,
    ray: &Ray,
    best: Option<Hit>,
    mb: &mut M,
    c: &mut C,
) -> Option<Hit> {
    prims_closest(&bsp.geometry, bsp.leaf_refs(leaf), ray, best, mb, c)
}

/// Tests `prims` (those the mailbox has not seen for this ray) and returns the
/// closer of `best` and their closest hit.
#[inline(always)]
pub(crate) fn prims_closest<C: Counters, M: Mailbox>(
    geometry: &GeometryView<'_>,
    prims: &[u32],
    ray: &Ray,
    mut best: Option<Hit>,
    mb: &mut M,
    c: &mut C,
) -> Option<Hit> {
    for &prim in prims {
        if mb.seen(prim) {
            c.mailbox_hit();
            continue;
        }
        c.intersection_test();
        if let Some(hit) = geometry.hit_before(prim, ray, best) {
            best = Hit::closest(best, Some(hit));
        }
    }
    best
}

/// Does any of `prims` (those the mailbox has not seen) block the ray? A loop,
/// not `Iterator::any`, which the walks called out of line at every leaf.
#[inline(always)]
pub(crate) fn prims_any<C: Counters, M: Mailbox>(
    geometry: &GeometryView<'_>,
    prims: &[u32],
    ray: &Ray,
    mb: &mut M,
    c: &mut C,
) -> bool {
    for &prim in prims {
        if mb.seen(prim) {
            c.mailbox_hit();
            continue;
        }
        c.intersection_test();
        if geometry.intersect(prim, ray).is_some() {
            return true;
        }
    }
    false
}

/// Keeps a two-way choice in a walk a branch, where the compiler would make it a
/// conditional move: the processor predicts a branch and fetches the next node
/// ahead, while after a conditional move that load waits on the compare. An empty
/// `asm!` statement in one arm, which the compiler cannot move out of it.
#[inline(always)]
pub(crate) fn keep_branch() {
    #[cfg(any(target_arch = "x86_64", target_arch = "aarch64"))]
    // SAFETY: an empty statement, which reads and writes nothing.
    unsafe {
        std::arch::asm!("", options(nomem, nostack, preserves_flags));
    }
}

/// Can the search stop at a hit at `t` once the cell it is in has been left at
/// `t_exit`? Only when the hit is clearly before the exit: a hit on the exit face
/// itself may tie with a primitive of the next cell, and rounding may put a later
/// cell's hit a hair before the exit, so such hits wait for the next cell.
#[inline(always)]
pub(crate) fn near_enough(t: f32, t_exit: f32) -> bool {
    t < t_exit - t_exit.abs() * 1e-5
}
