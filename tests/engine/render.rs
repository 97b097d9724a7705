//! The renderer: ray counts that do not depend on the method, the SPD reference
//! counts, images identical across methods and thread counts, and bad options.

use crate::common;

use ropebsp::Accel;
use ropebsp::build::{Bsp, ropes::set_ropes, sah};
use ropebsp::lab::measure::{CellStats, count, replay};
use ropebsp::render::{RayCounts, Record, RenderError, RenderOptions, Rendered, render};
use ropebsp::scene::{Scene, load};
use ropebsp::trace::{TraceError, Tracer};
use ropebsp::view::RopeMode;
use std::path::Path;

/// The tree of `scene` bare, with ropes and with rope trees (the paper's termination).
fn trees(scene: &Scene) -> [Bsp; 3] {
    let g = scene.geometry.view();
    let base = sah::build(&g, &sah::SahOptions::paper());
    let mut ropes = base.clone();
    set_ropes(&mut ropes, RopeMode::Ropes);
    let mut ropes_trees = base.clone();
    set_ropes(&mut ropes_trees, RopeMode::Trees);
    [base, ropes, ropes_trees]
}

/// Renders `scene` with the stack, rope and rope-tree traversals.
fn render_all(scene: &Scene, opts: &RenderOptions) -> Vec<(String, Rendered)> {
    let g = scene.geometry.view();
    let [base, ropes, ropes_trees] = trees(scene);
    let tracers: [&dyn Tracer; 3] =
        [&Accel::stack(base.view(g)), &Accel::tree(ropes.view(g)), &Accel::tree(ropes_trees.view(g))];
    tracers
        .iter()
        .map(|t| (t.name().to_string(), render(&scene.view(), *t, opts, &|| {}).expect("renders")))
        .collect()
}

fn scene_file(name: &str) -> Scene {
    load(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name).to_str().unwrap()).unwrap()
}

/// `got` within 10% of `want` (the SPD `Readme.txt`: "should all be within about 10%").
fn near(what: &str, got: u64, want: u64) {
    let rel = (got as f64 - want as f64).abs() / (want as f64).max(1.0);
    assert!(rel <= 0.10, "{what}: {got}, reference {want} ({:+.1}%)", 100.0 * rel);
}

#[test]
fn spd_counts_match_the_reference_and_every_method() {
    let Some(dir) = common::shared_dir("spd_counts_match_the_reference_and_every_method") else { return };
    // The SPD Readme.txt column: eye rays that hit, reflected, refracted, shadow.
    for (name, [eye_hits, reflected, refracted, shadow]) in [
        ("tetra", [49788, 0, 0, 46112]),
        ("balls", [263169, 175095, 0, 954368]),
        ("mount", [173125, 354769, 354769, 412922]),
    ] {
        let scene = load(dir.join("spd").join(format!("{name}.nff")).to_str().unwrap()).unwrap();
        let all = render_all(&scene, &RenderOptions::default());
        let c = all[0].1.counts;
        for (method, r) in &all {
            assert_eq!(r.counts, c, "{name}: {method} casts other rays than {}", all[0].0);
        }
        assert_eq!(c.eye, 513 * 513);
        near(&format!("{name} eye hits"), c.eye_hits, eye_hits);
        near(&format!("{name} reflected"), c.reflected, reflected);
        near(&format!("{name} refracted"), c.refracted, refracted);
        near(&format!("{name} shadow"), c.shadow, shadow);
    }
}

#[test]
fn every_method_renders_the_same_image() {
    for scene in [scene_file("glass.nff"), load("spd:balls:2").unwrap(), scene_file("all_entities.nff")] {
        let opts = RenderOptions { size: 48, count: true, ..Default::default() };
        let all = render_all(&scene, &opts);
        let (first, r0) = &all[0];
        for (method, r) in &all[1..] {
            assert_eq!(r.counts, r0.counts, "{}: {method} vs {first}", scene.name);
            assert!(r.pixels == r0.pixels, "{}: {method} renders another image than {first}", scene.name);
        }
        assert_eq!(r0.pixels.len(), 48 * 48);
        assert_eq!(r0.corner_stats.len(), 49 * 49);
        assert!(r0.stats.intersection_tests > 0);
    }
}

#[test]
fn the_glass_scene_casts_every_kind_of_ray() {
    let scene = scene_file("glass.nff");
    let all = render_all(&scene, &RenderOptions { size: 40, ..Default::default() });
    let c: RayCounts = all[0].1.counts;
    assert!(c.eye_hits > 0 && c.eye_hits < c.eye, "{c:?}");
    assert!(c.shadow > 0 && c.shadow_blocked > 0 && c.shadow_blocked < c.shadow, "{c:?}");
    assert!(c.reflected > 0 && c.refracted > 0 && c.secondary_hits > 0, "{c:?}");
    // Depth 1 is the eye rays alone, with their shadow rays.
    let flat = render_all(&scene, &RenderOptions { size: 40, depth: 1, ..Default::default() });
    let f = flat[0].1.counts;
    assert_eq!((f.reflected, f.refracted, f.eye_hits), (0, 0, c.eye_hits));
}

#[test]
fn the_image_does_not_depend_on_the_thread_count() {
    let scene = scene_file("glass.nff");
    let [_, _, ropes_trees] = trees(&scene);
    let tracer = Accel::tree(ropes_trees.view(scene.geometry.view()));
    let opts = RenderOptions { size: 40, count: true, record: Record::Casts, ..Default::default() };
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| render(&scene.view(), &tracer, &opts, &|| {}).unwrap())
    };
    let (one, three) = (run(1), run(3));
    assert!(one.pixels == three.pixels);
    assert_eq!(one.counts, three.counts);
    assert_eq!(one.corner_stats, three.corner_stats);
    assert_eq!(one.casts, three.casts);
    assert_eq!(one.fingerprint, three.fingerprint);
    assert_eq!(one.rgb8(), three.rgb8());
}

#[test]
fn a_scene_without_camera_or_lights_gets_defaults() {
    let scene = scene_file("colored.obj");
    assert!(scene.camera.is_none() && scene.lights.is_empty());
    let all = render_all(&scene, &RenderOptions { size: 32, ..Default::default() });
    let r = &all[0].1;
    assert!(r.counts.eye_hits > 0 && r.counts.shadow > 0, "{:?}", r.counts);
    assert_eq!(r.rgb8().len(), 32 * 32 * 3);
}

#[test]
fn bad_options_are_errors_and_a_tree_without_ropes_takes_the_stack_traversal() {
    let scene = scene_file("glass.nff");
    let [base, ..] = trees(&scene);
    let stack = Accel::stack(base.view(scene.geometry.view()));
    let bad = |opts: RenderOptions| render(&scene.view(), &stack, &opts, &|| {}).err();
    assert!(matches!(bad(RenderOptions { size: 0, ..Default::default() }), Some(RenderError::Size(0))));
    assert!(matches!(bad(RenderOptions { depth: 0, ..Default::default() }), Some(RenderError::Depth(0))));
    let view = base.view(scene.geometry.view());
    assert_eq!(Accel::tree(view).name(), "stack");
    let ray = ropebsp::Ray::new(glam::Vec3::ZERO, glam::Vec3::X);
    let r = ropebsp::trace::rope::closest(&view, &ray, None, &mut ropebsp::trace::NoCounters);
    assert_eq!(r, Err(TraceError::NoRopes), "the rope walk itself refuses a tree without ropes");
}

#[test]
fn the_measure_counts_and_replays_the_rays() {
    let scene = scene_file("glass.nff");
    let [base, _, ropes_trees] = trees(&scene);
    let g = scene.geometry.view();
    let opts = RenderOptions { size: 32, ..Default::default() };
    let mut results = Vec::new();
    let mut first_casts = Vec::new();
    for (bsp, tracer) in [
        (&base, &Accel::stack(base.view(g)) as &dyn Tracer),
        (&ropes_trees, &Accel::tree(ropes_trees.view(g))),
    ] {
        let stats = ropebsp::build::stats::TreeStats::of(bsp, scene.len(), &ropebsp::build::CostModel::AUTO);
        // The first keeps its rays, the second only its start leaves.
        let record = if results.is_empty() { Record::Casts } else { Record::Starts };
        let opts = RenderOptions { record, ..opts };
        let cells = CellStats::from(&stats);
        let c = count(&scene.view(), tracer, &cells, stats.neighbours(), 0.0, false, &opts).unwrap();
        let mut m = c.measure;
        let (casts, starts) = if results.is_empty() {
            first_casts = c.casts;
            (&first_casts, None)
        } else {
            assert!(c.casts.is_empty() && c.starts.len() == first_casts.len());
            (&first_casts, Some(&c.starts[..]))
        };
        m.ttr = replay(tracer, casts, starts, m.counts.hits()).unwrap();
        // A replay that finds other than the rendering's hits says so.
        assert!(replay(tracer, casts, starts, m.counts.hits() + 1).is_err());
        assert_eq!(m.nc, bsp.leaf_count());
        assert!(m.nrprt >= 1.0 && m.nat > 0.0 && m.nat_paper > m.nat, "{m:?}");
        assert!(m.nrprt_unmailboxed >= m.nrprt, "{m:?}");
        assert_eq!(m.x.is_some(), bsp.rope_mode == RopeMode::Trees);
        results.push((m, c.fingerprint));
    }
    assert_eq!(results[0].0.counts, results[1].0.counts);
    assert_eq!(results[0].1, results[1].1, "the two traversals cast other rays");
    assert_eq!(results[0].0.stats.intersection_tests, results[1].0.stats.intersection_tests);
}
