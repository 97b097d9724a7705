//! The cases that break rope traversal: rays through cell edges and corners, rays
//! in splitting planes, zero direction components of both signs, origins on leaf
//! faces and outside the scene box, tiny and degenerate scenes, cones nearly flat
//! or nearly parallel to an axis, corrupted ropes; on SAH and spatial-median trees.

use crate::common;

use glam::Vec3;
use ropebsp::build::{Bsp, Termination, median, ropes::set_ropes, sah};
use ropebsp::geom::{Aabb, Ray};
use ropebsp::layout::{Cone, Rope, Sphere};
use ropebsp::rays::{Rng, random_rays};
use ropebsp::scene::{Scene, SceneBuilder};
use ropebsp::trace::{NoCounters, TraceError, brute, rope, stack};
use ropebsp::view::RopeMode;

/// Trees of every kind for a scene: SAH and (with the paper's termination)
/// spatial-median, with ropes and with rope trees.
fn trees(scene: &Scene, termination: Termination) -> Vec<Bsp> {
    let g = scene.geometry.view();
    let mut bases = vec![sah::build(&g, &sah::SahOptions { termination, ..Default::default() })];
    if termination == Termination::Paper {
        bases.push(median::build(&g, &median::MedianOptions::default()));
    }
    bases
        .iter()
        .flat_map(|base| {
            [RopeMode::Ropes, RopeMode::Trees].map(|m| {
                let mut b = base.clone();
                set_ropes(&mut b, m);
                b
            })
        })
        .collect()
}

/// Every traversal answers every ray as brute force does, started from the root and
/// from the leaf that holds the origin.
fn agree(scene: &Scene, rays: &[Ray]) {
    let g = scene.geometry.view();
    for termination in [Termination::Paper, Termination::Auto] {
        for bsp in trees(scene, termination) {
            let v = bsp.view(g);
            for r in rays {
                let want = brute::closest(&g, r, &mut NoCounters);
                let blocked = brute::occluded(&g, r, &mut NoCounters);
                assert_eq!(stack::closest(&v, r, &mut NoCounters), want, "stack {r:?}");
                assert_eq!(stack::occluded(&v, r, &mut NoCounters), blocked, "stack {r:?}");
                let inside = v.bounds.contains(r.origin);
                let home = inside
                    .then(|| rope::locate(v.nodes, 0, r.origin.to_array(), [0.0; 3], &mut NoCounters))
                    .flatten();
                for start in [None, home, Some(0)] {
                    let got = rope::closest(&v, r, start, &mut NoCounters).unwrap();
                    assert_eq!(got.hit, want, "{:?} from {start:?}: {r:?}", v.rope_mode);
                    let occ = rope::occluded(&v, r, start, &mut NoCounters).unwrap();
                    assert_eq!(occ, blocked, "{:?} occluded from {start:?}: {r:?}", v.rope_mode);
                }
            }
        }
    }
}

/// Rays aimed at the corners and edge midpoints of every leaf cell, and rays
/// lying in every splitting plane, with zero components of both signs.
fn cell_rays(scene: &Scene, rng: &mut Rng) -> Vec<Ray> {
    let g = scene.geometry.view();
    let mut bsp = sah::build(&g, &sah::SahOptions::default());
    set_ropes(&mut bsp, RopeMode::Ropes);
    let bounds = scene.bounds();
    let mut rays = Vec::new();
    for cell in bsp.leaf_boxes.iter().map(|b| Aabb::from(*b)) {
        for k in 0..8 {
            let corner = Vec3::new(
                if k & 1 == 0 { cell.min.x } else { cell.max.x },
                if k & 2 == 0 { cell.min.y } else { cell.max.y },
                if k & 4 == 0 { cell.min.z } else { cell.max.z },
            );
            let edge_mid = Vec3::new((cell.min.x + cell.max.x) * 0.5, corner.y, corner.z);
            for target in [corner, edge_mid] {
                let o = bounds.center() + rng.unit_vector() * bounds.extent().length();
                rays.push(Ray::new(o, target - o));
                // From the corner itself, on a face of several cells.
                rays.push(Ray::new(target, rng.unit_vector()));
                // Axis-parallel through the corner, in up to two planes at once.
                for a in 0..3 {
                    for zero in [0.0f32, -0.0] {
                        let mut d = Vec3::splat(zero);
                        d[a] = if rng.f32() < 0.5 { 1.0 } else { -1.0 };
                        let mut o = target;
                        o[a] = bounds.min[a] - 1.0;
                        rays.push(Ray::new(o, d));
                        rays.push(Ray::new(target, d));
                    }
                }
                // In the plane of one face, at an angle within it.
                for a in 0..3 {
                    let mut d = rng.unit_vector();
                    d[a] = if rng.f32() < 0.5 { 0.0 } else { -0.0 };
                    rays.push(Ray::new(target - d * 10.0, d));
                }
            }
        }
    }
    rays
}

#[test]
fn edges_corners_and_planes_of_cells() {
    let scene = common::lattice();
    let mut rng = Rng::new(3);
    let rays = cell_rays(&scene, &mut rng);
    assert!(rays.len() > 1000);
    agree(&scene, &rays);
}

#[test]
fn random_rays_with_segments_and_outside_origins() {
    let scene = common::lattice();
    let rays = common::mixed_rays(&scene, 5000, 11);
    agree(&scene, &rays);
}

#[test]
fn one_primitive_and_empty_scenes() {
    let mut b = SceneBuilder::default();
    b.sphere(Sphere { center: [1.0, 2.0, 3.0], radius: 0.5 }, 0);
    let one = b.finish("one");
    let rays = random_rays(&Aabb::new(Vec3::splat(0.0), Vec3::splat(4.0)), 2000, 1);
    agree(&one, &rays);
    let empty = SceneBuilder::default().finish("empty");
    agree(&empty, &rays);
    for bsp in trees(&empty, Termination::Auto) {
        let v = bsp.view(empty.geometry.view());
        assert_eq!(rope::closest(&v, &rays[0], None, &mut NoCounters).unwrap().hit, None);
    }
}

#[test]
fn primitives_in_the_corners_of_the_scene_box() {
    let mut b = SceneBuilder::default();
    for k in 0..8 {
        let c = Vec3::new((k & 1) as f32, ((k >> 1) & 1) as f32, ((k >> 2) & 1) as f32) * 10.0;
        b.triangle(
            [
                c.to_array(),
                (c + Vec3::new(0.3, 0.0, 0.0)).to_array(),
                (c + Vec3::new(0.0, 0.3, 0.3)).to_array(),
            ],
            0,
        );
        b.sphere(Sphere { center: (c + Vec3::splat(0.1)).to_array(), radius: 0.1 }, 0);
    }
    let scene = b.finish("corners");
    let mut rng = Rng::new(8);
    let mut rays = random_rays(&scene.bounds(), 3000, 2);
    rays.extend(cell_rays(&scene, &mut rng));
    agree(&scene, &rays);
}

#[test]
fn nearly_axis_parallel_cones_reach_past_their_ends() {
    // Tilted by 1e-4 from z: the base rim dips 1e-4 below z = 0 (and the apex rim
    // rises as far above z = 1), where `1 − w_z²` rounds to 0 in `f32`.
    let mut b = SceneBuilder::default();
    b.cone(Cone { base: [0.0; 3], base_radius: 1.0, apex: [1e-4, 0.0, 1.0], apex_radius: 1.0 }, 0);
    b.cone(Cone { base: [3.0, 0.0, 0.0], base_radius: 0.5, apex: [3.0, 1e-4, 1.0], apex_radius: 1.0 }, 0);
    let scene = b.finish("steep cones");
    let mut rays = Vec::new();
    for z in [-8e-5f32, -5e-5, -2e-5, 1.0 + 2e-5, 1.0 + 5e-5] {
        for x in [-0.99f32, -0.9, 0.6, 0.9, 0.99, 2.1, 2.5, 3.4, 3.9] {
            rays.push(Ray::new(Vec3::new(x, -5.0, z), Vec3::Y));
            rays.push(Ray::new(Vec3::new(x, 5.0, z), -Vec3::Y));
        }
        for y in [-0.9f32, 0.0, 0.5, 0.99] {
            rays.push(Ray::new(Vec3::new(-5.0, y, z), Vec3::X));
        }
    }
    let g = scene.geometry.view();
    let hits = rays.iter().filter(|r| brute::closest(&g, r, &mut NoCounters).is_some()).count();
    assert!(hits > rays.len() / 4, "the rays must meet the rims: {hits} of {}", rays.len());
    agree(&scene, &rays);
}

#[test]
fn flat_scene_boxes() {
    // Triangles in the plane z = 0 (a box flat on one axis), and triangles on a
    // line along x (a box flat on two axes).
    let mut flat = SceneBuilder::default();
    let mut line = SceneBuilder::default();
    for i in 0..40 {
        let x = i as f32 * 0.5;
        flat.triangle([[x, 0.0, 0.0], [x + 0.4, 0.0, 0.0], [x, 0.4 + (i % 3) as f32, 0.0]], 0);
        line.triangle([[x, 0.0, 0.0], [x + 0.4, 0.0, 0.0], [x + 0.2, 0.0, 0.0]], 0);
    }
    for scene in [flat.finish("flat"), line.finish("line")] {
        let mut rng = Rng::new(4);
        let mut rays =
            random_rays(&Aabb::new(Vec3::new(-1.0, -1.0, -1.0), Vec3::new(21.0, 4.0, 1.0)), 3000, 6);
        rays.extend(cell_rays(&scene, &mut rng));
        agree(&scene, &rays);
    }
}

#[test]
fn corrupted_ropes_are_an_error_not_a_loop() {
    let scene = common::lattice();
    let g = scene.geometry.view();
    let mut bsp = sah::build(&g, &sah::SahOptions::default());
    set_ropes(&mut bsp, RopeMode::Ropes);
    // Every rope of every leaf points back to the leaf itself.
    let ropes: Vec<_> = (0..bsp.leaves.len() as u32).map(|l| [Rope::leaf(l); 6]).collect();
    bsp.ropes = ropes.into();
    let v = bsp.view(g);
    let miss = Ray::new(Vec3::new(-1.0, 0.01, 0.02), Vec3::new(1.0, 0.001, 0.002));
    let err = rope::closest(&v, &miss, None, &mut NoCounters).unwrap_err();
    assert!(matches!(err, TraceError::StepLimit { .. }), "{err:?}");
    assert!(rope::occluded(&v, &miss, None, &mut NoCounters).is_err());
}

#[test]
fn flat_cones_hit_at_their_rims() {
    // Almost flat: the radius grows by 1000 per unit of height.
    let mut b = SceneBuilder::default();
    let mut rng = Rng::new(21);
    for _ in 0..30 {
        let base = Vec3::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
        let apex = base + rng.unit_vector() * rng.range(1e-4, 1e-2);
        let (rb, ra) = (rng.range(0.0, 1.0), rng.range(0.0, 1.0));
        b.cone(Cone { base: base.to_array(), base_radius: rb, apex: apex.to_array(), apex_radius: ra }, 0);
    }
    let scene = b.finish("flat cones");
    let mut rays = random_rays(&scene.bounds(), 5000, 9);
    rays.extend(cell_rays(&scene, &mut rng));
    // Aimed at points of the rims, where a flat cone's hits lie farthest from
    // its exact surface.
    for c in scene.geometry.view().cones {
        let (base, apex) = (Vec3::from_array(c.base), Vec3::from_array(c.apex));
        let w = (apex - base).normalize();
        let (u, v) = (w.any_orthonormal_vector(), w.cross(w.any_orthonormal_vector()));
        for k in 0..40 {
            let phi = k as f32 * 0.157;
            let (center, r) = if k % 2 == 0 { (base, c.base_radius) } else { (apex, c.apex_radius) };
            let target = center + (u * phi.cos() + v * phi.sin()) * r * (1.0 - 1e-4 * (k % 3) as f32);
            let from = Vec3::new(rng.range(-6.0, 6.0), rng.range(-6.0, 6.0), rng.range(-6.0, 6.0));
            rays.push(Ray::new(from, target - from));
        }
    }
    let g = scene.geometry.view();
    let hits = rays.iter().filter(|r| brute::closest(&g, r, &mut NoCounters).is_some()).count();
    assert!(hits > 100, "{hits}");
    agree(&scene, &rays);
}

#[test]
fn polygons_whose_vertices_leave_their_plane() {
    // The NFF reader takes a polygon's plane through its first vertex, with the
    // Newell normal; hits on a polygon with a vertex far out of that plane lie
    // outside the box of its vertices (found by the fuzz target parse_and_trace).
    let text = "p 4\n-2 -2 -2\n2 -2 -2\n3 2 -2\n-2 2 27\npp 3\n0 0 3 0 0 1\n1 0 3 0 0 1\n0 1 3 0 0 1\n";
    let scene = ropebsp::scene::nff::parse(text, std::path::Path::new("bent.nff")).unwrap();
    let mut rng = Rng::new(12);
    let mut rays = random_rays(&scene.bounds(), 4000, 3);
    rays.extend(cell_rays(&scene, &mut rng));
    rays.push(Ray::new(
        Vec3::new(-2.3610277, 2.3330255, 7.9859333),
        Vec3::new(0.9781798, 0.18334849, 0.097711444),
    ));
    let g = scene.geometry.view();
    let hits =
        rays.iter().filter(|r| brute::closest(&g, r, &mut NoCounters).is_some_and(|h| h.prim == 1)).count();
    assert!(hits > 100, "the rays must meet the bent polygon: {hits}");
    agree(&scene, &rays);
}

#[test]
fn large_and_concave_obj_faces_kept_whole_agree_with_brute_force() {
    // A star of 2,000 points (concave, one polygon, whose fan would cover the
    // notches) above a concave quad, an L-shaped hexagon and a bent face (a fan).
    let mut text = String::new();
    let n = 2000;
    for i in 0..n {
        let a = i as f32 / n as f32 * std::f32::consts::TAU;
        let r = if i % 2 == 0 { 1.0 } else { 0.4 };
        text += &format!("v {} {} 1\n", r * a.cos(), r * a.sin());
    }
    text += &format!("f {}\n", (1..=n).map(|i| i.to_string()).collect::<Vec<_>>().join(" "));
    text += "v -1 -1 0\nv 1 -1 0\nv 0 -0.5 0\nv 0 1 0\nf -4 -3 -2 -1\n";
    text += "v -1 -1 -1\nv 1 -1 -1\nv 1 0 -1\nv 0 0 -1\nv 0 1 -1\nv -1 1 -1\nf -6 -5 -4 -3 -2 -1\n";
    text += "v -1 -1 -2\nv 1 -1 -2\nv 1 1 -1.5\nv -1 1 -2\nf -4 -3 -2 -1\n";
    let scene = ropebsp::scene::obj::parse(&text, std::path::Path::new("faces.obj")).unwrap();
    assert_eq!(
        (scene.geometry.polygons.len(), scene.geometry.triangles.len()),
        (3, 2),
        "{:?}",
        scene.warnings
    );
    let mut rng = Rng::new(29);
    let mut rays = random_rays(&scene.bounds(), 4000, 5);
    rays.extend(cell_rays(&scene, &mut rng));
    // Straight down through the star's notches: they must be misses.
    let notch = |i: usize| {
        let a = i as f32 / n as f32 * std::f32::consts::TAU;
        Vec3::new(0.7 * a.cos(), 0.7 * a.sin(), 5.0)
    };
    let g = scene.geometry.view();
    let star = g.triangles.len() + g.polygons.iter().position(|q| q.count == n as u32).unwrap();
    for i in (1..n).step_by(2).take(50) {
        let ray = Ray::new(notch(i), -Vec3::Z);
        let hit = brute::closest(&g, &ray, &mut NoCounters).map(|h| h.prim);
        assert_ne!(hit, Some(star as u32), "the ray through notch {i} hit the star");
        rays.push(ray);
    }
    agree(&scene, &rays);
}

#[test]
fn grid_best_chooses_by_counted_cost_the_same_grid_every_run() {
    use ropebsp::build::grid::{self, DENSITIES, Resolution};
    use ropebsp::method::GridChoice;
    let scene = ropebsp::scene::spd::generate("balls", 2).unwrap();
    let g = scene.geometry.view();
    let rays = ropebsp::rays::eye_rays(&scene.view().camera_or_default(), 64);
    let cost = |k: f32| {
        let grid = grid::build(&g, Resolution::Density(k)).unwrap();
        let mut s = ropebsp::trace::Stats::default();
        for r in &rays {
            ropebsp::trace::grid::closest(&grid.view(g), r, &mut s);
        }
        s.traversal_steps as f64 + 0.75 * s.intersection_tests as f64
    };
    let least = DENSITIES.into_iter().min_by(|a, b| cost(*a).total_cmp(&cost(*b))).unwrap();
    let runs: Vec<_> = (0..3).map(|_| GridChoice::LeastCost.build(&scene.view()).unwrap()).collect();
    for b in &runs {
        assert_eq!(b.density, Some(least));
        assert_eq!(b.grid.header, runs[0].grid.header);
        assert_eq!(&b.grid.refs[..], &runs[0].grid.refs[..]);
    }
}

/// A segment of `spd:tetra:3` that lies within rounding of the plane
/// `x + y + z = −1` of triangle 0 (and of the faces beside it): `e1 · (dir × e2)` is
/// 7.45e-8 against terms of 6.5e-3, and in `f32` Möller–Trumbore reported a hit at
/// t = 0.8, at a point outside the triangle and its box (the true crossing, at
/// t = 1.0, misses it). Brute force said "blocked"; the traversals, which never
/// reach the triangle's leaves, "not blocked". Such a ray is tested in `f64`.
#[test]
fn segment_grazing_a_triangle_plane() {
    let scene = ropebsp::scene::spd::generate("tetra", 3).unwrap();
    let g = scene.geometry.view();
    let r = Ray::segment(
        Vec3::new(0.32752866, -0.9383285, -0.38920045),
        Vec3::new(-0.8039383, 0.025978565, 0.77796006),
        0.0003095647,
        0.9996904,
    );
    assert_eq!(g.intersect(0, &r), None);
    let mut bsp = sah::build(&g, &sah::SahOptions::default());
    set_ropes(&mut bsp, RopeMode::Ropes);
    let v = bsp.view(g);
    assert_eq!(stack::occluded(&v, &r, &mut NoCounters), brute::occluded(&g, &r, &mut NoCounters));
    agree(&scene, &[r]);
}
