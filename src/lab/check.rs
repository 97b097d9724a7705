//! Cross-method agreement: every traversal against the brute-force oracle, ray for
//! ray, on eye rays, random rays, and the shadow rays, segments and reflection rays
//! spawned at the eye rays' hits (started from the leaf where the eye ray
//! terminated).

use crate::geom::{Hit, Ray};
use crate::rays::{
    Rng, eye_rays, random_rays, reflection_ray, segment_ray, shadow_rays, side_light, surface_offset,
};
use crate::scene::SceneView;
use crate::trace::{BruteTracer, TraceError, Traced, Tracer};
use glam::Vec3;
use rayon::prelude::*;
use std::time::Instant;

/// The kinds of rays a check casts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum RayKind {
    /// Through the pixel corners of the scene's camera.
    Eye,
    /// Random origins about the scene box, random directions.
    Random,
    /// From each eye-ray hit to each light.
    Shadow,
    /// From each eye-ray hit to another, drawn at random.
    Segment,
    /// The mirror reflection of each eye-ray hit.
    Reflection,
}

impl RayKind {
    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            RayKind::Eye => "eye",
            RayKind::Random => "random",
            RayKind::Shadow => "shadow",
            RayKind::Segment => "segment",
            RayKind::Reflection => "reflection",
        }
    }
}

/// The rays of a check and what the oracle says of them.
pub struct Workload {
    /// The camera's eye, where the eye rays start.
    pub viewpoint: Vec3,
    /// Eye rays and the oracle's closest hits.
    pub eye: Vec<(Ray, Option<Hit>)>,
    /// Random rays and the oracle's closest hits.
    pub random: Vec<(Ray, Option<Hit>)>,
    /// Shadow rays (segments to the lights), the eye ray each starts from, and
    /// whether the oracle finds them blocked.
    pub shadow: Vec<(Ray, u32, bool)>,
    /// Segments between two eye-ray hits, the eye ray each starts from, and
    /// whether the oracle finds them blocked.
    pub segment: Vec<(Ray, u32, bool)>,
    /// Reflection rays, the eye ray each starts from, and the oracle's closest hits.
    pub reflection: Vec<(Ray, u32, Option<Hit>)>,
}

impl Workload {
    /// The rays for `scene`: `(size + 1)²` eye rays, `random` random rays from
    /// `seed`, and the secondary rays of every eye-ray hit, with the oracle's
    /// answers. Shadow rays go to the scene's lights, or, for a scene without any,
    /// to the light at the camera and to a [`side_light`], so that some are
    /// blocked; each hit also sends a segment to a hit drawn from `seed`.
    pub fn new(scene: &SceneView<'_>, size: u32, random: usize, seed: u64) -> Workload {
        let g = scene.geometry;
        let oracle = BruteTracer(g);
        let closest = |r: &Ray| oracle.closest(r, None, None).ok().and_then(|t| t.hit);
        let bounds = scene.ray_bounds();
        let answer = |rays: Vec<Ray>| rays.into_par_iter().map(|r| (r, closest(&r))).collect::<Vec<_>>();
        let camera = scene.camera_or_default();
        let eye = answer(eye_rays(&camera, size));
        let random = answer(random_rays(&bounds, random, seed));
        let mut lights = scene.light_positions();
        if scene.lights.is_empty() {
            lights.push(side_light(&bounds));
        }
        let eps = surface_offset(&bounds);
        let hits: Vec<(u32, Vec3, Hit)> =
            eye.iter().enumerate().filter_map(|(i, (r, h))| h.map(|h| (i as u32, r.at(h.t), h))).collect();
        let mut shadow = Vec::new();
        let mut segment = Vec::new();
        let mut reflection = Vec::new();
        let mut rng = Rng::new(seed);
        for (i, p, h) in &hits {
            shadow.extend(shadow_rays(*p, &lights, eps).map(|r| (r, *i)));
            let (_, q, _) = hits[(rng.next_u64() % hits.len() as u64) as usize];
            segment.extend(segment_ray(*p, q, eps).map(|r| (r, *i)));
            reflection.push((reflection_ray(&g, &eye[*i as usize].0, h, eps), *i));
        }
        let blocked = |rays: Vec<(Ray, u32)>| {
            rays.into_par_iter()
                .map(|(r, i)| (r, i, oracle.occluded(&r, None, None).unwrap_or(false)))
                .collect::<Vec<_>>()
        };
        let (shadow, segment) = (blocked(shadow), blocked(segment));
        let reflection = reflection.into_par_iter().map(|(r, i)| (r, i, closest(&r))).collect();
        Workload { viewpoint: Vec3::from_array(camera.from), eye, random, shadow, segment, reflection }
    }
}

/// The rays of a benchmark, without answers: eye rays, the shadow and reflection
/// rays of their hits, each with the leaf where its eye ray terminated (where a
/// rope traversal starts it), and random rays.
pub struct RaySet {
    /// The camera's eye, where the eye rays start (a rope traversal in its leaf,
    /// when it lies in the scene).
    pub viewpoint: Vec3,
    /// Through the `(size + 1)²` pixel corners of the scene's camera.
    pub eye: Vec<Ray>,
    /// From each eye-ray hit to each light, with the eye ray's terminating leaf.
    pub shadow: Vec<(Ray, Option<u32>)>,
    /// The mirror reflection of each eye-ray hit, with the same leaf.
    pub reflection: Vec<(Ray, Option<u32>)>,
    /// Random origins about the scene box, random directions (seed 1).
    pub random: Vec<Ray>,
}

impl RaySet {
    /// The rays for `scene`, the eye rays' hits and terminating leaves found by
    /// `tracer` (a rope traversal: another gives no leaves).
    pub fn new(scene: &SceneView<'_>, tracer: &dyn Tracer, size: u32, random: usize) -> RaySet {
        let g = scene.geometry;
        let camera = scene.camera_or_default();
        let viewpoint = Vec3::from_array(camera.from);
        let eye = eye_rays(&camera, size);
        let bounds = scene.ray_bounds();
        let eps = surface_offset(&bounds);
        let lights = scene.light_positions();
        let start = tracer.leaf_at(viewpoint);
        let (mut shadow, mut reflection) = (Vec::new(), Vec::new());
        for ray in &eye {
            let Ok(Traced { hit: Some(h), leaf, .. }) = tracer.closest(ray, start, None) else { continue };
            shadow.extend(shadow_rays(ray.at(h.t), &lights, eps).map(|r| (r, leaf)));
            reflection.push((reflection_ray(&g, ray, &h, eps), leaf));
        }
        RaySet { viewpoint, eye, shadow, reflection, random: random_rays(&bounds, random, 1) }
    }
}

/// The share of `rays` (shadow rays or segments) that the oracle finds blocked;
/// `None` when there are none.
pub fn blocked_share(rays: &[(Ray, u32, bool)]) -> Option<f64> {
    let blocked = rays.iter().filter(|r| r.2).count();
    (!rays.is_empty()).then(|| blocked as f64 / rays.len() as f64)
}

/// How one method did on one kind of ray.
#[derive(Clone, Debug)]
pub struct Tally {
    /// The ray kind.
    pub kind: RayKind,
    /// Rays cast.
    pub rays: usize,
    /// Rays that hit (or, for shadow rays and segments, were blocked).
    pub hits: usize,
    /// Rays whose answer differs from the oracle's.
    pub disagreements: usize,
    /// Rays the traversal could not answer.
    pub errors: usize,
    /// Wall time of the traversal alone.
    pub seconds: f64,
    /// The first disagreeing ray, with the oracle's and the method's answer.
    pub first: Option<String>,
}

/// Casts every ray of `work` with `tracer` and compares with the oracle. Eye rays
/// start from the viewpoint's leaf, when the tracer takes one and the viewpoint lies
/// in the scene, or else from the leaf where the eye ray before them entered it;
/// shadow rays, segments and reflection rays from the leaf where this tracer's eye
/// ray terminated.
pub fn check(tracer: &dyn Tracer, work: &Workload) -> Vec<Tally> {
    let start = tracer.leaf_at(work.viewpoint);
    let row = |c: &[(Ray, Option<Hit>)]| {
        let mut from = start;
        c.iter()
            .map(|(r, _)| {
                let traced = tracer.closest(r, from, None);
                from = start.or(traced.as_ref().ok().and_then(|t| t.entry));
                traced
            })
            .collect::<Vec<_>>()
    };
    let (eye_s, eye) = timed(|| work.eye.par_chunks(256).flat_map_iter(row).collect::<Vec<_>>());
    let leaf = |i: &u32| eye[*i as usize].as_ref().ok().and_then(|t| t.leaf);
    let hits = |r: Result<Traced, TraceError>| r.map(|t| t.hit);
    let (random_s, random) = timed(|| {
        work.random.par_iter().map(|(r, _)| hits(tracer.closest(r, None, None))).collect::<Vec<_>>()
    });
    let occluded = |rays: &[(Ray, u32, bool)]| {
        timed(|| rays.par_iter().map(|(r, i, _)| tracer.occluded(r, leaf(i), None)).collect::<Vec<_>>())
    };
    let (shadow_s, shadow) = occluded(&work.shadow);
    let (segment_s, segment) = occluded(&work.segment);
    let (reflection_s, reflection) = timed(|| {
        work.reflection.par_iter().map(|(r, i, _)| hits(tracer.closest(r, leaf(i), None))).collect::<Vec<_>>()
    });
    let eye = eye.into_iter().map(hits);
    vec![
        tally(RayKind::Eye, eye_s, work.eye.iter().zip(eye).map(|((r, w), g)| (r, *w, g))),
        tally(RayKind::Random, random_s, work.random.iter().zip(random).map(|((r, w), g)| (r, *w, g))),
        tally(RayKind::Shadow, shadow_s, work.shadow.iter().zip(shadow).map(|((r, _, w), g)| (r, *w, g))),
        tally(RayKind::Segment, segment_s, work.segment.iter().zip(segment).map(|((r, _, w), g)| (r, *w, g))),
        tally(
            RayKind::Reflection,
            reflection_s,
            work.reflection.iter().zip(reflection).map(|((r, _, w), g)| (r, *w, g)),
        ),
    ]
}

/// The result of `f` and the seconds it took.
fn timed<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let t = Instant::now();
    let out = f();
    (t.elapsed().as_secs_f64(), out)
}

/// Answers that count as a hit.
trait Answer: PartialEq + Copy + std::fmt::Debug {
    fn is_hit(&self) -> bool;
}

impl Answer for Option<Hit> {
    fn is_hit(&self) -> bool {
        self.is_some()
    }
}

impl Answer for bool {
    fn is_hit(&self) -> bool {
        *self
    }
}

fn tally<'a, A: Answer>(
    kind: RayKind,
    seconds: f64,
    items: impl Iterator<Item = (&'a Ray, A, Result<A, TraceError>)>,
) -> Tally {
    let mut t = Tally { kind, rays: 0, hits: 0, disagreements: 0, errors: 0, seconds, first: None };
    for (ray, want, got) in items {
        t.rays += 1;
        match got {
            Ok(got) => {
                t.hits += usize::from(got.is_hit());
                if got != want {
                    t.disagreements += 1;
                    if t.first.is_none() {
                        t.first = Some(format!("{ray:?}: expected {want:?}, got {got:?}"));
                    }
                }
            }
            Err(e) => {
                t.errors += 1;
                if t.first.is_none() {
                    t.first = Some(format!("{ray:?}: {e}"));
                }
            }
        }
    }
    t
}
