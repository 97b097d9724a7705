//! The other structures of Table 2 agree with brute force, ray for ray: Kaplan's
//! median tree (A) with the stack, rope and rope-tree traversals, the SAH tree
//! cleaned up (BC, CC), the uniform grid (G) raw and cleaned, each without and with
//! both kinds of mailbox. On the built-in generators everywhere, and on the six SPD
//! scenes and three of the meshes of `../shared`.

use crate::common;

use ropebsp::Accel;
use ropebsp::build::clean::{clean_bsp, clean_grid};
use ropebsp::build::grid::{self, Resolution};
use ropebsp::build::{Bsp, median, ropes::set_ropes, sah};
use ropebsp::lab::check::Workload;
use ropebsp::scene::{Scene, load};
use ropebsp::trace::MailboxKind;
use ropebsp::view::RopeMode;

fn roped(base: &Bsp, mode: RopeMode) -> Bsp {
    let mut b = base.clone();
    set_ropes(&mut b, mode);
    b
}

/// Every tracer of a tree: stack, ropes, rope trees; each plain and mailboxed.
fn check_tree(scene: &Scene, work: &Workload, label: &str, base: &Bsp) {
    let g = scene.geometry.view();
    let (ropes, trees) = (roped(base, RopeMode::Ropes), roped(base, RopeMode::Trees));
    common::agrees::assert_agrees(scene, work, label, &Accel::stack(base.view(g)));
    common::agrees::assert_agrees(scene, work, label, &Accel::tree(ropes.view(g)));
    common::agrees::assert_agrees(scene, work, label, &Accel::tree(trees.view(g)));
    for kind in [MailboxKind::Hashed, MailboxKind::Stamps] {
        common::agrees::assert_agrees(scene, work, label, &Accel::stack(base.view(g)).with_mailbox(kind));
        common::agrees::assert_agrees(scene, work, label, &Accel::tree(ropes.view(g)).with_mailbox(kind));
        common::agrees::assert_agrees(scene, work, label, &Accel::tree(trees.view(g)).with_mailbox(kind));
    }
}

fn check_grid(scene: &Scene, work: &Workload, label: &str, grid: &grid::Grid) {
    let g = scene.geometry.view();
    common::agrees::assert_agrees(scene, work, label, &Accel::grid(grid.view(g)));
    for kind in [MailboxKind::Hashed, MailboxKind::Stamps] {
        common::agrees::assert_agrees(scene, work, label, &Accel::grid(grid.view(g)).with_mailbox(kind));
    }
}

fn agree(scene: &Scene, size: u32, random: usize) {
    let work = common::workload(scene, size, random, 23);
    let g = scene.geometry.view();
    check_tree(scene, &work, "A", &median::build(&g, &median::MedianOptions::default()));
    let b = sah::build(&g, &sah::SahOptions::paper());
    let mut bc = b.clone();
    let removed = clean_bsp(&mut bc, &g);
    assert_eq!(bc.refs.len() + removed, b.refs.len());
    let indexed = |t: &ropebsp::build::Bsp| {
        let mut t = t.clone();
        t.index_leaves();
        t.nodes
    };
    assert_eq!(indexed(&bc)[..], indexed(&b)[..], "cleaning keeps the shape");
    check_tree(scene, &work, "BC", &bc);
    // Cleaning after the ropes keeps them valid.
    let mut cc = roped(&b, RopeMode::Trees);
    clean_bsp(&mut cc, &g);
    common::agrees::assert_agrees(scene, &work, "CC", &Accel::tree(cc.view(g)));
    for res in [Resolution::Density(2.0), Resolution::Density(16.0), Resolution::Cells([7, 1, 13])] {
        let mut grid = grid::build(&g, res).unwrap();
        check_grid(scene, &work, &format!("G {res:?}"), &grid);
        clean_grid(&mut grid, &g);
        check_grid(scene, &work, &format!("GC {res:?}"), &grid);
    }
}

#[test]
fn generated_scenes() {
    for spec in ["spd:tetra:4", "spd:balls:2"] {
        agree(&load(spec).unwrap(), 64, 3_000);
    }
}

#[test]
fn spd_scenes() {
    let Some(dir) = common::shared_dir("spd_scenes") else { return };
    for name in ["balls", "gears", "mount", "rings", "tetra", "tree"] {
        agree(&common::spd_scene(&dir, name), 64, 2_000);
    }
}

#[test]
fn model_meshes() {
    let Some(dir) = common::shared_dir("model_meshes") else { return };
    // The smaller meshes: the bunny's and sponza's traversals are checked in
    // `agreement.rs`.
    for name in ["cornellbox-original", "suzanne", "teapot"] {
        let path = dir.join("models").join(format!("{name}.obj"));
        agree(&load(path.to_str().unwrap()).unwrap(), 32, 1_000);
    }
}
