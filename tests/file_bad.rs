//! Bad files are refused with the error that says what is wrong, and never make
//! `open`, traversal or the statistics panic or hang; a failed write leaves what
//! was there before.

use ropebsp::build::{Bsp, CostModel, ropes::add_ropes, sah, stats::TreeStats};
use ropebsp::file::{self, BspFile, FileError, Section, SectionKind};
use ropebsp::layout::{BuildRecord, Node, SectionEntry};
use ropebsp::rays::{Rng, random_rays};
use ropebsp::scene::{Scene, spd};
use ropebsp::trace::{NoCounters, rope, stack};
use ropebsp::view::RopeMode;
use zerocopy::{FromBytes, IntoBytes};

fn tetra() -> (Bsp, Scene) {
    let scene = spd::generate("tetra", 4).unwrap();
    let mut bsp = sah::build(&scene.view(), &sah::SahOptions::default());
    add_ropes(&mut bsp, RopeMode::Trees);
    (bsp, scene)
}

fn valid() -> Vec<u8> {
    let (bsp, scene) = tetra();
    file::to_bytes(&bsp, &scene, &BuildRecord::sah(&Default::default(), scene.len(), "test")).unwrap()
}

fn golden() -> Vec<u8> {
    std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/format/golden.bsp")).unwrap()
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

fn open(bytes: &[u8]) -> Result<BspFile, FileError> {
    BspFile::from_bytes(bytes)
}

/// The first interior node of the BSP tree, and the node count.
fn interior(bytes: &[u8]) -> (usize, usize) {
    let f = open(bytes).unwrap();
    let nodes = f.view().nodes;
    (nodes.iter().position(|n| !n.is_leaf()).unwrap(), nodes.len())
}

#[test]
fn truncated_files_are_refused() {
    let bytes = valid();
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
    b[16..20].copy_from_slice(&(1u32 << 16).to_le_bytes());
    assert!(matches!(open(&b), Err(FileError::Flags { .. })));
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
    let above = f.view().nodes[i].index();
    let mut b = bytes.clone();
    set_u32(&mut b, nodes, i, node_size, 4, ((above + 1) << 2) | f.view().nodes[i].axis() as u32);
    assert!(matches!(open(&b), Err(FileError::BadValue { section: Section::Data(SectionKind::NODES), .. })));
    // A NaN split.
    let mut b = bytes.clone();
    set_u32(&mut b, nodes, i, node_size, 0, f32::NAN.to_bits());
    assert!(matches!(open(&b), Err(FileError::BadValue { section: Section::Data(SectionKind::NODES), .. })));
    // A leaf index past the leaves.
    let leaf = f.view().nodes.iter().position(|n| n.is_leaf()).unwrap();
    let mut b = bytes.clone();
    set_u32(&mut b, nodes, leaf, node_size, 4, ((f.view().leaves.len() as u32) << 2) | 3);
    assert!(matches!(open(&b), Err(FileError::BadIndex { section: Section::Data(SectionKind::NODES), .. })));
    // A leaf range past the references.
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::LEAVES, 0, 8, 4, f.view().refs.len() as u32 + 1);
    assert!(matches!(open(&b), Err(FileError::BadIndex { section: Section::Data(SectionKind::LEAVES), .. })));
    // A reference past the primitives.
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::REFS, 3, 4, 0, f.view().geometry.len() as u32);
    assert!(matches!(
        open(&b),
        Err(FileError::BadIndex { section: Section::Data(SectionKind::REFS), index: 3, .. })
    ));
}

#[test]
fn rope_errors() {
    let bytes = valid();
    let f = open(&bytes).unwrap();
    let leaves = f.view().leaves.len() as u32;
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::ROPES, 1, 24, 8, leaves);
    assert!(matches!(
        open(&b),
        Err(FileError::BadIndex { section: Section::Data(SectionKind::ROPES), index: 8, .. })
    ));
    let mut b = bytes.clone();
    set_u32(&mut b, SectionKind::ROPES, 0, 24, 0, (1 << 31) | f.view().rope_nodes.len() as u32);
    assert!(matches!(open(&b), Err(FileError::BadIndex { section: Section::Data(SectionKind::ROPES), .. })));
    // A rope-tree leaf past the BSP leaves.
    let leaf = f.view().rope_nodes.iter().position(|n| n.is_leaf()).unwrap();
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
    let depth = ropebsp::build::MAX_DEPTH + 1;
    let mut nodes = Vec::new();
    for d in 0..depth as u32 {
        nodes.push(Node::interior(0, 0.5, 2 * d + 2));
        nodes.push(Node::leaf(d));
    }
    nodes.push(Node::leaf(depth as u32));
    let deep =
        Bsp { nodes: nodes.into(), leaves: vec![Default::default(); depth + 1].into(), ..Default::default() };
    assert!(matches!(
        file::to_bytes(&deep, &scene, &rec),
        Err(FileError::BadValue { section: Section::Data(SectionKind::NODES), .. })
    ));
    scene.material_of[0] = scene.materials.len() as u32;
    assert!(matches!(file::to_bytes(&bsp, &scene, &rec), Err(FileError::BadIndex { .. })));
}

/// Opens `bytes`; if they are accepted, casts rays with every traversal and takes
/// the statistics, none of which may panic.
fn exercise(bytes: &[u8], rays: &[ropebsp::geom::Ray]) -> bool {
    let Ok(f) = open(bytes) else { return false };
    let v = f.view();
    for r in rays {
        let c = &mut NoCounters;
        stack::closest(&v, r, c);
        stack::occluded(&v, r, c);
        let _ = rope::closest(&v, r, Some(0), c);
        let _ = rope::occluded(&v, r, None, c);
    }
    TreeStats::of_view(&v, v.geometry.len(), &CostModel::default());
    let _ = f.verify();
    true
}

#[test]
fn random_mutations_never_panic() {
    let (bsp, scene) = tetra();
    let rays = random_rays(&scene.bounds(), 300, 3);
    let rec = BuildRecord::sah(&Default::default(), scene.len(), "test");
    let mut plain = bsp.clone();
    add_ropes(&mut plain, RopeMode::Ropes);
    let files = [valid(), file::to_bytes(&plain, &scene, &rec).unwrap(), golden()];
    let mut rng = Rng::new(2024);
    let (mut accepted, mut tries) = (0, 0);
    for i in 0..2000 {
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
        accepted += usize::from(exercise(&b, &rays));
    }
    println!("{accepted} of {tries} mutated files accepted and traced");
    assert!(accepted > 100, "the mutations should mostly hit data that traversal tolerates");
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
        file::write(dir.join("missing/out.bsp"), &bsp, &scene, &rec),
        Err(FileError::Io { .. })
    ));
    assert!(listing().is_empty());
    // The final name is a folder: the rename fails after the data were written.
    std::fs::create_dir(dir.join("taken.bsp")).unwrap();
    std::fs::write(dir.join("taken.bsp/keep"), b"x").unwrap();
    assert!(matches!(file::write(dir.join("taken.bsp"), &bsp, &scene, &rec), Err(FileError::Io { .. })));
    assert_eq!(listing(), ["taken.bsp"]);
    assert_eq!(std::fs::read(dir.join("taken.bsp/keep")).unwrap(), b"x");
    // An existing file survives a write that fails, and is replaced by one that succeeds.
    let out = dir.join("out.bsp");
    std::fs::write(&out, b"old").unwrap();
    let good = scene.clone();
    scene.material_of[0] = u32::MAX;
    assert!(file::write(&out, &bsp, &scene, &rec).is_err());
    assert_eq!(std::fs::read(&out).unwrap(), b"old");
    assert_eq!(listing(), ["out.bsp", "taken.bsp"]);
    file::write(&out, &bsp, &good, &rec).unwrap();
    assert!(file::open(&out).is_ok());
    assert_eq!(listing(), ["out.bsp", "taken.bsp"]);
    std::fs::remove_dir_all(&dir).unwrap();
}
