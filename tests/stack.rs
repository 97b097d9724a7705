//! The stack traversal agrees with brute force on generated scenes.

use glam::Vec3;
use ropebsp::build::{Termination, sah};
use ropebsp::geom::Aabb;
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

#[test]
fn stack_agrees_with_brute_force_on_a_soup() {
    let scene = soup(3000, 1);
    let g = scene.view();
    let bounds: Aabb = scene.bounds();
    for termination in [Termination::Paper, Termination::Auto] {
        let opts = sah::SahOptions { termination, ..Default::default() };
        let bsp = sah::build(&g, &opts);
        let view = bsp.view(g);
        let mut bad = 0;
        for ray in random_rays(&bounds, 20_000, 7) {
            let want = brute::closest(&g, &ray, &mut NoCounters);
            let got = stack::closest(&view, &ray, &mut NoCounters);
            if want != got {
                bad += 1;
            }
            assert_eq!(
                brute::occluded(&g, &ray, &mut NoCounters),
                stack::occluded(&view, &ray, &mut NoCounters)
            );
        }
        assert_eq!(bad, 0, "{termination:?}: {} nodes", bsp.nodes.len());
    }
}

#[test]
fn rope_traversals_agree_with_brute_force_on_a_soup() {
    use ropebsp::build::ropes::add_ropes;
    use ropebsp::trace::rope;
    use ropebsp::view::RopeMode;
    let scene = soup(3000, 2);
    let g = scene.view();
    for termination in [Termination::Paper, Termination::Auto] {
        let opts = sah::SahOptions { termination, ..Default::default() };
        for mode in [RopeMode::Ropes, RopeMode::Trees] {
            let mut bsp = sah::build(&g, &opts);
            add_ropes(&mut bsp, mode);
            let view = bsp.view(g);
            let mut bad = 0;
            for ray in random_rays(&scene.bounds(), 20_000, 9) {
                let want = brute::closest(&g, &ray, &mut NoCounters);
                let got = rope::closest(&view, &ray, None, &mut NoCounters).unwrap();
                if want != got.hit {
                    bad += 1;
                    if bad < 5 {
                        eprintln!("{ray:?}: want {want:?} got {got:?}");
                    }
                }
                assert_eq!(
                    brute::occluded(&g, &ray, &mut NoCounters),
                    rope::occluded(&view, &ray, None, &mut NoCounters).unwrap()
                );
            }
            assert_eq!(bad, 0, "{termination:?} {mode:?}");
        }
    }
}
