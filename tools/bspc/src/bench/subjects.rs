//! The structures `bench` measures: ours, built here or mapped from a file, and
//! the baselines, each built and timed.

use super::*;

/// Writes `bsp` to a temporary file and times opening it (mapping and checking
/// everything, as a renderer loads it): the median of `reps`, in milliseconds.
pub(super) fn load_ms(
    scene: &SceneView<'_>,
    bsp: &Bsp,
    opts: &SahOptions,
    reps: usize,
) -> Result<f64, Box<dyn std::error::Error>> {
    let path = std::env::temp_dir().join(format!("bspc-bench-{}.bsp", std::process::id()));
    let record = BuildRecord::sah(opts, scene.len(), concat!("bspc ", env!("CARGO_PKG_VERSION")));
    file::write(&path, &Contents::of_tree(*scene, bsp, &record))?;
    // One open untimed first, as every structure's first trace is.
    let times: Result<Vec<f64>, _> = (0..=reps)
        .map(|_| {
            let t = Instant::now();
            open_bsp(&path).map(|f| {
                std::hint::black_box(f.tree().is_some());
                t.elapsed().as_secs_f64() * 1e3
            })
        })
        .collect();
    let _ = std::fs::remove_file(&path);
    Ok(median(times?[1..].to_vec()))
}

/// The median of `v` (of the two middle values, their mean).
pub(super) fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 }
}

/// Our traversals of the file `f`: the stack traversal of its tree, its rope
/// walk if it has ropes, its grid, the first two also with the hashed mailbox;
/// and how many come before the mailboxed ones.
pub(super) fn from_file<'f>(
    f: &'f BspFile,
    path: &str,
    reps: usize,
) -> Result<(Vec<Subject<'f>>, usize), Box<dyn Error>> {
    let times: Result<Vec<f64>, _> = (0..=reps)
        .map(|_| {
            let t = Instant::now();
            open_bsp(path).map(|f| {
                std::hint::black_box(f.tree().is_some());
                t.elapsed().as_secs_f64() * 1e3
            })
        })
        .collect();
    let load_ms = Some(median(times?[1..].to_vec()));
    let subject = |query: Accel<'f>| Subject {
        name: query.name().to_string(),
        build_ms: None,
        load_ms,
        bytes: query.bytes(),
        query: Box::new(query),
        packets: None,
    };
    let mut plain = Vec::new();
    if let Some(t) = f.tree() {
        plain.push(Accel::stack(t));
        if t.rope_mode != RopeMode::None {
            plain.push(Accel::tree(t));
        }
    }
    plain.extend(f.grid().map(Accel::grid));
    let n = plain.len();
    let hashed: Vec<_> =
        plain.iter().filter(|x| x.as_tree().is_some()).map(|x| x.with_mailbox(MailboxKind::Hashed)).collect();
    let packets: Vec<_> =
        plain.iter().filter(|x| x.as_tree().is_some()).flat_map(|x| in_packets(*x)).collect();
    let mut subjects: Vec<Subject<'f>> = plain.into_iter().chain(hashed).map(subject).collect();
    subjects.extend(packets.into_iter().map(|(name, query, trace)| Subject {
        name,
        query: Box::new(query),
        packets: Some(trace),
        ..subject(query)
    }));
    Ok((subjects, n))
}

/// Our packet and stream traces of `accel` (a tree): packets of eight and of
/// four, and the stream query; each with its name.
pub(super) fn in_packets<'a>(accel: Accel<'a>) -> [(String, Accel<'a>, PacketTrace<'a>); 3] {
    let name = accel.name().to_string();
    [
        (format!("{name}-packet8"), accel, Box::new(move |r, k| trace_our_packets::<8>(&accel, r, k))),
        (format!("{name}-packet4"), accel, Box::new(move |r, k| trace_our_packets::<4>(&accel, r, k))),
        (format!("{name}-stream"), accel, Box::new(move |r, k| trace_stream(&accel, r, k))),
    ]
}

/// Our three traversals of the structures `ours` built (the stack traversal, ropes,
/// rope trees), and the first and last with the paper's per-ray hashed mailbox;
/// and how many come before the mailboxed ones.
pub(super) fn built_here<'a>(
    scene: &SceneView<'a>,
    (built, build_ms): &'a ([Bsp; 3], [f64; 3]),
    a: &Args,
) -> Result<(Vec<Subject<'a>>, usize), Box<dyn Error>> {
    let opts = a.build.sah(Termination::Auto);
    let mut subjects = Vec::new();
    for (i, bsp) in built.iter().enumerate() {
        let query = Accel::tree(bsp.view(scene.geometry));
        subjects.push(Subject {
            name: query.name().to_string(),
            build_ms: Some(build_ms[i]),
            load_ms: Some(load_ms(scene, bsp, &opts, a.reps)?),
            bytes: bsp.bytes(),
            query: Box::new(query),
            packets: None,
        });
    }
    for i in [0, 2] {
        let query = Accel::tree(built[i].view(scene.geometry)).with_mailbox(MailboxKind::Hashed);
        subjects.push(Subject {
            name: query.name().to_string(),
            build_ms: Some(build_ms[i]),
            load_ms: subjects[i].load_ms,
            bytes: built[i].bytes(),
            query: Box::new(query),
            packets: None,
        });
    }
    for i in [0, 2] {
        for (name, query, trace) in in_packets(Accel::tree(built[i].view(scene.geometry))) {
            subjects.push(Subject {
                name,
                build_ms: Some(build_ms[i]),
                load_ms: subjects[i].load_ms,
                bytes: built[i].bytes(),
                query: Box::new(query),
                packets: Some(trace),
            });
        }
    }
    Ok((subjects, 3))
}

/// Builds our three structures: the tree alone, with ropes, with rope trees; on
/// one thread, as the baselines build.
pub(super) fn ours(g: &GeometryView<'_>, a: &Args) -> ([Bsp; 3], [f64; 3]) {
    let opts = a.build.sah(Termination::Auto);
    let mut times = [Vec::new(), Vec::new(), Vec::new()];
    let mut out = None;
    for _ in 0..a.reps {
        let t = Instant::now();
        let base = sah::build(g, &opts);
        let base_ms = t.elapsed().as_secs_f64() * 1e3;
        let mut built = [base.clone(), base.clone(), base];
        for (i, mode) in [(1, RopeMode::Ropes), (2, RopeMode::Trees)] {
            let t = Instant::now();
            set_ropes(&mut built[i], mode);
            times[i].push(base_ms + t.elapsed().as_secs_f64() * 1e3);
        }
        times[0].push(base_ms);
        out = Some(built);
    }
    let [a0, a1, a2] = times;
    (out.expect("at least one repetition"), [median(a0), median(a1), median(a2)])
}

/// The baselines asked for, built `reps` times (the median build time is kept).
pub(super) fn baselines<'g>(
    g: &GeometryView<'g>,
    a: &Args,
) -> Result<Vec<Subject<'g>>, Box<dyn std::error::Error>> {
    let mut out = Vec::new();
    for name in &a.baseline {
        out.extend(baseline(g, name, a.reps)?);
    }
    Ok(out)
}

/// The variants of one baseline library.
pub(super) fn baseline<'g>(
    g: &GeometryView<'g>,
    name: &str,
    reps: usize,
) -> Result<Vec<Subject<'g>>, Box<dyn std::error::Error>> {
    match name {
        #[cfg(feature = "obvhs")]
        "obvhs" => {
            use ropebsp::lab::baseline::obvhs::{ObvhsBvh2, ObvhsCwBvh, ObvhsPreset};
            let mut out = Vec::new();
            for preset in ObvhsPreset::ALL {
                out.push(timed_build(reps, || ObvhsBvh2::build(g, preset), ObvhsBvh2::bytes)?);
                out.push(timed_build(reps, || ObvhsCwBvh::build(g, preset), ObvhsCwBvh::bytes)?);
            }
            Ok(out)
        }
        #[cfg(feature = "embree")]
        "embree" => {
            use ropebsp::lab::baseline::embree::{Embree, EmbreeOptions};
            let mut out = Vec::new();
            for options in EmbreeOptions::ALL {
                let single = timed_build(reps, || Embree::build(g, options), Embree::structure_bytes)?;
                if !options.robust {
                    // The same build traced in packets of eight.
                    let e = std::sync::Arc::new(Embree::build(g, options)?);
                    let traced = e.clone();
                    out.push(Subject {
                        name: format!("{}-packet8", options.name()),
                        bytes: e.structure_bytes(),
                        query: Box::new(e.clone()),
                        packets: Some(Box::new(move |rays, kind| trace_packets(&traced, rays, kind))),
                        ..single
                    });
                }
                out.push(single);
            }
            Ok(out)
        }
        other => {
            let _ = (g, reps);
            Err(unknown_baseline(other).into())
        }
    }
}

/// Is `name` a baseline this build of bspc has?
pub(super) fn is_enabled(name: &str) -> bool {
    (name == "obvhs" && cfg!(feature = "obvhs")) || (name == "embree" && cfg!(feature = "embree"))
}

pub(super) fn unknown_baseline(name: &str) -> String {
    format!("unknown or disabled baseline '{name}' (this bspc has: {})", enabled())
}

/// The baselines this build of bspc has.
pub(super) fn enabled() -> &'static str {
    match (cfg!(feature = "obvhs"), cfg!(feature = "embree")) {
        (true, true) => "obvhs, embree",
        (true, false) => "obvhs",
        (false, true) => "embree",
        (false, false) => "none",
    }
}

#[cfg(any(feature = "obvhs", feature = "embree"))]
pub(super) fn timed_build<'g, B: Tracer + 'g, E: std::error::Error + 'static>(
    reps: usize,
    build: impl Fn() -> Result<B, E>,
    bytes: impl Fn(&B) -> usize,
) -> Result<Subject<'g>, Box<dyn std::error::Error>> {
    // One build untimed first: a library's first build pays its own start-up
    // (Embree starts its task scheduler).
    build()?;
    let mut times = Vec::new();
    let mut last = None;
    for _ in 0..reps {
        let t = Instant::now();
        let b = build()?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
        last = Some(b);
    }
    let b = last.expect("at least one repetition");
    let (name, bytes) = (b.name().to_string(), bytes(&b));
    Ok(Subject {
        name,
        build_ms: Some(median(times)),
        load_ms: None,
        bytes,
        query: Box::new(b),
        packets: None,
    })
}
