//! Bad files are refused with the error that says what is wrong, and never make
//! `open`, traversal or the statistics panic or hang; a failed write leaves what
//! was there before. Trees and grids alike.

use ropebsp::build::grid::{self, Grid, Resolution};
use ropebsp::build::stats::TreeStats;
use ropebsp::build::{Bsp, CostModel, ropes::set_ropes, sah};
use ropebsp::file::{self, BspFile, Contents, FileError, Section, SectionKind};
use ropebsp::layout::{BuildRecord, GridHeader, Leaf, Node, PackedAabb, ROPE_INDIRECT, Rope, SectionEntry};
use ropebsp::rays::{Rng, random_rays};
use ropebsp::scene::{Scene, spd};
use ropebsp::trace::{Stats, grid as dda};
use ropebsp::view::{GridView, RopeMode};
use zerocopy::{FromBytes, IntoBytes};

#[path = "common/exercise.rs"]
mod exercise;

fn tetra() -> (Bsp, Scene) {
    let scene = spd::generate("tetra", 4).unwrap();
    let mut bsp = sah::build(&scene.geometry.view(), &sah::SahOptions::default());
    set_ropes(&mut bsp, RopeMode::Trees);
    (bsp, scene)
}

fn valid() -> Vec<u8> {
    let (bsp, scene) = tetra();
    file::to_bytes(&Contents::of_tree(
        scene.view(),
        &bsp,
        &BuildRecord::sah(&Default::default(), scene.len(), "test"),
    ))
    .unwrap()
}

fn golden() -> Vec<u8> {
    std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/format/golden.bsp")).unwrap()
}

fn golden_grid() -> Vec<u8> {
    std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/format/golden-grid.bsp")).unwrap()
}

/// A 4 × 4 × 4 grid over the tetrahedron.
fn tetra_grid() -> (Grid, Scene) {
    let scene = spd::generate("tetra", 4).unwrap();
    (grid::build(&scene.geometry.view(), Resolution::Cells([4, 4, 4])).unwrap(), scene)
}

fn valid_grid() -> Vec<u8> {
    let (grid, scene) = tetra_grid();
    let rec = BuildRecord::grid(grid.header.resolution, None, scene.len(), "test");
    file::to_bytes(&Contents::of_grid(scene.view(), &grid, &rec)).unwrap()
}

/// A file with the tetrahedron's rope-tree BSP and its grid.
fn tree_and_grid() -> Vec<u8> {
    let (bsp, scene) = tetra();
    let (grid, _) = tetra_grid();
    let rec = BuildRecord::sah(&Default::default(), scene.len(), "test").with_grid([4, 4, 4], None);
    file::to_bytes(&Contents {
        scene: scene.view(),
        tree: Some(&bsp),
        grid: Some(&grid),
        build: &rec,
        cleaned: false,
    })
    .unwrap()
}

/// The table entry of `kind` and the byte position of the entry.
fn entry(bytes: &[u8], kind: SectionKind) -> (SectionEntry, usize) {
    let n = u32::from_le_bytes(bytes[20..24].try_into().unwrap()) as usize;
    (0..n)
        .map(|i| 64 + 40 * i)
        .map(|at| (SectionEntry::read_from_bytes(&bytes[at..at + 40]).unwrap(), at))
        .find(|(e, _)| e.kind == kind.0)
        .unwrap()
}

/// Overwrites the `u32` at element `index` (of `size` bytes, at byte `field`) of section `kind`.
fn set_u32(bytes: &mut [u8], kind: SectionKind, index: usize, size: usize, field: usize, value: u32) {
    let at = entry(bytes, kind).0.offset as usize + index * size + field;
    bytes[at..at + 4].copy_from_slice(&value.to_le_bytes());
}

/// Overwrites the `f32` at element `index` (of `size` bytes, at byte `field`) of section `kind`.
fn set_f32(bytes: &mut [u8], kind: SectionKind, index: usize, size: usize, field: usize, value: f32) {
    set_u32(bytes, kind, index, size, field, value.to_bits());
}

/// The kind of section `kind` in the table set to `to`.
fn relabel(bytes: &[u8], kind: SectionKind, to: u32) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let at = entry(bytes, kind).1;
    b[at..at + 4].copy_from_slice(&to.to_le_bytes());
    b
}

/// `bytes` with section `kind` holding `count` elements `data` instead: appended at
/// the end of the file, its table entry moved last (sections come in table order).
fn replace_section(bytes: &[u8], kind: SectionKind, data: &[u8], count: u64) -> Vec<u8> {
    let n = u32::from_le_bytes(bytes[20..24].try_into().unwrap()) as usize;
    let table = 64..64 + 40 * n;
    let mut entries: Vec<SectionEntry> =
        bytes[table.clone()].chunks(40).map(|e| SectionEntry::read_from_bytes(e).unwrap()).collect();
    let i = entries.iter().position(|e| e.kind == kind.0).unwrap();
    let offset = bytes.len().next_multiple_of(64);
    let moved = SectionEntry { count, offset: offset as u64, length: data.len() as u64, ..entries.remove(i) };
    entries.push(moved);
    let mut b = bytes.to_vec();
    b.resize(offset, 0);
    b.extend_from_slice(data);
    b[table].copy_from_slice(entries.as_bytes());
    let length = b.len() as u64;
    b[24..32].copy_from_slice(&length.to_le_bytes());
    b
}

fn open(bytes: &[u8]) -> Result<BspFile, FileError> {
    BspFile::from_bytes(bytes)
}

/// The message of a [`FileError::BadValue`] in `section`, element `index`.
fn bad_value(result: Result<BspFile, FileError>, section: SectionKind, index: u64) -> String {
    match result {
        Err(FileError::BadValue { section: Section::Data(k), index: i, message })
            if k == section && i == index =>
        {
            message
        }
        other => panic!("expected a bad value in {} element {index}, got {:?}", section.name(), other.err()),
    }
}

/// The first interior node of the BSP tree, and the node count.
fn interior(bytes: &[u8]) -> (usize, usize) {
    let f = open(bytes).unwrap();
    let nodes = f.tree().unwrap().nodes;
    (nodes.iter().position(|n| !n.is_leaf()).unwrap(), nodes.len())
}

#[test]
fn truncated_files_are_refused() {
    for bytes in [valid(), valid_grid()] {
        truncated_file_is_refused(bytes);
    }
}

fn truncated_file_is_refused(bytes: Vec<u8>) {
    for cut in [0, 10, 63] {
        assert!(
            matches!(open(&bytes[..cut]), Err(FileError::Truncated { section: Section::Header, .. })),
            "{cut}"
        );
    }
    assert!(matches!(open(&bytes[..64 + 20]), Err(FileError::Truncated { section: Section::Table, .. })));
    let f = open(&bytes).unwrap();
    for e in f.sections() {
        for cut in [e.offset as usize, (e.offset + e.length) as usize - 1] {
            match open(&bytes[..cut]) {
                Err(FileError::Truncated { section: Section::Data(k), needed, available }) => {
                    assert_eq!(k.0, e.kind);
                    assert!(needed > available && available == cut as u64);
                }
                other => panic!("cut at {cut}: {:?}", other.err()),
            }
        }
    }
    // One byte too many is refused too: the header gives the length.
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(matches!(open(&longer), Err(FileError::BadValue { section: Section::Header, .. })));
}

#[test]
fn header_errors() {
    let bytes = valid();
    let mut b = bytes.clone();
    b[0] = b'X';
    assert!(matches!(open(&b), Err(FileError::Magic { .. })));
    let mut b = bytes.clone();
    b[8..10].copy_from_slice(&2u16.to_le_bytes());
    assert!(matches!(open(&b), Err(FileError::Version { expected: 1, found: 2 })));
    let mut b = bytes.clone();
    b[10..12].copy_from_slice(&7u16.to_le_bytes());
    assert!(open(&b).is_ok(), "a newer minor version is read");
    let mut b = bytes.clone();
    b[12..16].copy_from_slice(&0x0102_0304u32.to_be_bytes());
    assert!(matches!(open(&b), Err(FileError::Endian { found: 0x0403_0201 })));
    let mut b = bytes.clone();
    b[16..20].copy_from_slice(&1u32.to_le_bytes());
    assert!(open(&b).is_ok(), "an unknown optional flag is ignored");
    b[16..20].copy_from_slice(&(1u32 << 18).to_le_bytes());
    assert!(matches!(open(&b), Err(FileError::Flags { .. })));
    // The required flags this reader knows: rope trees that share subtrees, and
    // inline leaves, which a tree with ropes and leaf records cannot have.
    b[16..20].copy_from_slice(&file::FLAG_SHARED_SUBTREES.to_le_bytes());
    assert!(open(&b).is_ok(), "a known required flag is read");
    b[16..20].copy_from_slice(&file::FLAG_INLINE_LEAVES.to_le_bytes());
    let e = open(&b).err().expect("refused").to_string();
    assert!(e.contains("leaves section (kind 3)") && e.contains("but the leaves are inline"), "{e}");
}

#[test]
fn table_errors() {
    let bytes = valid();
    let (e, at) = entry(&bytes, SectionKind::NODES);
    let mut b = bytes.clone();
    b[at + 16..at + 24].copy_from_slice(&(1u64 << 40).to_le_bytes());
    assert!(matches!(open(&b), Err(FileError::Truncated { section: Section::Data(SectionKind::NODES), .. })));
    let mut b = bytes.clone();
    b[at + 16..at + 24].copy_from_slice(&(e.offset + 8).to_le_bytes());
    assert!(matches!(
        open(&b),
        Err(FileError::Misaligned { section: Section::Data(SectionKind::NODES), offset }) if offset == e.offset + 8
    ));
    let mut b = bytes.clone();
    b[at + 4..at + 8].copy_from_slice(&12u32.to_le_bytes());
    assert!(matches!(open(&b), Err(FileError::ElementSize { expected: 8, found: 12, .. })));
    let mut b = bytes.clone();
    b[at + 8..at + 16].copy_from_slice(&(e.count + 1).to_le_bytes());
    assert!(matches!(open(&b), Err(FileError::BadValue { section: Section::Table, .. })));
    // A kind this version does not know is skipped.
    let (_, lights) = entry(&bytes, SectionKind::LIGHTS);
    let mut b = bytes.clone();
    b[lights..lights + 4].copy_from_slice(&99u32.to_le_bytes());
    let f = open(&b).unwrap();
    assert!(f.lights().is_empty());
    assert!(f.sections().any(|e| e.kind == 99));
    // The same kind twice: the leaf boxes relabelled as lights (both 24 bytes each).
    let (_, boxes) = entry(&bytes, SectionKind::LEAF_BOXES);
    let mut b = bytes.clone();
    b[boxes..boxes + 4].copy_from_slice(&SectionKind::LIGHTS.0.to_le_bytes());
    assert!(matches!(open(&b), Err(FileError::Duplicate { section: Section::Data(SectionKind::LIGHTS) })));
}

#[test]
fn tree_errors() {
    let bytes = valid();
    let (i, n) = interior(&bytes);
    let node_size = size_of::<Node>();
    let nodes = SectionKind::NODES;
    // A second child past the end.
    let mut b = bytes.clone();
    set_u32(&mut b, nodes, i, node_size, 4, ((n as u32 + 5) << 2) | 1);
    assert!(matches!(
        open(&b),
        Err(FileError::BadIndex { section: Section::Data(SectionKind::NODES), index, limit, .. }) if index == i as u64 && limit == n as u64
    ));
    // A second child pointing back at its parent: a cycle.
    let mut b = bytes.clone();
    set_u32(&mut b, nodes, i, node_size, 4, (i as u32) << 2);
    assert!(
        matches!(open(&b), Err(FileError::BadValue { section: Section::Data(SectionKind::NODES), index, .. }) if index == i as u64)
    );
    // A second child forward but not where depth-first order puts it.
    let f = open(&bytes).unwrap();
    let above = f.tree().unwrap().nodes[i].index();
    let mut b = bytes.clone();
    set_u32(&mut b, nodes, i, node_size, 4, ((above + 1) << 2) | f.tree().unwrap().nodes[i].axis() as u32);
    assert!(matches!(open(&b), Err(FileError::BadValue { section: Section::Data(SectionKind::NODES), .. })));
    // A NaN split.
    let mut b = bytes.clone();
    set_u32(&mut b, nodes, i, node_size, 0, f32::NAN.to_bits());
    assert!(matches!(open(&b), Err(FileError::BadValue { section: Section::Data(SectionKind::NODES), .. })));
    // A leaf index past the leaves.
    let leaf = f.tree().unwrap().nodes.iter().position(|n| n.is_leaf()).unwrap();
    let mut b = bytes.clone();
    set_u32(&mut b, nodes, leaf, node_size, 4, ((f.tree().unwrap().leaves.len() as u32) << 2) | 3);
    assert!(matches!(open(&b), Err(FileError::BadIndex { section: Section::Data(SectionKind::NODES), .. })));
    // A leaf range past the references.
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::LEAVES, 0, 8, 4, f.tree().unwrap().refs.len() as u32 + 1);
    assert!(matches!(open(&b), Err(FileError::BadIndex { section: Section::Data(SectionKind::LEAVES), .. })));
    // A reference past the primitives.
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::REFS, 3, 4, 0, f.tree().unwrap().geometry.len() as u32);
    assert!(matches!(
        open(&b),
        Err(FileError::BadIndex { section: Section::Data(SectionKind::REFS), index: 3, .. })
    ));
}

/// The 65,536-triangle tetrahedron's rope-tree BSP, and its file: large enough
/// for the node checks to run in parallel.
fn large() -> (Scene, Bsp, Vec<u8>) {
    let scene = spd::generate("tetra", 8).unwrap();
    let mut bsp = sah::build(&scene.geometry.view(), &sah::SahOptions::default());
    set_ropes(&mut bsp, RopeMode::Trees);
    let rec = BuildRecord::sah(&Default::default(), scene.len(), "test");
    let bytes = file::to_bytes(&Contents::of_tree(scene.view(), &bsp, &rec)).unwrap();
    (scene, bsp, bytes)
}

/// The BSP nodes of a large tree are checked subtree by subtree in parallel: an
/// error in either subtree of the root is found, and of two the first in order.
#[test]
fn large_tree_errors() {
    let (_, bsp, bytes) = large();
    let nodes = &bsp.nodes;
    let kind = SectionKind::NODES;
    let second = nodes[0].index() as usize;
    assert!(second > 1 << 15 && nodes.len() - second > 1 << 15, "subtrees too small to check in parallel");
    let interior_from = |i: usize| (i..nodes.len()).find(|&k| !nodes[k].is_leaf()).unwrap();
    let (left, right) = (interior_from(second / 2), interior_from(second + (nodes.len() - second) / 2));
    for i in [left, right] {
        let mut b = bytes.clone();
        set_f32(&mut b, kind, i, 8, 0, f32::NAN);
        assert!(bad_value(open(&b), kind, i as u64).contains("split NaN"));
        // A second child forward, but not where its sibling's subtree ends.
        let mut b = bytes.clone();
        set_u32(&mut b, kind, i, 8, 4, ((nodes[i].index() + 2) << 2) | nodes[i].axis() as u32);
        assert!(bad_value(open(&b), kind, i as u64).contains("depth-first order"));
    }
    let mut b = bytes.clone();
    set_f32(&mut b, kind, right, 8, 0, f32::NAN);
    set_f32(&mut b, kind, left, 8, 0, f32::NAN);
    bad_value(open(&b), kind, left as u64);
}

/// The rope-tree nodes are checked in blocks, in parallel: an error anywhere,
/// in the first block, the last one or across a block's edge, is found and named,
/// and of two errors the first in order. Trees that share subtrees (a second child
/// anywhere after the first) are valid: a descent needs no depth-first order.
#[test]
fn rope_forest_errors() {
    let (scene, bsp, bytes) = large();
    let forest = &bsp.rope_nodes;
    let n = forest.len();
    assert!(n > 2 << 16, "{n} rope-tree nodes: too few for blocks in parallel");
    let kind = SectionKind::ROPE_NODES;
    let interior_from = |i: usize| (i..n).find(|&k| !forest[k].is_leaf()).unwrap();
    let last_interior = (0..n).rev().find(|&k| !forest[k].is_leaf()).unwrap();
    let at = [interior_from(0), interior_from((1 << 16) - 2), interior_from(n / 2), last_interior];
    for &i in &at {
        let mut b = bytes.clone();
        set_f32(&mut b, kind, i, 8, 0, f32::NAN);
        assert!(bad_value(open(&b), kind, i as u64).contains("split NaN"));
        // A second child back at its first child, and one past the end.
        let axis = forest[i].axis() as u32;
        let mut b = bytes.clone();
        set_u32(&mut b, kind, i, 8, 4, ((i as u32 + 1) << 2) | axis);
        assert!(bad_value(open(&b), kind, i as u64).contains("does not come after"));
        let mut b = bytes.clone();
        set_u32(&mut b, kind, i, 8, 4, ((n as u32) << 2) | axis);
        assert!(matches!(
            open(&b),
            Err(FileError::BadIndex { section: Section::Data(k), index, limit, .. })
                if k == kind && index == i as u64 && limit == n as u64
        ));
    }
    // Of two errors, the first.
    let mut b = bytes.clone();
    set_f32(&mut b, kind, at[3], 8, 0, f32::INFINITY);
    set_f32(&mut b, kind, at[1], 8, 0, f32::INFINITY);
    bad_value(open(&b), kind, at[1] as u64);
    // Every second child moved to the node after next: trees that share all but
    // their first node. Valid, and traversal and statistics finish.
    let mut b = bytes.clone();
    for i in (0..n - 2).filter(|&i| !forest[i].is_leaf()) {
        set_u32(&mut b, kind, i, 8, 4, ((i as u32 + 2) << 2) | forest[i].axis() as u32);
    }
    let rays = random_rays(&scene.bounds(), 200, 5);
    assert!(exercise(&b, &rays), "shared subtrees refused");
    let shared = open(&b).unwrap();
    let stats = TreeStats::of_view(&shared.tree().unwrap(), scene.len(), &CostModel::AUTO);
    assert!(stats.rope_tree_interior > 0);
}

#[test]
fn rope_errors() {
    let bytes = valid();
    let f = open(&bytes).unwrap();
    let leaves = f.tree().unwrap().leaves.len() as u32;
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::ROPES, 1, 24, 8, leaves);
    assert!(matches!(
        open(&b),
        Err(FileError::BadIndex { section: Section::Data(SectionKind::ROPES), index: 8, .. })
    ));
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::ROPES, 0, 24, 0, (1 << 31) | f.tree().unwrap().rope_nodes.len() as u32);
    assert!(matches!(open(&b), Err(FileError::BadIndex { section: Section::Data(SectionKind::ROPES), .. })));
    // A rope-tree leaf past the BSP leaves.
    let leaf = f.tree().unwrap().rope_nodes.iter().position(|n| n.is_leaf()).unwrap();
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::ROPE_NODES, leaf, 8, 4, (leaves << 2) | 3);
    assert!(matches!(
        open(&b),
        Err(FileError::BadIndex { section: Section::Data(SectionKind::ROPE_NODES), .. })
    ));
    // A rope mode the file's arrays do not fit.
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::TREE, 0, 40, 24, 1);
    assert!(matches!(
        open(&b),
        Err(FileError::BadValue { section: Section::Data(SectionKind::ROPE_NODES), .. })
    ));
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::TREE, 0, 40, 24, 3);
    assert!(matches!(open(&b), Err(FileError::BadValue { section: Section::Data(SectionKind::TREE), .. })));
}

#[test]
fn polygon_and_material_errors() {
    let bytes = golden();
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::POLYGONS, 0, 24, 20, 2);
    assert!(matches!(
        open(&b),
        Err(FileError::BadValue { section: Section::Data(SectionKind::POLYGONS), .. })
    ));
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::POLYGONS, 0, 24, 16, 1);
    assert!(matches!(
        open(&b),
        Err(FileError::BadIndex { section: Section::Data(SectionKind::POLYGONS), .. })
    ));
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::MATERIAL_OF, 2, 4, 0, 2);
    assert!(matches!(
        open(&b),
        Err(FileError::BadIndex {
            section: Section::Data(SectionKind::MATERIAL_OF),
            index: 2,
            value: 2,
            limit: 2
        })
    ));
}

#[test]
fn flipped_bytes_fail_verify() {
    let bytes = valid();
    let (tri, _) = entry(&bytes, SectionKind::TRIANGLES);
    let mut b = bytes.clone();
    b[tri.offset as usize + 5] ^= 0x10;
    let f = open(&b).unwrap();
    assert!(matches!(
        f.verify(),
        Err(FileError::Checksum { section: Section::Data(SectionKind::TRIANGLES), .. })
    ));
    let mut b = bytes.clone();
    b[40] ^= 1;
    assert!(matches!(open(&b).unwrap().verify(), Err(FileError::Checksum { section: Section::Header, .. })));
    open(&bytes).unwrap().verify().unwrap();
}

#[test]
fn writer_refuses_what_open_would() {
    let (bsp, mut scene) = tetra();
    let rec = BuildRecord::sah(&Default::default(), scene.len(), "test");
    // A chain one deeper than the stack traversal supports.
    let depth = ropebsp::layout::MAX_DEPTH + 1;
    let mut nodes = Vec::new();
    for d in 0..depth as u32 {
        nodes.push(Node::interior(0, 0.5, 2 * d + 2));
        nodes.push(Node::leaf(d));
    }
    nodes.push(Node::leaf(depth as u32));
    let deep =
        Bsp { nodes: nodes.into(), leaves: vec![Default::default(); depth + 1].into(), ..Default::default() };
    assert!(matches!(
        file::to_bytes(&Contents::of_tree(scene.view(), &deep, &rec)),
        Err(FileError::BadValue { section: Section::Data(SectionKind::NODES), .. })
    ));
    scene.material_of[0] = scene.materials.len() as u32;
    assert!(matches!(
        file::to_bytes(&Contents::of_tree(scene.view(), &bsp, &rec)),
        Err(FileError::BadIndex { .. })
    ));
}

/// The tetrahedron's tree without ropes, as written: format 1.4, its leaves inline.
fn bare() -> Vec<u8> {
    let (mut bsp, scene) = tetra();
    set_ropes(&mut bsp, RopeMode::None);
    file::to_bytes(&Contents::of_tree(
        scene.view(),
        &bsp,
        &BuildRecord::sah(&Default::default(), scene.len(), "test"),
    ))
    .unwrap()
}

#[test]
fn inline_leaves_are_checked_like_leaf_records() {
    let bytes = bare();
    let f = open(&bytes).unwrap();
    let (header, tree) = (f.header(), f.tree().unwrap());
    assert_eq!((header.minor, header.flags & file::FLAG_INLINE_LEAVES), (4, file::FLAG_INLINE_LEAVES));
    assert!(tree.leaves.is_empty() && f.sections().all(|e| e.kind != SectionKind::LEAVES.0));
    assert!(exercise(&bytes, &random_rays(&tetra().1.bounds(), 200, 7)));
    let refs = tree.refs.len() as u32;
    let leaf = tree.nodes.iter().position(|n| n.is_leaf() && n.inline_count() > 0).unwrap();
    let count = tree.nodes[leaf].inline_count();
    // A range past the references: by its count, or by its first reference.
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::NODES, leaf, 8, 0, refs + 1);
    assert!(matches!(
        open(&b),
        Err(FileError::BadIndex { section: Section::Data(SectionKind::NODES), index, value, limit })
            if index == leaf as u64 && value > limit - 1 && limit == refs as u64 + 1
    ));
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::NODES, leaf, 8, 4, ((refs - count + 1) << 2) | 3);
    assert!(matches!(open(&b), Err(FileError::BadIndex { section: Section::Data(SectionKind::NODES), .. })));
    // Without the flag, the ranges are leaf indices, and there are no leaf records.
    let mut b = bytes.clone();
    let flags = header.flags & !file::FLAG_INLINE_LEAVES;
    b[16..20].copy_from_slice(&flags.to_le_bytes());
    assert!(matches!(open(&b), Err(FileError::BadIndex { section: Section::Data(SectionKind::NODES), .. })));
    // The flag on a file with ropes, or with no tree.
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::TREE, 0, 40, 24, 1);
    let e = open(&b).err().expect("refused").to_string();
    assert!(e.contains("inline leaves, but rope mode Ropes"), "{e}");
    let mut b = valid_grid();
    b[16..20].copy_from_slice(&file::FLAG_INLINE_LEAVES.to_le_bytes());
    let e = open(&b).err().expect("refused").to_string();
    assert!(e.contains("inline leaves, but no tree"), "{e}");
}

/// Opens `bytes`; if they are accepted, runs every traversal of the tree and of
/// the grid, the statistics and `verify` on them, none of which may panic.
fn exercise(bytes: &[u8], rays: &[ropebsp::geom::Ray]) -> bool {
    let Ok(f) = open(bytes) else { return false };
    exercise::exercise(&f, rays);
    true
}

#[test]
fn random_mutations_never_panic() {
    let (bsp, scene) = tetra();
    let rays = random_rays(&scene.bounds(), 300, 3);
    let rec = BuildRecord::sah(&Default::default(), scene.len(), "test");
    let mut plain = bsp.clone();
    set_ropes(&mut plain, RopeMode::Ropes);
    let files = [
        valid(),
        file::to_bytes(&Contents::of_tree(scene.view(), &plain, &rec)).unwrap(),
        bare(),
        golden(),
        valid_grid(),
        tree_and_grid(),
        golden_grid(),
    ];
    let mut rng = Rng::new(2024);
    let (mut accepted, mut tries) = ([0; 7], 0);
    for i in 0..3000 {
        let mut b = files[i % files.len()].clone();
        match rng.next_u64() % 4 {
            0 => b.truncate((rng.next_u64() % b.len() as u64) as usize),
            1 => {
                let at = (rng.next_u64() % b.len() as u64) as usize;
                b[at] ^= 1 << (rng.next_u64() % 8);
            }
            2 => {
                // A random small or extreme word at a 4-byte boundary.
                let at = (rng.next_u64() % (b.len() as u64 / 4)) as usize * 4;
                let v = [0, 1, 2, 3, u32::MAX, 1 << 31, (rng.next_u64() % 64) as u32, rng.next_u64() as u32];
                b[at..at + 4].copy_from_slice(v[(rng.next_u64() % 8) as usize].as_bytes());
            }
            _ => {
                for _ in 0..8 {
                    let at = (rng.next_u64() % b.len() as u64) as usize;
                    b[at] = rng.next_u64() as u8;
                }
            }
        }
        tries += 1;
        accepted[i % files.len()] += usize::from(exercise(&b, &rays));
    }
    println!("{accepted:?} of {tries} mutated files accepted and traced, by original");
    assert!(
        accepted.iter().all(|&n| n > 50),
        "the mutations should mostly hit data that traversal tolerates: {accepted:?}"
    );
}

#[test]
fn grid_header_errors() {
    let bytes = valid_grid();
    let header = SectionKind::GRID_HEADER;
    let size = size_of::<GridHeader>();
    let (min, max, res, cell) = (0, 12, 24, 36);
    let with = |field: usize, value: u32| {
        let mut b = bytes.clone();
        set_u32(&mut b, header, 0, size, field, value);
        open(&b)
    };
    assert!(bad_value(with(res + 4, 0), header, 0).contains("at least one cell"));
    // 1024 × 4 × 4 cells: the cell starts no longer fit, but the header is checked first.
    let too_many = {
        let mut b = bytes.clone();
        for (a, n) in [1024u32, 1024, 256].into_iter().enumerate() {
            set_u32(&mut b, header, 0, size, res + 4 * a, n);
        }
        open(&b)
    };
    assert!(bad_value(too_many, header, 0).contains("more than 134217728 cells"));
    // So many that their number overflows 64 bits.
    let mut b = bytes.clone();
    for a in 0..3 {
        set_u32(&mut b, header, 0, size, res + 4 * a, u32::MAX);
    }
    assert!(bad_value(open(&b), header, 0).contains("more than 134217728 cells"));
    for (field, value) in [(min, f32::NAN), (max + 4, f32::INFINITY), (min + 8, f32::NEG_INFINITY)] {
        assert!(bad_value(with(field, value.to_bits()), header, 0).contains("not finite and ordered"));
    }
    // min above max.
    let f = open(&bytes).unwrap();
    let h = f.grid().unwrap().header;
    assert!(bad_value(with(min, (h.max[0] + 1.0).to_bits()), header, 0).contains("not finite and ordered"));
    // A cell size one ulp off, not finite, and NaN.
    let off = f32::from_bits(h.cell_size[1].to_bits() + 1);
    assert!(bad_value(with(cell + 4, off.to_bits()), header, 0).contains("the box and the resolution give"));
    assert!(bad_value(with(cell, f32::INFINITY.to_bits()), header, 0).contains("not finite"));
    assert!(bad_value(with(cell + 8, f32::NAN.to_bits()), header, 0).contains("not finite"));
    // A box whose cell size overflows f32.
    let mut b = bytes.clone();
    set_f32(&mut b, header, 0, size, min, -3e38);
    set_f32(&mut b, header, 0, size, max, 3e38);
    set_f32(&mut b, header, 0, size, cell, f32::INFINITY);
    assert!(bad_value(open(&b), header, 0).contains("not finite"));
    // A flat axis with four cells (of size zero).
    let mut b = bytes.clone();
    set_f32(&mut b, header, 0, size, max + 8, h.min[2]);
    set_f32(&mut b, header, 0, size, cell + 8, 0.0);
    assert!(bad_value(open(&b), header, 0).contains("flat"));
}

#[test]
fn grid_cell_errors() {
    let bytes = valid_grid();
    let f = open(&bytes).unwrap();
    let g = f.grid().unwrap();
    let (cells, refs, prims) = (g.header.cells(), g.refs.len() as u32, g.geometry.len() as u32);
    let starts = SectionKind::GRID_CELL_STARTS;
    let with = |index: usize, value: u32| {
        let mut b = bytes.clone();
        set_u32(&mut b, starts, index, 4, 0, value);
        open(&b)
    };
    assert!(bad_value(with(0, 1), starts, 0).contains("not 0"));
    // A start below the one before it.
    let i = g.cell_start.iter().position(|&s| s > 0).unwrap() + 1;
    assert!(bad_value(with(i, 0), starts, i as u64).contains("below the entry before it"));
    // The last start past, or short of, the references.
    assert!(bad_value(with(cells, refs + 1), starts, cells as u64).contains("references"));
    let short = with(cells, refs - 1);
    if g.cell_start[cells - 1] < refs {
        assert!(bad_value(short, starts, cells as u64).contains("references"));
    } else {
        assert!(short.is_err());
    }
    // One start too few (the table entry says so, the bytes agree).
    let (e, at) = entry(&bytes, starts);
    let mut b = bytes.clone();
    b[at + 8..at + 16].copy_from_slice(&(e.count - 1).to_le_bytes());
    b[at + 24..at + 32].copy_from_slice(&(e.length - 4).to_le_bytes());
    assert!(bad_value(open(&b), starts, 0).contains(&format!("{cells} entries")));
    // A reference past the primitives.
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::GRID_CELL_REFS, 3, 4, 0, prims);
    assert!(matches!(
        open(&b),
        Err(FileError::BadIndex { section: Section::Data(SectionKind::GRID_CELL_REFS), index: 3, value, limit })
            if value == prims as u64 && limit == prims as u64
    ));
}

#[test]
fn grid_section_errors() {
    let bytes = valid_grid();
    let header = SectionKind::GRID_HEADER;
    // Element sizes.
    let (_, at) = entry(&bytes, header);
    let mut b = bytes.clone();
    b[at + 4..at + 8].copy_from_slice(&44u32.to_le_bytes());
    assert!(matches!(
        open(&b),
        Err(FileError::ElementSize {
            section: Section::Data(SectionKind::GRID_HEADER),
            expected: 48,
            found: 44
        })
    ));
    let (_, at) = entry(&bytes, SectionKind::GRID_CELL_STARTS);
    let mut b = bytes.clone();
    b[at + 4..at + 8].copy_from_slice(&8u32.to_le_bytes());
    assert!(matches!(open(&b), Err(FileError::ElementSize { expected: 4, found: 8, .. })));
    // Two grid headers, and none.
    let h = open(&bytes).unwrap().grid().unwrap().header;
    assert!(
        bad_value(open(&replace_section(&bytes, header, [h, h].as_bytes(), 2)), header, 1)
            .contains("2 records")
    );
    let none = open(&replace_section(&bytes, header, &[], 0));
    assert!(matches!(none, Err(FileError::Missing { section: Section::Data(SectionKind::GRID_HEADER) })));
    // Missing sections: the cell starts, the header, everything.
    let missing = |b: Vec<u8>| match open(&b) {
        Err(FileError::Missing { section: Section::Data(k) }) => k,
        other => panic!("expected a missing section, got {:?}", other.err()),
    };
    assert_eq!(missing(relabel(&bytes, SectionKind::GRID_CELL_STARTS, 99)), SectionKind::GRID_CELL_STARTS);
    assert_eq!(missing(relabel(&bytes, header, 99)), header);
    let mut neither = bytes.clone();
    for (kind, to) in [(header, 97), (SectionKind::GRID_CELL_STARTS, 98), (SectionKind::GRID_CELL_REFS, 99)] {
        neither = relabel(&neither, kind, to);
    }
    assert!(matches!(open(&neither), Err(FileError::NoStructure)));
    // A tree file without its nodes, and a file with a tree and a grid without either.
    assert_eq!(missing(relabel(&valid(), SectionKind::NODES, 99)), SectionKind::NODES);
    let both = tree_and_grid();
    assert_eq!(missing(relabel(&both, SectionKind::NODES, 99)), SectionKind::NODES);
    // A grid file with a tree's ropes, leaf boxes and rope-tree nodes, but no tree.
    let mut roped_grid = both.clone();
    set_u32(&mut roped_grid, SectionKind::TREE, 0, 40, 24, 0);
    for (kind, to) in [(SectionKind::NODES, 97), (SectionKind::LEAVES, 98), (SectionKind::REFS, 99)] {
        roped_grid = relabel(&roped_grid, kind, to);
    }
    assert_eq!(missing(roped_grid), SectionKind::NODES);
    let grid_only = open(&relabel(&relabel(&both, header, 97), SectionKind::GRID_CELL_STARTS, 98));
    assert!(matches!(
        grid_only,
        Err(FileError::Missing { section: Section::Data(SectionKind::GRID_HEADER) })
    ));
    // The grid's sections unknown: what is left is a tree file that opens.
    let mut tree_only = both.clone();
    for (kind, to) in [(header, 97), (SectionKind::GRID_CELL_STARTS, 98), (SectionKind::GRID_CELL_REFS, 99)] {
        tree_only = relabel(&tree_only, kind, to);
    }
    let f = open(&tree_only).unwrap();
    assert!(f.tree().is_some() && f.grid().is_none());
}

#[test]
fn writer_refuses_bad_grids() {
    let (grid, scene) = tetra_grid();
    let rec = BuildRecord::grid(grid.header.resolution, None, scene.len(), "test");
    let mut refs = grid.refs.to_vec();
    refs[0] = scene.len() as u32;
    let bad = Grid { refs: refs.into(), ..grid.clone() };
    assert!(matches!(
        file::to_bytes(&Contents::of_grid(scene.view(), &bad, &rec)),
        Err(FileError::BadIndex { section: Section::Data(SectionKind::GRID_CELL_REFS), index: 0, .. })
    ));
    let mut bad = grid.clone();
    bad.header.resolution[2] = 0;
    assert!(matches!(
        file::to_bytes(&Contents::of_grid(scene.view(), &bad, &rec)),
        Err(FileError::BadValue { section: Section::Data(SectionKind::GRID_HEADER), .. })
    ));
    let mut bad = grid.clone();
    bad.cell_start = grid.cell_start[1..].to_vec().into();
    assert!(matches!(
        file::to_bytes(&Contents::of_grid(scene.view(), &bad, &rec)),
        Err(FileError::BadValue { section: Section::Data(SectionKind::GRID_CELL_STARTS), .. })
    ));
}

/// Grids that `open` accepts but no builder makes: cells of size zero on an axis
/// that is not flat, a box near the largest `f32`, a long thin grid; every cell
/// referencing primitives. Traversal ends on every ray, in at most `nx + ny + nz`
/// steps.
#[test]
fn odd_but_valid_grids_trace_and_stop() {
    let scene = spd::generate("tetra", 2).unwrap();
    let tiny = f32::from_bits(1);
    let headers = [
        GridHeader::new([0.0; 3], [tiny, 1.0, 1.0], [1000, 3, 1]),
        GridHeader::new([-1e38; 3], [1e38; 3], [40, 40, 40]),
        GridHeader::new([-1.0; 3], [1.0; 3], [1 << 16, 2, 1]),
    ];
    let prims = scene.len() as u32;
    for header in headers {
        assert!(header.cell_size.iter().all(|s| s.is_finite()));
        let cells = header.cells();
        let grid = Grid {
            header,
            cell_start: (0..=cells as u32).map(|c| c * 2).collect::<Vec<_>>().into(),
            refs: (0..2 * cells as u32).map(|r| r % prims).collect::<Vec<_>>().into(),
        };
        let rec = BuildRecord::grid(header.resolution, None, scene.len(), "test");
        let f = open(&file::to_bytes(&Contents::of_grid(scene.view(), &grid, &rec)).unwrap()).unwrap();
        let g: GridView<'_> = f.grid().unwrap();
        let bound = header.resolution.iter().map(|&n| n as u64).sum::<u64>();
        let b = ropebsp::geom::Aabb::new(header.min.into(), header.max.into());
        let mut rays = random_rays(&b, 200, 9);
        rays.extend(random_rays(&scene.bounds(), 200, 10));
        for r in &rays {
            let mut c = Stats::default();
            dda::closest(&g, r, &mut c);
            dda::occluded(&g, r, &mut c);
            assert!(c.traversal_steps <= 2 * bound, "{header:?} {r:?}: {} steps", c.traversal_steps);
        }
    }
}

#[test]
fn failed_writes_leave_no_trace() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("file_bad-atomic");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (bsp, mut scene) = tetra();
    let rec = BuildRecord::sah(&Default::default(), scene.len(), "test");
    let listing = || {
        let mut v: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
        v.sort();
        v
    };
    // No such folder.
    assert!(matches!(
        file::write(dir.join("missing/out.bsp"), &Contents::of_tree(scene.view(), &bsp, &rec)),
        Err(FileError::Io { .. })
    ));
    assert!(listing().is_empty());
    // The final name is a folder: refused.
    std::fs::create_dir(dir.join("taken.bsp")).unwrap();
    std::fs::write(dir.join("taken.bsp/keep"), b"x").unwrap();
    assert!(matches!(
        file::write(dir.join("taken.bsp"), &Contents::of_tree(scene.view(), &bsp, &rec)),
        Err(FileError::Io { .. })
    ));
    assert_eq!(listing(), ["taken.bsp"]);
    assert_eq!(std::fs::read(dir.join("taken.bsp/keep")).unwrap(), b"x");
    // A pipe (as a device would be): refused, not replaced by a file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let pipe = dir.join("pipe.bsp");
        assert!(std::process::Command::new("mkfifo").arg(&pipe).status().expect("mkfifo runs").success());
        let e = file::write(&pipe, &Contents::of_tree(scene.view(), &bsp, &rec)).unwrap_err();
        assert!(e.to_string().contains("not a regular file"), "{e}");
        assert!(std::fs::metadata(&pipe).unwrap().file_type().is_fifo());
        std::fs::remove_file(&pipe).unwrap();
    }
    // An existing file survives a write that fails, and is replaced by one that succeeds.
    let out = dir.join("out.bsp");
    std::fs::write(&out, b"old").unwrap();
    let good = scene.clone();
    scene.material_of[0] = u32::MAX;
    assert!(file::write(&out, &Contents::of_tree(scene.view(), &bsp, &rec)).is_err());
    assert_eq!(std::fs::read(&out).unwrap(), b"old");
    assert_eq!(listing(), ["out.bsp", "taken.bsp"]);
    file::write(&out, &Contents::of_tree(good.view(), &bsp, &rec)).unwrap();
    assert!(file::open(&out).is_ok());
    assert_eq!(listing(), ["out.bsp", "taken.bsp"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A tree of `2^depth` leaves split on y and z in turn, every leaf's box the root
/// box and every rope pointing to the root: `open` takes it (it checks indices,
/// not geometry), and counting its neighbour leaves would take quadratic time.
fn ropes_to_the_root(depth: u32) -> Bsp {
    fn lay(nodes: &mut Vec<Node>, leaves: &mut u32, cell: [[f32; 2]; 2], level: u32, depth: u32) {
        if level == depth {
            nodes.push(Node::leaf(*leaves));
            *leaves += 1;
            return;
        }
        let (at, a) = (nodes.len(), level as usize % 2);
        let split = (cell[a][0] + cell[a][1]) / 2.0;
        let (mut below, mut above) = (cell, cell);
        (below[a][1], above[a][0]) = (split, split);
        nodes.push(Node::leaf(0));
        lay(nodes, leaves, below, level + 1, depth);
        nodes[at] = Node::interior(1 + a, split, nodes.len() as u32);
        lay(nodes, leaves, above, level + 1, depth);
    }
    let (mut nodes, mut leaves) = (Vec::new(), 0);
    lay(&mut nodes, &mut leaves, [[0.0, 1.0]; 2], 0, depth);
    let n = leaves as usize;
    let cell = PackedAabb { min: [0.0; 3], max: [1.0; 3] };
    Bsp {
        bounds: cell,
        nodes: nodes.into(),
        leaves: vec![Leaf { first: 0, count: 0 }; n].into(),
        refs: Vec::new().into(),
        ropes: vec![[Rope(ROPE_INDIRECT); 6]; n].into(),
        leaf_boxes: vec![cell; n].into(),
        rope_nodes: Vec::new().into(),
        rope_mode: RopeMode::Ropes,
        triangle_blocks: Vec::new().into(),
    }
}

#[test]
fn neighbour_count_is_bounded_where_ropes_do_not_describe_the_tree() {
    let scene = spd::generate("tetra", 4).unwrap();
    let record = BuildRecord::sah(&Default::default(), scene.len(), "test");
    let stats = |bsp: &Bsp| {
        let bytes = file::to_bytes(&Contents::of_tree(scene.view(), bsp, &record)).unwrap();
        TreeStats::of_view(&open(&bytes).unwrap().tree().unwrap(), scene.len(), &CostModel::AUTO)
    };
    // The honest tree's faces have one neighbour leaf or more each.
    let mut honest = sah::build(&scene.geometry.view(), &sah::SahOptions::default());
    set_ropes(&mut honest, RopeMode::Ropes);
    let s = stats(&honest);
    assert!(s.rope_faces > 0 && s.neighbours().is_some_and(|x| x >= 1.0), "{s:?}");
    // 4096 leaves: every ±x face would count all of them.
    let s = stats(&ropes_to_the_root(12));
    assert_eq!((s.rope_faces, s.neighbour_leaves, s.neighbours()), (6 * 4096, None, None));
}

#[test]
fn a_directory_is_neither_opened_nor_written() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("a-directory.bsp");
    std::fs::create_dir_all(&dir).unwrap();
    let is_a_directory =
        |e: FileError| matches!(e, FileError::Io { .. }) && e.to_string().ends_with("is a directory");
    assert!(file::open(&dir).err().is_some_and(is_a_directory));
    let (bsp, scene) = tetra();
    let record = BuildRecord::sah(&Default::default(), scene.len(), "test");
    assert!(is_a_directory(file::write(&dir, &Contents::of_tree(scene.view(), &bsp, &record)).unwrap_err()));
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    let parent = dir.parent().unwrap();
    let left: Vec<_> = std::fs::read_dir(parent)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn rope_trees_deeper_than_any_tree_are_answered_by_the_stack() {
    let (bsp, scene) = tetra();
    let bytes = valid();
    // A chain of 1000 rope-tree nodes, each passing every point to the next, and
    // every indirect rope pointing to its head.
    let n = 1000u32;
    let chain: Vec<Node> =
        (0..=n).map(|i| if i + 1 < n { Node::interior(0, f32::MAX, n) } else { Node::leaf(0) }).collect();
    let mut b = replace_section(&bytes, SectionKind::ROPE_NODES, chain.as_bytes(), chain.len() as u64);
    let mut redirected = 0;
    for (leaf, ropes) in bsp.ropes.iter().enumerate() {
        for (face, rope) in ropes.iter().enumerate() {
            if rope.0 & ROPE_INDIRECT != 0 {
                set_u32(&mut b, SectionKind::ROPES, leaf, 24, 4 * face, ROPE_INDIRECT);
                redirected += 1;
            }
        }
    }
    assert!(redirected > 0, "the tree has no indirect rope to point at the chain");
    let f = open(&b).unwrap();
    let v = f.tree().unwrap();
    assert_eq!(v.rope_nodes.len(), chain.len());
    let c = &mut ropebsp::trace::NoCounters;
    // A walk that reaches the chain hands its ray to the stack traversal, which
    // knows no leaf.
    let mut by_the_stack = 0;
    for ray in random_rays(&scene.bounds(), 300, 7) {
        let want = ropebsp::trace::brute::closest(&v.geometry, &ray, c);
        let traced = ropebsp::trace::rope::closest(&v, &ray, None, c).unwrap();
        assert_eq!(traced.hit, want, "{ray:?}");
        by_the_stack += traced.leaf.is_none() as usize;
        assert_eq!(ropebsp::trace::rope::occluded(&v, &ray, None, c).unwrap(), want.is_some(), "{ray:?}");
    }
    assert!(by_the_stack > 0, "no ray reached the chain");
}

/// The bytes of section `kind`.
fn section(bytes: &[u8], kind: SectionKind) -> &[u8] {
    let e = entry(bytes, kind).0;
    &bytes[e.offset as usize..(e.offset + e.length) as usize]
}

#[test]
fn records_boxes_and_the_table_are_refused_by_name() {
    let bytes = valid();
    let tree = SectionKind::TREE;
    // No tree record, and two.
    assert!(matches!(
        open(&relabel(&bytes, tree, 99)),
        Err(FileError::Missing { section: Section::Data(SectionKind::TREE) })
    ));
    let two = section(&bytes, tree).repeat(2);
    assert!(
        bad_value(open(&replace_section(&bytes, tree, &two, 2)), tree, 0).contains("2 records, expected 1")
    );
    // A scene box that is not finite, and one upside down.
    let mut b = bytes.clone();
    set_f32(&mut b, tree, 0, 40, 0, f32::NAN);
    assert!(bad_value(open(&b), tree, 0).contains("not finite"));
    let mut b = bytes.clone();
    set_f32(&mut b, tree, 0, 40, 0, 1e30);
    assert!(bad_value(open(&b), tree, 0).contains("not finite and ordered"));
    // Two cameras, two build records.
    for kind in [SectionKind::CAMERA, SectionKind::BUILD] {
        let two = section(&bytes, kind).repeat(2);
        assert!(bad_value(open(&replace_section(&bytes, kind, &two, 2)), kind, 1).contains("at most 1"));
    }
    // Fewer material indices than primitives.
    let m = section(&bytes, SectionKind::MATERIAL_OF);
    let short = replace_section(&bytes, SectionKind::MATERIAL_OF, &m[4..], (m.len() / 4 - 1) as u64);
    assert!(bad_value(open(&short), SectionKind::MATERIAL_OF, 0).contains("entries for"));
    // A leaf box that is not finite.
    let mut b = bytes.clone();
    set_f32(&mut b, SectionKind::LEAF_BOXES, 3, 24, 12, f32::INFINITY);
    assert!(bad_value(open(&b), SectionKind::LEAF_BOXES, 3).contains("cell box"));
    // A node after the end of the tree.
    let nodes = section(&bytes, SectionKind::NODES);
    let n = (nodes.len() / 8) as u64;
    let longer = [nodes, &nodes[nodes.len() - 8..]].concat();
    let message = bad_value(
        open(&replace_section(&bytes, SectionKind::NODES, &longer, n + 1)),
        SectionKind::NODES,
        n - 1,
    );
    assert!(message.contains("the tree ends here, 1 nodes before the end"), "{message}");
    // A section that starts inside the one before it.
    let (e, at) = entry(&bytes, SectionKind::LEAVES);
    let mut b = bytes.clone();
    b[at + 16..at + 24].copy_from_slice(&(e.offset - 64).to_le_bytes());
    match open(&b) {
        Err(FileError::BadValue { section: Section::Table, message, .. }) => {
            assert!(message.contains("overlaps"))
        }
        other => panic!("expected an overlap, got {:?}", other.err()),
    }
}

#[test]
fn what_is_not_a_file_of_64_bytes_or_more_is_refused() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("file-bad-short");
    std::fs::create_dir_all(&dir).unwrap();
    let short = dir.join("short.bsp");
    std::fs::write(&short, &valid()[..63]).unwrap();
    assert!(matches!(file::open(&short), Err(FileError::Truncated { needed: 64, available: 63, .. })));
    assert!(matches!(file::open(&dir), Err(FileError::Io { .. })));
    #[cfg(unix)]
    match file::open("/dev/null") {
        Err(e @ FileError::Io { .. }) => assert!(e.to_string().contains("not a regular file"), "{e}"),
        other => panic!("/dev/null: {:?}", other.err()),
    }
}

/// A fresh folder for the files of test `name`.
fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("file_bad").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[cfg(unix)]
#[test]
fn opening_a_fifo_is_refused_at_once_not_blocked() {
    let fifo = scratch("fifo").join("pipe.bsp");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let (done, answer) = std::sync::mpsc::channel();
    let path = fifo.clone();
    std::thread::spawn(move || done.send(file::open(&path).err().map(|e| e.to_string())));
    let e = answer.recv_timeout(std::time::Duration::from_secs(10)).expect("open blocked on a FIFO");
    let e = e.expect("a FIFO opened");
    assert!(e.contains("pipe.bsp") && e.contains("not a regular file (a FIFO)"), "{e}");
}

#[cfg(unix)]
#[test]
fn writing_through_a_symlink_replaces_its_target_and_keeps_the_link() {
    let dir = scratch("through_link");
    let (target, link) = (dir.join("target.bsp"), dir.join("link.bsp"));
    std::fs::write(&target, b"stale").unwrap();
    std::os::unix::fs::symlink("target.bsp", &link).unwrap();
    let (bsp, scene) = tetra();
    let record = BuildRecord::sah(&Default::default(), scene.len(), "test");
    file::write(&link, &Contents::of_tree(scene.view(), &bsp, &record)).unwrap();
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link was replaced");
    assert_eq!(std::fs::read(&target).unwrap(), valid());
    // A link to a pipe is refused, and the pipe stays.
    let pipe = dir.join("pipe");
    assert!(std::process::Command::new("mkfifo").arg(&pipe).status().unwrap().success());
    std::os::unix::fs::symlink(&pipe, dir.join("to-pipe.bsp")).unwrap();
    assert!(file::write(dir.join("to-pipe.bsp"), &Contents::of_tree(scene.view(), &bsp, &record)).is_err());
    use std::os::unix::fs::FileTypeExt;
    assert!(std::fs::metadata(&pipe).unwrap().file_type().is_fifo());
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 4, "a temporary file was left: {left:?}");
}

#[cfg(unix)]
#[test]
fn a_killed_writers_temporary_file_is_removed_by_the_next_write() {
    let dir = scratch("stale");
    // A process that has ended: its PID names no running process.
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let stale = dir.join(format!(".old.bsp.bspc-tmp.{dead}-0"));
    // PID 1 always runs; the others are not our temporary files.
    let kept = [".old.bsp.bspc-tmp.1-0", ".x.bspc-tmp.", "notes.bspc-tmp.7-0", ".y.bspc-tmp.12x-0"];
    for name in kept.iter().map(|n| dir.join(n)).chain([stale.clone()]) {
        std::fs::write(name, b"partial").unwrap();
    }
    file::write_atomically(&dir.join("new.png"), |w| std::io::Write::write_all(w, b"png")).unwrap();
    assert!(!stale.exists(), "the dead writer's temporary file is still there");
    for name in kept {
        assert!(dir.join(name).exists(), "{name} was removed");
    }
    assert_eq!(std::fs::read(dir.join("new.png")).unwrap(), b"png");
}
