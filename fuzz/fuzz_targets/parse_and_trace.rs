//! Any text, read as NFF or as OBJ: the reader either refuses it with an error or
//! gives a scene on which every structure builds and every traversal agrees with
//! brute force, ray for ray, without a panic or a hang.
#![no_main]

use libfuzzer_sys::fuzz_target;
use ropebsp::build::{Termination, clean, grid, median, ropes::set_ropes, sah};
use ropebsp::lab::check::Workload;
use ropebsp::scene::{nff, obj};
use ropebsp::trace::{MailboxKind, Tracer};
use ropebsp::Accel;
use ropebsp::view::RopeMode;
use std::path::Path;

#[path = "../../tests/engine/common/agrees.rs"]
mod agrees;

/// Scenes larger than this are only read: building and tracing them would make
/// each run slow.
const MAX_PRIMITIVES: usize = 64;

fuzz_target!(|data: &[u8]| {
    let Some((&kind, text)) = data.split_first() else { return };
    let text = String::from_utf8_lossy(text);
    // The folder holds no material library, so an OBJ's `mtllib` is a warning.
    let path = Path::new("/nonexistent/fuzz.scene");
    let scene = if kind & 1 == 0 { nff::parse(&text, path) } else { obj::parse(&text, path) };
    let Ok(scene) = scene else { return };
    if scene.is_empty() || scene.len() > MAX_PRIMITIVES {
        return;
    }
    let g = scene.geometry.view();
    let work = Workload::new(&scene.view(), 8, 200, 1);
    let mut trees = Vec::new();
    for termination in [Termination::Paper, Termination::Auto] {
        trees.push(sah::build(&g, &sah::SahOptions { termination, ..Default::default() }));
    }
    // Kaplan's tree divides down to its depth bound wherever more than two
    // primitives coincide (2^18 leaves at the paper's): a lower bound keeps a run short.
    trees.push(median::build(&g, &median::MedianOptions { max_depth: 10, ..Default::default() }));
    let mut cleaned = trees[0].clone();
    clean::clean_bsp(&mut cleaned, &g);
    trees.push(cleaned);
    let roped: Vec<_> = trees
        .iter()
        .flat_map(|t| {
            [RopeMode::Ropes, RopeMode::Trees].map(|m| {
                let mut t = t.clone();
                set_ropes(&mut t, m);
                t
            })
        })
        .collect();
    let grid = grid::build(&g, grid::Resolution::Density(8.0)).ok();
    let mut tracers: Vec<Box<dyn Tracer + '_>> = Vec::new();
    for t in &trees {
        tracers.push(Box::new(Accel::stack(t.view(g))));
        tracers.push(Box::new(Accel::stack(t.view(g)).with_mailbox(MailboxKind::Hashed)));
    }
    for t in &roped {
        tracers.push(Box::new(Accel::tree(t.view(g))));
        tracers.push(Box::new(Accel::tree(t.view(g)).with_mailbox(MailboxKind::Stamps)));
    }
    if let Some(grid) = &grid {
        tracers.push(Box::new(Accel::grid(grid.view(g))));
    }
    for tracer in &tracers {
        agrees::assert_agrees(&scene, &work, "fuzz", tracer.as_ref());
    }
});
