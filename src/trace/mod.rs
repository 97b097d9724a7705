//! Ray traversal: every method answers the closest-hit and any-hit queries over a
//! borrowed view, generic over a [`Counters`] type and a [`Mailbox`]; [`Tracer`]
//! is the one query every structure answers.

pub mod brute;
mod counters;
pub mod grid;
mod leaf;
pub mod mailbox;
pub mod packet;
pub mod rope;
pub mod stack;
pub(crate) mod tracer;

pub use counters::{Counters, NoCounters, Stats};
pub use mailbox::{Mailbox, MailboxKind, NoMailbox};
pub use tracer::{BruteTracer, Tracer};

use crate::geom::{GeometryView, Hit, Ray};
use crate::view::BspView;
use std::ops::Range;

/// Why a traversal could not answer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TraceError {
    /// The tree holds no ropes.
    #[error("the tree has no ropes")]
    NoRopes,
    /// The walk took more than `2 × leaves + 2` steps: the ropes are corrupt.
    #[error("rope traversal exceeded {limit} steps: the ropes do not describe the tree")]
    StepLimit {
        /// The bound that was reached.
        limit: usize,
    },
}

/// The closest hit of a rope traversal, the leaf where the ray terminated (the
/// leaf that holds the hit point), from which rays spawned at the hit can start,
/// and the leaf where it entered the scene, from which a ray beside it can start.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Traced {
    /// The closest hit, if any.
    pub hit: Option<Hit>,
    /// The terminating leaf, when the walk knows it.
    pub leaf: Option<u32>,
    /// The leaf the walk started in, when it walked.
    pub entry: Option<u32>,
}

impl Traced {
    /// The answer of a traversal that knows no leaves.
    pub fn without_leaves(hit: Option<Hit>) -> Traced {
        Traced { hit, leaf: None, entry: None }
    }
}

/// Tests the primitives of a leaf, its references `range`, and returns the
/// closer of `best` and their closest hit. A hit beyond the leaf's exit is kept
/// all the same: the primitive reaches into a later cell, where the search will
/// stop at it. Without a mailbox, where the tree has triangle blocks, the leaf's
/// triangles (the first of its references) are tested eight at a time, each
/// counted as one test; the other primitives one at a time.
#[inline(always)]
pub(crate) fn leaf_closest<C: Counters, M: Mailbox>(
    bsp: &BspView<'_>,
    range: Range<usize>,
    ray: &Ray,
    mut best: Option<Hit>,
    mb: &mut M,
    c: &mut C,
) -> Option<Hit> {
    let refs = &bsp.refs[range.clone()];
    if M::REMEMBERS || bsp.triangle_blocks.is_empty() {
        return prims_closest(&bsp.geometry, refs, ray, best, mb, c);
    }
    let n = triangle_refs(bsp, refs);
    if n > 0 {
        c.intersection_tests(n);
        let (blocks, triangles) = (bsp.triangle_blocks, bsp.geometry.triangles);
        best = leaf::closest(blocks, triangles, bsp.refs, range.start..range.start + n, ray, best);
    }
    prims_closest(&bsp.geometry, &refs[n..], ray, best, mb, c)
}

/// Does any primitive of a leaf, its references `range`, block the ray? Its
/// triangles as [`leaf_closest`] tests them, counted as the tests up to the first
/// that hits, as one at a time would count them.
#[inline(always)]
pub(crate) fn leaf_any<C: Counters, M: Mailbox>(
    bsp: &BspView<'_>,
    range: Range<usize>,
    ray: &Ray,
    mb: &mut M,
    c: &mut C,
) -> bool {
    let refs = &bsp.refs[range.clone()];
    if M::REMEMBERS || bsp.triangle_blocks.is_empty() {
        return prims_any(&bsp.geometry, refs, ray, mb, c);
    }
    let n = triangle_refs(bsp, refs);
    if n > 0 {
        let (blocks, triangles) = (bsp.triangle_blocks, bsp.geometry.triangles);
        if let Some(at) = leaf::first_hit(blocks, triangles, bsp.refs, ray, range.start..range.start + n) {
            c.intersection_tests(at + 1 - range.start);
            return true;
        }
        c.intersection_tests(n);
    }
    prims_any(&bsp.geometry, &refs[n..], ray, mb, c)
}

/// How many of a leaf's references, sorted, are triangles (which come first).
#[inline(always)]
fn triangle_refs(bsp: &BspView<'_>, refs: &[u32]) -> usize {
    let triangles = bsp.geometry.triangles.len();
    match refs.last() {
        Some(&last) if (last as usize) < triangles => refs.len(),
        _ => refs.partition_point(|&p| (p as usize) < triangles),
    }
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
