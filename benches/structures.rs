//! Rays per second of the mailbox variants (none, hashed per ray, stamps per
//! thread) in the stack, rope-tree and grid traversals, and of the grid at several
//! densities; single-threaded, eye rays. The SPD scenes of `../shared` (or, where
//! absent, the built-in generators).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use ropebsp::build::grid::{self, DENSITIES, Resolution};
use ropebsp::build::{ropes::add_ropes, sah};
use ropebsp::check::camera_of;
use ropebsp::geom::Ray;
use ropebsp::rays::eye_rays;
use ropebsp::scene::Scene;
use ropebsp::trace::{GridTracer, MailboxKind, Mailboxed, RopeTracer, StackTracer, Tracer};
use ropebsp::view::RopeMode;
use std::time::Duration;

mod common;

fn scenes() -> Vec<Scene> {
    common::shared_scenes("structures", "spd", &["balls", "gears", "rings", "tree"], "nff")
        .unwrap_or_else(common::generated)
}

fn hits(tracer: &dyn Tracer, rays: &[Ray]) -> usize {
    rays.iter().filter(|r| tracer.closest(r, None).is_ok_and(|t| t.hit.is_some())).count()
}

fn structures(c: &mut Criterion) {
    for scene in scenes() {
        let g = scene.view();
        let eye = eye_rays(&camera_of(&scene), 128);
        let base = sah::build(&g, &sah::SahOptions::paper());
        let mut trees = base.clone();
        add_ropes(&mut trees, RopeMode::Trees);
        let grid = grid::build(&g, Resolution::Density(8.0)).expect("grid");

        let mut group = c.benchmark_group(format!("mailbox/{}", scene.name));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_millis(300))
            .measurement_time(Duration::from_secs(2));
        group.throughput(Throughput::Elements(eye.len() as u64));
        let tracers: Vec<(&str, Box<dyn Tracer + '_>)> = vec![
            ("stack", Box::new(StackTracer(base.view(g)))),
            ("stack+hashed", Box::new(Mailboxed::new(StackTracer(base.view(g)), MailboxKind::Hashed))),
            ("stack+stamps", Box::new(Mailboxed::new(StackTracer(base.view(g)), MailboxKind::Stamps))),
            ("rope-trees", Box::new(RopeTracer(trees.view(g)))),
            ("rope-trees+hashed", Box::new(Mailboxed::new(RopeTracer(trees.view(g)), MailboxKind::Hashed))),
            ("rope-trees+stamps", Box::new(Mailboxed::new(RopeTracer(trees.view(g)), MailboxKind::Stamps))),
            ("grid", Box::new(GridTracer(grid.view(g)))),
            ("grid+hashed", Box::new(Mailboxed::new(GridTracer(grid.view(g)), MailboxKind::Hashed))),
            ("grid+stamps", Box::new(Mailboxed::new(GridTracer(grid.view(g)), MailboxKind::Stamps))),
        ];
        for (name, t) in &tracers {
            group.bench_function(*name, |b| b.iter(|| hits(t.as_ref(), &eye)));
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
            let t = Mailboxed::new(GridTracer(grid.view(g)), MailboxKind::Hashed);
            let r = grid.header.resolution;
            group.bench_function(format!("K{k}-{}x{}x{}", r[0], r[1], r[2]), |b| b.iter(|| hits(&t, &eye)));
        }
        group.finish();
    }
}

criterion_group!(benches, structures);
criterion_main!(benches);
