//! The built-in SPD generators and `scene::load` specs; at the paper's sizes, against
//! the NFF files of the SPD programs in `../shared/spd` (skipped without them).

use crate::common;

use glam::Vec3;
use ropebsp::scene::{self, Scene, SceneError, spd};
use std::collections::HashSet;

fn spec_error(r: Result<scene::Scene, SceneError>) -> String {
    match r {
        Err(SceneError::Spec(message)) => message,
        other => panic!("expected a spec error, got {other:?}"),
    }
}

#[test]
fn tetra_has_4_to_the_size_triangles() {
    for size in 1..=6 {
        let s = spd::generate("tetra", size).unwrap();
        assert_eq!(s.name, format!("tetra-{size}"));
        assert_eq!(s.geometry.triangles.len(), 4usize.pow(size));
        assert_eq!(s.len(), 4usize.pow(size));
        let b = s.bounds();
        assert_eq!((b.min, b.max), (Vec3::splat(-1.0), Vec3::ONE));
    }
}

#[test]
fn tetra_faces_point_outward() {
    // Each small tetrahedron is 4 consecutive triangles; each face's normal points
    // away from the fourth vertex.
    let s = spd::generate("tetra", 3).unwrap();
    for tet in s.geometry.triangles.chunks(4) {
        let centre = tet.iter().flat_map(|t| t.v).map(Vec3::from_array).sum::<Vec3>() / 12.0;
        for t in tet {
            let [a, b, c] = t.v.map(Vec3::from_array);
            assert!((b - a).cross(c - a).dot(a - centre) > 0.0);
        }
    }
}

#[test]
fn tetra_size_10_is_a_million_triangles() {
    let s = spd::generate("tetra", 10).unwrap();
    assert_eq!(s.len(), 1 << 20);
}

#[test]
fn balls_counts_and_touching_children() {
    for size in 0..=4u32 {
        let s = spd::generate("balls", size).unwrap();
        let spheres = (9usize.pow(size + 1) - 1) / 8;
        assert_eq!(s.geometry.spheres.len(), spheres);
        assert_eq!(s.geometry.polygons.len(), 1);
        assert_eq!(s.name, format!("balls-{size}"));
    }
    // Every sphere but the first touches one of three times its radius.
    let s = spd::generate("balls", 3).unwrap();
    let sp = &s.geometry.spheres;
    for c in &sp[1..] {
        let touches = sp.iter().any(|p| {
            let d = Vec3::from_array(p.center).distance(Vec3::from_array(c.center));
            (p.radius - 3.0 * c.radius).abs() < 1e-6 && (d - p.radius - c.radius).abs() < 1e-5
        });
        assert!(touches, "{c:?}");
    }
}

#[test]
fn unknown_generators_and_sizes_are_spec_errors() {
    let m = spec_error(spd::generate("teapot", 3));
    assert!(
        m.contains("unknown SPD generator 'teapot'") && m.contains("tetra") && m.contains("balls"),
        "{m}"
    );
    let m = spec_error(spd::generate("tetra", 11));
    assert!(m.contains("sizes 1 to 10"), "{m}");
    spec_error(spd::generate("tetra", 0));
    spec_error(spd::generate("balls", u32::MAX));
}

#[test]
fn load_specs() {
    assert_eq!(scene::load("spd:tetra").unwrap().name, "tetra-6");
    assert_eq!(scene::load("spd:balls").unwrap().len(), 7382);
    assert_eq!(scene::load("spd:balls:2").unwrap().len(), 92);
    let m = spec_error(scene::load("spd:tetra:big"));
    assert!(m.contains("'big' is not a whole number"), "{m}");
    assert_eq!(scene::load("spd:gears").unwrap().len(), 9345);
    assert_eq!(scene::load("spd:tree:3").unwrap().name, "tree-3");
    spec_error(scene::load("spd:teapot"));
    let m = spec_error(scene::load("scene.ply"));
    assert!(m.contains(".nff or .obj") && m.contains("spd:NAME[:SIZE]"), "{m}");
    spec_error(scene::load(""));
}

#[test]
fn load_by_extension_in_any_case() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/");
    assert_eq!(scene::load(&format!("{dir}upper_case.NFF")).unwrap().len(), 1);
    assert_eq!(scene::load(&format!("{dir}colored.obj")).unwrap().len(), 3);
}

/// The number of triangles, polygons, spheres and cones.
fn kinds(s: &Scene) -> [usize; 4] {
    let g = &s.geometry;
    [g.triangles.len(), g.polygons.len(), g.spheres.len(), g.cones.len()]
}

/// The largest difference of a coordinate or radius between two scenes of the same
/// primitives, kind by kind in order, and the largest over `max(1, |b's value|)`;
/// the vertex counts of their polygons agree.
fn largest_difference(a: &Scene, b: &Scene) -> (f32, f32) {
    let (a, b) = (&a.geometry, &b.geometry);
    let counts = |g: &ropebsp::geom::Geometry| g.polygons.iter().map(|p| p.count).collect::<Vec<_>>();
    assert_eq!(counts(a), counts(b), "polygon vertex counts");
    let mut numbers = Vec::new();
    for (s, t) in a.triangles.iter().zip(&b.triangles[..]) {
        numbers.extend(s.v.iter().flatten().zip(t.v.iter().flatten()));
    }
    numbers.extend(a.polygon_vertices.iter().flatten().zip(b.polygon_vertices.iter().flatten()));
    for (s, t) in a.spheres.iter().zip(&b.spheres[..]) {
        numbers.extend(s.center.iter().zip(&t.center));
        numbers.push((&s.radius, &t.radius));
    }
    for (s, t) in a.cones.iter().zip(&b.cones[..]) {
        numbers.extend(s.base.iter().chain(&s.apex).zip(t.base.iter().chain(&t.apex)));
        numbers.push((&s.base_radius, &t.base_radius));
        numbers.push((&s.apex_radius, &t.apex_radius));
    }
    numbers.into_iter().fold((0.0, 0.0), |(absolute, scaled), (x, y)| {
        let d = (x - y).abs();
        (d.max(absolute), (d / y.abs().max(1.0)).max(scaled))
    })
}

/// Generator `name` at its default size makes the objects of its NFF file, kind by
/// kind in the file's order within 1e-4 and within the rounding of the file's six
/// significant digits, in the same setting: camera, lights, background, surfaces
/// and the surface of every primitive.
fn generator_matches_its_file(name: &str) {
    let Some(dir) = common::shared_dir(&format!("{name}_generator_matches_its_file")) else {
        return;
    };
    let file = common::spd_scene(&dir, name);
    let generated = spd::generate(name, spd::default_size(name).unwrap()).unwrap();
    assert_eq!(kinds(&generated), kinds(&file), "{name}: triangles, polygons, spheres, cones");
    let (difference, scaled) = largest_difference(&generated, &file);
    println!("{name}: {} objects, largest difference {difference:e} ({scaled:e} scaled)", generated.len());
    assert!(difference < 1e-4, "{name}: a coordinate differs by {difference}");
    assert!(scaled < 1e-5, "{name}: a coordinate differs by {scaled} of its size");
    assert_eq!(generated.camera, file.camera, "{name}");
    assert_eq!(generated.lights, file.lights, "{name}");
    assert_eq!(generated.background, file.background, "{name}");
    assert_eq!(generated.materials, file.materials, "{name}");
    assert_eq!(generated.material_of, file.material_of, "{name}");
    assert!(generated.warnings.is_empty(), "{name}: {:?}", generated.warnings);
}

#[test]
fn balls_generator_matches_its_file() {
    generator_matches_its_file("balls");
}

#[test]
fn gears_generator_matches_its_file() {
    generator_matches_its_file("gears");
}

#[test]
fn mount_generator_matches_its_file() {
    generator_matches_its_file("mount");
}

#[test]
fn rings_generator_matches_its_file() {
    generator_matches_its_file("rings");
}

#[test]
fn tetra_generator_matches_its_file() {
    generator_matches_its_file("tetra");
}

#[test]
fn tree_generator_matches_its_file() {
    generator_matches_its_file("tree");
}

#[test]
fn gears_counts() {
    for size in 1..=5 {
        let s = spd::generate("gears", size).unwrap();
        let gears = size.pow(3) as usize;
        assert_eq!(kinds(&s), [0, 1 + 146 * gears, 0, 0], "size {size}");
        let faces = s.geometry.polygons.iter().filter(|p| p.count == 144).count();
        assert_eq!(faces, 2 * gears);
        assert_eq!(s.materials.len(), 1 + gears);
    }
    // The counts of the SPD program at the paper's size and either side of it.
    let len = |size| spd::generate("gears", size).unwrap().len();
    assert_eq!([len(3), len(4), len(5)], [3943, 9345, 18251]);
}

#[test]
fn gear_faces_and_sides() {
    let s = spd::generate("gears", 2).unwrap();
    let g = &s.geometry;
    let vertices = |k: usize| {
        let p = &g.polygons[k];
        &g.polygon_vertices[p.first as usize..][..p.count as usize]
    };
    // Each gear: its top (facing up), 144 side quads, its bottom (facing down), at
    // the same centre and 0.1 apart.
    for gear in 0..8 {
        let first = 1 + 146 * gear;
        let (top, bottom) = (&g.polygons[first], &g.polygons[first + 145]);
        assert!(top.normal[2] > 0.999 && bottom.normal[2] < -0.999);
        let z = |k| vertices(k)[0][2];
        assert!((z(first) - z(first + 145) - 0.1).abs() < 1e-6);
        assert!(vertices(first).iter().all(|v| v[2] == z(first)));
        let centre = |k| vertices(k).iter().map(|&v| Vec3::from_array(v)).sum::<Vec3>().truncate() / 144.0;
        assert!((centre(first) - centre(first + 145)).length() < 1e-6);
        for side in first + 1..first + 145 {
            let v = vertices(side);
            assert_eq!(v.len(), 4);
            assert!(g.polygons[side].normal[2].abs() < 1e-6, "a side quad is vertical");
        }
    }
}

#[test]
fn mount_counts_and_shared_vertices() {
    for size in 0..=7 {
        let s = spd::generate("mount", size).unwrap();
        let cells = 1usize << size;
        assert_eq!(kinds(&s), [2 * cells * cells, 0, 4, 0], "size {size}");
        // A watertight height field: the cells share their (2^size + 1)² corners.
        let corners: HashSet<[u32; 3]> =
            s.geometry.triangles.iter().flat_map(|t| t.v).map(|v| v.map(f32::to_bits)).collect();
        assert_eq!(corners.len(), (cells + 1) * (cells + 1), "size {size}");
        // Over [-1, 1]², its corners at height 0.
        assert!(corners.iter().all(|v| v[..2].iter().all(|&c| f32::from_bits(c).abs() <= 1.0)));
        for corner in [[-1.0, -1.0, 0.0f32], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]] {
            assert!(corners.contains(&corner.map(f32::to_bits)), "size {size}: {corner:?}");
        }
    }
    let len = |size| spd::generate("mount", size).unwrap().len();
    assert_eq!([len(5), len(6), len(7)], [2052, 8196, 32772]);
}

#[test]
fn mount_spheres_touch_in_a_pyramid() {
    let s = spd::generate("mount", 2).unwrap();
    let sp = &s.geometry.spheres;
    for (i, a) in sp.iter().enumerate() {
        assert_eq!(a.radius, 0.17);
        for b in &sp[i + 1..] {
            let d = Vec3::from_array(a.center).distance(Vec3::from_array(b.center));
            assert!((d - 0.34).abs() < 1e-5, "{a:?} {b:?}");
        }
    }
}

#[test]
fn rings_counts() {
    for size in 1..=8usize {
        let s = spd::generate("rings", size as u32).unwrap();
        let rings = size * (size + 1) * (2 * size + 1) / 6;
        assert_eq!(kinds(&s), [0, 1, 30 * rings, 30 * rings], "size {size}");
        assert_eq!(s.materials.len(), 1 + 6 * rings);
    }
    let len = |size| spd::generate("rings", size).unwrap().len();
    assert_eq!([len(6), len(7), len(8)], [5461, 8401, 12241]);
}

#[test]
fn rings_are_closed_pentagons() {
    // Every pentagon is 5 cylinders, each from a corner back to the one before it,
    // and a sphere on each corner, all of one radius.
    let s = spd::generate("rings", 2).unwrap();
    let g = &s.geometry;
    for (cones, spheres) in g.cones.chunks(5).zip(g.spheres.chunks(5)) {
        for k in 0..5 {
            let (c, s) = (&cones[k], &spheres[k]);
            assert_eq!(c.base, s.center);
            assert_eq!(c.apex, spheres[(k + 4) % 5].center);
            assert!(c.base_radius == 0.07412 && c.apex_radius == 0.07412 && s.radius == 0.07412);
        }
    }
}

#[test]
fn tree_counts() {
    for size in 0..=12 {
        let s = spd::generate("tree", size).unwrap();
        let branches = (1usize << (size + 1)) - 1;
        assert_eq!(kinds(&s), [0, 1, branches, branches], "size {size}");
    }
    let len = |size| spd::generate("tree", size).unwrap().len();
    assert_eq!([len(10), len(11), len(12)], [4095, 8191, 16383]);
}

#[test]
fn tree_branches_carry_spheres_and_narrow() {
    let s = spd::generate("tree", 5).unwrap();
    let g = &s.geometry;
    // The trunk stands on the field; every branch tip carries a sphere of its radius.
    assert_eq!((g.cones[0].base, g.cones[0].base_radius), ([0.0; 3], 0.15));
    for (c, s) in g.cones.iter().zip(&g.spheres[..]) {
        assert_eq!((c.apex, c.apex_radius), (s.center, s.radius));
        assert!((c.apex_radius / c.base_radius - 0.67).abs() < 1e-6);
    }
    // Every branch but the trunk starts where an earlier one ends.
    for c in &g.cones[1..] {
        assert!(g.spheres.iter().any(|s| s.center == c.base), "{c:?}");
    }
}

#[test]
fn largest_sizes_are_about_a_million_primitives() {
    for g in spd::GENERATORS {
        let len = spd::generate(g.name, g.max_size).unwrap().len();
        assert!((500_000..1_100_000).contains(&len), "{} {}: {len}", g.name, g.max_size);
        spec_error(spd::generate(g.name, g.max_size + 1));
        spec_error(spd::generate(g.name, g.min_size.wrapping_sub(1)));
    }
}

#[test]
fn a_size_out_of_range_says_which_sizes_there_are() {
    for spec in ["spd:tetra:-1", "spd:tetra:99999999999"] {
        let m = spec_error(scene::load(spec));
        assert!(m.contains("its sizes are 1 to 10") && !m.contains("whole number"), "{spec}: {m}");
    }
    let m = spec_error(scene::load("spd:nothing:-1"));
    assert!(m.contains("unknown SPD generator 'nothing'"), "{m}");
}
