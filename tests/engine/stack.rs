//! The stack traversal agrees with brute force on generated scenes.

use glam::Vec3;
use rayon::prelude::*;
use ropebsp::build::{Termination, sah};
use ropebsp::geom::{Hit, Ray};
use ropebsp::layout::Sphere;
use ropebsp::rays::{Rng, random_rays};
use ropebsp::scene::{Scene, SceneBuilder};
use ropebsp::trace::{NoCounters, brute, stack};

fn soup(n: usize, seed: u64) -> Scene {
    let mut rng = Rng::new(seed);
    let mut b = SceneBuilder::default();
    for i in 0..n {
        let c = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let s = rng.range(0.01, 0.2);
        if i % 5 == 0 {
            b.sphere(Sphere { center: c.to_array(), radius: s * 0.5 }, 0);
        } else {
            let v = std::array::from_fn(|_| (c + rng.unit_vector() * s).to_array());
            b.triangle(v, 0);
        }
    }
    b.finish("soup")
}

/// Random rays about `scene` with the oracle's answers: the closest hit, and
/// whether the ray is blocked.
fn oracle(scene: &Scene, n: usize, seed: u64) -> Vec<(Ray, Option<Hit>, bool)> {
    let g = scene.geometry.view();
    let rays = random_rays(&scene.bounds(), n, seed);
    rays.into_par_iter()
        .map(|r| (r, brute::closest(&g, &r, &mut NoCounters), brute::occluded(&g, &r, &mut NoCounters)))
        .collect()
}

#[test]
fn stack_agrees_with_brute_force_on_a_soup() {
    let scene = soup(3000, 1);
    let g = scene.geometry.view();
    let rays = oracle(&scene, 20_000, 7);
    for termination in [Termination::Paper, Termination::Auto] {
        let opts = sah::SahOptions { termination, ..Default::default() };
        let bsp = sah::build(&g, &opts);
        let view = bsp.view(g);
        let mut bad = 0;
        for (ray, want, blocked) in &rays {
            if *want != stack::closest(&view, ray, &mut NoCounters) {
                bad += 1;
            }
            assert_eq!(*blocked, stack::occluded(&view, ray, &mut NoCounters));
        }
        assert_eq!(bad, 0, "{termination:?}: {} nodes", bsp.nodes.len());
    }
}

#[test]
fn rope_traversals_agree_with_brute_force_on_a_soup() {
    use ropebsp::build::ropes::set_ropes;
    use ropebsp::trace::rope;
    use ropebsp::view::RopeMode;
    let scene = soup(3000, 2);
    let g = scene.geometry.view();
    let rays = oracle(&scene, 20_000, 9);
    for termination in [Termination::Paper, Termination::Auto] {
        let opts = sah::SahOptions { termination, ..Default::default() };
        for mode in [RopeMode::Ropes, RopeMode::Trees] {
            let mut bsp = sah::build(&g, &opts);
            set_ropes(&mut bsp, mode);
            let view = bsp.view(g);
            let mut bad = 0;
            for (ray, want, blocked) in &rays {
                let got = rope::closest(&view, ray, None, &mut NoCounters).unwrap();
                if *want != got.hit {
                    bad += 1;
                    if bad < 5 {
                        eprintln!("{ray:?}: want {want:?} got {got:?}");
                    }
                }
                assert_eq!(*blocked, rope::occluded(&view, ray, None, &mut NoCounters).unwrap());
            }
            assert_eq!(bad, 0, "{termination:?} {mode:?}");
        }
    }
}
