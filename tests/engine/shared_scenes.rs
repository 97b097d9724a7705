//! The readers and generators against the reference data in `../shared`: object
//! counts, bounding boxes, views and lights of the SPD files, triangle counts of
//! the models, generators against the SPD files, and a concave gear face.

use crate::common;

use glam::Vec3;
use ropebsp::geom::{Ray, intersect_polygon};
use ropebsp::layout::Camera;
use ropebsp::scene::{self, Scene, nff, spd};

/// One SPD file as its README describes it.
struct Expected {
    name: &'static str,
    /// Triangles, polygons (more than 3 vertices), spheres, cones.
    kinds: [usize; 4],
    min: [f32; 3],
    max: [f32; 3],
    lights: usize,
    surfaces: usize,
    from: [f32; 3],
    at: [f32; 3],
}

/// The README's tables (boxes with the exact cone bound).
const SPD: [Expected; 6] = [
    Expected {
        name: "balls",
        kinds: [0, 1, 7381, 0],
        min: [-12.0, -12.0, -0.5],
        max: [12.0, 12.0, 0.830567],
        lights: 3,
        surfaces: 2,
        from: [2.1, 1.3, 1.7],
        at: [0.0, 0.0, 0.0],
    },
    Expected {
        name: "gears",
        kinds: [0, 9345, 0, 0],
        min: [-2.0, -2.0, 0.0],
        max: [2.0, 2.0, 1.0],
        lights: 5,
        surfaces: 65,
        from: [-1.1, -2.1, 2.6],
        at: [0.0, 0.0, 0.0],
    },
    Expected {
        name: "mount",
        kinds: [8192, 0, 4, 0],
        min: [-1.15961, -1.0, -0.702953],
        max: [1.0, 1.15961, 1.37821],
        lights: 1,
        surfaces: 2,
        from: [-1.6, 1.6, 1.7],
        at: [0.0, 0.0, 0.0],
    },
    Expected {
        name: "rings",
        kinds: [0, 1, 4200, 4200],
        min: [-10.8389, 1.65358, -9.33895],
        max: [8.83895, 20.905, 10.3389],
        lights: 3,
        surfaces: 841,
        from: [-1.0, -2.61313, 0.5],
        at: [-1.0, -1.61313, 0.5],
    },
    Expected {
        name: "tetra",
        kinds: [4096, 0, 0, 0],
        min: [-1.0, -1.0, -1.0],
        max: [1.0, 1.0, 1.0],
        lights: 1,
        surfaces: 1,
        from: [1.02285, -3.17715, -2.17451],
        at: [-0.004103, -0.004103, 0.216539],
    },
    Expected {
        name: "tree",
        kinds: [0, 1, 4095, 4095],
        min: [-50.0, -50.0, 0.0],
        max: [50.0, 50.0, 3.13749],
        lights: 7,
        surfaces: 2,
        from: [4.5, 0.4, 2.0],
        at: [0.0, 0.0, 1.5],
    },
];

/// Within 1e-4 relative (absolute below 1).
fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-4 * b.abs().max(1.0)
}

fn kinds(s: &Scene) -> [usize; 4] {
    let g = &s.geometry;
    [g.triangles.len(), g.polygons.len(), g.spheres.len(), g.cones.len()]
}

fn assert_box(s: &Scene, e: &Expected) {
    let b = s.bounds();
    for a in 0..3 {
        assert!(close(b.min[a], e.min[a]) && close(b.max[a], e.max[a]), "{}: box {b:?}", s.name);
    }
}

fn load_spd(dir: &std::path::Path, name: &str) -> Scene {
    nff::load(&dir.join("spd").join(format!("{name}.nff"))).unwrap()
}

#[test]
fn spd_files_have_the_readme_counts_boxes_and_views() {
    let Some(dir) = common::shared_dir("spd_files_have_the_readme_counts_boxes_and_views") else {
        return;
    };
    for e in &SPD {
        let s = load_spd(&dir, e.name);
        assert_eq!(s.name, e.name);
        assert!(s.warnings.is_empty(), "{}: {:?}", e.name, s.warnings);
        assert_eq!(kinds(&s), e.kinds, "{}", e.name);
        assert_eq!(s.len(), e.kinds.iter().sum::<usize>());
        assert_box(&s, e);
        assert_eq!(s.lights.len(), e.lights, "{}", e.name);
        assert!(s.lights.iter().all(|l| l.color == [1.0; 3]));
        assert_eq!(s.materials.len(), e.surfaces, "{}", e.name);
        assert_eq!(s.background, [0.078, 0.361, 0.753]);
        let c = s.camera.unwrap();
        assert_eq!((c.from, c.at, c.angle, c.resolution), (e.from, e.at, 45.0, [512, 512]), "{}", e.name);
    }
}

#[test]
fn spd_files_load_by_spec() {
    let Some(dir) = common::shared_dir("spd_files_load_by_spec") else {
        return;
    };
    let path = dir.join("spd/tetra.nff");
    let s = scene::load(path.to_str().unwrap()).unwrap();
    assert_eq!(s.len(), 4096);
}

#[test]
fn models_have_the_readme_triangle_counts() {
    let Some(dir) = common::shared_dir("models_have_the_readme_triangle_counts") else {
        return;
    };
    let models = [
        ("cornellbox-original", 36),
        ("suzanne", 968),
        ("teapot", 6320),
        ("sponza", 66454),
        ("stanford-bunny", 69451),
    ];
    for (name, triangles) in models {
        let path = dir.join("models").join(format!("{name}.obj"));
        let s = scene::load(path.to_str().unwrap()).unwrap();
        assert_eq!(s.name, name);
        assert_eq!(s.geometry.triangles.len(), triangles, "{name}");
        assert_eq!(s.len(), triangles, "{name}");
        assert_eq!(s.camera, None);
    }
}

#[test]
fn model_quirks() {
    let Some(dir) = common::shared_dir("model_quirks") else {
        return;
    };
    let models = dir.join("models");
    // Cornell box: 8 materials from its .mtl, plus the default; the README's box.
    let s = scene::obj::load(&models.join("cornellbox-original.obj")).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.materials.len(), 9);
    assert!(s.material_of.iter().all(|&m| m > 0));
    let b = s.bounds();
    assert_eq!((b.min, b.max), (Vec3::new(-1.02, 0.0, -1.04), Vec3::new(1.0, 1.99, 0.99)));
    // Sponza's one zero-area triangle is kept and reported.
    let s = scene::obj::load(&models.join("sponza.obj")).unwrap();
    assert_eq!(s.warnings, ["triangles with no area kept (no ray hits them): 1"]);
}

#[test]
fn tetra_generator_gives_the_triangles_of_the_file() {
    let Some(dir) = common::shared_dir("tetra_generator_gives_the_triangles_of_the_file") else {
        return;
    };
    let file = load_spd(&dir, "tetra");
    let generated = spd::generate("tetra", 6).unwrap();
    // The same triangles, vertex for vertex, in the same order.
    assert_eq!(generated.geometry.triangles[..], file.geometry.triangles[..]);
    assert_same_setting(&generated, &file);
    assert_box(&generated, &SPD[4]);
}

#[test]
fn balls_generator_gives_the_spheres_of_the_file() {
    let Some(dir) = common::shared_dir("balls_generator_gives_the_spheres_of_the_file") else {
        return;
    };
    let file = load_spd(&dir, "balls");
    let generated = spd::generate("balls", 4).unwrap();
    assert_eq!(kinds(&generated), kinds(&file));
    assert_box(&generated, &SPD[0]);
    // The file has 6 significant digits.
    for (g, f) in generated.geometry.spheres.iter().zip(&file.geometry.spheres[..]) {
        let d = Vec3::from_array(g.center) - Vec3::from_array(f.center);
        assert!(d.abs().max_element() < 1e-5 && (g.radius - f.radius).abs() < 1e-6, "{g:?} vs {f:?}");
    }
    assert_eq!(generated.geometry.polygons[..], file.geometry.polygons[..]);
    assert_eq!(generated.geometry.polygon_vertices[..], file.geometry.polygon_vertices[..]);
    assert_same_setting(&generated, &file);
}

/// Same camera, lights, background, surfaces and surface of every primitive.
fn assert_same_setting(generated: &Scene, file: &Scene) {
    assert_eq!(generated.camera, file.camera);
    assert_eq!(generated.lights, file.lights);
    assert_eq!(generated.background, file.background);
    assert_eq!(generated.materials, file.materials);
    assert_eq!(generated.material_of, file.material_of);
}

#[test]
fn gear_face_is_concave() {
    let Some(dir) = common::shared_dir("gear_face_is_concave") else {
        return;
    };
    let s = load_spd(&dir, "gears");
    let g = &s.geometry;
    let gons: Vec<_> = g.polygons.iter().filter(|p| p.count == 144).collect();
    assert_eq!(gons.len(), 128);
    let poly = gons[0];
    let v: Vec<Vec3> =
        g.polygon_vertices[poly.first as usize..][..144].iter().map(|&p| Vec3::from_array(p)).collect();
    let z = v[0].z;
    assert!(v.iter().all(|p| p.z == z));
    let centre = v.iter().sum::<Vec3>() / 144.0;
    let radius = |p: Vec3| (p - centre).truncate().length();
    let root = v.iter().map(|&p| radius(p)).fold(f32::INFINITY, f32::min);
    // Two consecutive corners at the root radius are the bottom of a notch; the
    // corners before and after them are tooth tips.
    let k = (0..144).find(|&k| close(radius(v[k]), root) && close(radius(v[(k + 1) % 144]), root)).unwrap();
    let (tip_a, bottom_a, bottom_b, tip_b) = (v[(k + 143) % 144], v[k], v[(k + 1) % 144], v[(k + 2) % 144]);
    assert!(radius(tip_a) > root * 1.05 && radius(tip_b) > root * 1.05);
    // A point in the notch: beyond the notch bottom, inside the triangle of the
    // centre and the two tips (so inside the gear's convex hull).
    let bottom_mid = (bottom_a + bottom_b) / 2.0;
    let tip_mid = (tip_a + tip_b) / 2.0;
    let notch = bottom_mid + (tip_mid - bottom_mid) * 0.5;
    let side = |a: Vec3, b: Vec3, p: Vec3| (b - a).truncate().perp_dot((p - a).truncate());
    let inside_hull_triangle = [(centre, tip_a), (tip_a, tip_b), (tip_b, centre)]
        .iter()
        .map(|&(a, b)| side(a, b, notch).signum())
        .collect::<Vec<_>>();
    assert!(inside_hull_triangle.windows(2).all(|w| w[0] == w[1]), "the notch point is outside the hull");
    assert!(side(bottom_a, bottom_b, notch).signum() != side(bottom_a, bottom_b, centre).signum());
    // A point in the solid part, halfway between the centre and the notch bottom.
    let solid = (centre + bottom_mid) / 2.0;

    let above = Vec3::new(0.0, 0.0, 1.0);
    let tilt = Vec3::new(0.1, -0.05, 1.0);
    for offset in [above, tilt] {
        let through = |p: Vec3| Ray::new(p + offset, -offset);
        assert_eq!(intersect_polygon(poly, &g.polygon_vertices, &through(notch)), None);
        let t = intersect_polygon(poly, &g.polygon_vertices, &through(solid)).expect("the solid part is hit");
        assert!((t - 1.0).abs() < 1e-5);
    }
}

#[test]
fn camera_up_is_kept_as_written() {
    let Some(dir) = common::shared_dir("camera_up_is_kept_as_written") else {
        return;
    };
    let s = load_spd(&dir, "tetra");
    let expected = Camera {
        from: [1.02285, -3.17715, -2.17451],
        at: [-0.004103, -0.004103, 0.216539],
        up: [-0.816497, -0.816497, 0.816497],
        angle: 45.0,
        resolution: [512, 512],
    };
    assert_eq!(s.camera, Some(expected));
}
