use super::rope::{TraceError, Traced};
use super::{Counters, NoCounters, Stats, brute, rope, stack};
use crate::geom::{GeometryView, Ray};
use crate::view::BspView;

/// A structure with its traversal, as checks, renderers and the measure use it.
/// Every query comes uncounted (the timed path, at no cost) and counted.
pub trait Tracer: Sync {
    /// A short name for reports (`stack`, `ropes`, `rope-trees`, …).
    fn name(&self) -> &str;
    /// The closest hit; `start` is the leaf where the parent ray terminated, if known.
    fn closest(&self, ray: &Ray, start: Option<u32>) -> Result<Traced, TraceError>;
    /// Is the ray's interval blocked?
    fn occluded(&self, ray: &Ray, start: Option<u32>) -> Result<bool, TraceError>;
    /// [`Tracer::closest`], counted into `stats`.
    fn closest_stats(&self, ray: &Ray, start: Option<u32>, stats: &mut Stats) -> Result<Traced, TraceError>;
    /// [`Tracer::occluded`], counted into `stats`.
    fn occluded_stats(&self, ray: &Ray, start: Option<u32>, stats: &mut Stats) -> Result<bool, TraceError>;
}

/// A traversal generic over its counters; every `Traverse` is a [`Tracer`].
pub trait Traverse: Sync {
    /// See [`Tracer::name`].
    fn name(&self) -> &str;
    /// See [`Tracer::closest`].
    fn closest_with<C: Counters>(
        &self,
        ray: &Ray,
        start: Option<u32>,
        c: &mut C,
    ) -> Result<Traced, TraceError>;
    /// See [`Tracer::occluded`].
    fn occluded_with<C: Counters>(
        &self,
        ray: &Ray,
        start: Option<u32>,
        c: &mut C,
    ) -> Result<bool, TraceError>;
}

impl<T: Traverse> Tracer for T {
    fn name(&self) -> &str {
        Traverse::name(self)
    }
    fn closest(&self, ray: &Ray, start: Option<u32>) -> Result<Traced, TraceError> {
        self.closest_with(ray, start, &mut NoCounters)
    }
    fn occluded(&self, ray: &Ray, start: Option<u32>) -> Result<bool, TraceError> {
        self.occluded_with(ray, start, &mut NoCounters)
    }
    fn closest_stats(&self, ray: &Ray, start: Option<u32>, stats: &mut Stats) -> Result<Traced, TraceError> {
        self.closest_with(ray, start, stats)
    }
    fn occluded_stats(&self, ray: &Ray, start: Option<u32>, stats: &mut Stats) -> Result<bool, TraceError> {
        self.occluded_with(ray, start, stats)
    }
}

/// The stack traversal over a BSP tree.
pub struct StackTracer<'a>(pub BspView<'a>);

impl Traverse for StackTracer<'_> {
    fn name(&self) -> &str {
        "stack"
    }
    fn closest_with<C: Counters>(&self, ray: &Ray, _: Option<u32>, c: &mut C) -> Result<Traced, TraceError> {
        Ok(Traced { hit: stack::closest(&self.0, ray, c), leaf: None })
    }
    fn occluded_with<C: Counters>(&self, ray: &Ray, _: Option<u32>, c: &mut C) -> Result<bool, TraceError> {
        Ok(stack::occluded(&self.0, ray, c))
    }
}

/// The rope traversal over a BSP tree with ropes or rope trees.
pub struct RopeTracer<'a>(pub BspView<'a>);

impl Traverse for RopeTracer<'_> {
    fn name(&self) -> &str {
        match self.0.rope_mode {
            crate::view::RopeMode::Trees => "rope-trees",
            _ => "ropes",
        }
    }
    fn closest_with<C: Counters>(
        &self,
        ray: &Ray,
        start: Option<u32>,
        c: &mut C,
    ) -> Result<Traced, TraceError> {
        rope::closest(&self.0, ray, start, c)
    }
    fn occluded_with<C: Counters>(
        &self,
        ray: &Ray,
        start: Option<u32>,
        c: &mut C,
    ) -> Result<bool, TraceError> {
        rope::occluded(&self.0, ray, start, c)
    }
}

/// Brute force: every primitive for every ray.
pub struct BruteTracer<'a>(pub GeometryView<'a>);

impl Traverse for BruteTracer<'_> {
    fn name(&self) -> &str {
        "brute"
    }
    fn closest_with<C: Counters>(&self, ray: &Ray, _: Option<u32>, c: &mut C) -> Result<Traced, TraceError> {
        Ok(Traced { hit: brute::closest(&self.0, ray, c), leaf: None })
    }
    fn occluded_with<C: Counters>(&self, ray: &Ray, _: Option<u32>, c: &mut C) -> Result<bool, TraceError> {
        Ok(brute::occluded(&self.0, ray, c))
    }
}
