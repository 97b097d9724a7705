//! `format/golden.bsp`: a small file of format 1.0 with every primitive kind and
//! rope trees. It opens, traverses to known hits, and today's writer still writes
//! it byte for byte (set `ROPEBSP_BLESS_GOLDEN=1` to rewrite it after a deliberate
//! format change, with a new version number).

use glam::Vec3;
use ropebsp::build::{ropes::add_ropes, sah};
use ropebsp::file;
use ropebsp::geom::{Hit, Ray};
use ropebsp::layout::{BuildRecord, Camera, Cone, Light, Sphere};
use ropebsp::scene::{DEFAULT_MATERIAL, Scene, SceneBuilder};
use ropebsp::trace::{NoCounters, brute, rope, stack};
use ropebsp::view::RopeMode;

const GOLDEN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/format/golden.bsp");

/// Two triangles, a square, a sphere and a cylinder, two materials, a light, a camera.
fn scene() -> Scene {
    let mut b = SceneBuilder::default();
    b.materials =
        vec![DEFAULT_MATERIAL, ropebsp::layout::Material { color: [1.0, 0.2, 0.1], ..DEFAULT_MATERIAL }];
    b.triangle([[0.0, 0.0, 0.0], [4.0, 0.0, 0.0], [0.0, 0.0, 4.0]], 0);
    b.triangle([[4.0, 0.0, 0.0], [4.0, 0.0, 4.0], [0.0, 0.0, 4.0]], 0);
    b.polygon(&[[0.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 4.0, 4.0], [0.0, 0.0, 4.0]], 1);
    b.sphere(Sphere { center: [2.0, 1.0, 2.0], radius: 1.0 }, 1);
    b.cone(Cone { base: [3.0, 0.0, 1.0], base_radius: 0.5, apex: [3.0, 3.0, 1.0], apex_radius: 0.25 }, 0);
    b.lights = vec![Light { position: [5.0, 5.0, 5.0], color: [1.0; 3] }];
    b.camera = Some(Camera {
        from: [8.0, 6.0, 9.0],
        at: [2.0, 1.0, 2.0],
        up: [0.0, 1.0, 0.0],
        angle: 40.0,
        resolution: [64, 64],
    });
    b.background = [0.1, 0.2, 0.3];
    b.finish("golden")
}

fn bytes() -> Vec<u8> {
    let scene = scene();
    let opts = sah::SahOptions { perfect_splits: false, ..Default::default() };
    let mut bsp = sah::build(&scene.view(), &opts);
    add_ropes(&mut bsp, RopeMode::Trees);
    file::to_bytes(&bsp, &scene, &BuildRecord::sah(&opts, scene.len(), "ropebsp golden")).unwrap()
}

/// Rays and the hits brute force found for them when the file was made: (t, primitive).
fn known() -> Vec<(Ray, Option<(f32, u32)>)> {
    let r = |o: [f32; 3], d: [f32; 3]| Ray::new(Vec3::from(o), Vec3::from(d));
    vec![
        (r([2.0, 5.0, 2.0], [0.0, -1.0, 0.0]), Some((3.0, 3))),
        (r([1.0, 5.0, 3.5], [0.0, -1.0, 0.0]), Some((5.0, 1))),
        (r([1.0, 5.0, 1.0], [0.0, -1.0, 0.0]), Some((5.0, 0))),
        (r([5.0, 1.0, 2.0], [-1.0, 0.0, 0.0]), Some((2.0, 3))),
        (r([5.0, 3.5, 3.5], [-1.0, 0.0, 0.0]), Some((5.0, 2))),
        (r([5.0, 1.5, 1.0], [-1.0, 0.0, 0.0]), Some((1.625, 4))),
        (r([5.0, 5.0, 5.0], [1.0, 1.0, 1.0]), None),
        (r([8.0, 6.0, 9.0], [-6.0, -5.0, -7.0]), Some((0.9046537, 3))),
    ]
}

#[test]
fn golden_file_opens_and_traces_to_known_hits() {
    if std::env::var("ROPEBSP_BLESS_GOLDEN").as_deref() == Ok("1") {
        std::fs::write(GOLDEN, bytes()).unwrap();
    }
    assert!(
        std::fs::read(GOLDEN).unwrap() == bytes(),
        "format/golden.bsp differs from what the writer writes"
    );
    let f = file::open(GOLDEN).unwrap();
    f.verify().unwrap();
    let v = f.view();
    assert_eq!(v.rope_mode, RopeMode::Trees);
    assert_eq!(v.geometry.len(), 5);
    assert_eq!(f.lights().len(), 1);
    assert_eq!(f.tree_record().background, [0.1, 0.2, 0.3]);
    assert_eq!(f.build_record().unwrap().tool_name(), "ropebsp golden");
    for (ray, want) in known() {
        let want = want.map(|(t, prim)| Hit { t, prim });
        let c = &mut NoCounters;
        let brute = brute::closest(&v.geometry, &ray, c);
        assert_eq!(brute, want, "brute force, {ray:?}");
        assert_eq!(stack::closest(&v, &ray, c), want, "stack, {ray:?}");
        assert_eq!(rope::closest(&v, &ray, None, c).unwrap().hit, want, "rope trees, {ray:?}");
    }
}
