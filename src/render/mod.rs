//! Whitted ray tracing by the SPD testing rules (the SPD `Readme.txt`, "Testing
//! Procedures"), over any [`Tracer`].
//!
//! - Eye rays go through the `(N + 1)²` pixel corners of an `N × N` image, with the
//!   NFF camera's `up` made orthogonal to the view ([`Frame`]); each pixel is the mean
//!   of its four corners (rule 6). The paper's 513 × 513 rays are `N = 512`.
//! - A surface is shaded with the normal turned towards the incoming ray (opaque
//!   surfaces are seen from outside only, rule 2; transparent ones from both sides).
//!   Each light on that side gets a shadow ray; none goes to a light behind the
//!   surface, transmitting or not (rule 10).
//! - Colour: ambient `Kd·C·I`, and per unblocked light `I·(Kd·C·(N·L) + Ks·(R·V)^Shine)`
//!   with `I` from [`shade::light_intensity`]; plus `Ks` times the reflected colour and
//!   `T` times the refracted one. Misses take the background colour.
//! - A surface with `Ks > 0` or `T > 0` spawns a reflection ray (rule 8), one with
//!   `T > 0` a refraction ray by Snell's law, entering where the ray meets the outward
//!   normal and leaving otherwise; on total internal reflection only the reflection
//!   ray is cast, carrying `Ks + T` (rule 9). The ray tree has at most
//!   [`RenderOptions::depth`] levels, the eye ray being level 1 (rule 7).
//! - Secondary and shadow rays start at the hit point, their interval opened by an
//!   epsilon of `1e-5` of the scene diagonal, and are handed the leaf where their
//!   parent terminated (section 4 of the paper); tracers without ropes ignore it.
//!
//! Rows are rendered in parallel; every pixel depends only on its own rays, so the
//! image and the counts do not depend on the number of threads.

pub mod heatmap;
pub mod shade;

use crate::geom::{GeometryView, Hit, Ray};
use crate::layout::Material;
use crate::rays::Frame;
use crate::scene::SceneView;
use crate::trace::packet::MAX_LANES;
use crate::trace::{Stats, TraceError, Traced, Tracer};
use glam::Vec3;
use rayon::prelude::*;
use shade::{highlight, light_intensity, reflect, refract};

/// The largest image side accepted.
pub const MAX_SIZE: u32 = 16384;

/// The deepest ray tree accepted.
pub const MAX_RAY_DEPTH: u32 = 16;

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenderOptions {
    /// `N`: an `N × N`-pixel image from `(N + 1)²` eye rays.
    pub size: u32,
    /// Levels of the ray tree, the eye ray being level 1 (the SPD rules: 5).
    pub depth: u32,
    /// Count traversal steps and intersection tests of every eye ray's tree with
    /// the tracer's counted methods ([`Rendered::corner_stats`]).
    pub count: bool,
    /// What to keep of the rays cast, to cast them again with [`cast_all`].
    pub record: Record,
}

/// What a rendering keeps of the rays it casts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Record {
    /// Nothing.
    #[default]
    Nothing,
    /// Every ray with its start leaf ([`Rendered::casts`]).
    Casts,
    /// Only each ray's start leaf ([`Rendered::starts`]), for a tracer whose rays
    /// are known already (every structure casts the same rays): a fingerprint of
    /// the rays ([`Rendered::fingerprint`]) tells that they are the same.
    Starts,
    /// Only the fingerprint, for a tracer that takes no start leaves.
    Fingerprint,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions { size: 512, depth: 5, count: false, record: Record::Nothing }
    }
}

/// Why a rendering failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The image size is zero or too large.
    #[error("image size {0} is not in 1..={MAX_SIZE}")]
    Size(u32),
    /// The ray depth is zero or too large.
    #[error("ray depth {0} is not in 1..={MAX_RAY_DEPTH}")]
    Depth(u32),
    /// The tracer could not answer a ray.
    #[error(transparent)]
    Trace(#[from] TraceError),
}

/// The rays of a rendering by kind. They depend on the scene and the shading rules
/// only, never on the acceleration structure: equal counts across methods are the
/// paper's check of a correct implementation (section 6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct RayCounts {
    /// Eye rays: `(N + 1)²`.
    pub eye: u64,
    /// Eye rays that hit an object.
    pub eye_hits: u64,
    /// Shadow rays (to lights on the front side of a surface).
    pub shadow: u64,
    /// Shadow rays that something blocks.
    pub shadow_blocked: u64,
    /// Reflection rays.
    pub reflected: u64,
    /// Refraction rays.
    pub refracted: u64,
    /// Reflection and refraction rays that hit an object.
    pub secondary_hits: u64,
}

impl RayCounts {
    /// All rays cast.
    pub fn total(&self) -> u64 {
        self.eye + self.shadow + self.reflected + self.refracted
    }

    /// Rays that found an object: closest-hit rays that hit, and blocked shadow rays.
    pub fn hits(&self) -> u64 {
        self.eye_hits + self.shadow_blocked + self.secondary_hits
    }
}

impl std::ops::AddAssign for RayCounts {
    fn add_assign(&mut self, o: RayCounts) {
        self.eye += o.eye;
        self.eye_hits += o.eye_hits;
        self.shadow += o.shadow;
        self.shadow_blocked += o.shadow_blocked;
        self.reflected += o.reflected;
        self.refracted += o.refracted;
        self.secondary_hits += o.secondary_hits;
    }
}

/// One ray of a rendering, as cast: kept to cast the same rays again, untimed
/// shading left out (the measure's TTR). 40 bytes: the ray without its inverse
/// direction, which [`Cast::ray`] computes again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cast {
    origin: [f32; 3],
    dir: [f32; 3],
    interval: [f32; 2],
    start: u32,
    /// What kind of ray it is.
    pub kind: CastKind,
}

impl Cast {
    /// `ray` of kind `kind`, started in leaf `start`.
    pub fn new(ray: &Ray, start: Option<u32>, kind: CastKind) -> Cast {
        Cast {
            origin: ray.origin.to_array(),
            dir: ray.dir.to_array(),
            interval: [ray.t_min, ray.t_max],
            start: packed(start),
            kind,
        }
    }

    /// The ray.
    #[inline(always)]
    pub fn ray(&self) -> Ray {
        Ray::segment(
            Vec3::from_array(self.origin),
            Vec3::from_array(self.dir),
            self.interval[0],
            self.interval[1],
        )
    }

    /// The start leaf handed to the tracer.
    #[inline(always)]
    pub fn start(&self) -> Option<u32> {
        Some(self.start).filter(|&l| l != u32::MAX)
    }
}

/// The kinds of ray a rendering casts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CastKind {
    /// An eye ray (closest hit).
    Eye,
    /// A shadow ray (any hit).
    Shadow,
    /// A reflection or refraction ray (closest hit).
    Secondary,
}

impl CastKind {
    /// Every kind.
    pub const ALL: [CastKind; 3] = [CastKind::Eye, CastKind::Shadow, CastKind::Secondary];

    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            CastKind::Eye => "eye",
            CastKind::Shadow => "shadow",
            CastKind::Secondary => "secondary",
        }
    }
}

/// The start leaf of a cast, in four bytes: `u32::MAX` for none.
fn packed(start: Option<u32>) -> u32 {
    start.unwrap_or(u32::MAX)
}

/// Folds a ray and its kind into an FNV-1a fingerprint.
fn fingerprint(h: u64, ray: &Ray, kind: CastKind) -> u64 {
    let [o, d] = [ray.origin.to_array(), ray.dir.to_array()];
    let words = [o[0], o[1], o[2], d[0], d[1], d[2], ray.t_min, ray.t_max];
    let bits = words.into_iter().map(|x| u64::from(x.to_bits()));
    bits.chain([kind as u64]).fold(h, |h, w| (h ^ w).wrapping_mul(0x100_0000_01b3))
}

/// A rendered image with what it took.
#[derive(Clone, Debug, Default)]
pub struct Rendered {
    /// `N`.
    pub size: u32,
    /// `N × N` linear RGB colours, row by row from the top.
    pub pixels: Vec<Vec3>,
    /// The rays cast, by kind.
    pub counts: RayCounts,
    /// Traversal counts of all rays (zero unless counted).
    pub stats: Stats,
    /// The counts of each eye ray's whole tree, `(N + 1)²` corners row by row from
    /// the top (empty unless counted).
    pub corner_stats: Vec<Stats>,
    /// Every ray cast, eye-ray tree by tree, row by row ([`Record::Casts`]).
    pub casts: Vec<Cast>,
    /// The start leaf of every ray cast, in the same order, `u32::MAX` for none
    /// ([`Record::Starts`]).
    pub starts: Vec<u32>,
    /// A fingerprint of every ray cast, in order, and its kind (where recorded):
    /// equal for renderings that cast the same rays.
    pub fingerprint: u64,
}

impl Rendered {
    /// The image as 8-bit RGB, `N × N` row by row, each channel clamped to `[0, 1]`.
    pub fn rgb8(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|c| c.to_array().map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8))
            .collect()
    }

    /// A per-pixel number from the corner counts: the mean of `f` over the pixel's
    /// four corners, `N × N` row by row (empty unless counted).
    pub fn pixel_counts(&self, f: impl Fn(&Stats) -> u64) -> Vec<f64> {
        if self.corner_stats.is_empty() {
            return Vec::new();
        }
        let n = self.size as usize;
        let at = |i: usize, j: usize| f(&self.corner_stats[j * (n + 1) + i]) as f64;
        (0..n)
            .flat_map(|j| (0..n).map(move |i| (i, j)))
            .map(|(i, j)| 0.25 * (at(i, j) + at(i + 1, j) + at(i, j + 1) + at(i + 1, j + 1)))
            .collect()
    }
}

/// Renders `scene` with `tracer` by the SPD rules. Scenes without a camera or
/// lights get [`SceneView::camera_or_default`] and [`SceneView::light_positions`]. `row_done` is called once for each of
/// the `N + 1` rows of pixel corners, from any thread.
pub fn render(
    scene: &SceneView<'_>,
    tracer: &dyn Tracer,
    opts: &RenderOptions,
    row_done: &(dyn Fn() + Sync),
) -> Result<Rendered, RenderError> {
    if opts.size == 0 || opts.size > MAX_SIZE {
        return Err(RenderError::Size(opts.size));
    }
    if opts.depth == 0 || opts.depth > MAX_RAY_DEPTH {
        return Err(RenderError::Depth(opts.depth));
    }
    let shader = Shader::new(scene, tracer, opts.depth);
    let frame = Frame::new(&scene.camera_or_default());
    // Eye rays start in the viewpoint's leaf when it lies in the scene (section 4).
    let eye_leaf = tracer.leaf_at(frame.eye);
    let n = opts.size;
    // Eye rays in tiles of 2 × 4 pixel corners, each tile one packet, and their
    // shadow rays a packet per light (one by one where every ray is counted); each
    // row pair a task of its own (rayon would otherwise run long runs of rows on
    // one thread, and the rows that meet the model can fall in one run).
    let pairs = (0..=n)
        .step_by(2)
        .collect::<Vec<_>>()
        .into_par_iter()
        .with_max_len(1)
        .map(|j0| {
            let rows = j0..(j0 + 2).min(n + 1);
            let mut tally = ThreadCasts::new(opts);
            let mut colors = vec![Vec::with_capacity(n as usize + 1); rows.len()];
            let mut stats = vec![Vec::new(); rows.len()];
            let starts = [eye_leaf; MAX_LANES];
            let mut blocked = Vec::new();
            for i0 in (0..=n).step_by(4) {
                let (mut corners, mut rays, mut len) =
                    ([(0, 0); MAX_LANES], [Ray::new(Vec3::ZERO, Vec3::Z); MAX_LANES], 0);
                for j in rows.clone() {
                    for i in i0..(i0 + 4).min(n + 1) {
                        (corners[len], rays[len]) = ((i, j), frame.corner_ray(i, j, n));
                        len += 1;
                    }
                }
                let (corners, rays) = (&corners[..len], &rays[..len]);
                let mut traced = [Traced::default(); MAX_LANES];
                let traced = &mut traced[..len];
                if !opts.count {
                    for r in rays {
                        tally.keep(r, eye_leaf, CastKind::Eye);
                    }
                    tracer.closest_packet(rays, &starts[..len], traced)?;
                    shader.tile_shadows(rays, traced, &mut tally, &mut blocked)?;
                }
                let lights = shader.lights.len();
                for (k, (&(i, j), ray)) in corners.iter().zip(rays).enumerate() {
                    let before = tally.stats;
                    tally.counts.eye += 1;
                    if opts.count {
                        traced[k] = tally.closest(tracer, ray, eye_leaf, CastKind::Eye)?;
                    }
                    let row = (j - j0) as usize;
                    let shadows = (!opts.count).then(|| &blocked[k * lights..(k + 1) * lights]);
                    colors[row].push(shader.shade(ray, &traced[k], 1, shadows, &mut tally)?);
                    if opts.count {
                        stats[row].push(difference(tally.stats, before));
                    }
                    debug_assert_eq!(colors[row].len() as u32, i + 1);
                }
            }
            for _ in rows {
                row_done();
            }
            tally.casts.shrink_to_fit();
            tally.starts.shrink_to_fit();
            Ok((colors, stats, tally))
        })
        .collect::<Result<Vec<_>, TraceError>>()?;
    let mut rows = Vec::with_capacity(n as usize + 1);
    let mut tallies = Vec::with_capacity(pairs.len());
    for (colors, stats, tally) in pairs {
        rows.extend(colors.into_iter().zip(stats));
        tallies.push(tally);
    }
    let mut out = Rendered { size: n, ..Default::default() };
    let w = n as usize + 1;
    out.pixels = (0..n as usize)
        .flat_map(|j| (0..n as usize).map(move |i| (i, j)))
        .map(|(i, j)| {
            let (a, b) = (&rows[j].0, &rows[j + 1].0);
            (a[i] + a[i + 1] + b[i] + b[i + 1]) * 0.25
        })
        .collect();
    out.fingerprint = FNV_OFFSET;
    // Each row's rays (its vectors cut to their length) and the whole: never more.
    out.casts.reserve_exact(tallies.iter().map(|t| t.casts.len()).sum());
    out.starts.reserve_exact(tallies.iter().map(|t| t.starts.len()).sum());
    for (_, stats) in rows {
        out.corner_stats.extend(stats);
    }
    for tally in tallies {
        out.counts += tally.counts;
        out.stats += tally.stats;
        out.casts.extend(tally.casts);
        out.starts.extend(tally.starts);
        out.fingerprint = (out.fingerprint ^ tally.fingerprint).wrapping_mul(0x100_0000_01b3);
    }
    debug_assert!(!opts.count || out.corner_stats.len() == w * w);
    Ok(out)
}

/// Casts `casts` again with the tracer's uncounted methods, in parallel, each
/// from its own start leaf or, given `starts` (of [`Record::Starts`], in the same
/// order), from those; returns the number that hit (so the work cannot be
/// optimised away).
pub fn cast_all(tracer: &dyn Tracer, casts: &[Cast], starts: Option<&[u32]>) -> Result<u64, TraceError> {
    let start = |i: usize, c: &Cast| match starts {
        Some(s) => Some(s[i]).filter(|&l| l != u32::MAX),
        None => c.start(),
    };
    casts
        .par_chunks(4096)
        .with_max_len(1)
        .enumerate()
        .map(|(k, chunk)| {
            let mut hits = 0;
            for (j, c) in chunk.iter().enumerate() {
                let (ray, from) = (c.ray(), start(k * 4096 + j, c));
                let hit = match c.kind {
                    CastKind::Shadow => tracer.occluded(&ray, from, None)?,
                    _ => tracer.closest(&ray, from, None)?.hit.is_some(),
                };
                hits += u64::from(hit);
            }
            Ok(hits)
        })
        .sum()
}

/// `a − b` for counters that only grow.
fn difference(a: Stats, b: Stats) -> Stats {
    Stats {
        traversal_steps: a.traversal_steps - b.traversal_steps,
        leaves_visited: a.leaves_visited - b.leaves_visited,
        intersection_tests: a.intersection_tests - b.intersection_tests,
        mailbox_hits: a.mailbox_hits - b.mailbox_hits,
        stack_fallbacks: a.stack_fallbacks - b.stack_fallbacks,
    }
}

/// The rays one task has cast so far: their counts, their traversal counts, and
/// the rays themselves when recorded.
struct ThreadCasts {
    count: bool,
    record: Record,
    counts: RayCounts,
    stats: Stats,
    casts: Vec<Cast>,
    starts: Vec<u32>,
    fingerprint: u64,
}

impl ThreadCasts {
    fn new(opts: &RenderOptions) -> ThreadCasts {
        ThreadCasts {
            count: opts.count,
            record: opts.record,
            counts: RayCounts::default(),
            stats: Stats::default(),
            casts: Vec::new(),
            starts: Vec::new(),
            fingerprint: FNV_OFFSET,
        }
    }

    /// Keeps what `record` asks of a ray about to be cast.
    fn keep(&mut self, ray: &Ray, start: Option<u32>, kind: CastKind) {
        match self.record {
            Record::Nothing => return,
            Record::Casts => self.casts.push(Cast::new(ray, start, kind)),
            Record::Starts => self.starts.push(packed(start)),
            Record::Fingerprint => {}
        }
        self.fingerprint = fingerprint(self.fingerprint, ray, kind);
    }

    fn closest(
        &mut self,
        tracer: &dyn Tracer,
        ray: &Ray,
        start: Option<u32>,
        kind: CastKind,
    ) -> Result<Traced, TraceError> {
        self.keep(ray, start, kind);
        tracer.closest(ray, start, self.count.then_some(&mut self.stats))
    }

    fn occluded(&mut self, tracer: &dyn Tracer, ray: &Ray, start: Option<u32>) -> Result<bool, TraceError> {
        self.keep(ray, start, CastKind::Shadow);
        tracer.occluded(ray, start, self.count.then_some(&mut self.stats))
    }
}

/// The FNV-1a offset basis.
const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// The scene as the shading sees it.
struct Shader<'a> {
    tracer: &'a dyn Tracer,
    scene: SceneView<'a>,
    geometry: GeometryView<'a>,
    /// Light positions and colours times intensity.
    lights: Vec<(Vec3, Vec3)>,
    ambient: f32,
    background: Vec3,
    eps: f32,
    depth: u32,
}

impl<'a> Shader<'a> {
    fn new(scene: &SceneView<'a>, tracer: &'a dyn Tracer, depth: u32) -> Shader<'a> {
        let positions = scene.light_positions();
        let intensity = light_intensity(positions.len());
        let lights = positions
            .iter()
            .enumerate()
            .map(|(k, &p)| {
                let color = scene.lights.get(k).map_or(Vec3::ONE, |l| Vec3::from_array(l.color));
                (p, color * intensity)
            })
            .collect();
        Shader {
            tracer,
            scene: *scene,
            geometry: scene.geometry,
            lights,
            ambient: intensity,
            background: Vec3::from_array(scene.background),
            eps: 1e-5 * scene.ray_bounds().extent().length().max(f32::MIN_POSITIVE),
            depth,
        }
    }

    fn material(&self, prim: u32) -> Material {
        self.scene.material(prim)
    }

    /// The colour seen along `ray`, a ray of tree level `level` (1: an eye ray).
    fn trace(
        &self,
        ray: &Ray,
        start: Option<u32>,
        level: u32,
        tally: &mut ThreadCasts,
    ) -> Result<Vec3, TraceError> {
        let kind = if level == 1 { CastKind::Eye } else { CastKind::Secondary };
        let traced = tally.closest(self.tracer, ray, start, kind)?;
        self.shade(ray, &traced, level, None, tally)
    }

    /// The shadow rays of a tile's eye-ray hits, a packet per light: whether lane
    /// `k`'s ray to light `l` is blocked, into `blocked[k * lights + l]` (false
    /// where the light is behind the surface).
    fn tile_shadows(
        &self,
        rays: &[Ray],
        traced: &[Traced],
        tally: &mut ThreadCasts,
        blocked: &mut Vec<bool>,
    ) -> Result<(), TraceError> {
        let lights = self.lights.len();
        blocked.clear();
        blocked.resize(rays.len() * lights, false);
        let mut points = [None; MAX_LANES];
        for (k, (ray, t)) in rays.iter().zip(traced).enumerate() {
            points[k] = t.hit.map(|hit| self.surface(ray, hit));
        }
        for (l, &(light, _)) in self.lights.iter().enumerate() {
            let (mut packet, mut starts, mut lanes, mut len) =
                ([Ray::new(Vec3::ZERO, Vec3::Z); MAX_LANES], [None; MAX_LANES], [0; MAX_LANES], 0);
            for (k, point) in points.iter().enumerate().take(rays.len()) {
                let Some(shadow) = point.and_then(|(p, _, n, _)| self.shadow_ray(p, n, light)) else {
                    continue;
                };
                tally.keep(&shadow, traced[k].leaf, CastKind::Shadow);
                (packet[len], starts[len], lanes[len]) = (shadow, traced[k].leaf, k);
                len += 1;
            }
            let mut out = [false; MAX_LANES];
            self.tracer.occluded_packet(&packet[..len], &starts[..len], &mut out[..len])?;
            for (&k, &b) in lanes[..len].iter().zip(&out) {
                blocked[k * lights + l] = b;
            }
        }
        Ok(())
    }

    /// The point of `hit` on `ray`, the ray's unit direction, the unit normal
    /// facing the ray, and whether the ray enters the surface there.
    fn surface(&self, ray: &Ray, hit: Hit) -> (Vec3, Vec3, Vec3, bool) {
        let p = ray.at(hit.t);
        let d = ray.dir.normalize();
        let outward = match self.geometry.normal(hit.prim, p) {
            n if n == Vec3::ZERO => -d,
            n => n,
        };
        let entering = outward.dot(d) < 0.0;
        (p, d, if entering { outward } else { -outward }, entering)
    }

    /// The shadow ray from `p`, where the surface faces `n`, to a light at
    /// `light`: none where the light is behind the surface or on it.
    fn shadow_ray(&self, p: Vec3, n: Vec3, light: Vec3) -> Option<Ray> {
        let to = light - p;
        let len = to.length();
        (n.dot(to) > 0.0 && len > self.eps).then(|| Ray::segment(p, to, self.eps / len, 1.0))
    }

    /// The colour seen along `ray`, which `traced` answers; `shadows`, where
    /// given, say which of its hit's shadow rays are blocked, light by light
    /// ([`tile_shadows`](Self::tile_shadows)), else they are traced here.
    fn shade(
        &self,
        ray: &Ray,
        traced: &Traced,
        level: u32,
        shadows: Option<&[bool]>,
        tally: &mut ThreadCasts,
    ) -> Result<Vec3, TraceError> {
        let Some(hit) = traced.hit else { return Ok(self.background) };
        if level == 1 {
            tally.counts.eye_hits += 1;
        } else {
            tally.counts.secondary_hits += 1;
        }
        let leaf = traced.leaf;
        let (p, d, n, entering) = self.surface(ray, hit);
        let m = self.material(hit.prim);
        let base = Vec3::from_array(m.color);
        let mut color = base * (m.kd * self.ambient);
        for (k, &(light, light_color)) in self.lights.iter().enumerate() {
            let Some(shadow) = self.shadow_ray(p, n, light) else { continue };
            tally.counts.shadow += 1;
            let blocked = match shadows {
                Some(b) => b[k],
                None => tally.occluded(self.tracer, &shadow, leaf)?,
            };
            if blocked {
                tally.counts.shadow_blocked += 1;
                continue;
            }
            let to = light - p;
            let l = to / to.length();
            let spec = if m.ks > 0.0 { m.ks * highlight(d, n, l, m.shine) } else { 0.0 };
            color += light_color * (base * (m.kd * n.dot(l)) + Vec3::splat(spec));
        }
        if level >= self.depth {
            return Ok(color);
        }
        let transmits = m.transmittance > 0.0;
        let refracted = if transmits {
            let ior = if m.ior.is_finite() && m.ior > 0.0 { m.ior } else { 1.0 };
            refract(d, n, if entering { 1.0 / ior } else { ior })
        } else {
            None
        };
        if m.ks > 0.0 || transmits {
            tally.counts.reflected += 1;
            let weight = m.ks + if transmits && refracted.is_none() { m.transmittance } else { 0.0 };
            let r = Ray::segment(p, reflect(d, n), self.eps, f32::INFINITY);
            color += self.trace(&r, leaf, level + 1, tally)? * weight;
        }
        if let Some(t) = refracted {
            tally.counts.refracted += 1;
            let r = Ray::segment(p, t, self.eps, f32::INFINITY);
            color += self.trace(&r, leaf, level + 1, tally)? * m.transmittance;
        }
        Ok(color)
    }
}
