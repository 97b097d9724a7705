//! The textbook 3D-DDA (`lab::dda`) against brute force, ray for ray: over method
//! G's grid of each SPD scene (eye, random, shadow, segment and reflection rays),
//! and over grids of the lattice on the rays through cell planes, edges and
//! corners that break a 3D-DDA.

use crate::common;

use ropebsp::build::grid::{self, Resolution};
use ropebsp::lab::dda::{self, TextbookDda};
use ropebsp::method::{self, Settings, Structure};
use ropebsp::rays::Rng;
use ropebsp::trace::{NoCounters, brute};

#[test]
fn textbook_dda_agrees_with_brute_force_on_spd_scenes() {
    let Some(dir) = common::shared_dir("textbook_dda_agrees_with_brute_force_on_spd_scenes") else { return };
    for name in ["balls", "gears", "mount", "rings", "tetra", "tree"] {
        let scene = common::spd_scene(&dir, name);
        let view = scene.view();
        let built = method::find("G").unwrap().build(&view, &Settings::default()).unwrap();
        let Structure::Grid(grid) = &built.structure else { panic!("G builds a grid") };
        let work = common::workload(&scene, 64, 4000, 7);
        common::agrees::assert_agrees(&scene, &work, "G", &TextbookDda(grid.view(view.geometry)));
    }
}

#[test]
fn textbook_dda_agrees_on_cell_planes_edges_and_corners() {
    let scene = common::lattice();
    let g = scene.geometry.view();
    let mut rays = crate::grid::plane_rays(&scene.bounds(), &mut Rng::new(1));
    rays.extend(common::mixed_rays(&scene, 4000, 3));
    for res in [Resolution::Cells([6, 6, 3]), Resolution::Cells([12, 12, 6]), Resolution::Cells([5, 7, 2])] {
        let built = grid::build(&g, res).unwrap();
        let v = built.view(g);
        for r in &rays {
            let want = brute::closest(&g, r, &mut NoCounters);
            assert_eq!(dda::closest(&v, r, &mut NoCounters), want, "{res:?} {r:?}");
            let blocked = brute::occluded(&g, r, &mut NoCounters);
            assert_eq!(dda::occluded(&v, r, &mut NoCounters), blocked, "{res:?} occluded {r:?}");
        }
    }
}
