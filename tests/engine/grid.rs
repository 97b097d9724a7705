//! The cases that break a 3D-DDA: rays through cell edges and corners, rays lying
//! in cell planes, zero direction components of both signs, origins inside and
//! outside the grid, flat grids, an empty scene and a single primitive. Every
//! answer is brute force's, with and without mailboxes, raw and cleaned.

use crate::common;

use glam::Vec3;
use ropebsp::build::clean::clean_grid;
use ropebsp::build::grid::{self, Resolution};
use ropebsp::geom::{Aabb, Ray};
use ropebsp::layout::Sphere;
use ropebsp::rays::{Rng, random_rays};
use ropebsp::scene::{Scene, SceneBuilder};
use ropebsp::trace::mailbox::{HashedMailbox, StampMailbox};
use ropebsp::trace::{NoCounters, Stats, brute, grid as dda};

fn agree(scene: &Scene, res: Resolution, rays: &[Ray]) {
    let g = scene.geometry.view();
    let raw = grid::build(&g, res).unwrap();
    let mut cleaned = raw.clone();
    clean_grid(&mut cleaned, &g);
    let mut stamps = StampMailbox::new(g.len());
    for grid in [&raw, &cleaned] {
        let v = grid.view(g);
        for r in rays {
            let want = brute::closest(&g, r, &mut NoCounters);
            let blocked = brute::occluded(&g, r, &mut NoCounters);
            assert_eq!(dda::closest(&v, r, &mut NoCounters), want, "{res:?} {r:?}");
            assert_eq!(dda::occluded(&v, r, &mut NoCounters), blocked, "{res:?} occluded {r:?}");
            let mut hashed = HashedMailbox::<8>::default();
            assert_eq!(dda::closest_in(&v, r, &mut hashed, &mut NoCounters), want, "hashed {r:?}");
            assert_eq!(dda::closest_in(&v, r, &mut stamps, &mut NoCounters), want, "stamps {r:?}");
            assert_eq!(dda::occluded_in(&v, r, &mut stamps, &mut NoCounters), blocked, "stamps {r:?}");
        }
    }
}

/// Rays at and along the integer planes, edges and corners of `bounds`, from
/// inside and outside, axis-parallel with ±0, and in planes at an angle.
pub(crate) fn plane_rays(bounds: &Aabb, rng: &mut Rng) -> Vec<Ray> {
    let mut rays = Vec::new();
    let (lo, hi) = (bounds.min.floor(), bounds.max.ceil());
    for _ in 0..400 {
        let corner = Vec3::new(
            rng.range(lo.x, hi.x + 1.0).floor(),
            rng.range(lo.y, hi.y + 1.0).floor(),
            rng.range(lo.z, hi.z + 1.0).floor(),
        );
        let o = bounds.center() + rng.unit_vector() * bounds.extent().length();
        rays.push(Ray::new(o, corner - o));
        rays.push(Ray::new(corner, rng.unit_vector()));
        for a in 0..3 {
            for zero in [0.0f32, -0.0] {
                let mut d = Vec3::splat(zero);
                d[a] = if rng.f32() < 0.5 { 1.0 } else { -1.0 };
                let mut outside = corner;
                outside[a] = lo[a] - 1.0;
                rays.push(Ray::new(outside, d));
                rays.push(Ray::new(corner, d));
                // In one plane, at an angle within it.
                let mut d = rng.unit_vector();
                d[a] = zero;
                rays.push(Ray::new(corner - d * 10.0, d));
                rays.push(Ray::new(corner, d));
            }
        }
        // Along a cell edge: two zero components.
        let a = (rng.next_u64() % 3) as usize;
        let mut d = Vec3::splat(if rng.f32() < 0.5 { 0.0 } else { -0.0 });
        d[a] = 1.0;
        rays.push(Ray::new(corner - d * 20.0, d));
    }
    rays
}

#[test]
fn rays_on_cell_planes_edges_and_corners() {
    let scene = common::lattice();
    let mut rng = Rng::new(1);
    let rays = plane_rays(&scene.bounds(), &mut rng);
    agree(&scene, Resolution::Cells([6, 6, 3]), &rays);
    agree(&scene, Resolution::Cells([12, 3, 6]), &rays);
    agree(&scene, Resolution::Cells([1, 1, 1]), &rays);
    agree(&scene, Resolution::Density(7.0), &rays);
}

#[test]
fn random_rays_segments_and_distant_origins() {
    let scene = common::lattice();
    let rays = common::mixed_rays(&scene, 4000, 3);
    agree(&scene, Resolution::Cells([6, 6, 3]), &rays);
    agree(&scene, Resolution::Density(3.0), &rays);
}

#[test]
fn flat_grids() {
    let mut flat = SceneBuilder::default();
    let mut line = SceneBuilder::default();
    for i in 0..40 {
        let x = i as f32 * 0.5;
        flat.triangle([[x, 0.0, 0.0], [x + 0.4, 0.0, 0.0], [x, 0.4 + (i % 3) as f32, 0.0]], 0);
        line.triangle([[x, 0.0, 0.0], [x + 0.4, 0.0, 0.0], [x + 0.2, 0.0, 0.0]], 0);
    }
    for scene in [flat.finish("flat"), line.finish("line")] {
        let g = grid::build(&scene.geometry.view(), Resolution::Cells([8, 8, 8])).unwrap();
        assert_eq!(g.header.resolution[2], 1, "a flat axis has one cell");
        let mut rng = Rng::new(4);
        let mut rays =
            random_rays(&Aabb::new(Vec3::new(-1.0, -1.0, -1.0), Vec3::new(21.0, 4.0, 1.0)), 3000, 6);
        rays.extend(plane_rays(&scene.bounds(), &mut rng));
        agree(&scene, Resolution::Cells([8, 8, 8]), &rays);
        agree(&scene, Resolution::Density(4.0), &rays);
    }
}

#[test]
fn one_primitive_and_empty_scenes() {
    let mut b = SceneBuilder::default();
    b.sphere(Sphere { center: [1.0, 2.0, 3.0], radius: 0.5 }, 0);
    let one = b.finish("one");
    let rays = random_rays(&Aabb::new(Vec3::splat(0.0), Vec3::splat(4.0)), 2000, 1);
    agree(&one, Resolution::Cells([3, 3, 3]), &rays);
    agree(&one, Resolution::Density(1.0), &rays);
    let empty = SceneBuilder::default().finish("empty");
    agree(&empty, Resolution::Density(1.0), &rays);
    agree(&empty, Resolution::Cells([4, 4, 4]), &rays);
}

#[test]
fn mailboxes_save_tests_on_straddling_primitives() {
    // Large spheres in a fine grid: each is referenced in many cells.
    let mut b = SceneBuilder::default();
    for i in 0..4 {
        b.sphere(Sphere { center: [i as f32 * 3.0, 0.0, 0.0], radius: 1.4 }, 0);
    }
    let scene = b.finish("big");
    let g = scene.geometry.view();
    let grid = grid::build(&g, Resolution::Cells([40, 10, 10])).unwrap();
    let v = grid.view(g);
    let ray = Ray::new(Vec3::new(-5.0, 1.3, 0.1), Vec3::new(1.0, 0.0, 0.0));
    let (mut plain, mut boxed) = (Stats::default(), Stats::default());
    let want = dda::closest(&v, &ray, &mut plain);
    let mut mb = StampMailbox::new(g.len());
    assert_eq!(dda::closest_in(&v, &ray, &mut mb, &mut boxed), want);
    assert!(boxed.mailbox_hits > 0 && boxed.intersection_tests <= g.len() as u64, "{boxed:?}");
    assert_eq!(boxed.intersection_tests + boxed.mailbox_hits, plain.intersection_tests);
}
