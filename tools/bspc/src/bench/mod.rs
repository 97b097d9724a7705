//! `bspc bench`: our traversals against the baselines on the same rays, in the
//! same run: build time, bytes per primitive, and rays per second per ray kind at
//! each thread count, structures traced in alternation, median of the repetitions;
//! then, in one pass apart from the timed ones, the ray–primitive tests each made
//! per ray (the numerator of the paper's NRPRT, Table 1) and its traversal steps
//! per ray (NAT), where the structure lets them be counted.

use crate::options::{Outcome, TreeArgs, at_least_one, describe, open_bsp, random_ray_count, thread_count};
use crate::source::Source;
use clap::Args as ClapArgs;
use rayon::prelude::*;
use ropebsp::build::{Bsp, Termination, ropes::set_ropes, sah, sah::SahOptions};
use ropebsp::file::{self, Contents};
use ropebsp::geom::{GeometryView, Ray};
use ropebsp::glam::Vec3;
use ropebsp::lab::check::RaySet;
use ropebsp::layout::BuildRecord;
use ropebsp::trace::{MailboxKind, Stats, TraceError, Traced, Tracer};
use ropebsp::view::RopeMode;
use ropebsp::{Accel, BspFile, SceneView};
use std::error::Error;
use std::process::ExitCode;
use std::time::Instant;

/// Arguments of `bspc bench`.
#[derive(ClapArgs)]
pub struct Args {
    /// Scenes: .nff or .obj files, or built-in generators such as spd:balls:4.
    #[arg(required = true)]
    scenes: Vec<String>,
    /// Baselines to measure against (obvhs, embree).
    #[arg(long, value_delimiter = ',', default_value = "obvhs")]
    baseline: Vec<String>,
    /// Thread counts to trace with.
    #[arg(long, value_delimiter = ',', default_value = "1,2", value_parser = thread_count)]
    threads: Vec<usize>,
    /// Repetitions; the median is reported.
    #[arg(long, default_value_t = 3, value_parser = at_least_one)]
    reps: usize,
    /// Eye rays through the pixel corners of a SIZE × SIZE image.
    #[arg(long, default_value_t = 512, value_parser = clap::value_parser!(u32).range(1..=ropebsp::render::MAX_SIZE as i64))]
    size: u32,
    /// Random rays.
    #[arg(long, default_value_t = 100_000, value_parser = random_ray_count)]
    rays: usize,
    /// Print one JSON object per scene, one per line, instead of tables (docs/json.md).
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    build: TreeArgs,
}

/// The width of the table's first column: the longest label, a ratio of ours
/// over a baseline library, fits.
const LABEL_WIDTH: usize = 31;

/// The ray kinds of a benchmark.
const KINDS: [&str; 4] = ["eye", "shadow", "reflection", "random"];

/// The number of rays of kind `kind` (in the order of [`KINDS`]).
fn count(rays: &RaySet, kind: usize) -> usize {
    [rays.eye.len(), rays.shadow.len(), rays.reflection.len(), rays.random.len()][kind]
}

/// Something measured: one of ours, or a baseline.
struct Subject<'a> {
    name: String,
    /// Building it, where this run built it.
    build_ms: Option<f64>,
    /// Opening our file of the structure: mapping and checking, as a renderer loads it.
    load_ms: Option<f64>,
    bytes: usize,
    query: Box<dyn Tracer + 'a>,
    /// Its own timed trace in packets, where it has one: the hits of a ray kind.
    packets: Option<PacketTrace<'a>>,
}

/// A subject's trace of the rays of a kind in packets.
type PacketTrace<'a> = Box<dyn Fn(&PacketRays, usize) -> usize + Sync + 'a>;

/// The rays of a [`RaySet`] in packet order: the eye rays by tiles of 2 × 4 pixel
/// corners (short at the image's edges), each tile a packet; the shadow and
/// reflection rays in the order of their eye rays, with the eye ray's terminating
/// leaf, and the random rays as they come, in packets of eight.
struct PacketRays {
    viewpoint: Vec3,
    eye: Vec<Ray>,
    /// Each tile's range in `eye`.
    tiles: Vec<std::ops::Range<usize>>,
    /// The eye rays row by row, as a renderer without tiles casts them.
    eye_rows: Vec<Ray>,
    shadow: Vec<Ray>,
    shadow_starts: Vec<Option<u32>>,
    reflection: Vec<Ray>,
    reflection_starts: Vec<Option<u32>>,
    random: Vec<Ray>,
}

impl PacketRays {
    /// `rays`, whose eye rays' hits `tracer` found, reordered for packets.
    fn new(rays: &RaySet, tracer: &dyn Tracer, size: u32) -> PacketRays {
        let n = size as usize + 1;
        // Each eye ray's shadow and reflection rays: those of a hit come in eye-ray
        // order, the shadow rays starting at the hit point.
        let start = tracer.leaf_at(rays.viewpoint);
        let (mut shadow_of, mut reflection_of) = (vec![0..0; rays.eye.len()], vec![0..0; rays.eye.len()]);
        let (mut s, mut r) = (0, 0);
        for (e, ray) in rays.eye.iter().enumerate() {
            let Ok(Traced { hit: Some(h), .. }) = tracer.closest(ray, start, None) else { continue };
            let (p, first) = (ray.at(h.t), s);
            while s < rays.shadow.len() && rays.shadow[s].0.origin == p {
                s += 1;
            }
            shadow_of[e] = first..s;
            reflection_of[e] = r..(r + 1).min(rays.reflection.len());
            r += 1;
        }
        let mut out = PacketRays {
            viewpoint: rays.viewpoint,
            eye: Vec::new(),
            tiles: Vec::new(),
            eye_rows: rays.eye.clone(),
            shadow: Vec::new(),
            shadow_starts: Vec::new(),
            reflection: Vec::new(),
            reflection_starts: Vec::new(),
            random: rays.random.clone(),
        };
        for ty in (0..n).step_by(2) {
            for tx in (0..n).step_by(4) {
                let first = out.eye.len();
                for e in (ty..(ty + 2).min(n)).flat_map(|j| (tx..(tx + 4).min(n)).map(move |i| j * n + i)) {
                    out.eye.push(rays.eye[e]);
                    for (ray, leaf) in &rays.shadow[shadow_of[e].clone()] {
                        out.shadow.push(*ray);
                        out.shadow_starts.push(*leaf);
                    }
                    for (ray, leaf) in &rays.reflection[reflection_of[e].clone()] {
                        out.reflection.push(*ray);
                        out.reflection_starts.push(*leaf);
                    }
                }
                out.tiles.push(first..out.eye.len());
            }
        }
        out
    }
}

/// Rays per task, as `trace` hands them out.
const CHUNK: usize = 256;

/// `items` in chunks of `len`, each chunk a task of its own: rayon's adaptive
/// splitting would otherwise run long runs of chunks on one thread, and the
/// costly part of an image (the rays that meet the model) can fall in one run
/// while the other thread has nothing left to steal.
fn tasks<T: Sync>(items: &[T], len: usize) -> rayon::iter::MaxLen<rayon::slice::Chunks<'_, T>> {
    items.par_chunks(len).with_max_len(1)
}

/// The hits of our packets of `N` on rays of `kind`, traced with the current
/// thread pool: eye rays a tile a packet (a tile of eight in two packets of four),
/// started in the viewpoint's leaf where the camera is in the scene; shadow and
/// reflection rays `N` at a time from their eye ray's terminating leaf; random
/// rays by the stream query.
fn trace_our_packets<const N: usize>(a: &Accel<'_>, rays: &PacketRays, kind: usize) -> usize {
    let closest = |c: &[Ray], starts: &[Option<u32>]| {
        let mut out = [Traced::default(); N];
        let mut hits = 0;
        for (i, p) in c.chunks(N).enumerate() {
            let s = if starts.is_empty() { starts } else { &starts[i * N..][..p.len()] };
            if a.closest_packet::<N>(p, s, &mut out[..p.len()]).is_ok() {
                hits += out[..p.len()].iter().filter(|t| t.hit.is_some()).count();
            }
        }
        hits
    };
    match kind {
        0 => {
            let start = a.leaf_at(rays.viewpoint);
            let starts = [start; 8];
            tasks(&rays.tiles, CHUNK / 8)
                .map(|c| {
                    let from =
                        |t: &std::ops::Range<usize>| if start.is_some() { &starts[..t.len()] } else { &[] };
                    c.iter().map(|t| closest(&rays.eye[t.clone()], from(t))).sum::<usize>()
                })
                .sum()
        }
        1 => tasks(&rays.shadow, CHUNK)
            .zip(tasks(&rays.shadow_starts, CHUNK))
            .map(|(c, s)| {
                let mut out = [false; N];
                let mut hits = 0;
                for (p, s) in c.chunks(N).zip(s.chunks(N)) {
                    if a.occluded_packet::<N>(p, s, &mut out[..p.len()]).is_ok() {
                        hits += out[..p.len()].iter().filter(|&&b| b).count();
                    }
                }
                hits
            })
            .sum(),
        2 => tasks(&rays.reflection, CHUNK)
            .zip(tasks(&rays.reflection_starts, CHUNK))
            .map(|(c, s)| closest(c, s))
            .sum(),
        _ => trace_stream(a, rays, kind),
    }
}

/// The hits of `q`'s stream query ([`Tracer::closest_many`]) on rays of `kind`,
/// traced with the current thread pool, the eye rays row by row.
fn trace_stream(q: &dyn Tracer, rays: &PacketRays, kind: usize) -> usize {
    let closest = |c: &[Ray]| {
        let mut out = [None; CHUNK];
        q.closest_many(c, &mut out[..c.len()]).map_or(0, |_| out[..c.len()].iter().flatten().count())
    };
    match kind {
        0 => tasks(&rays.eye_rows, CHUNK).map(closest).sum(),
        1 => tasks(&rays.shadow, CHUNK)
            .map(|c| {
                let mut out = [false; CHUNK];
                q.occluded_many(c, &mut out[..c.len()])
                    .map_or(0, |_| out[..c.len()].iter().filter(|&&b| b).count())
            })
            .sum(),
        2 => tasks(&rays.reflection, CHUNK).map(closest).sum(),
        _ => tasks(&rays.random, CHUNK).map(closest).sum(),
    }
}

/// The hits of `q` on rays of `kind`, traced with the current thread pool, and,
/// when `counted`, what the queries counted.
fn trace(q: &dyn Tracer, rays: &RaySet, kind: usize, counted: bool) -> (usize, Stats) {
    /// The hits of a chunk of rays and what they counted.
    fn chunk<R>(
        rays: &[R],
        mut query: impl FnMut(&R, Option<&mut Stats>) -> bool,
        counted: bool,
    ) -> (usize, Stats) {
        let mut stats = Stats::default();
        let hits = rays.iter().filter(|r| query(r, counted.then_some(&mut stats))).count();
        (hits, stats)
    }
    let sum = |(h, mut s): (usize, Stats), (h2, s2): (usize, Stats)| {
        s += s2;
        (h + h2, s)
    };
    let none = || (0, Stats::default());
    match kind {
        // A rope traversal starts each eye ray in the viewpoint's leaf, or else where
        // the ray before it (the pixel beside it) entered the scene.
        0 => {
            let start = q.leaf_at(rays.viewpoint);
            let row = |c: &[Ray]| {
                let mut from = start;
                let query = |r: &Ray, s: Option<&mut Stats>| {
                    let traced = q.closest(r, from, s).ok();
                    from = start.or(traced.and_then(|t| t.entry));
                    traced.is_some_and(|t| t.hit.is_some())
                };
                chunk(c, query, counted)
            };
            tasks(&rays.eye, CHUNK).map(row).reduce(none, sum)
        }
        1 => tasks(&rays.shadow, CHUNK)
            .map(|c| chunk(c, |(r, l), s| q.occluded(r, *l, s).unwrap_or(false), counted))
            .reduce(none, sum),
        2 => tasks(&rays.reflection, CHUNK)
            .map(|c| chunk(c, |(r, l), s| hit(q.closest(r, *l, s)), counted))
            .reduce(none, sum),
        _ => tasks(&rays.random, CHUNK)
            .map(|c| chunk(c, |r, s| hit(q.closest(r, None, s)), counted))
            .reduce(none, sum),
    }
}

/// Did the query find a hit?
fn hit(traced: Result<Traced, TraceError>) -> bool {
    traced.is_ok_and(|t| t.hit.is_some())
}

/// The hits of Embree's packets of eight on rays of `kind`, traced with the
/// current thread pool: eye rays a tile a packet, the others eight at a time.
#[cfg(feature = "embree")]
fn trace_packets(e: &ropebsp::lab::baseline::embree::Embree<'_>, rays: &PacketRays, kind: usize) -> usize {
    let closest = |c: &[Ray]| {
        let mut out = [None; CHUNK];
        e.intersect8(c, &mut out[..c.len()]);
        out[..c.len()].iter().filter(|h| h.is_some()).count()
    };
    match kind {
        0 => tasks(&rays.tiles, CHUNK / 8)
            .map(|c| c.iter().map(|t| closest(&rays.eye[t.clone()])).sum::<usize>())
            .sum(),
        1 => tasks(&rays.shadow, CHUNK)
            .map(|c| {
                let mut out = [false; CHUNK];
                e.occluded8(c, &mut out[..c.len()]);
                out[..c.len()].iter().filter(|&&b| b).count()
            })
            .sum(),
        2 => tasks(&rays.reflection, CHUNK).map(closest).sum(),
        _ => tasks(&rays.random, CHUNK).map(closest).sum(),
    }
}

/// What a structure did per ray of each kind, counted in one pass apart from
/// the timed ones.
struct PerRay {
    /// Ray–primitive intersection tests.
    tests: [f64; 4],
    /// Traversal steps, where the structure counts them.
    steps: Option<[f64; 4]>,
}

impl PerRay {
    fn of(q: &dyn Tracer, rays: &RaySet) -> PerRay {
        let stats: [Stats; 4] = std::array::from_fn(|k| trace(q, rays, k, true).1);
        let per = |f: fn(&Stats) -> u64| {
            std::array::from_fn(|k| f(&stats[k]) as f64 / count(rays, k).max(1) as f64)
        };
        PerRay {
            tests: per(|s| s.intersection_tests),
            steps: q.counts_steps().then(|| per(|s| s.traversal_steps)),
        }
    }
}

mod output;
mod subjects;

use output::print_json;
use subjects::{baselines, built_here, from_file, is_enabled, median, ours, unknown_baseline};

pub fn run(mut a: Args) -> Outcome {
    // Every baseline is known before anything is built, and each is measured once.
    if let Some(name) = a.baseline.iter().find(|b| !is_enabled(b)) {
        return Err(unknown_baseline(name).into());
    }
    let mut seen = Vec::new();
    a.baseline.retain(|b| {
        !seen.contains(b) && {
            seen.push(b.clone());
            true
        }
    });
    let mut failed = false;
    for spec in &a.scenes {
        let source = Source::open(spec)?;
        let scene = source.view();
        let g = scene.geometry;
        let built;
        let (mut subjects, plain) = match source.file() {
            Some(f) => from_file(f, spec, a.reps)?,
            None => {
                built = rayon::ThreadPoolBuilder::new().num_threads(1).build()?.install(|| ours(&g, &a));
                built_here(&scene, &built, &a)?
            }
        };
        // Eye rays' hits and terminating leaves from the last of our plain traversals
        // (a rope walk, where there is one).
        let rays = &RaySet::new(&scene, subjects[plain - 1].query.as_ref(), a.size, a.rays);
        let packets = &PacketRays::new(rays, subjects[plain - 1].query.as_ref(), a.size);
        let geo = g.bytes();
        let ours_count = subjects.len();
        subjects.extend(baselines(&g, &a)?);
        // samples[subject][threads][kind]: seconds per repetition; hits likewise.
        let mut samples = vec![vec![vec![Vec::new(); KINDS.len()]; a.threads.len()]; subjects.len()];
        let mut hits = vec![[0usize; 4]; subjects.len()];
        for (ti, &threads) in a.threads.iter().enumerate() {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
            // A first round untimed, so that no structure is timed cold.
            for rep in 0..=a.reps {
                for (si, s) in subjects.iter().enumerate() {
                    for kind in 0..KINDS.len() {
                        let t = Instant::now();
                        let h = pool.install(|| match &s.packets {
                            Some(p) => p(packets, kind),
                            None => trace(s.query.as_ref(), rays, kind, false).0,
                        });
                        if rep > 0 {
                            samples[si][ti][kind].push(t.elapsed().as_secs_f64());
                        }
                        hits[si][kind] = h;
                    }
                }
            }
        }
        let per_ray: Vec<PerRay> = subjects.iter().map(|s| PerRay::of(s.query.as_ref(), rays)).collect();
        let mrays =
            |si: usize, ti: usize, k: usize| count(rays, k) as f64 / median(samples[si][ti][k].clone()) / 1e6;
        let agree = hits.iter().all(|h| *h == hits[0]);
        failed |= !agree;
        let n = scene.len().max(1) as f64;
        if a.json {
            print_json(&source, &a, &subjects, rays, &hits, &per_ray, &mrays)?;
            continue;
        }
        println!("{}", describe(source.name(), &scene));
        println!(
            "rays: {} eye, {} shadow, {} reflection, {} random; hits {} across all structures",
            count(rays, 0),
            count(rays, 1),
            count(rays, 2),
            count(rays, 3),
            if agree { "agree" } else { "DIFFER" }
        );
        print!(
            "{:<LABEL_WIDTH$} {:>9} {:>8} {:>8} {:>8}",
            "structure", "build ms", "load ms", "B/prim", "+geom"
        );
        for &t in &a.threads {
            for k in KINDS {
                print!(" {:>9}", format!("{k}@{t}"));
            }
        }
        println!("   (Mrays/s)");
        for (si, s) in subjects.iter().enumerate() {
            print!(
                "{:<LABEL_WIDTH$} {:>9} {:>8} {:>8.1} {:>8.1}",
                s.name,
                s.build_ms.map_or("-".into(), |ms| format!("{ms:.1}")),
                s.load_ms.map_or("-".into(), |ms| format!("{ms:.2}")),
                s.bytes as f64 / n,
                (s.bytes + geo) as f64 / n
            );
            for ti in 0..a.threads.len() {
                for k in 0..KINDS.len() {
                    print!(" {:>9}", figure(count(rays, k), mrays(si, ti, k), 3));
                }
            }
            println!();
        }
        // Per baseline library (obvhs, embree): each of ours, the slowest of our
        // three plain traversals and the fastest of all ours, over its fastest.
        let mut libraries: Vec<&str> =
            subjects[ours_count..].iter().map(|s| s.name.split('-').next().unwrap_or("")).collect();
        libraries.dedup();
        for lib in libraries {
            let theirs: Vec<usize> =
                (ours_count..subjects.len()).filter(|&si| subjects[si].name.starts_with(lib)).collect();
            let best = |ti, k| theirs.iter().map(|&si| mrays(si, ti, k)).fold(0.0, f64::max);
            let ratio_row = |label: String, mine: &dyn Fn(usize, usize) -> f64, note: &str| {
                print!("{label:<LABEL_WIDTH$} {:>9} {:>8} {:>8} {:>8}", "", "", "", "");
                for ti in 0..a.threads.len() {
                    for k in 0..KINDS.len() {
                        print!(" {:>9}", figure(count(rays, k), mine(ti, k) / best(ti, k), 2));
                    }
                }
                println!("{note}");
            };
            for (si, s) in subjects[..ours_count].iter().enumerate() {
                ratio_row(format!("{} / best {lib}", s.name), &|ti, k| mrays(si, ti, k), "");
            }
            let slowest = |ti, k| (0..plain).map(|si| mrays(si, ti, k)).fold(f64::INFINITY, f64::min);
            let fastest = |ti, k| (0..ours_count).map(|si| mrays(si, ti, k)).fold(0.0, f64::max);
            let note = format!("   (slowest of our plain traversals / the fastest {lib})");
            ratio_row(format!("slowest / best {lib}"), &slowest, &note);
            let note = format!("   (fastest of ours / the fastest {lib})");
            ratio_row(format!("fastest / best {lib}"), &fastest, &note);
        }
        let per_ray_table = |label: &str, note: &str, of: &dyn Fn(&PerRay) -> Option<[f64; 4]>| {
            print!("{label:<LABEL_WIDTH$} {:>9} {:>8} {:>8} {:>8}", "", "", "", "");
            for k in KINDS {
                print!(" {k:>9}");
            }
            println!("   ({note})");
            for (s, p) in subjects.iter().zip(&per_ray) {
                print!("{:<LABEL_WIDTH$} {:>9} {:>8} {:>8} {:>8}", s.name, "", "", "", "");
                for k in 0..KINDS.len() {
                    print!(" {:>9}", of(p).map_or("-".into(), |v| figure(count(rays, k), v[k], 2)));
                }
                println!();
            }
        };
        per_ray_table("tests per ray", "ray–primitive intersection tests", &|p| Some(p.tests));
        per_ray_table("steps per ray", "traversal steps: interior nodes, ropes, 8-wide nodes", &|p| p.steps);
        let fastest_build = (ours_count..subjects.len())
            .filter_map(|si| Some((&subjects[si].name, subjects[si].build_ms?)))
            .min_by(|x, y| x.1.total_cmp(&y.1));
        if let Some(((name, build_ms), open_ms)) = fastest_build.zip(subjects[plain - 1].load_ms) {
            println!(
                "building {name} takes {:.1}x as long as opening the {} file ({build_ms:.1} ms vs {open_ms:.2} ms)",
                build_ms / open_ms,
                subjects[plain - 1].name,
            );
        }
        for (si, s) in subjects.iter().enumerate() {
            if hits[si] != hits[0] {
                println!(
                    "  {} hits {:?} differ from {} hits {:?}",
                    s.name, hits[si], subjects[0].name, hits[0]
                );
            }
        }
        println!();
    }
    Ok(if failed { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}

/// A figure of the table to `decimals` places, or "-" for a kind with no rays.
fn figure(rays: usize, value: f64, decimals: usize) -> String {
    if rays == 0 { "-".into() } else { format!("{value:.decimals$}") }
}
