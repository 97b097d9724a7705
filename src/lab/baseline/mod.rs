//! Baseline accelerators from other libraries over this crate's geometry, each
//! answering the same [`Tracer`](crate::Tracer) queries, so that benchmarks compare
//! like with like. Each also counts its ray–primitive tests (through the leaf
//! callbacks) and, where its traversal is ours to see into, its node visits.
//!
//! Every baseline intersects primitives with [`GeometryView::hit_before`] (closest
//! hits) and [`GeometryView::intersect`] (occlusion) on the caller's own [`Ray`](crate::Ray),
//! keeps the hit that comes first by `(t, prim)`, and so answers exactly as
//! [`crate::trace::brute::closest`] and [`crate::trace::brute::occluded`] do. Only the acceleration structure differs.
//! Embree is the exception: it tests triangles and spheres natively, as its users
//! run it, and agrees ties aside.
//!
//! The structures are built over primitive boxes padded by a few ulps, which keeps
//! their box tests conservative for rays grazing a box face or lying in a face plane
//! with a zero direction component. Rays are expected to have `t_min >= 0`: the
//! libraries cull boxes that lie wholly behind the origin.

#[cfg(feature = "embree")]
pub mod embree;
#[cfg(feature = "obvhs")]
pub mod obvhs;

use crate::geom::{Aabb, GeometryView, Hit};
use glam::Vec3;

/// Why a baseline could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BaselineError {
    /// A primitive's bounding box, or the box grown by a few ulps, has a NaN or
    /// infinite coordinate.
    #[error("primitive {0} has a non-finite bounding box (or one too large to pad)")]
    NonFiniteBounds(u32),
    /// The structure is deeper than the library's fixed traversal stack.
    #[error("the {name} is {depth} levels deep; its traversal stack holds {limit}")]
    TooDeep {
        /// The structure.
        name: &'static str,
        /// Its depth.
        depth: usize,
        /// The most its traversal handles.
        limit: usize,
    },
    /// The library reported an error.
    #[error("{library}: {message}")]
    Library {
        /// The library.
        library: &'static str,
        /// What it reported.
        message: String,
    },
}

/// The bounding box of primitive `id`, grown by about four ulps of its largest
/// coordinate or extent on every side.
pub(crate) fn padded_bounds(geometry: &GeometryView<'_>, id: u32) -> Result<Aabb, BaselineError> {
    pad(geometry.bounds(id)).ok_or(BaselineError::NonFiniteBounds(id))
}

/// `b` grown as in [`padded_bounds`], or `None` when `b` or the grown box is not
/// finite (an extent beyond `f32::MAX`).
pub(crate) fn pad(b: Aabb) -> Option<Aabb> {
    let scale = b.min.abs().max(b.max.abs()).max(b.extent()).max_element();
    let margin = Vec3::splat(scale * 4.0 * f32::EPSILON);
    let padded = Aabb::new(b.min - margin, b.max + margin);
    (padded.min.is_finite() && padded.max.is_finite()).then_some(padded)
}

/// Keeps `candidate` in `best` if it comes first; says whether it did.
#[inline(always)]
pub(crate) fn keep_first(best: &mut Option<Hit>, candidate: Hit) -> bool {
    let first = best.is_none_or(|b| candidate.before(&b));
    if first {
        *best = Some(candidate);
    }
    first
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pad_grows_and_rejects_non_finite() {
        let b = pad(Aabb::new(Vec3::ONE, Vec3::splat(2.0))).unwrap();
        assert!(b.min.cmplt(Vec3::ONE).all() && b.max.cmpgt(Vec3::splat(2.0)).all());
        assert!(pad(Aabb::new(Vec3::ZERO, Vec3::new(f32::NAN, 0.0, 0.0))).is_none());
        assert!(pad(Aabb::new(Vec3::ZERO, Vec3::INFINITY)).is_none());
    }
}
