//! The obvhs BVH2 and compressed wide BVH (CWBVH), built by its PLOC builder.
//!
//! Both are built over `padded_bounds` of every primitive; with a preset that
//! pre-splits, the boxes of large triangles are split first (other kinds are never
//! split). Traversal is obvhs's own; each leaf primitive is tested with
//! [`GeometryView::intersect`].
//!
//! The CWBVH's node test starts every box at a fixed `t`; its rays are handed
//! over so that this cuts off nothing in front of their origin (`cwbvh_ray`).

use super::{BaselineError, keep_first, pad, padded_bounds};
use crate::geom::{GeometryView, Hit, Ray, next_up};
use crate::trace::{Counters, NoCounters, Stats, TraceError, Traced, Tracer};
use glam::{UVec2, Vec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb as OAabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::leaf_collapser::collapse;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::bvh2_to_cwbvh::bvh2_to_cwbvh;
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::ploc::PlocBuilder;
use obvhs::ray::{Ray as ORay, RayHit};
use obvhs::splits::split_aabbs_preset;
use obvhs::triangle::Triangle as OTriangle;
use std::panic::{self, AssertUnwindSafe};
use std::sync::Mutex;

/// The two queries of [`Tracer`], by the type's `closest_with` and
/// `occluded_with`, uncounted and counted.
macro_rules! queries {
    () => {
        fn closest(
            &self,
            ray: &Ray,
            _: Option<u32>,
            stats: Option<&mut Stats>,
        ) -> Result<Traced, TraceError> {
            Ok(Traced::without_leaves(match stats {
                Some(s) => self.closest_with(ray, s),
                None => self.closest_with(ray, &mut NoCounters),
            }))
        }

        fn occluded(&self, ray: &Ray, _: Option<u32>, stats: Option<&mut Stats>) -> Result<bool, TraceError> {
            Ok(match stats {
                Some(s) => self.occluded_with(ray, s),
                None => self.occluded_with(ray, &mut NoCounters),
            })
        }
    };
}

/// Which of obvhs's build presets to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ObvhsPreset {
    /// `BvhBuildParams::medium_build`.
    Medium,
    /// `BvhBuildParams::very_slow_build` (pre-splits large triangles).
    VerySlow,
}

impl ObvhsPreset {
    /// Both presets.
    pub const ALL: [ObvhsPreset; 2] = [ObvhsPreset::Medium, ObvhsPreset::VerySlow];

    /// obvhs's parameters for this preset.
    pub fn params(self) -> BvhBuildParams {
        match self {
            ObvhsPreset::Medium => BvhBuildParams::medium_build(),
            ObvhsPreset::VerySlow => BvhBuildParams::very_slow_build(),
        }
    }
}

/// The deepest CWBVH that obvhs's fixed traversal stack handles.
const CWBVH_STACK_LIMIT: usize = 32;

/// An obvhs BVH2 (binary, leaves of up to 8 primitives after collapsing).
#[derive(Clone)]
pub struct ObvhsBvh2<'g> {
    geometry: GeometryView<'g>,
    bvh: Bvh2,
    preset: ObvhsPreset,
}

impl<'g> ObvhsBvh2<'g> {
    /// Builds the BVH2 over `geometry`.
    pub fn build(geometry: &GeometryView<'g>, preset: ObvhsPreset) -> Result<Self, BaselineError> {
        let params = preset.params();
        let mut bvh = ploc_bvh2(geometry, params)?;
        if !bvh.nodes.is_empty() {
            let mut reinsertion = ReinsertionOptimizer::default();
            reinsertion.run(&mut bvh, params.reinsertion_batch_ratio, None);
            collapse(&mut bvh, params.max_prims_per_leaf.clamp(1, 255), params.collapse_traversal_cost);
            reinsertion.run(
                &mut bvh,
                params.reinsertion_batch_ratio * params.post_collapse_reinsertion_batch_ratio_multiplier,
                None,
            );
            // obvhs sizes its traversal stack by `max_depth`, which the builder leaves
            // at its default.
            bvh.max_depth = bvh.max_depth.max(bvh2_depth(&bvh.nodes) + 1);
            // What only obvhs's dynamic updates use.
            bvh.parents = Vec::new();
            bvh.primitives_to_nodes = Vec::new();
            bvh.primitive_indices_freelist = Vec::new();
        }
        Ok(ObvhsBvh2 { geometry: *geometry, bvh, preset })
    }

    /// The obvhs structure.
    pub fn bvh(&self) -> &Bvh2 {
        &self.bvh
    }

    /// Runs obvhs's stack traversal, handing each leaf to `leaf` until it says stop.
    #[inline(always)]
    fn traverse(&self, ray: &Ray, mut leaf: impl FnMut(&Bvh2Node, &mut ORay) -> bool) {
        let mut leaf = |node: &Bvh2Node, oray: &mut ORay, _: &mut RayHit| leaf(node, oray);
        obvhs::fast_stack!(u32, (96, 192), self.bvh.max_depth, stack, {
            self.bvh.ray_traverse_dynamic(&mut stack, obvhs_ray(ray), &mut RayHit::none(), &mut leaf)
        });
    }

    /// The primitives of a leaf.
    #[inline(always)]
    fn prims(&self, node: &Bvh2Node) -> &[u32] {
        let first = node.first_index as usize;
        &self.bvh.primitive_indices[first..first + node.prim_count as usize]
    }

    /// [`Tracer::closest`], counted into `c`.
    #[inline(always)]
    fn closest_with<C: Counters>(&self, ray: &Ray, c: &mut C) -> Option<Hit> {
        let mut best = None;
        self.traverse(ray, |node, oray| {
            c.leaf_visited();
            for &prim in self.prims(node) {
                c.intersection_test();
                if let Some(hit) = self.geometry.hit_before(prim, ray, best)
                    && keep_first(&mut best, hit)
                {
                    oray.tmax = next_up(hit.t);
                }
            }
            true
        });
        best
    }

    /// [`Tracer::occluded`], counted into `c`.
    #[inline(always)]
    fn occluded_with<C: Counters>(&self, ray: &Ray, c: &mut C) -> bool {
        let mut blocked = false;
        self.traverse(ray, |node, _| {
            c.leaf_visited();
            blocked = self.prims(node).iter().any(|&prim| {
                c.intersection_test();
                self.geometry.intersect(prim, ray).is_some()
            });
            !blocked
        });
        blocked
    }
}

impl Tracer for ObvhsBvh2<'_> {
    fn name(&self) -> &str {
        match self.preset {
            ObvhsPreset::Medium => "obvhs-bvh2-medium",
            ObvhsPreset::VerySlow => "obvhs-bvh2-very-slow",
        }
    }

    queries!();

    /// Its node visits happen inside obvhs's traversal.
    fn counts_steps(&self) -> bool {
        false
    }
}

impl ObvhsBvh2<'_> {
    /// Bytes of the structure alone (its leaves test our primitives).
    pub fn bytes(&self) -> usize {
        vec_bytes(&self.bvh.nodes) + vec_bytes(&self.bvh.primitive_indices)
    }
}

/// An obvhs compressed 8-wide BVH (80-byte nodes, leaves of up to 3 primitives).
#[derive(Clone)]
pub struct ObvhsCwBvh<'g> {
    geometry: GeometryView<'g>,
    bvh: CwBvh,
    preset: ObvhsPreset,
}

impl<'g> ObvhsCwBvh<'g> {
    /// Builds the CWBVH over `geometry`.
    pub fn build(geometry: &GeometryView<'g>, preset: ObvhsPreset) -> Result<Self, BaselineError> {
        let params = preset.params();
        let mut bvh2 = ploc_bvh2(geometry, params)?;
        let bvh = if bvh2.nodes.is_empty() {
            CwBvh::default()
        } else {
            ReinsertionOptimizer::default().run(&mut bvh2, params.reinsertion_batch_ratio, None);
            to_cwbvh(&bvh2, params.max_prims_per_leaf.clamp(1, 3))?
        };
        let depth = cwbvh_depth(&bvh.nodes);
        if depth >= CWBVH_STACK_LIMIT {
            return Err(BaselineError::TooDeep { name: "obvhs CWBVH", depth, limit: CWBVH_STACK_LIMIT - 1 });
        }
        Ok(ObvhsCwBvh { geometry: *geometry, bvh, preset })
    }

    /// The obvhs structure.
    pub fn bvh(&self) -> &CwBvh {
        &self.bvh
    }

    /// [`Tracer::closest`], counted into `c`.
    #[inline(always)]
    fn closest_with<C: Counters>(&self, ray: &Ray, c: &mut C) -> Option<Hit> {
        let bvh = &self.bvh;
        let (mut oray, scale) = cwbvh_ray(ray);
        let mut state = bvh.new_traversal(oray.direction);
        let mut node: &CwBvhNode;
        let mut best = None;
        obvhs::traverse!(bvh, node, state, counted_node(node, &oray, state.oct_inv4, c), {
            let prim = bvh.primitive_indices[state.primitive_id as usize];
            c.intersection_test();
            if let Some(hit) = self.geometry.hit_before(prim, ray, best)
                && keep_first(&mut best, hit)
            {
                oray.tmax = cwbvh_t(hit.t, scale);
            }
        });
        best
    }

    /// [`Tracer::occluded`], counted into `c`.
    #[inline(always)]
    fn occluded_with<C: Counters>(&self, ray: &Ray, c: &mut C) -> bool {
        let bvh = &self.bvh;
        let (oray, _) = cwbvh_ray(ray);
        let mut state = bvh.new_traversal(oray.direction);
        let mut node: &CwBvhNode;
        'search: {
            obvhs::traverse!(bvh, node, state, counted_node(node, &oray, state.oct_inv4, c), {
                let prim = bvh.primitive_indices[state.primitive_id as usize];
                c.intersection_test();
                if self.geometry.intersect(prim, ray).is_some() {
                    break 'search true;
                }
            });
            false
        }
    }
}

impl Tracer for ObvhsCwBvh<'_> {
    fn name(&self) -> &str {
        match self.preset {
            ObvhsPreset::Medium => "obvhs-cwbvh-medium",
            ObvhsPreset::VerySlow => "obvhs-cwbvh-very-slow",
        }
    }

    queries!();
}

impl ObvhsCwBvh<'_> {
    /// Bytes of the structure alone (its leaves test our primitives).
    pub fn bytes(&self) -> usize {
        let b = &self.bvh;
        vec_bytes(&b.nodes)
            + vec_bytes(&b.primitive_indices)
            + b.exact_node_aabbs.as_ref().map_or(0, |v| vec_bytes(v))
    }
}

/// The CWBVH's node test, one traversal step counted into `c`.
#[inline(always)]
fn counted_node<C: Counters>(node: &CwBvhNode, ray: &ORay, oct_inv4: u32, c: &mut C) -> u32 {
    c.traversal_step();
    node.intersect_ray(ray, oct_inv4)
}

/// obvhs's ray for `ray`. A zero direction component (of either sign) gets the
/// inverse +1e18 and a tiny one ±1e18, rather than ±∞: obvhs's quantised box test
/// cannot take `0 · ∞`, and it picks each slab's near side by `dir < 0`, which must
/// agree with the inverse's sign (`-0.0 < 0` is false). Over padded boxes such a
/// slab is as good as unbounded.
#[inline(always)]
fn obvhs_ray(ray: &Ray) -> ORay {
    const BIG: f32 = 1e18;
    let big = Vec3::splat(BIG);
    let inv = Vec3::select(ray.inv_dir.abs().cmpgt(big), big.copysign(ray.inv_dir), ray.inv_dir);
    let inv = Vec3::select(ray.dir.cmpeq(Vec3::ZERO), big, inv);
    ORay {
        origin: Vec3A::from(ray.origin),
        direction: Vec3A::from(ray.dir),
        inv_direction: Vec3A::from(inv),
        tmin: ray.t_min,
        tmax: ray.t_max,
    }
}

/// The ray handed to obvhs's CWBVH traversal for `ray`, and the scale of its
/// parameter (the length of `ray.dir`). obvhs 0.4's CWBVH node test starts every
/// child's interval at a fixed `t` of 10⁻⁴, not at the ray's `t_min`
/// (`cwbvh/node.rs`, `cwbvh/simd.rs`): a box that the ray leaves sooner is never
/// entered. So the ray is handed over with a unit direction (a long one makes
/// that `t` a long way) and its origin moved back along it by [`CWBVH_BACK`],
/// its interval shifted to match: the culled stretch then lies behind the
/// origin. Found by `tests/engine/baseline.rs` in shadow segments `(ε, 1)` toward
/// distant lights, blocked at tiny `t`, and in rays starting next to small
/// triangles. Hits are still computed on `ray`.
#[inline(always)]
fn cwbvh_ray(ray: &Ray) -> (ORay, f32) {
    let scale = ray.dir.length();
    let dir = ray.dir / scale;
    let moved = Ray::segment(
        ray.origin - dir * CWBVH_BACK,
        dir,
        // Rounded down and up, so that no box at the interval's ends is lost.
        -next_up(next_up(-ray.t_min * scale) - CWBVH_BACK),
        cwbvh_t(ray.t_max, scale),
    );
    (obvhs_ray(&moved), scale)
}

/// `t` of `ray` as a parameter of its [`cwbvh_ray`] of scale `scale`, rounded up.
#[inline(always)]
fn cwbvh_t(t: f32, scale: f32) -> f32 {
    next_up(next_up(t * scale) + CWBVH_BACK)
}

/// How far back a [`cwbvh_ray`] starts: twice the `t` that obvhs's node test
/// starts from.
const CWBVH_BACK: f32 = 2e-4;

/// obvhs's PLOC BVH2 over the padded boxes (large triangles pre-split when the
/// parameters ask for it), before reinsertion; empty for empty geometry.
/// obvhs's conversion of a BVH2 to a CWBVH, which panics (an index out of
/// bounds) on scenes whose coordinates span 1e26 and more: the panic is caught,
/// its message kept off standard error, and returned as an error.
fn to_cwbvh(bvh2: &Bvh2, max_prims_per_leaf: u32) -> Result<CwBvh, BaselineError> {
    // The panic hook is global: one conversion at a time swaps it.
    static HOOK: Mutex<()> = Mutex::new(());
    let _one = HOOK.lock().unwrap_or_else(|e| e.into_inner());
    let hook = panic::take_hook();
    panic::set_hook(Box::new(|_| {}));
    let result =
        panic::catch_unwind(AssertUnwindSafe(|| bvh2_to_cwbvh(bvh2, max_prims_per_leaf, true, false)));
    panic::set_hook(hook);
    result.map_err(|payload| {
        let what = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("a panic");
        BaselineError::Library {
            library: "obvhs",
            message: format!("its CWBVH conversion failed on this scene ({what}); the span of its coordinates may be too large"),
        }
    })
}

fn ploc_bvh2(geometry: &GeometryView<'_>, params: BvhBuildParams) -> Result<Bvh2, BaselineError> {
    let n = geometry.len() as u32;
    let mut aabbs = Vec::with_capacity(n as usize);
    let mut indices: Vec<u32> = Vec::with_capacity(n as usize);
    let split = params.pre_split && !geometry.triangles.is_empty();
    if split {
        // Triangles hold the global indices 0 .. T, so a triangle's index is its id.
        let triangles: Vec<OTriangle> = geometry
            .triangles
            .iter()
            .map(|t| {
                let [v0, v1, v2] = t.v.map(Vec3A::from_array);
                OTriangle { v0, v1, v2 }
            })
            .collect();
        for id in 0..triangles.len() as u32 {
            // Validate first: the splitter needs finite boxes.
            padded_bounds(geometry, id)?;
            aabbs.push(to_obvhs(geometry.bounds(id)));
        }
        indices.extend(0..triangles.len() as u32);
        let (mut largest, mut total) = (0.0f32, 0.0f32);
        for b in &aabbs {
            largest = largest.max(b.half_area());
            total += b.half_area();
        }
        let average = total / triangles.len() as f32;
        split_aabbs_preset(&mut aabbs, &mut indices, &triangles, average, largest);
        for (b, &id) in aabbs.iter_mut().zip(&indices) {
            let grown = pad(from_obvhs(*b)).ok_or(BaselineError::NonFiniteBounds(id))?;
            *b = to_obvhs(grown);
        }
    }
    let first = if split { geometry.triangles.len() as u32 } else { 0 };
    for id in first..n {
        aabbs.push(to_obvhs(padded_bounds(geometry, id)?));
        indices.push(id);
    }
    if aabbs.is_empty() {
        return Ok(Bvh2::default());
    }
    let mut bvh = PlocBuilder::with_capacity(aabbs.len()).build(
        params.ploc_search_distance,
        &aabbs,
        indices,
        params.sort_precision,
        params.search_depth_threshold,
    );
    bvh.uses_spatial_splits = split;
    Ok(bvh)
}

fn to_obvhs(b: crate::geom::Aabb) -> OAabb {
    OAabb::new(Vec3A::from(b.min), Vec3A::from(b.max))
}

fn from_obvhs(b: OAabb) -> crate::geom::Aabb {
    crate::geom::Aabb::new(Vec3::from(b.min), Vec3::from(b.max))
}

/// The number of levels of a BVH2 (0 when empty).
fn bvh2_depth(nodes: &[Bvh2Node]) -> usize {
    let mut deepest = 0;
    let mut pending = if nodes.is_empty() { vec![] } else { vec![(0usize, 1usize)] };
    while let Some((i, depth)) = pending.pop() {
        deepest = deepest.max(depth);
        let node = &nodes[i];
        if !node.is_leaf() {
            let first = node.first_index as usize;
            pending.extend([(first, depth + 1), (first + 1, depth + 1)]);
        }
    }
    deepest
}

/// The number of levels of interior nodes in a CWBVH (0 when empty).
fn cwbvh_depth(nodes: &[CwBvhNode]) -> usize {
    if nodes.is_empty() {
        return 0;
    }
    let mut deepest = 0;
    let mut pending = vec![(0usize, 1usize)];
    while let Some((i, depth)) = pending.pop() {
        deepest = deepest.max(depth);
        let node = &nodes[i];
        let base = node.child_base_idx as usize;
        for k in 0..node.imask.count_ones() as usize {
            pending.push((base + k, depth + 1));
        }
    }
    deepest
}

fn vec_bytes<T>(v: &[T]) -> usize {
    std::mem::size_of_val(v)
}
