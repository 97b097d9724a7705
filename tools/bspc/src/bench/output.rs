//! `bspc bench --json`: the figures of one scene as one line of JSON.

use super::*;
use crate::json::{self, Num};
use serde::Serialize;

/// `bspc bench --json`: one scene.
#[derive(Serialize)]
pub(super) struct Bench<'a> {
    scene: &'a str,
    primitives: usize,
    geometry_bytes: usize,
    rays: PerKind<usize>,
    structures: Vec<Measured<'a>>,
    hits_agree: bool,
}

/// One structure's row.
#[derive(Serialize)]
pub(super) struct Measured<'a> {
    name: &'a str,
    build_ms: Option<Num<f64>>,
    load_ms: Option<Num<f64>>,
    bytes: usize,
    hits: PerKind<usize>,
    /// By thread count.
    #[serde(serialize_with = "json::pairs")]
    mrays_per_s: Vec<(String, PerKind<Option<Num<f64>>>)>,
    tests_per_ray: PerKind<Option<Num<f64>>>,
    steps_per_ray: Option<PerKind<Option<Num<f64>>>>,
}

/// One value per ray kind.
#[derive(Serialize)]
pub(super) struct PerKind<T> {
    eye: T,
    shadow: T,
    reflection: T,
    random: T,
}

impl<T> PerKind<T> {
    /// The values of `f` for the kinds in the order of [`KINDS`].
    fn of(f: impl Fn(usize) -> T) -> PerKind<T> {
        PerKind { eye: f(0), shadow: f(1), reflection: f(2), random: f(3) }
    }
}

pub(super) fn print_json(
    source: &Source,
    a: &Args,
    subjects: &[Subject<'_>],
    rays: &RaySet,
    hits: &[[usize; 4]],
    per_ray: &[PerRay],
    mrays: &dyn Fn(usize, usize, usize) -> f64,
) -> Result<(), serde_json::Error> {
    let scene = source.view();
    // A figure of a kind with rays; `None` for one without.
    let figure = |k: usize, x: f64| (count(rays, k) > 0).then_some(Num(x));
    let structures = subjects
        .iter()
        .enumerate()
        .map(|(si, s)| Measured {
            name: &s.name,
            build_ms: s.build_ms.map(Num),
            load_ms: s.load_ms.map(Num),
            bytes: s.bytes,
            hits: PerKind::of(|k| hits[si][k]),
            mrays_per_s: (a.threads.iter().enumerate())
                .map(|(ti, t)| (t.to_string(), PerKind::of(|k| figure(k, mrays(si, ti, k)))))
                .collect(),
            tests_per_ray: PerKind::of(|k| figure(k, per_ray[si].tests[k])),
            steps_per_ray: per_ray[si].steps.map(|v| PerKind::of(|k| figure(k, v[k]))),
        })
        .collect();
    json::print(&Bench {
        scene: source.name(),
        primitives: scene.len(),
        geometry_bytes: scene.geometry.bytes(),
        rays: PerKind::of(|k| count(rays, k)),
        structures,
        hits_agree: hits.iter().all(|h| *h == hits[0]),
    })
}
