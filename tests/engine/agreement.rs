//! Every traversal agrees with brute force, ray for ray, on the six SPD scenes and
//! the real meshes of `../shared`, and on the built-in generators everywhere:
//! eye rays at a reduced image size, random rays, and the shadow rays, segments
//! and reflection rays of every eye-ray hit started from the terminating leaf. On
//! every scene at least a tenth of the occlusion rays compared are blocked and at
//! least a tenth are not, so that an any-hit traversal stopping too early or too
//! late is seen.

use crate::common;

use ropebsp::Accel;
use ropebsp::build::{Termination, ropes::set_ropes, sah};
use ropebsp::scene::{Scene, load};
use ropebsp::trace::Tracer;
use ropebsp::view::RopeMode;

fn agree(scene: &Scene, size: u32, random: usize) {
    let work = common::workload(scene, size, random, 17);
    let (blocked, rays) = common::blocked(&work);
    let share = blocked as f64 / rays as f64;
    assert!((0.1..=0.9).contains(&share), "{}: {blocked} of {rays} occlusion rays blocked", scene.name);
    let g = scene.geometry.view();
    for termination in [Termination::Paper, Termination::Auto] {
        let base = sah::build(&g, &sah::SahOptions { termination, ..Default::default() });
        let mut ropes = base.clone();
        set_ropes(&mut ropes, RopeMode::Ropes);
        let mut trees = base.clone();
        set_ropes(&mut trees, RopeMode::Trees);
        let tracers: [&dyn Tracer; 3] =
            [&Accel::stack(base.view(g)), &Accel::tree(ropes.view(g)), &Accel::tree(trees.view(g))];
        for tracer in tracers {
            common::agrees::assert_agrees(scene, &work, &format!("{termination:?}"), tracer);
        }
    }
}

#[test]
fn generated_scenes() {
    for spec in ["spd:tetra:5", "spd:balls:3"] {
        agree(&load(spec).unwrap(), 96, 5_000);
    }
}

#[test]
fn spd_scenes() {
    let Some(dir) = common::shared_dir("spd_scenes") else { return };
    for name in ["balls", "gears", "mount", "rings", "tetra", "tree"] {
        agree(&common::spd_scene(&dir, name), 96, 5_000);
    }
}

#[test]
fn model_meshes() {
    let Some(dir) = common::shared_dir("model_meshes") else { return };
    for name in ["cornellbox-original", "suzanne", "teapot", "stanford-bunny", "sponza"] {
        let path = dir.join("models").join(format!("{name}.obj"));
        agree(&load(path.to_str().unwrap()).unwrap(), 48, 2_000);
    }
}
