//! Triangle blocks (`format/SPEC.md`, "`TriangleBlock`"): a tree traced with them
//! agrees with brute force ray for ray, built in memory and read back from a file,
//! counts the same intersection tests as without them, and a file whose blocks
//! differ from its triangles by one bit is refused.

use crate::common;

use ropebsp::Accel;
use ropebsp::build::{Bsp, ropes::set_ropes, sah};
use ropebsp::file::{self, BspFile, Contents, FileError, SectionKind};
use ropebsp::geom::Ray;
use ropebsp::lab::check::Workload;
use ropebsp::layout::{BuildRecord, LANES, TriangleBlock};
use ropebsp::scene::{Scene, load};
use ropebsp::trace::{MailboxKind, Stats, Tracer};
use ropebsp::view::RopeMode;

/// The SAH tree of `scene` with `mode`'s ropes and its triangle blocks.
fn tree(scene: &Scene, mode: RopeMode) -> Bsp {
    let mut bsp = sah::build(&scene.geometry.view(), &sah::SahOptions::default());
    set_ropes(&mut bsp, mode);
    bsp.add_triangle_blocks(&scene.geometry.triangles);
    assert!(!bsp.triangle_blocks.is_empty() || scene.geometry.triangles.is_empty());
    bsp
}

/// The file of `bsp` over `scene`.
fn bytes(scene: &Scene, bsp: &Bsp) -> Vec<u8> {
    let record = BuildRecord::sah(&sah::SahOptions::default(), scene.len(), "test");
    file::to_bytes(&Contents::of_tree(scene.view(), bsp, &record)).unwrap()
}

/// Every traversal of `bsp`, with triangle blocks and without, in memory and read
/// back from a file, agrees with the oracle; the counted tests are the same.
fn agrees(scene: &Scene, work: &Workload, mode: RopeMode) {
    let bsp = tree(scene, mode);
    let g = scene.geometry.view();
    let view = bsp.view(g);
    let f = BspFile::from_bytes(&bytes(scene, &bsp)).unwrap();
    let read = f.tree().unwrap();
    assert_eq!(read.triangle_blocks, view.triangle_blocks, "{}: the blocks read back", scene.name);
    let scalar = ropebsp::view::BspView { triangle_blocks: &[], ..view };
    for (label, v) in [("in memory", view), ("from a file", read)] {
        common::agrees::assert_agrees(scene, work, label, &Accel::tree(v));
        common::agrees::assert_agrees(scene, work, label, &Accel::stack(v));
    }
    let mailboxed = Accel::tree(view).with_mailbox(MailboxKind::Hashed);
    common::agrees::assert_agrees(scene, work, "with a mailbox", &mailboxed);
    // NRPRT: the same tests counted, one per triangle of a leaf.
    let rays: Vec<&Ray> = work.eye.iter().map(|e| &e.0).chain(work.shadow.iter().map(|s| &s.0)).collect();
    for accel in [Accel::tree, Accel::stack] {
        let counted = |v| {
            let (a, mut s) = (accel(v), Stats::default());
            for (k, r) in rays.iter().enumerate() {
                if k % 2 == 0 {
                    a.closest(r, None, Some(&mut s)).unwrap();
                } else {
                    a.occluded(r, None, Some(&mut s)).unwrap();
                }
            }
            s
        };
        assert_eq!(counted(view), counted(scalar), "{} {mode:?}: the counts", scene.name);
    }
}

#[test]
fn traversals_with_triangle_blocks_agree_with_brute_force() {
    // Every primitive kind: the triangles in lanes, the rest one at a time.
    let scene = common::every_kind();
    let work = common::workload(&scene, 24, 500, 1);
    for mode in [RopeMode::None, RopeMode::Ropes, RopeMode::Trees] {
        agrees(&scene, &work, mode);
    }
    for spec in ["spd:tetra:4", "spd:balls:2"] {
        let scene = load(spec).unwrap();
        let work = common::workload(&scene, 48, 2000, 2);
        agrees(&scene, &work, RopeMode::Trees);
        agrees(&scene, &work, RopeMode::None);
    }
}

#[test]
fn triangle_blocks_agree_on_the_shared_models_and_spd_files() {
    let Some(dir) = common::shared_dir("triangle_blocks_agree_on_the_shared_models_and_spd_files") else {
        return;
    };
    let models = ["models/teapot.obj", "models/stanford-bunny.obj"];
    for path in models.iter().map(|m| dir.join(m)) {
        let scene = load(path.to_str().unwrap()).unwrap();
        let work = common::workload(&scene, 64, 2000, 3);
        agrees(&scene, &work, RopeMode::Trees);
    }
    // Triangles and spheres together.
    let scene = common::spd_scene(&dir, "mount");
    let work = common::workload(&scene, 64, 2000, 4);
    agrees(&scene, &work, RopeMode::Trees);
    agrees(&scene, &work, RopeMode::None);
}

/// The byte offset of the triangle-block section in `bytes`.
fn blocks_offset(bytes: &[u8]) -> usize {
    let f = BspFile::from_bytes(bytes).unwrap();
    let e = f.sections().find(|e| e.kind == SectionKind::TRIANGLE_BLOCKS.0).expect("the section");
    e.offset as usize
}

#[test]
fn a_block_that_differs_from_its_triangle_is_refused() {
    let scene = load("spd:tetra:2").unwrap();
    let bsp = tree(&scene, RopeMode::Trees);
    let good = bytes(&scene, &bsp);
    let at = blocks_offset(&good);
    let lane = size_of::<TriangleBlock>() + 3 * 4; // block 1, lane 3: reference 11
    let refused = |offset: usize, what: &str| {
        let mut bad = good.clone();
        bad[at + offset] ^= 1;
        let e = BspFile::from_bytes(&bad).err().unwrap_or_else(|| panic!("{what}: accepted"));
        assert!(matches!(e, FileError::BadValue { index: 1, .. }), "{what}: {e}");
        let message = e.to_string();
        for part in ["triangle blocks section (kind 8)", "element 1", "lane 3", "reference 11", what] {
            assert!(message.contains(part), "{what}: {message} does not name {part}");
        }
        assert!(message.contains(&format!("byte {offset} of the section")), "{message}");
    };
    refused(lane, "v0.x");
    refused(lane + 4 * LANES * 4, "e1.y");
    refused(lane + 8 * LANES * 4, "e2.z");
    // A block too few: the count is refused.
    let mut short = bsp.clone();
    short.triangle_blocks = short.triangle_blocks[1..].iter().copied().collect();
    let record = BuildRecord::sah(&sah::SahOptions::default(), scene.len(), "test");
    let e = file::to_bytes(&Contents::of_tree(scene.view(), &short, &record)).unwrap_err();
    assert!(e.to_string().contains("blocks for"), "{e}");
}

#[test]
fn files_with_and_without_blocks_give_the_same_answers_and_versions() {
    let scene = load("spd:tetra:3").unwrap();
    let with = tree(&scene, RopeMode::Trees);
    let without = Bsp { triangle_blocks: Default::default(), ..with.clone() };
    let (a, b) = (bytes(&scene, &with), bytes(&scene, &without));
    let (fa, fb) = (BspFile::from_bytes(&a).unwrap(), BspFile::from_bytes(&b).unwrap());
    assert_eq!((fa.header().minor, fb.header().minor), (5, 2));
    assert!(fb.tree().unwrap().triangle_blocks.is_empty());
    let rays = common::mixed_rays(&scene, 2000, 5);
    let (ta, tb) = (fa.accel(), fb.accel());
    for r in &rays {
        assert_eq!(ta.closest(r, None, None).unwrap().hit, tb.closest(r, None, None).unwrap().hit);
        assert_eq!(ta.occluded(r, None, None).unwrap(), tb.occluded(r, None, None).unwrap());
    }
}
