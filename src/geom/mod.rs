//! Geometry: rays, boxes, and the four primitive kinds with their closest-hit
//! intersection, geometric normal, bounding box and exact or conservative box-overlap test.
//!
//! The primitives live in flat per-kind arrays ([`Geometry`]) that share one global
//! index space: triangles first, then polygons, spheres and cones, so the range an
//! index falls in tells its kind.

mod aabb;
pub(crate) mod cone;
mod geometry;
pub mod overlap;
pub(crate) mod polygon;
mod ray;
pub(crate) mod sphere;
pub(crate) mod triangle;

pub use aabb::Aabb;
#[cfg(test)]
pub(crate) use aabb::tests as aabb_tests;
pub use cone::{cone_bounds, intersect_cone};
pub use geometry::{Geometry, GeometryView, PrimKind};
pub use polygon::{intersect_polygon, polygon_bounds};
pub use ray::{Hit, Ray, next_up};
pub use sphere::{intersect_sphere, sphere_bounds};
pub use triangle::{block_lane, intersect_triangle, triangle_bounds, triangle_edges};

/// Converts a stored `[f32; 3]` to a vector.
#[inline(always)]
pub fn v3(a: [f32; 3]) -> glam::Vec3 {
    glam::Vec3::from_array(a)
}
