//! Where the paper fixes the configuration, our structures are its: the uniform
//! grid at Table 2's own resolutions, and Kaplan's tree over the ε-box on tetra.

use crate::common;
use ropebsp::lab::measure::{paper_row, paper_rows};
use ropebsp::method::{self, GridChoice, Settings};

/// `ours` within `tolerance` (relative) of `theirs`.
fn near(what: &str, ours: f64, theirs: f64, tolerance: f64) {
    let off = (ours - theirs).abs() / theirs.abs().max(1e-9);
    assert!(off <= tolerance, "{what}: ours {ours:.4}, the paper's {theirs:.4}, {:.1}% off", 100.0 * off);
}

#[test]
fn the_grid_at_the_papers_resolutions_has_its_structure() {
    let Some(dir) = common::shared_dir("the_grid_at_the_papers_resolutions_has_its_structure") else {
        return;
    };
    let rows = paper_rows();
    for name in ["balls", "gears", "mount", "rings", "tetra", "tree"] {
        let scene = common::spd_scene(&dir, name);
        let paper = paper_row(&rows, name, scene.len(), "G").expect("the paper's G row");
        let res = paper.grid_res.expect("the paper's grid resolution");
        let settings = Settings { grid: GridChoice::Cells(res), ..Settings::default() };
        let g = method::find("G").unwrap().build(&scene.view(), &settings).unwrap();
        let (ours, _) = g.structure.accel(scene.geometry.view()).cells(&settings.cost());
        let p = &paper.measure;
        assert_eq!(ours.cells, p.nc, "{name}: NC");
        near(&format!("{name} RETNC"), ours.retnc(), p.retnc, 0.05);
        near(&format!("{name} REVWV"), ours.revwv(), p.revwv, 0.05);
        near(&format!("{name} NADC"), ours.nadc(), p.nadc, 0.05);
        near(&format!("{name} NAOIFC"), ours.naoifc(), p.naoifc, 0.05);
    }
}

#[test]
fn kaplans_tree_over_the_eps_box_is_the_papers_on_tetra() {
    let Some(dir) = common::shared_dir("kaplans_tree_over_the_eps_box_is_the_papers_on_tetra") else {
        return;
    };
    let scene = common::spd_scene(&dir, "tetra");
    let rows = paper_rows();
    let p = &paper_row(&rows, "tetra", scene.len(), "A").unwrap().measure;
    let settings = Settings::default();
    let cells = |name| {
        let m = method::find(name).unwrap().build(&scene.view(), &settings).unwrap();
        m.structure.accel(scene.geometry.view()).cells(&settings.cost()).0
    };
    let eps = cells("Ae");
    near("tetra A(ε) NC", eps.cells as f64, p.nc as f64, 0.10);
    near("tetra A(ε) NADC", eps.nadc(), p.nadc, 0.10);
    // Without it, the median planes pass through the Sierpinski vertices.
    assert!((cells("A").cells as f64) < 0.5 * p.nc as f64);
}
