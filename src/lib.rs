//! Ray casting with axis-aligned BSP trees (kd-trees) and rope trees, after Havran,
//! Bittner and Žára, "Ray Tracing with Rope Trees".

pub mod aligned;
#[cfg(any(feature = "obvhs", feature = "embree"))]
pub mod baseline;
pub mod geom;
pub mod layout;
pub mod scene;
pub mod trace;
pub mod build;
pub mod view;
pub mod rays;
pub mod check;
