//! `format/golden.bsp`: a small file of format 1.0 with every primitive kind and
//! rope trees, its tree one leaf; `format/golden-ropes.bsp`: the same scene in a
//! tree of 6 leaves with rope trees that share subtrees, format 1.2;
//! `format/golden-grid.bsp`: the same scene with a uniform grid and no tree,
//! format 1.1. They open, traverse to known hits, and today's writer still writes
//! them byte for byte (set `ROPEBSP_BLESS_GOLDEN=1` to rewrite them after a
//! deliberate format change, with a new version number).

use crate::common;

use glam::Vec3;
use ropebsp::build::grid::{self, Resolution};
use ropebsp::build::{CostModel, ropes::set_ropes, sah};
use ropebsp::file::{self, Contents};
use ropebsp::geom::{Hit, Ray};
use ropebsp::layout::{BuildRecord, ROPE_INDIRECT, Rope};
use ropebsp::trace::mailbox::StampMailbox;
use ropebsp::trace::{NoCounters, brute, grid as dda, rope, stack};
use ropebsp::view::{BspView, RopeMode};

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/format/golden.bsp");
const GOLDEN_ROPES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/format/golden-ropes.bsp");
const GOLDEN_GRID: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/format/golden-grid.bsp");

fn bytes() -> Vec<u8> {
    tree_bytes(sah::SahOptions { perfect_splits: false, cost: CostModel::PAPER, ..Default::default() })
}

/// The tree file of divided cells: T_i = 4 makes the automatic termination split.
fn ropes_bytes() -> Vec<u8> {
    let cost = CostModel { traversal: 1.0, intersection: 4.0, parent: 0.0 };
    tree_bytes(sah::SahOptions { cost, ..Default::default() })
}

fn tree_bytes(opts: sah::SahOptions) -> Vec<u8> {
    let scene = common::every_kind();
    let mut bsp = sah::build(&scene.geometry.view(), &opts);
    set_ropes(&mut bsp, RopeMode::Trees);
    let record = BuildRecord::sah(&opts, scene.len(), "ropebsp golden");
    file::to_bytes(&Contents::of_tree(scene.view(), &bsp, &record)).unwrap()
}

/// The grid file: 4 × 3 × 4 cells.
fn grid_bytes() -> Vec<u8> {
    let scene = common::every_kind();
    let grid = grid::build(&scene.geometry.view(), Resolution::Cells([4, 3, 4])).unwrap();
    let record = BuildRecord::grid(grid.header.resolution, None, scene.len(), "ropebsp golden");
    file::to_bytes(&Contents::of_grid(scene.view(), &grid, &record)).unwrap()
}

/// Rays and the hits brute force found for them when the file was made: (t, primitive).
fn known() -> Vec<(Ray, Option<(f32, u32)>)> {
    let r = |o: [f32; 3], d: [f32; 3]| Ray::new(Vec3::from(o), Vec3::from(d));
    vec![
        (r([2.0, 5.0, 2.0], [0.0, -1.0, 0.0]), Some((3.0, 3))),
        (r([1.0, 5.0, 3.5], [0.0, -1.0, 0.0]), Some((5.0, 1))),
        (r([1.0, 5.0, 1.0], [0.0, -1.0, 0.0]), Some((5.0, 0))),
        (r([5.0, 1.0, 2.0], [-1.0, 0.0, 0.0]), Some((2.0, 3))),
        (r([5.0, 3.5, 3.5], [-1.0, 0.0, 0.0]), Some((5.0, 2))),
        (r([5.0, 1.5, 1.0], [-1.0, 0.0, 0.0]), Some((1.625, 4))),
        (r([5.0, 5.0, 5.0], [1.0, 1.0, 1.0]), None),
        (r([8.0, 6.0, 9.0], [-6.0, -5.0, -7.0]), Some((0.9046537, 3))),
    ]
}

/// The file at `path`, opened and verified, after checking that it is what
/// `bytes` gives (or making it so, when blessing).
fn golden(path: &str, bytes: Vec<u8>) -> file::BspFile {
    if std::env::var("ROPEBSP_BLESS_GOLDEN").as_deref() == Ok("1") {
        std::fs::write(path, &bytes).unwrap();
    }
    assert!(std::fs::read(path).unwrap() == bytes, "{path} differs from what the writer writes");
    let f = file::open(path).unwrap();
    f.verify().unwrap();
    f
}

/// The tree's traversals find the known hits: brute force, the stack, rope trees.
fn traces_to_known_hits(v: &BspView<'_>) {
    for (ray, want) in known() {
        let want = want.map(|(t, prim)| Hit { t, prim });
        let c = &mut NoCounters;
        assert_eq!(brute::closest(&v.geometry, &ray, c), want, "brute force, {ray:?}");
        assert_eq!(stack::closest(v, &ray, c), want, "stack, {ray:?}");
        assert_eq!(rope::closest(v, &ray, None, c).unwrap().hit, want, "rope trees, {ray:?}");
        assert_eq!(rope::occluded(v, &ray, None, c).unwrap(), want.is_some(), "rope trees, any hit, {ray:?}");
    }
}

#[test]
fn golden_file_opens_and_traces_to_known_hits() {
    let f = golden(GOLDEN, bytes());
    assert_eq!((f.header().major, f.header().minor), (1, 0));
    assert!(f.grid().is_none());
    let v = f.tree().unwrap();
    assert_eq!(v.rope_mode, RopeMode::Trees);
    assert_eq!(v.geometry.len(), 5);
    assert_eq!(f.lights().len(), 1);
    assert_eq!(f.tree_record().background, [0.1, 0.2, 0.3]);
    assert_eq!(f.build_record().unwrap().tool_name(), "ropebsp golden");
    traces_to_known_hits(&v);
}

#[test]
fn golden_ropes_file_opens_and_traces_to_known_hits() {
    let f = golden(GOLDEN_ROPES, ropes_bytes());
    assert_eq!((f.header().major, f.header().minor), (1, 2));
    assert_eq!(f.header().flags, file::FLAG_SHARED_SUBTREES);
    let v = f.tree().unwrap();
    assert_eq!(
        (v.rope_mode, v.nodes.len(), v.leaves.len(), v.rope_nodes.len()),
        (RopeMode::Trees, 11, 6, 13)
    );
    let ropes = v.ropes.iter().flatten();
    assert!(ropes.clone().any(|r| r.0 & ROPE_INDIRECT != 0) && ropes.clone().any(|r| *r == Rope::NONE));
    traces_to_known_hits(&v);
}

#[test]
fn golden_grid_file_opens_and_traces_to_known_hits() {
    let f = golden(GOLDEN_GRID, grid_bytes());
    assert_eq!((f.header().major, f.header().minor), (1, 1));
    assert!(f.tree().is_none());
    let g = f.grid().unwrap();
    assert_eq!(g.header.resolution, [4, 3, 4]);
    assert_eq!(g.cell_start.len(), 4 * 3 * 4 + 1);
    assert_eq!(g.geometry.len(), 5);
    assert_eq!(f.tree_record().rope_mode, 0);
    assert_eq!(f.tree_record().background, [0.1, 0.2, 0.3]);
    let record = f.build_record().unwrap();
    assert_eq!((record.method_name(), record.tool_name()), ("grid", "ropebsp golden".to_string()));
    assert_eq!(record.grid_parameters(), Some(([4, 3, 4], None)));
    let mut stamps = StampMailbox::new(g.geometry.len());
    for (ray, want) in known() {
        let want = want.map(|(t, prim)| Hit { t, prim });
        let c = &mut NoCounters;
        assert_eq!(dda::closest(&g, &ray, c), want, "3D-DDA, {ray:?}");
        assert_eq!(dda::closest_in(&g, &ray, &mut stamps, c), want, "3D-DDA with mailbox, {ray:?}");
        assert_eq!(dda::occluded(&g, &ray, c), want.is_some(), "3D-DDA, any hit, {ray:?}");
    }
}
