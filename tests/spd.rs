//! The built-in SPD generators and `scene::load` specs (no reference data needed).

use glam::Vec3;
use ropebsp::scene::{self, SceneError, spd};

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
    spec_error(scene::load("spd:gears"));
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

#[test]
fn a_size_out_of_range_says_which_sizes_there_are() {
    for spec in ["spd:tetra:-1", "spd:tetra:99999999999"] {
        let m = spec_error(scene::load(spec));
        assert!(m.contains("its sizes are 1 to 10") && !m.contains("whole number"), "{spec}: {m}");
    }
    let m = spec_error(scene::load("spd:nothing:-1"));
    assert!(m.contains("unknown SPD generator 'nothing'"), "{m}");
}
