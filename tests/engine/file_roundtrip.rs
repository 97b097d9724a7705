//! Round trips through `.bsp` files: the mapped tree answers every ray as the tree
//! in memory does, and the same input always gives the same bytes.

use crate::common;

use ropebsp::build::{Bsp, ropes::set_ropes, sah};
use ropebsp::file::{self, BspFile, Contents};
use ropebsp::layout::BuildRecord;
use ropebsp::rays::random_rays;
use ropebsp::scene::{Scene, spd};
use ropebsp::trace::{NoCounters, rope, stack};
use ropebsp::view::{BspView, RopeMode};

fn built(scene: &Scene, mode: RopeMode) -> (Bsp, BuildRecord) {
    let opts = sah::SahOptions::default();
    let mut bsp = sah::build(&scene.geometry.view(), &opts);
    set_ropes(&mut bsp, mode);
    (bsp, BuildRecord::sah(&opts, scene.len(), "test"))
}

/// Stack and rope traversals give the same hits on both views.
fn same_hits(a: &BspView<'_>, b: &BspView<'_>, scene: &Scene) {
    for r in random_rays(&scene.bounds(), 3000, 7) {
        let c = &mut NoCounters;
        assert_eq!(stack::closest(a, &r, c), stack::closest(b, &r, c), "{r:?}");
        assert_eq!(stack::occluded(a, &r, c), stack::occluded(b, &r, c), "{r:?}");
        if a.rope_mode != RopeMode::None {
            assert_eq!(rope::closest(a, &r, None, c), rope::closest(b, &r, None, c), "{r:?}");
            assert_eq!(rope::occluded(a, &r, None, c), rope::occluded(b, &r, None, c), "{r:?}");
        }
    }
}

#[test]
fn mapped_file_traces_like_memory() {
    let dir = tempdir("roundtrip");
    for scene in [spd::generate("tetra", 4).unwrap(), spd::generate("balls", 2).unwrap()] {
        for mode in [RopeMode::None, RopeMode::Ropes, RopeMode::Trees] {
            let (bsp, rec) = built(&scene, mode);
            let path = dir.join(format!("{}-{mode:?}.bsp", scene.name.replace(':', "_")));
            file::write(&path, &Contents::of_tree(scene.view(), &bsp, &rec)).unwrap();
            let f = file::open(&path).unwrap();
            f.verify().unwrap();
            let v = f.tree().unwrap();
            assert_eq!(v.nodes, &bsp.nodes[..]);
            assert_eq!(v.rope_mode, mode);
            assert_eq!(f.material_of(), &scene.material_of[..]);
            assert_eq!(f.materials(), &scene.materials[..]);
            assert_eq!(f.lights(), &scene.lights[..]);
            assert_eq!(f.camera(), scene.camera);
            assert_eq!(f.build_record(), Some(rec));
            assert_eq!(f.bytes().as_ptr() as usize % 64, 0);
            same_hits(&bsp.view(scene.geometry.view()), &v, &scene);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn writes_are_byte_identical_with_any_thread_count() {
    let scene = spd::generate("balls", 2).unwrap();
    let bytes = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let opts = sah::SahOptions { parallel_above: 64, ..Default::default() };
            let mut bsp = sah::build(&scene.geometry.view(), &opts);
            set_ropes(&mut bsp, RopeMode::Trees);
            file::to_bytes(&Contents::of_tree(
                scene.view(),
                &bsp,
                &BuildRecord::sah(&opts, scene.len(), "test"),
            ))
            .unwrap()
        })
    };
    let one = bytes(1);
    assert_eq!(one, bytes(1));
    assert_eq!(one, bytes(2));
    assert_eq!(one, bytes(4));
    let dir = tempdir("identical");
    let (bsp, rec) = built(&scene, RopeMode::Trees);
    for name in ["a.bsp", "b.bsp"] {
        file::write(dir.join(name), &Contents::of_tree(scene.view(), &bsp, &rec)).unwrap();
    }
    let a = std::fs::read(dir.join("a.bsp")).unwrap();
    assert_eq!(a, std::fs::read(dir.join("b.bsp")).unwrap());
    assert_eq!(a, file::to_bytes(&Contents::of_tree(scene.view(), &bsp, &rec)).unwrap());
    assert!(BspFile::from_bytes(&a).is_ok());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn shared_scenes_round_trip() {
    let Some(shared) = common::shared_dir("shared_scenes_round_trip") else { return };
    let dir = tempdir("shared");
    for name in ["spd/gears.nff", "models/cornellbox-original.obj"] {
        let scene = ropebsp::scene::load(shared.join(name).to_str().unwrap()).unwrap();
        let (bsp, rec) = built(&scene, RopeMode::Trees);
        let path = dir.join("scene.bsp");
        file::write(&path, &Contents::of_tree(scene.view(), &bsp, &rec)).unwrap();
        let f = file::open(&path).unwrap();
        f.verify().unwrap();
        assert_eq!(f.geometry().polygons, &scene.geometry.polygons[..], "{name}");
        same_hits(&bsp.view(scene.geometry.view()), &f.tree().unwrap(), &scene);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A fresh folder under the target directory.
fn tempdir(name: &str) -> std::path::PathBuf {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("file_roundtrip-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn median_trees_round_trip() {
    use ropebsp::build::median::{self, MedianOptions};
    let scene = spd::generate("balls", 2).unwrap();
    let opts = MedianOptions::default();
    let mut bsp = median::build(&scene.geometry.view(), &opts);
    set_ropes(&mut bsp, RopeMode::Trees);
    let rec = BuildRecord::median(&opts, scene.len(), "test");
    let f =
        BspFile::from_bytes(&file::to_bytes(&Contents::of_tree(scene.view(), &bsp, &rec)).unwrap()).unwrap();
    assert_eq!(f.build_record().map(|r| r.method_name()), Some("median"));
    same_hits(&bsp.view(scene.geometry.view()), &f.tree().unwrap(), &scene);
}
