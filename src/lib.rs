//! Ray casting with axis-aligned BSP trees (kd-trees) and rope trees, after Havran,
//! Bittner and Žára, "Ray Tracing with Rope Trees".

pub mod aligned;
#[cfg(any(feature = "obvhs", feature = "embree"))]
pub mod baseline;
pub mod build;
pub mod check;
pub mod file;
pub mod geom;
pub mod layout;
pub mod measure;
pub mod rays;
pub mod render;
pub mod scene;
pub mod trace;
pub mod view;
