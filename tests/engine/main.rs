//! The library's integration tests, one binary: every traversal against brute
//! force on real scenes, the `.bsp` file and its validation, the scene readers,
//! the builders, the renderer and the baselines. `common` holds the helpers they
//! share: finding `../shared`, the scene lists, the workloads, the agreement
//! assertion.

mod common;

mod agreement;
mod baseline;
mod check_catches;
mod file_bad;
mod file_golden;
mod file_grid;
mod file_roundtrip;
mod file_spec;
mod grid;
mod invariants;
mod nff;
mod obj;
mod overlap;
mod packets;
mod paper;
mod render;
mod robustness;
mod rope_trees;
mod sah_reference;
mod shared_scenes;
mod spd;
mod stack;
mod structures;
mod textbook_dda;
mod triangle_blocks;
