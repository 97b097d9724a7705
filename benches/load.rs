//! Opening a `.bsp` file (memory map plus full validation), and opening it and
//! casting a first ray, against building the same tree from the scene and building
//! the obvhs BVHs over the same primitives: the Sierpinski tetrahedron of sizes 9
//! and 10 (262,144 and 1,048,576 triangles) and the bunny of `../shared/models`
//! when present.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use ropebsp::build::{ropes::set_ropes, sah};
use ropebsp::file::{self, Contents};
use ropebsp::geom::Ray;
use ropebsp::lab::baseline::obvhs::{ObvhsBvh2, ObvhsCwBvh, ObvhsPreset};
use ropebsp::layout::BuildRecord;
use ropebsp::scene::{Scene, load};
use ropebsp::trace::{NoCounters, rope};
use ropebsp::view::RopeMode;
use std::path::PathBuf;
use std::time::Duration;

mod common;

fn scenes() -> Vec<Scene> {
    let mut out: Vec<Scene> = [9, 10]
        .iter()
        .map(|n| load(&format!("spd:tetra:{n}")).expect("the generator takes sizes 9 and 10"))
        .collect();
    out.extend(common::shared_scenes("load", "models", &["stanford-bunny"], "obj").into_iter().flatten());
    out
}

fn build(scene: &Scene) -> ropebsp::build::Bsp {
    let mut bsp = sah::build(&scene.geometry.view(), &sah::SahOptions::default());
    set_ropes(&mut bsp, RopeMode::Trees);
    bsp
}

fn loading(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("ropebsp-load-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    for scene in scenes() {
        let path: PathBuf = dir.join(format!("{}.bsp", scene.name));
        let record = BuildRecord::sah(&sah::SahOptions::default(), scene.len(), "bench");
        file::write(&path, &Contents::of_tree(scene.view(), &build(&scene), &record))
            .expect("writable temporary folder");
        let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        let b = scene.bounds();
        let ray = Ray::new(b.center() - b.extent(), b.extent());
        let g = scene.geometry.view();

        let mut group = c.benchmark_group(format!("load/{}", scene.name));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(4));
        group.throughput(criterion::Throughput::Bytes(bytes));
        group.bench_function("open", |b| b.iter(|| file::open(&path).expect("valid file")));
        group.bench_function("open+first-ray", |b| {
            b.iter(|| {
                let f = file::open(&path).expect("valid file");
                rope::closest(&f.tree().unwrap(), &ray, None, &mut NoCounters).map(|t| t.hit.is_some())
            })
        });
        group.bench_function(BenchmarkId::new("build", "sah+rope-trees"), |b| b.iter(|| build(&scene)));
        group.bench_function(BenchmarkId::new("build", "obvhs-bvh2-medium"), |b| {
            b.iter(|| ObvhsBvh2::build(&g, ObvhsPreset::Medium).expect("finite scene"))
        });
        group.bench_function(BenchmarkId::new("build", "obvhs-cwbvh-medium"), |b| {
            b.iter(|| ObvhsCwBvh::build(&g, ObvhsPreset::Medium).expect("finite scene"))
        });
        group.finish();
    }
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, loading);
criterion_main!(benches);
