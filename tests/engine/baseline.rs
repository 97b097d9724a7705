//! Every baseline accelerator answers exactly as the brute-force oracle, ray for ray.

#![cfg(any(feature = "obvhs", feature = "embree"))]

use crate::common;

use glam::Vec3;
use ropebsp::Tracer;
use ropebsp::geom::{Aabb, Geometry, GeometryView, Hit, Ray};
use ropebsp::layout::{Cone, Sphere};
use ropebsp::scene::SceneBuilder;
use ropebsp::trace::{NoCounters, Stats, brute};

/// splitmix64: small, deterministic, good enough for test data.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    fn f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f32()
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    fn in_box(&mut self, b: Aabb) -> Vec3 {
        Vec3::new(self.range(b.min.x, b.max.x), self.range(b.min.y, b.max.y), self.range(b.min.z, b.max.z))
    }

    /// Uniform on the unit sphere.
    fn direction(&mut self) -> Vec3 {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f32::consts::TAU);
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }

    /// A unit axis direction, its zero components +0.0 or −0.0 at random.
    fn axis_direction(&mut self) -> Vec3 {
        let mut d = [0.0f32; 3];
        for c in &mut d {
            if self.next_u64() & 1 == 1 {
                *c = -0.0;
            }
        }
        d[self.below(3)] = if self.next_u64() & 1 == 1 { 1.0 } else { -1.0 };
        Vec3::from_array(d)
    }
}

/// A triangle soup of small and large triangles, some axis-aligned, some repeated
/// exactly (so that hits tie at the same `t`).
fn triangle_soup(seed: u64, count: usize) -> Geometry {
    let mut rng = Rng(seed);
    let mut b = SceneBuilder::default();
    let mut kept: Vec<[[f32; 3]; 3]> = Vec::new();
    for i in 0..count {
        let v = if i % 10 == 9 && !kept.is_empty() {
            kept[rng.below(kept.len())]
        } else {
            let c = rng.in_box(Aabb::new(Vec3::splat(-10.0), Vec3::splat(10.0)));
            let size = if rng.f32() < 0.05 { 8.0 } else { 0.8 };
            let mut v = [0; 3].map(|_| (c + rng.direction() * rng.range(0.1, 1.0) * size).to_array());
            if i % 7 == 0 {
                // Flat in an axis plane.
                let axis = rng.below(3);
                for p in &mut v {
                    p[axis] = c[axis];
                }
            }
            v
        };
        kept.push(v);
        b.triangle(v, 0);
    }
    b.finish("soup").geometry
}

/// All four kinds: triangles, planar polygons, spheres and cones.
fn mixed_scene(seed: u64) -> Geometry {
    let mut rng = Rng(seed);
    let mut b = SceneBuilder::default();
    let room = Aabb::new(Vec3::splat(-5.0), Vec3::splat(5.0));
    for _ in 0..600 {
        let c = rng.in_box(room);
        let v = [0; 3].map(|_| (c + rng.direction() * rng.range(0.2, 1.0)).to_array());
        b.triangle(v, 0);
    }
    for i in 0..300 {
        // A regular n-gon in a random plane, or an axis-aligned square.
        let c = rng.in_box(room);
        let (u, w) = if i % 4 == 0 {
            let a = rng.below(3);
            (Vec3::AXES[(a + 1) % 3], Vec3::AXES[(a + 2) % 3])
        } else {
            let n = rng.direction();
            let u = n.any_orthonormal_vector();
            (u, n.cross(u))
        };
        let sides = if i % 4 == 0 { 4 } else { 4 + rng.below(5) };
        let r = rng.range(0.2, 1.2);
        let v: Vec<[f32; 3]> = (0..sides)
            .map(|k| {
                let a = std::f32::consts::TAU * k as f32 / sides as f32;
                (c + (u * a.cos() + w * a.sin()) * r).to_array()
            })
            .collect();
        b.polygon(&v, 0);
    }
    for _ in 0..300 {
        let center = rng.in_box(room).to_array();
        b.sphere(Sphere { center, radius: rng.range(0.05, 0.8) }, 0);
    }
    for i in 0..300 {
        let base = rng.in_box(room);
        let apex = base + rng.direction() * rng.range(0.3, 2.0);
        let base_radius = rng.range(0.05, 0.5);
        let apex_radius = match i % 3 {
            0 => base_radius,
            1 => 0.0,
            _ => rng.range(0.0, 0.5),
        };
        b.cone(Cone { base: base.to_array(), base_radius, apex: apex.to_array(), apex_radius }, 0);
    }
    b.finish("mixed").geometry
}

/// `n` rays: random origins in 1.2× the scene box with uniform directions, exactly
/// axis-parallel ones, ones from inside aimed at a primitive, and ones grazing a
/// primitive's box corner; a third are segments `(t_min, t_max)`.
fn rays(geometry: &GeometryView<'_>, seed: u64, n: usize) -> Vec<Ray> {
    let mut rng = Rng(seed);
    let scene = geometry.bounds_all();
    let grown = Aabb::new(scene.center() - scene.extent() * 0.6, scene.center() + scene.extent() * 0.6);
    (0..n)
        .map(|i| {
            let (origin, dir) = match i % 8 {
                0..=3 => (rng.in_box(grown), rng.direction()),
                4 | 5 => (rng.in_box(grown), rng.axis_direction()),
                6 => {
                    let origin = rng.in_box(scene);
                    let target = geometry.bounds(rng.below(geometry.len()) as u32).center();
                    let dir = (target - origin).normalize_or(Vec3::X);
                    (origin, dir)
                }
                _ => {
                    // From a box corner, shifted along one axis and cast back along it.
                    let b = geometry.bounds(rng.below(geometry.len()) as u32);
                    let dir = rng.axis_direction();
                    let corner = Vec3::select(
                        glam::BVec3::new(rng.f32() < 0.5, rng.f32() < 0.5, rng.f32() < 0.5),
                        b.min,
                        b.max,
                    );
                    (corner - dir * rng.range(0.5, 3.0), dir)
                }
            };
            if i % 3 == 2 {
                let t_min = if rng.f32() < 0.5 { 0.0 } else { rng.range(0.0, 2.0) };
                Ray::segment(origin, dir, t_min, t_min + rng.range(0.0, 12.0))
            } else {
                Ray::new(origin, dir)
            }
        })
        .collect()
}

/// The oracle's answers for `rays`.
struct Oracle {
    closest: Vec<Option<Hit>>,
    occluded: Vec<bool>,
}

impl Oracle {
    fn new(geometry: &GeometryView<'_>, rays: &[Ray]) -> Oracle {
        use rayon::prelude::*;
        Oracle {
            closest: rays.par_iter().map(|r| brute::closest(geometry, r, &mut NoCounters)).collect(),
            occluded: rays.par_iter().map(|r| brute::occluded(geometry, r, &mut NoCounters)).collect(),
        }
    }
}

fn key(h: Option<Hit>) -> Option<(u32, u32)> {
    h.map(|h| (h.prim, h.t.to_bits()))
}

/// A baseline under test, with its bytes and how it must agree.
struct Baseline<'g> {
    tracer: Box<dyn Tracer + 'g>,
    bytes: usize,
    /// Does it run our intersection routines on every primitive, and so answer
    /// exactly as the oracle? (Embree tests triangles and spheres natively.)
    exact: bool,
    /// Which primitives a counted query counts tests on.
    counts_tests: fn(&GeometryView<'_>, u32) -> bool,
}

/// How an answer stands to the oracle's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Agreement {
    /// The same primitive at the same `t`, bit for bit (or no hit, or the same
    /// occlusion answer).
    Exact,
    /// The same primitive, `t` within the tolerance.
    SamePrimitive,
    /// Another primitive at the same `t` within the tolerance: a tie between two
    /// surfaces.
    Tie,
    /// A hit or blocker one side sees and the other does not, within the
    /// tolerance of an end of the ray's interval.
    AtAnEnd,
    /// A hit or blocker one side sees and the other does not, within the
    /// tolerance of the primitive's boundary: a triangle's edge or vertex, a
    /// sphere's silhouette.
    Grazing,
    Wrong,
}

/// Ties aside, for a baseline whose own primitive tests round differently from
/// ours. Two `t` agree within `1e-4 × max(|t|, floor)`, where the floor is `1e-3`
/// of the scene's diagonal in units of the ray's direction (for hits next to the
/// origin); a point is within the tolerance of another at that `t` times the
/// direction's length.
///
/// Closest hits agree when they are the same primitive at a `t` within the
/// tolerance, or two primitives at `t` within it (a tie between surfaces), or
/// when the hit only one side reports comes first and lies within the tolerance
/// of an end of the interval or of its primitive's boundary (the ray grazes it).
/// Occlusion answers agree except on a ray whose blockers all lie within the
/// tolerance of an end or graze: the oracle blocks it, but every blocker it
/// finds does; or the oracle does not, but the interval grown by the tolerance is
/// blocked, or the baseline's own closest hit grazes.
struct Tolerance<'a, 'g> {
    geometry: &'a GeometryView<'g>,
    /// The scene's diagonal.
    scale: f32,
}

impl Tolerance<'_, '_> {
    fn of(&self, ray: &Ray, t: f32) -> f32 {
        1e-4 * t.abs().max(1e-3 * self.scale / ray.dir.length())
    }

    fn near_end(&self, ray: &Ray, t: f32) -> bool {
        let tol = self.of(ray, t);
        (t - ray.t_min).abs() <= tol || (t - ray.t_max).abs() <= tol
    }

    /// Does `ray` meet the boundary of `h`'s primitive within the tolerance at
    /// `h.t`, where two tests of it may differ on hit or miss?
    fn grazes(&self, ray: &Ray, h: Hit) -> bool {
        use ropebsp::geom::{PrimKind, v3};
        let tol = self.of(ray, h.t) * ray.dir.length();
        let p = ray.at(h.t);
        match self.geometry.locate(h.prim) {
            (PrimKind::Triangle, i) => {
                let v = self.geometry.triangles[i].v.map(v3);
                (0..3).any(|k| {
                    let (a, e) = (v[k], v[(k + 1) % 3] - v[k]);
                    let s = ((p - a).dot(e) / e.length_squared()).clamp(0.0, 1.0);
                    (a + e * s).distance(p) <= tol
                })
            }
            (PrimKind::Sphere, i) => {
                let s = self.geometry.spheres[i];
                let (d, oc) = (ray.dir.normalize(), v3(s.center) - ray.origin);
                ((oc - d * oc.dot(d)).length() - s.radius.abs()).abs() <= tol
            }
            _ => false,
        }
    }

    /// Why a hit only one side reports, coming first, may be excused.
    fn lone(&self, ray: &Ray, h: Hit) -> Agreement {
        if self.near_end(ray, h.t) {
            Agreement::AtAnEnd
        } else if self.grazes(ray, h) {
            Agreement::Grazing
        } else {
            Agreement::Wrong
        }
    }

    fn closest(&self, ray: &Ray, got: Option<Hit>, want: Option<Hit>) -> Agreement {
        if key(got) == key(want) {
            return Agreement::Exact;
        }
        match (got, want) {
            (Some(g), Some(w)) if (g.t - w.t).abs() <= self.of(ray, w.t) => {
                if g.prim == w.prim {
                    Agreement::SamePrimitive
                } else {
                    Agreement::Tie
                }
            }
            (Some(g), Some(w)) => self.lone(ray, if g.t < w.t { g } else { w }),
            (Some(h), None) | (None, Some(h)) => self.lone(ray, h),
            (None, None) => unreachable!("equal keys"),
        }
    }

    /// `got_closest` is the baseline's closest hit on the same ray.
    fn occluded(&self, ray: &Ray, got: bool, want: bool, got_closest: Option<Hit>) -> Agreement {
        if got == want {
            return Agreement::Exact;
        }
        if want {
            // Every blocker the oracle finds must be excused.
            let mut worst = Agreement::AtAnEnd;
            for prim in 0..self.geometry.len() as u32 {
                if let Some(t) = self.geometry.intersect(prim, ray) {
                    match self.lone(ray, Hit { t, prim }) {
                        Agreement::Wrong => return Agreement::Wrong,
                        Agreement::Grazing => worst = Agreement::Grazing,
                        _ => {}
                    }
                }
            }
            return worst;
        }
        let (lo, hi) = (self.of(ray, ray.t_min), self.of(ray, ray.t_max));
        let grown = Ray::segment(ray.origin, ray.dir, ray.t_min - lo, ray.t_max + hi);
        if brute::occluded(self.geometry, &grown, &mut NoCounters) {
            Agreement::AtAnEnd
        } else if got_closest.is_some_and(|h| self.grazes(ray, h)) {
            Agreement::Grazing
        } else {
            Agreement::Wrong
        }
    }
}

/// Asserts that `b` answers every ray as the oracle does: exactly, or for a
/// baseline that is not exact, ties aside (see [`Tolerance`]).
fn assert_agrees(b: &Baseline<'_>, geometry: &GeometryView<'_>, rays: &[Ray], oracle: &Oracle) {
    let tolerance = Tolerance { geometry, scale: geometry.bounds_all().extent().length() };
    let mut wrong = Vec::new();
    // Answers in each class but `Exact` and `Wrong`: closest hits, then occlusion.
    let mut tolerated = [[0usize; 4]; 2];
    let mut judge = |i: usize, what: &str, agreement: Agreement, detail: String| {
        let class = match agreement {
            Agreement::Exact => return,
            Agreement::SamePrimitive => 0,
            Agreement::Tie => 1,
            Agreement::AtAnEnd => 2,
            Agreement::Grazing => 3,
            Agreement::Wrong => {
                wrong.push(format!("ray {i} {:?}: {what} {detail}", rays[i]));
                return;
            }
        };
        if b.exact {
            wrong.push(format!("ray {i} {:?}: {what} {detail} ({agreement:?})", rays[i]));
        } else if !what.starts_with("counted") {
            tolerated[usize::from(what == "occluded")][class] += 1;
        }
    };
    let tracer = b.tracer.as_ref();
    for (i, ray) in rays.iter().enumerate() {
        let want = oracle.closest[i];
        let closest = tracer.closest(ray, None, None).unwrap().hit;
        judge(i, "closest", tolerance.closest(ray, closest, want), format!("{closest:?}, oracle {want:?}"));
        let got = tracer.occluded(ray, None, None).unwrap();
        let blocked = oracle.occluded[i];
        let agreement = tolerance.occluded(ray, got, blocked, closest);
        judge(i, "occluded", agreement, format!("{got}, oracle {blocked}"));
        // Counted, the same answers, and a hit on a primitive the structure counts
        // tests on was tested at least once (a blocker, where it counts them all).
        let (mut counted, mut occluded) = (Stats::default(), Stats::default());
        let got = tracer.closest(ray, None, Some(&mut counted)).unwrap().hit;
        let untested =
            got.is_some_and(|g| (b.counts_tests)(geometry, g.prim)) && counted.intersection_tests == 0;
        let agreement = if untested { Agreement::Wrong } else { tolerance.closest(ray, got, want) };
        judge(i, "counted closest", agreement, format!("{got:?} in {counted:?}, oracle {want:?}"));
        let got = tracer.occluded(ray, None, Some(&mut occluded)).unwrap();
        let untested = b.exact && got && occluded.intersection_tests == 0;
        let agreement =
            if untested { Agreement::Wrong } else { tolerance.occluded(ray, got, blocked, closest) };
        judge(i, "counted occluded", agreement, format!("{got} in {occluded:?}, oracle {blocked}"));
    }
    let hits = oracle.closest.iter().filter(|h| h.is_some()).count();
    let [[same, tie, end, grazing], [_, _, blocked_end, blocked_grazing]] = tolerated;
    eprintln!(
        "{}: {} rays ({hits} hit), {} structure bytes, {} disagreements; within the tolerance: closest {same} same primitive, {tie} ties, {end} at an end, {grazing} grazing; occluded {blocked_end} at an end, {blocked_grazing} grazing",
        tracer.name(),
        rays.len(),
        b.bytes,
        wrong.len()
    );
    assert!(
        wrong.is_empty(),
        "{}: {} disagreements, first:\n{}",
        tracer.name(),
        wrong.len(),
        wrong[..wrong.len().min(10)].join("\n")
    );
}

/// The baselines under test for `geometry`.
fn baselines<'g>(geometry: &GeometryView<'g>) -> Vec<Baseline<'g>> {
    let mut all: Vec<Baseline<'g>> = Vec::new();
    #[cfg(feature = "obvhs")]
    for preset in ropebsp::lab::baseline::obvhs::ObvhsPreset::ALL {
        use ropebsp::lab::baseline::obvhs::{ObvhsBvh2, ObvhsCwBvh};
        let every = |_: &GeometryView<'_>, _: u32| true;
        let b = ObvhsBvh2::build(geometry, preset).unwrap();
        all.push(Baseline { bytes: b.bytes(), tracer: Box::new(b), exact: true, counts_tests: every });
        let b = ObvhsCwBvh::build(geometry, preset).unwrap();
        all.push(Baseline { bytes: b.bytes(), tracer: Box::new(b), exact: true, counts_tests: every });
    }
    #[cfg(feature = "embree")]
    for options in ropebsp::lab::baseline::embree::EmbreeOptions::ALL {
        use ropebsp::geom::PrimKind;
        use ropebsp::lab::baseline::embree::Embree;
        let b = Embree::build(geometry, options).unwrap();
        // Its user geometry: polygons and cones.
        let user =
            |g: &GeometryView<'_>, id: u32| matches!(g.locate(id).0, PrimKind::Polygon | PrimKind::Cone);
        all.push(Baseline { bytes: b.bytes(), tracer: Box::new(b), exact: false, counts_tests: user });
    }
    all
}

fn check_scene(geometry: &GeometryView<'_>, seed: u64) {
    let rays = rays(geometry, seed, 20_000);
    let oracle = Oracle::new(geometry, &rays);
    let hits = oracle.closest.iter().filter(|h| h.is_some()).count();
    let blocked = oracle.occluded.iter().filter(|&&o| o).count();
    assert!(hits > 2_000 && hits < 18_000, "{hits} hits: rays too easy");
    assert!(blocked > 2_000, "{blocked} occluded");
    for b in baselines(geometry) {
        assert_agrees(&b, geometry, &rays, &oracle);
        assert!(b.bytes > 0, "{}", b.tracer.name());
    }
}

#[test]
fn triangle_soup_agrees_with_brute_force() {
    let g = triangle_soup(1, 4_000);
    check_scene(&g.view(), 11);
}

#[test]
fn mixed_kinds_agree_with_brute_force() {
    let g = mixed_scene(2);
    let v = g.view();
    assert!(!v.polygons.is_empty() && !v.spheres.is_empty() && !v.cones.is_empty());
    check_scene(&v, 12);
}

#[test]
fn empty_and_single_primitive_scenes() {
    let empty = Geometry::default();
    let ray = Ray::new(Vec3::ZERO, Vec3::X);
    for Baseline { tracer: b, .. } in baselines(&empty.view()) {
        assert_eq!(b.closest(&ray, None, None).unwrap().hit, None, "{}", b.name());
        assert!(!b.occluded(&ray, None, None).unwrap(), "{}", b.name());
    }
    let mut sb = SceneBuilder::default();
    sb.sphere(Sphere { center: [3.0, 0.0, 0.0], radius: 1.0 }, 0);
    let one = sb.finish("one").geometry;
    for Baseline { tracer: b, exact, counts_tests, .. } in baselines(&one.view()) {
        // At 2, or about 2 by a native test.
        let at_two = |h: Option<Hit>| {
            h.is_some_and(|h| h.prim == 0 && (h.t == 2.0 || !exact && (h.t - 2.0).abs() < 1e-5))
        };
        assert!(at_two(b.closest(&ray, None, None).unwrap().hit), "{}", b.name());
        assert!(b.occluded(&ray, None, None).unwrap(), "{}", b.name());
        assert!(
            !b.occluded(&Ray::segment(Vec3::ZERO, Vec3::X, 0.0, 1.5), None, None).unwrap(),
            "{}",
            b.name()
        );
        // One test per query of the ray that meets the sphere (none where the sphere
        // is tested natively, out of sight), and at most one (Embree tests a lone
        // primitive without a box) for a ray that misses its box.
        let mut stats = Stats::default();
        assert!(at_two(b.closest(&ray, None, Some(&mut stats)).unwrap().hit), "{}", b.name());
        assert!(b.occluded(&ray, None, Some(&mut stats)).unwrap(), "{}", b.name());
        let per_query = u64::from(counts_tests(&one.view(), 0));
        assert_eq!(stats.intersection_tests, 2 * per_query, "{}", b.name());
        assert_eq!(stats.traversal_steps > 0, b.counts_steps(), "{}: {stats:?}", b.name());
        let away = Ray::new(Vec3::ZERO, -Vec3::X);
        assert_eq!(b.closest(&away, None, Some(&mut stats)).unwrap().hit, None, "{}", b.name());
        assert!(!b.occluded(&away, None, Some(&mut stats)).unwrap(), "{}", b.name());
        assert!(stats.intersection_tests <= 4 * per_query, "{}: {stats:?}", b.name());
    }
}

#[cfg(feature = "obvhs")]
#[test]
fn obvhs_rejects_non_finite_bounds() {
    use ropebsp::lab::baseline::BaselineError;
    use ropebsp::lab::baseline::obvhs::{ObvhsBvh2, ObvhsCwBvh, ObvhsPreset};
    let mut nan = SceneBuilder::default();
    nan.triangle([[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], 0);
    nan.sphere(Sphere { center: [f32::NAN, 0.0, 0.0], radius: 1.0 }, 0);
    // Finite, but its box's extent is not.
    let mut huge = SceneBuilder::default();
    huge.triangle([[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], 0);
    huge.triangle([[-3e38, 0.0, 0.0], [3e38, 0.0, 0.0], [0.0, 1.0, 0.0]], 0);
    for g in [nan.finish("nan").geometry, huge.finish("huge").geometry] {
        for preset in ObvhsPreset::ALL {
            assert!(matches!(ObvhsBvh2::build(&g.view(), preset), Err(BaselineError::NonFiniteBounds(1))));
            assert!(matches!(ObvhsCwBvh::build(&g.view(), preset), Err(BaselineError::NonFiniteBounds(1))));
        }
    }
}

/// Spheres 1e28 apart: obvhs's CWBVH conversion panics on them, and the adapter
/// returns an error instead. The BVH2 is built.
#[cfg(feature = "obvhs")]
#[test]
fn obvhs_cwbvh_failure_on_a_vast_scene_is_an_error() {
    use ropebsp::lab::baseline::BaselineError;
    use ropebsp::lab::baseline::obvhs::{ObvhsBvh2, ObvhsCwBvh, ObvhsPreset};
    let mut b = SceneBuilder::default();
    for (c, r) in [([0.0, 0.0, 0.0], 1.0), ([0.0, 1e28, 0.0], 1.0), ([1.0, 1.0, 1.0], 0.5)] {
        b.sphere(Sphere { center: c, radius: r }, 0);
    }
    let g = b.finish("vast").geometry;
    for preset in ObvhsPreset::ALL {
        match ObvhsCwBvh::build(&g.view(), preset) {
            Err(BaselineError::Library { library: "obvhs", message }) => {
                assert!(message.contains("CWBVH"), "{message}")
            }
            Err(e) => panic!("{preset:?}: {e}"),
            Ok(_) => panic!("{preset:?}: obvhs converted it; this test's scene no longer shows the failure"),
        }
        assert!(ObvhsBvh2::build(&g.view(), preset).is_ok(), "{preset:?}");
    }
}

/// Shadow rays as renderers cast them: from points on the surface toward distant
/// lights, as segments `(ε, 1)` of a long direction, blocked by neighbours at tiny
/// `t`. obvhs's CWBVH misses some of these when handed their long direction.
#[test]
fn shadow_segments_with_long_directions() {
    let scene = ropebsp::scene::load("spd:tetra:6").unwrap();
    let g = scene.geometry.view();
    let eye = ropebsp::rays::eye_rays(&scene.view().camera_or_default(), 256);
    let eps = 1e-4 * scene.bounds().extent().length();
    let mut rays = Vec::new();
    for r in &eye {
        let Some(h) = brute::closest(&g, r, &mut NoCounters) else { continue };
        let p = r.at(h.t);
        for l in scene.view().light_positions() {
            let d = l - p;
            rays.push(Ray::segment(p, d, eps / d.length().max(eps), 1.0));
        }
    }
    let oracle = Oracle::new(&g, &rays);
    assert!(oracle.occluded.iter().filter(|&&o| o).count() > 1000);
    for b in baselines(&g) {
        assert_agrees(&b, &g, &rays, &oracle);
    }
}

/// Rays that start next to a small triangle and hit it at once, as random rays do
/// in a small mesh (the bunny is 0.15 units across, its triangles 10⁻³), at two
/// scales: obvhs's CWBVH never enters a box left within a fixed `t` of 10⁻⁴, and
/// misses these unless its rays start farther back.
#[test]
fn rays_that_start_next_to_small_triangles() {
    for scale in [1.0, 1e-3] {
        let mut rng = Rng(11);
        let mut b = SceneBuilder::default();
        let mut centres = Vec::new();
        for _ in 0..2_000 {
            let c = rng.in_box(Aabb::new(Vec3::splat(-0.1), Vec3::splat(0.1)));
            let v = [0; 3].map(|_| (c + rng.direction() * rng.range(0.2, 1.0) * 5e-4 * scale).to_array());
            centres.push(v.iter().map(|&p| Vec3::from_array(p)).sum::<Vec3>() / 3.0);
            b.triangle(v, 0);
        }
        let geometry = b.finish("specks").geometry;
        let g = geometry.view();
        let rays: Vec<Ray> = centres
            .iter()
            .map(|&c| {
                let d = rng.direction();
                Ray::new(c - d * rng.range(1e-6, 5e-5) * scale, d)
            })
            .collect();
        let oracle = Oracle::new(&g, &rays);
        let near = oracle.closest.iter().filter(|h| h.is_some_and(|h| h.t < 1e-4 * scale)).count();
        assert!(near > 1_000, "scale {scale}: {near} hits near the origin");
        for b in baselines(&g) {
            assert_agrees(&b, &g, &rays, &oracle);
        }
    }
}

/// The agreement workload's rays of a real scene: eye, random, shadow and
/// reflection rays, each asked both queries.
fn workload_rays(scene: &ropebsp::scene::Scene, size: u32, random: usize) -> Vec<Ray> {
    let work = common::workload(scene, size, random, 29);
    let eye = work.eye.iter().map(|(r, _)| *r);
    let random = work.random.iter().map(|(r, _)| *r);
    let shadow = work.shadow.iter().map(|(r, _, _)| *r);
    eye.chain(random).chain(shadow).chain(work.reflection.iter().map(|(r, _, _)| *r)).collect()
}

#[test]
fn shared_scenes_agree_with_brute_force() {
    let Some(dir) = common::shared_dir("shared_scenes_agree_with_brute_force") else { return };
    // Spheres on a floor, polygons of up to 144 vertices, cones, and two meshes.
    let mut scenes: Vec<_> = ["balls", "gears", "tree"].iter().map(|n| common::spd_scene(&dir, n)).collect();
    for name in ["teapot", "stanford-bunny"] {
        scenes.push(
            ropebsp::scene::load(dir.join("models").join(format!("{name}.obj")).to_str().unwrap()).unwrap(),
        );
    }
    for scene in &scenes {
        let g = scene.geometry.view();
        let rays = workload_rays(scene, 24, 1_000);
        let oracle = Oracle::new(&g, &rays);
        eprintln!("{}:", scene.name);
        for b in baselines(&g) {
            assert_agrees(&b, &g, &rays, &oracle);
        }
    }
}

/// Embree's packets of eight answer as its single rays do, ray for ray, on every
/// kind of primitive and on a real scene's rays, a partial packet last: its packet
/// kernels round differently from its one-ray kernels, so ties aside (as
/// [`Tolerance`] tells them, the single ray standing for the oracle).
#[cfg(feature = "embree")]
#[test]
fn embree_packets_answer_as_single_rays() {
    use ropebsp::lab::baseline::embree::{Embree, EmbreeOptions};
    let mut scenes: Vec<(Geometry, Vec<Ray>)> = [mixed_scene(3), triangle_soup(4, 2_000)]
        .into_iter()
        .map(|g| {
            let rays = rays(&g.view(), 13, 10_003);
            (g, rays)
        })
        .collect();
    if let Some(dir) = common::shared_dir("embree_packets_answer_as_single_rays") {
        let scene = ropebsp::scene::load(dir.join("models/teapot.obj").to_str().unwrap()).unwrap();
        let mut rays = workload_rays(&scene, 24, 1_000);
        rays.truncate(rays.len() / 8 * 8 - 5);
        scenes.push((scene.geometry, rays));
    }
    for (g, rays) in &scenes {
        let v = g.view();
        let tolerance = Tolerance { geometry: &v, scale: v.bounds_all().extent().length() };
        assert_eq!(rays.len() % 8, 3, "a partial packet last");
        for options in EmbreeOptions::ALL {
            let e = Embree::build(&v, options).unwrap();
            let mut closest = vec![Some(Hit { t: -1.0, prim: u32::MAX }); rays.len()];
            let mut occluded = vec![false; rays.len()];
            e.intersect8(rays, &mut closest);
            e.occluded8(rays, &mut occluded);
            let (mut hits, mut inexact) = (0, 0);
            for (i, r) in rays.iter().enumerate() {
                let single = e.closest(r, None, None).unwrap().hit;
                let agreement = tolerance.closest(r, closest[i], single);
                assert_ne!(
                    agreement,
                    Agreement::Wrong,
                    "{}: ray {i} {r:?}: {:?}, single {single:?}",
                    options.name(),
                    closest[i]
                );
                let blocked = e.occluded(r, None, None).unwrap();
                let agreement = tolerance.occluded(r, occluded[i], blocked, closest[i]);
                assert_ne!(
                    agreement,
                    Agreement::Wrong,
                    "{}: ray {i} {r:?}: occluded {}",
                    options.name(),
                    occluded[i]
                );
                hits += usize::from(single.is_some());
                inexact += usize::from(key(closest[i]) != key(single)) + usize::from(occluded[i] != blocked);
            }
            eprintln!("{}: {} rays, {hits} hit, {inexact} answers ties aside", options.name(), rays.len());
            assert!(hits > rays.len() / 10, "{}: {hits} hits", options.name());
        }
    }
}
