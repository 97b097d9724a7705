//! Rays per second of the stack, rope and rope-tree traversals against the obvhs
//! BVHs, single-threaded, on the same rays of each kind as `bspc bench`: eye
//! rays (ours started in the viewpoint's leaf, or where the eye ray before them
//! entered the scene), the shadow and reflection rays of their hits (ours started
//! in the leaf where the eye ray terminated), and random rays. The six SPD scenes of
//! `../shared/spd` (or, where absent, the built-in generators) and the models of
//! `../shared/models`, skipping those absent.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ropebsp::build::{ropes::set_ropes, sah};
use ropebsp::geom::Ray;
use ropebsp::lab::baseline::obvhs::{ObvhsBvh2, ObvhsCwBvh, ObvhsPreset};
use ropebsp::lab::check::RaySet;
use ropebsp::scene::Scene;
use ropebsp::view::RopeMode;
use ropebsp::{Accel, Tracer};
use std::time::Duration;

mod common;

const SPD: [&str; 6] = ["balls", "gears", "mount", "rings", "tetra", "tree"];
const MODELS: [&str; 5] = ["cornellbox-original", "suzanne", "teapot", "stanford-bunny", "sponza"];

fn scenes() -> Vec<Scene> {
    let mut scenes = common::shared_scenes("traverse", "spd", &SPD, "nff").unwrap_or_else(common::generated);
    scenes.extend(common::shared_scenes("traverse", "models", &MODELS, "obj").into_iter().flatten());
    scenes
}

fn traverse(c: &mut Criterion) {
    for scene in scenes() {
        let g = scene.geometry.view();
        let base = sah::build(&g, &sah::SahOptions::default());
        let mut ropes = base.clone();
        set_ropes(&mut ropes, RopeMode::Ropes);
        let mut trees = base.clone();
        set_ropes(&mut trees, RopeMode::Trees);
        let (stack, rope, tree) =
            (Accel::tree(base.view(g)), Accel::tree(ropes.view(g)), Accel::tree(trees.view(g)));
        // A 128 × 128 image and 20,000 random rays keep a run short.
        let rays = RaySet::new(&scene.view(), &tree, 128, 20_000);
        let bvh2 = ObvhsBvh2::build(&g, ObvhsPreset::Medium).expect("finite scene");
        let cwbvh = ObvhsCwBvh::build(&g, ObvhsPreset::Medium).expect("finite scene");
        let structures: [(&str, &dyn Tracer); 5] = [
            ("stack", &stack),
            ("ropes", &rope),
            ("rope-trees", &tree),
            ("obvhs-bvh2", &bvh2),
            ("obvhs-cwbvh", &cwbvh),
        ];
        let eye: Vec<(Ray, Option<u32>)> = rays.eye.iter().map(|&r| (r, None)).collect();
        let random: Vec<(Ray, Option<u32>)> = rays.random.iter().map(|&r| (r, None)).collect();
        for (kind, set, any_hit) in [
            ("eye", &eye, false),
            ("shadow", &rays.shadow, true),
            ("reflection", &rays.reflection, false),
            ("random", &random, false),
        ] {
            let mut group = c.benchmark_group(format!("{kind}/{}", scene.name));
            group
                .sample_size(10)
                .warm_up_time(Duration::from_millis(300))
                .measurement_time(Duration::from_secs(1));
            group.throughput(Throughput::Elements(set.len() as u64));
            for (name, t) in structures {
                let viewpoint_leaf = t.leaf_at(rays.viewpoint);
                group.bench_function(name, |b| {
                    b.iter(|| {
                        // Eye rays start in the viewpoint's leaf, or where the ray
                        // before entered the scene; the others where given.
                        let mut from = viewpoint_leaf;
                        set.iter()
                            .filter(|(r, l)| {
                                if any_hit {
                                    return t.occluded(r, *l, None).unwrap_or(false);
                                }
                                let traced = t.closest(r, if kind == "eye" { from } else { *l }, None).ok();
                                if kind == "eye" {
                                    from = viewpoint_leaf.or(traced.and_then(|x| x.entry));
                                }
                                traced.is_some_and(|x| x.hit.is_some())
                            })
                            .count()
                    })
                });
            }
            group.finish();
        }
    }
}

criterion_group!(benches, traverse);
criterion_main!(benches);
