//! Packets and the stream query against brute force and against the one-ray
//! traversal, ray for ray, on the six SPD scenes and the real meshes of
//! `../shared`, and on the built-in generators everywhere: eye rays in tiles of
//! 2 × 4 and 2 × 2 pixels, the shadow rays, segments and reflection rays of their
//! hits in the order of their eye rays and started from the eye ray's terminating
//! leaf, and random rays eight or four at a time (directions of every octant
//! mixed in a packet). Every packet answer is the one-ray answer: the same
//! primitive, the same `t`, the same leaves.

use crate::common;

use ropebsp::build::{Termination, ropes::set_ropes, sah};
use ropebsp::geom::Ray;
use ropebsp::lab::check::Workload;
use ropebsp::scene::{Scene, load};
use ropebsp::trace::{Traced, Tracer};
use ropebsp::view::RopeMode;
use ropebsp::{Accel, Hit};

/// The eye rays' indices of `work` (eye rays through `(size + 1)²` pixel
/// corners, row by row) in tiles of `w × h`, short at the edges.
fn tiles(n: usize, w: usize, h: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    for ty in (0..n).step_by(h) {
        for tx in (0..n).step_by(w) {
            out.push(
                (ty..(ty + h).min(n)).flat_map(|y| (tx..(tx + w).min(n)).map(move |x| y * n + x)).collect(),
            );
        }
    }
    out
}

/// `accel`'s packets of `N` agree with the oracle and with its one-ray answers on
/// every ray of `work`.
fn packets_agree<const N: usize>(scene: &Scene, work: &Workload, size: u32, accel: &Accel<'_>) {
    let label = format!("{} {} packets of {N}", scene.name, accel.name());
    let start = accel.leaf_at(work.viewpoint);
    let eye: Vec<Ray> = work.eye.iter().map(|e| e.0).collect();
    let single: Vec<Traced> = eye.iter().map(|r| accel.closest(r, start, None).unwrap()).collect();
    // Eye rays, a tile a packet, from the viewpoint's leaf where it has one.
    let (w, h) = if N == 8 { (4, 2) } else { (2, 2) };
    for tile in tiles(size as usize + 1, w, h) {
        let rays: Vec<Ray> = tile.iter().map(|&i| eye[i]).collect();
        let starts = vec![start; rays.len()];
        let mut out = vec![Traced::default(); rays.len()];
        accel.closest_packet::<N>(&rays, &starts, &mut out).unwrap();
        for (&i, o) in tile.iter().zip(&out) {
            assert_eq!(o.hit, work.eye[i].1, "{label}: eye ray {i} {:?}", eye[i]);
            assert_eq!(*o, single[i], "{label}: eye ray {i} against its one-ray answer");
        }
    }
    // Shadow rays and segments, eye ray by eye ray, from the terminating leaf.
    for (kind, rays) in [("shadow", &work.shadow), ("segment", &work.segment)] {
        for chunk in rays.chunks(N) {
            let r: Vec<Ray> = chunk.iter().map(|c| c.0).collect();
            let starts: Vec<Option<u32>> = chunk.iter().map(|c| single[c.1 as usize].leaf).collect();
            let mut out = vec![false; r.len()];
            accel.occluded_packet::<N>(&r, &starts, &mut out).unwrap();
            for (c, o) in chunk.iter().zip(&out) {
                assert_eq!(*o, c.2, "{label}: {kind} ray {:?}", c.0);
            }
        }
    }
    for chunk in work.reflection.chunks(N) {
        let r: Vec<Ray> = chunk.iter().map(|c| c.0).collect();
        let starts: Vec<Option<u32>> = chunk.iter().map(|c| single[c.1 as usize].leaf).collect();
        let mut out = vec![Traced::default(); r.len()];
        accel.closest_packet::<N>(&r, &starts, &mut out).unwrap();
        for ((c, o), s) in chunk.iter().zip(&out).zip(&starts) {
            assert_eq!(o.hit, c.2, "{label}: reflection ray {:?}", c.0);
            assert_eq!(*o, accel.closest(&c.0, *s, None).unwrap(), "{label}: reflection ray {:?}", c.0);
        }
    }
    // Random rays: every octant in one packet.
    for chunk in work.random.chunks(N) {
        let r: Vec<Ray> = chunk.iter().map(|c| c.0).collect();
        let mut out = vec![Traced::default(); r.len()];
        accel.closest_packet::<N>(&r, &[], &mut out).unwrap();
        for (c, o) in chunk.iter().zip(&out) {
            assert_eq!(o.hit, c.1, "{label}: random ray {:?}", c.0);
            assert_eq!(*o, accel.closest(&c.0, None, None).unwrap(), "{label}: random ray {:?}", c.0);
        }
    }
}

/// The stream query of `accel` agrees with the oracle on every ray of `work`.
fn stream_agrees(scene: &Scene, work: &Workload, accel: &Accel<'_>) {
    let label = format!("{} {} stream", scene.name, accel.name());
    for (kind, rays) in [("eye", &work.eye), ("random", &work.random)] {
        let r: Vec<Ray> = rays.iter().map(|e| e.0).collect();
        let mut out = vec![None; r.len()];
        accel.closest_many(&r, &mut out).unwrap();
        let expected: Vec<Option<Hit>> = rays.iter().map(|e| e.1).collect();
        assert!(out == expected, "{label}: {kind} rays differ");
    }
    let r: Vec<Ray> = work.reflection.iter().map(|e| e.0).collect();
    let mut out = vec![None; r.len()];
    accel.closest_many(&r, &mut out).unwrap();
    assert!(out.iter().zip(&work.reflection).all(|(o, e)| *o == e.2), "{label}: reflection rays differ");
    for (kind, rays) in [("shadow", &work.shadow), ("segment", &work.segment)] {
        let r: Vec<Ray> = rays.iter().map(|e| e.0).collect();
        let mut out = vec![false; r.len()];
        accel.occluded_many(&r, &mut out).unwrap();
        assert!(out.iter().zip(rays.iter()).all(|(o, e)| *o == e.2), "{label}: {kind} rays differ");
    }
}

fn agree(scene: &Scene, size: u32, random: usize) {
    let work = common::workload(scene, size, random, 17);
    let g = scene.geometry.view();
    let base = sah::build(&g, &sah::SahOptions { termination: Termination::Auto, ..Default::default() });
    let mut ropes = base.clone();
    set_ropes(&mut ropes, RopeMode::Ropes);
    let mut trees = base.clone();
    set_ropes(&mut trees, RopeMode::Trees);
    for accel in [Accel::stack(base.view(g)), Accel::tree(ropes.view(g)), Accel::tree(trees.view(g))] {
        packets_agree::<8>(scene, &work, size, &accel);
        packets_agree::<4>(scene, &work, size, &accel);
        stream_agrees(scene, &work, &accel);
    }
}

#[test]
fn generated_scenes() {
    for spec in ["spd:tetra:5", "spd:balls:3"] {
        agree(&load(spec).unwrap(), 96, 5_000);
    }
    agree(&common::lattice(), 64, 5_000);
}

#[test]
fn spd_scenes() {
    let Some(dir) = common::shared_dir("packets::spd_scenes") else { return };
    for name in ["balls", "gears", "mount", "rings", "tetra", "tree"] {
        agree(&common::spd_scene(&dir, name), 96, 5_000);
    }
}

#[test]
fn model_meshes() {
    let Some(dir) = common::shared_dir("packets::model_meshes") else { return };
    for name in ["cornellbox-original", "suzanne", "teapot", "stanford-bunny", "sponza"] {
        let path = dir.join("models").join(format!("{name}.obj"));
        agree(&load(path.to_str().unwrap()).unwrap(), 48, 2_000);
    }
}
