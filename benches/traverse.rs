//! Rays per second of the stack, rope and rope-tree traversals against the obvhs
//! BVHs, single-threaded, on the same rays: eye rays, and shadow rays started from
//! the leaf where the eye ray terminated. The six SPD scenes of `../shared` (or,
//! where absent, the built-in generators).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ropebsp::baseline::Baseline;
use ropebsp::baseline::obvhs::{ObvhsBvh2, ObvhsCwBvh, ObvhsPreset};
use ropebsp::build::{ropes::add_ropes, sah};
use ropebsp::check::{camera_of, lights_of};
use ropebsp::geom::Ray;
use ropebsp::rays::eye_rays;
use ropebsp::scene::{Scene, load};
use ropebsp::trace::{NoCounters, rope, stack};
use ropebsp::view::RopeMode;
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

fn scenes() -> Vec<Scene> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/spd");
    if dir.is_dir() {
        ["balls", "gears", "mount", "rings", "tetra", "tree"]
            .iter()
            .filter_map(|n| load(dir.join(format!("{n}.nff")).to_str()?).ok())
            .collect()
    } else {
        eprintln!("traverse: ../shared/spd not found, using the built-in generators");
        ["spd:balls:4", "spd:tetra:6"].iter().filter_map(|s| load(s).ok()).collect()
    }
}

fn traverse(c: &mut Criterion) {
    for scene in scenes() {
        let g = scene.view();
        let base = sah::build(&g, &sah::SahOptions::default());
        let mut ropes = base.clone();
        add_ropes(&mut ropes, RopeMode::Ropes);
        let mut trees = base.clone();
        add_ropes(&mut trees, RopeMode::Trees);
        let (vb, vr, vt) = (base.view(g), ropes.view(g), trees.view(g));
        // A 128 × 128 image keeps a run short; the rays are the SPD eye rays' kind.
        let eye = eye_rays(&camera_of(&scene), 128);
        let lights = lights_of(&scene);
        let mut shadow: Vec<(Ray, Option<u32>)> = Vec::new();
        for r in &eye {
            let t = rope::closest(&vt, r, None, &mut NoCounters).expect("valid ropes");
            if let Some(h) = t.hit {
                let p = r.at(h.t);
                for &l in &lights {
                    shadow.push((Ray::segment(p, l - p, 1e-4, 1.0), t.leaf));
                }
            }
        }
        let bvh2 = ObvhsBvh2::build(&g, ObvhsPreset::Medium).expect("finite scene");
        let cwbvh = ObvhsCwBvh::build(&g, ObvhsPreset::Medium).expect("finite scene");

        let mut group = c.benchmark_group(format!("eye/{}", scene.name));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(3));
        group.throughput(Throughput::Elements(eye.len() as u64));
        group.bench_function("stack", |b| {
            b.iter(|| eye.iter().filter(|r| stack::closest(&vb, r, &mut NoCounters).is_some()).count())
        });
        group.bench_function("ropes", |b| {
            b.iter(|| {
                eye.iter()
                    .filter(|r| rope::closest(&vr, r, None, &mut NoCounters).is_ok_and(|t| t.hit.is_some()))
                    .count()
            })
        });
        group.bench_function("rope-trees", |b| {
            b.iter(|| {
                eye.iter()
                    .filter(|r| rope::closest(&vt, r, None, &mut NoCounters).is_ok_and(|t| t.hit.is_some()))
                    .count()
            })
        });
        group.bench_function("obvhs-bvh2", |b| {
            b.iter(|| eye.iter().filter(|r| bvh2.closest(r).is_some()).count())
        });
        group.bench_function("obvhs-cwbvh", |b| {
            b.iter(|| eye.iter().filter(|r| cwbvh.closest(r).is_some()).count())
        });
        group.finish();

        let mut group = c.benchmark_group(format!("shadow/{}", scene.name));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_millis(500))
            .measurement_time(Duration::from_secs(3));
        group.throughput(Throughput::Elements(shadow.len() as u64));
        group.bench_function("stack", |b| {
            b.iter(|| shadow.iter().filter(|(r, _)| stack::occluded(&vb, r, &mut NoCounters)).count())
        });
        group.bench_function("ropes-from-leaf", |b| {
            b.iter(|| {
                shadow
                    .iter()
                    .filter(|(r, l)| rope::occluded(&vr, r, *l, &mut NoCounters).unwrap_or(false))
                    .count()
            })
        });
        group.bench_function("rope-trees-from-leaf", |b| {
            b.iter(|| {
                shadow
                    .iter()
                    .filter(|(r, l)| rope::occluded(&vt, r, *l, &mut NoCounters).unwrap_or(false))
                    .count()
            })
        });
        group.bench_function("obvhs-bvh2", |b| {
            b.iter(|| shadow.iter().filter(|(r, _)| bvh2.occluded(r)).count())
        });
        group.bench_function("obvhs-cwbvh", |b| {
            b.iter(|| shadow.iter().filter(|(r, _)| cwbvh.occluded(r)).count())
        });
        group.finish();
        black_box(&shadow);
    }
}

criterion_group!(benches, traverse);
criterion_main!(benches);
