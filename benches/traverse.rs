//! Rays per second of the stack, rope and rope-tree traversals against the obvhs
//! BVHs, single-threaded, on the same rays of each kind as `bspc bench`: eye
//! rays (ours started in the viewpoint's leaf, or where the eye ray before them
//! entered the scene), the shadow and reflection rays of their hits (ours started
//! in the leaf where the eye ray terminated), and random rays. The six SPD scenes of
//! `../shared/spd` (or, where absent, the built-in generators) and the models of
//! `../shared/models`, skipping those absent.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ropebsp::baseline::Baseline;
use ropebsp::baseline::obvhs::{ObvhsBvh2, ObvhsCwBvh, ObvhsPreset};
use ropebsp::build::{ropes::add_ropes, sah};
use ropebsp::check::RaySet;
use ropebsp::geom::Ray;
use ropebsp::scene::Scene;
use ropebsp::trace::{RopeTracer, StackTracer, Tracer};
use ropebsp::view::RopeMode;
use std::time::Duration;

mod common;

const SPD: [&str; 6] = ["balls", "gears", "mount", "rings", "tetra", "tree"];
const MODELS: [&str; 5] = ["cornellbox-original", "suzanne", "teapot", "stanford-bunny", "sponza"];

fn scenes() -> Vec<Scene> {
    let mut scenes = common::shared_scenes("traverse", "spd", &SPD, "nff").unwrap_or_else(common::generated);
    scenes.extend(common::shared_scenes("traverse", "models", &MODELS, "obj").into_iter().flatten());
    scenes
}

/// A query of a structure (is there a hit? is the ray blocked?), with the start
/// leaf that only our rope traversals use, and the leaf where the ray entered the
/// scene, which only they give.
type Query<'a> = Box<dyn Fn(&Ray, Option<u32>) -> (bool, Option<u32>) + 'a>;

/// The closest-hit and the any-hit query of one of ours.
fn ours<'a>(t: &'a dyn Tracer) -> (Query<'a>, Query<'a>) {
    (
        Box::new(move |r, l| t.closest(r, l).map_or((false, None), |x| (x.hit.is_some(), x.entry))),
        Box::new(move |r, l| (t.occluded(r, l).unwrap_or(false), None)),
    )
}

/// The closest-hit and the any-hit query of a baseline.
fn theirs<'a>(b: &'a dyn Baseline) -> (Query<'a>, Query<'a>) {
    (Box::new(move |r, _| (b.closest(r).is_some(), None)), Box::new(move |r, _| (b.occluded(r), None)))
}

fn traverse(c: &mut Criterion) {
    for scene in scenes() {
        let g = scene.view();
        let base = sah::build(&g, &sah::SahOptions::default());
        let mut ropes = base.clone();
        add_ropes(&mut ropes, RopeMode::Ropes);
        let mut trees = base.clone();
        add_ropes(&mut trees, RopeMode::Trees);
        let (stack, rope, tree) =
            (StackTracer(base.view(g)), RopeTracer(ropes.view(g)), RopeTracer(trees.view(g)));
        // A 128 × 128 image and 20,000 random rays keep a run short.
        let rays = RaySet::new(&scene, &tree, 128, 20_000);
        let bvh2 = ObvhsBvh2::build(&g, ObvhsPreset::Medium).expect("finite scene");
        let cwbvh = ObvhsCwBvh::build(&g, ObvhsPreset::Medium).expect("finite scene");
        let structures = [
            ("stack", ours(&stack), None),
            ("ropes", ours(&rope), rope.leaf_at(rays.viewpoint)),
            ("rope-trees", ours(&tree), tree.leaf_at(rays.viewpoint)),
            ("obvhs-bvh2", theirs(&bvh2), None),
            ("obvhs-cwbvh", theirs(&cwbvh), None),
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
            for (name, (closest, occluded), viewpoint_leaf) in &structures {
                let query = if any_hit { occluded } else { closest };
                group.bench_function(*name, |b| {
                    b.iter(|| {
                        // Eye rays start in the viewpoint's leaf, or where the ray
                        // before entered the scene; the others where given.
                        let mut from = *viewpoint_leaf;
                        set.iter()
                            .filter(|(r, l)| {
                                if kind != "eye" {
                                    return query(r, *l).0;
                                }
                                let (hit, entry) = query(r, from);
                                from = viewpoint_leaf.or(entry);
                                hit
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
