//! The ray invariants of the SPD scenes: the rays a correct renderer casts, by
//! kind, whatever its acceleration structure, against those of the same group's
//! 1999 statistics (`../shared/paper/havran-stats/havran_stats_grids.txt`, 513 ×
//! 513 eye rays): every count within the SPD's 10%, but for the differences named
//! in `DIFFERENT`, which must stay what they are.

use crate::common;
use ropebsp::Accel;
use ropebsp::build::{ropes::set_ropes, sah};
use ropebsp::render::{RayCounts, RenderOptions, render};
use ropebsp::view::RopeMode;

/// Our count of one kind of ray.
type Count = fn(&RayCounts) -> u64;

/// The invariants' rows, in the file's words, and our count of each.
const ROWS: [(&str, Count); 6] = [
    ("PrimaryRay[-]", |c| c.eye),
    ("UsedIntPrimRay[-]", |c| c.eye_hits),
    ("ShadowRay[-]", |c| c.shadow),
    ("UsedIntShadRay[-]", |c| c.shadow_blocked),
    ("SecondaryRay[-]", |c| c.reflected + c.refracted),
    ("UsedIntSecRay[-]", |c| c.secondary_hits),
];

/// Counts that differ by more than 10%, with our count over theirs as measured:
/// each must stay within 2% of it. Ours casts shadow rays from surfaces seen from
/// inside a transparent object too, and a transparent object blocks them; by
/// these counts the group's renderer did neither: the differences are on the
/// scenes with transmitting surfaces, mount's four glass spheres and gears'
/// gears, and on their shadow rays alone.
const DIFFERENT: [(&str, &str, f64); 3] = [
    ("gears", "UsedIntShadRay[-]", 1_224_723.0 / 1_057_557.0),
    ("mount", "ShadowRay[-]", 414_436.0 / 361_037.0),
    ("mount", "UsedIntShadRay[-]", 254_278.0 / 74_555.0),
];

#[test]
fn spd_ray_counts_match_the_groups_invariants() {
    let Some(dir) = common::shared_dir("spd_ray_counts_match_the_groups_invariants") else { return };
    let text = std::fs::read_to_string(dir.join("paper/havran-stats/havran_stats_grids.txt")).unwrap();
    let header: Vec<&str> = text
        .lines()
        .find(|l| l.trim_start().starts_with("balls"))
        .expect("the table's scene names")
        .split_whitespace()
        .collect();
    let theirs = |row: &str, scene: &str| -> f64 {
        // The table's row, not the definition above it.
        let numbers = |l: &str| -> Option<Vec<f64>> {
            let mut words = l.split_whitespace();
            (words.next() == Some(row)).then(|| words.map(|w| w.parse().ok()).collect()).flatten()
        };
        let values = text.lines().find_map(numbers).unwrap_or_else(|| panic!("no row {row}"));
        values[header.iter().position(|&h| h == scene).unwrap()]
    };
    for name in ["balls", "gears", "mount", "rings", "tetra", "tree"] {
        let scene = common::spd_scene(&dir, name);
        let mut bsp = sah::build(&scene.geometry.view(), &sah::SahOptions::default());
        set_ropes(&mut bsp, RopeMode::Trees);
        let accel = Accel::tree(bsp.view(scene.geometry.view()));
        let counts = render(&scene.view(), &accel, &RenderOptions::default(), &|| {}).unwrap().counts;
        for (row, ours) in ROWS {
            let (ours, theirs) = (ours(&counts) as f64, theirs(row, name));
            let ratio =
                if theirs == 0.0 { if ours == 0.0 { 1.0 } else { f64::INFINITY } } else { ours / theirs };
            match DIFFERENT.iter().find(|d| d.0 == name && d.1 == row) {
                Some(&(_, _, measured)) => {
                    assert!((ratio / measured - 1.0).abs() < 0.02, "{name} {row}: {ours} against {theirs}")
                }
                None => {
                    assert!((ratio - 1.0).abs() <= 0.10, "{name} {row}: {ours} against {theirs}, {ratio:.3}")
                }
            }
        }
    }
}
