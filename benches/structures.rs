//! Rays per second of the mailbox variants (none, hashed per ray, stamps per
//! thread) in the stack, rope-tree and grid traversals, and of the grid at several
//! densities; single-threaded, eye rays. The SPD scenes of `../shared` (or, where
//! absent, the built-in generators).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ropebsp::build::grid::{self, DENSITIES, Resolution};
use ropebsp::build::{ropes::set_ropes, sah};
use ropebsp::geom::Ray;
use ropebsp::rays::eye_rays;
use ropebsp::scene::Scene;
use ropebsp::trace::MailboxKind;
use ropebsp::view::RopeMode;
use ropebsp::{Accel, Tracer};
use std::time::Duration;

mod common;

fn scenes() -> Vec<Scene> {
    common::shared_scenes("structures", "spd", &["balls", "gears", "rings", "tree"], "nff")
        .unwrap_or_else(common::generated)
}

fn hits(tracer: &dyn Tracer, rays: &[Ray]) -> usize {
    rays.iter().filter(|r| tracer.closest(r, None, None).is_ok_and(|t| t.hit.is_some())).count()
}

fn structures(c: &mut Criterion) {
    for scene in scenes() {
        let g = scene.geometry.view();
        let eye = eye_rays(&scene.view().camera_or_default(), 128);
        let base = sah::build(&g, &sah::SahOptions::paper());
        let mut trees = base.clone();
        set_ropes(&mut trees, RopeMode::Trees);
        let grid = grid::build(&g, Resolution::Density(8.0)).expect("grid");

        let mut group = c.benchmark_group(format!("mailbox/{}", scene.name));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_millis(300))
            .measurement_time(Duration::from_secs(2));
        group.throughput(Throughput::Elements(eye.len() as u64));
        let mut tracers = Vec::new();
        for accel in [Accel::tree(base.view(g)), Accel::tree(trees.view(g)), Accel::grid(grid.view(g))] {
            tracers.extend([
                accel,
                accel.with_mailbox(MailboxKind::Hashed),
                accel.with_mailbox(MailboxKind::Stamps),
            ]);
        }
        for t in &tracers {
            group.bench_function(t.name(), |b| b.iter(|| hits(t, &eye)));
        }
        group.finish();

        let mut group = c.benchmark_group(format!("grid-density/{}", scene.name));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_millis(300))
            .measurement_time(Duration::from_secs(2));
        group.throughput(Throughput::Elements(eye.len() as u64));
        for k in DENSITIES {
            let grid = grid::build(&g, Resolution::Density(k)).expect("grid");
            let t = Accel::grid(grid.view(g)).with_mailbox(MailboxKind::Hashed);
            let r = grid.header.resolution;
            group.bench_function(format!("K{k}-{}x{}x{}", r[0], r[1], r[2]), |b| b.iter(|| hits(&t, &eye)));
        }
        group.finish();
    }
}

criterion_group!(benches, structures);
criterion_main!(benches);
