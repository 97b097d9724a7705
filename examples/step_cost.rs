//! Traces a scene's rays with one method, for a profiler: the structure is
//! built and the rays counted first, then every ray is traced once, uncounted, in
//! [`trace_all`], a function of its own that a profiler can collect alone
//! (`valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*trace_all*'`).
//!
//! Methods: `B` (stack traversal), `C` (rope trees), `G` (our 3D-DDA), `dda` (the
//! textbook 3D-DDA over G's grid). G's grid has the paper's resolution on an SPD
//! scene of Table 2 (as in `bspc measure`), else the density of least counted cost.
//! The rays are the `(SIZE + 1)²` eye rays (`eye`), which start in the viewpoint's
//! leaf when it lies in the scene, or the mirror reflections of their hits
//! (`reflection`), each started in the leaf where its eye ray terminated (section
//! 4), as in a rendering; B and G take no start leaf.
//!
//! It prints the counted steps, leaves and tests per ray, and the time of
//! `trace_all` (meaningful in a native run only).
//!
//! `cargo run --release --example step_cost -- ../shared/spd/balls.nff C 128 eye`

use ropebsp::geom::Ray;
use ropebsp::glam::Vec3;
use ropebsp::lab::check::RaySet;
use ropebsp::lab::dda::TextbookDda;
use ropebsp::lab::measure::{paper_row, paper_rows};
use ropebsp::method::{self, GridChoice, Settings, Structure};
use ropebsp::rays::eye_rays;
use ropebsp::trace::{Stats, Tracer};
use std::error::Error;
use std::time::Instant;

/// Traces every ray from its start leaf; the number that hit.
#[inline(never)]
fn trace_all(tracer: &dyn Tracer, rays: &[(Ray, Option<u32>)]) -> usize {
    rays.iter().filter(|(r, start)| tracer.closest(r, *start, None).is_ok_and(|t| t.hit.is_some())).count()
}

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [spec, name, rest @ ..] = args.as_slice() else {
        return Err("usage: step_cost SCENE (B|C|G|dda) [SIZE, default 128] [eye|reflection]".into());
    };
    let size: u32 = rest.first().map_or(Ok(128), |s| s.parse())?;
    let kind = rest.get(1).map_or("eye", String::as_str);
    let scene = ropebsp::scene::load(spec)?;
    let view = scene.view();
    let textbook = name.eq_ignore_ascii_case("dda");
    let m = method::find(if textbook { "G" } else { name })?;
    let rows = paper_rows();
    let paper_grid = paper_row(&rows, &scene.name, view.geometry.len(), "G").and_then(|r| r.grid_res);
    let grid = paper_grid.map_or(GridChoice::LeastCost, GridChoice::Cells);
    let built = m.build(&view, &Settings { grid, ..Settings::default() })?;
    let accel = built.structure.accel(view.geometry);
    let dda;
    let tracer: &dyn Tracer = match &built.structure {
        Structure::Grid(g) if textbook => {
            dda = TextbookDda(g.view(view.geometry));
            &dda
        }
        _ => &accel,
    };
    let rays: Vec<(Ray, Option<u32>)> = match kind {
        "eye" => {
            let camera = view.camera_or_default();
            let start = tracer.leaf_at(Vec3::from_array(camera.from));
            eye_rays(&camera, size).into_iter().map(|r| (r, start)).collect()
        }
        "reflection" => RaySet::new(&view, tracer, size, 0).reflection,
        k => return Err(format!("unknown rays '{k}': eye or reflection").into()),
    };

    let mut stats = Stats::default();
    let mut hits = 0;
    for (r, start) in &rays {
        hits += usize::from(tracer.closest(r, *start, Some(&mut stats))?.hit.is_some());
    }
    let clock = Instant::now();
    let traced = trace_all(tracer, &rays);
    let seconds = clock.elapsed().as_secs_f64();
    assert_eq!(traced, hits, "the counted and the uncounted pass disagree");

    let n = rays.len() as f64;
    println!(
        "scene {} ({} primitives), {kind} rays, method {} ({}), {}",
        scene.name,
        view.geometry.len(),
        m.name,
        tracer.name(),
        built.grid.as_deref().unwrap_or("tree")
    );
    println!(
        "rays {} hits {hits} steps {} leaves {} tests {} fallbacks {}",
        rays.len(),
        stats.traversal_steps,
        stats.leaves_visited,
        stats.intersection_tests,
        stats.stack_fallbacks
    );
    println!(
        "per ray: {:.2} traversal steps, {:.2} leaves or cells, {:.2} intersection tests",
        stats.traversal_steps as f64 / n,
        stats.leaves_visited as f64 / n,
        stats.intersection_tests as f64 / n
    );
    println!("trace_all: {seconds:.4} s, {:.1} ns per ray (native runs only)", seconds * 1e9 / n);
    Ok(())
}
