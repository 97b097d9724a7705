use super::rope::{TraceError, Traced};
use super::{Counters, Mailbox, NoCounters, NoMailbox, Stats, TraverseMailbox, brute, rope, stack};
use crate::geom::{GeometryView, Ray};
use crate::view::BspView;
use glam::Vec3;

/// A structure with its traversal, as checks, renderers and the measure use it.
/// Every query comes uncounted (the timed path, at no cost) and counted.
pub trait Tracer: Sync {
    /// A short name for reports (`stack`, `ropes`, `rope-trees`, …).
    fn name(&self) -> &str;
    /// The closest hit; `start` is the leaf where the parent ray terminated, or where
    /// a ray beside it entered the scene ([`Traced::entry`]), if known.
    fn closest(&self, ray: &Ray, start: Option<u32>) -> Result<Traced, TraceError>;
    /// Is the ray's interval blocked?
    fn occluded(&self, ray: &Ray, start: Option<u32>) -> Result<bool, TraceError>;
    /// [`Tracer::closest`], counted into `stats`.
    fn closest_stats(&self, ray: &Ray, start: Option<u32>, stats: &mut Stats) -> Result<Traced, TraceError>;
    /// [`Tracer::occluded`], counted into `stats`.
    fn occluded_stats(&self, ray: &Ray, start: Option<u32>, stats: &mut Stats) -> Result<bool, TraceError>;
    /// The start leaf for rays from `p` (section 4: the viewpoint's leaf, for the
    /// eye rays when it lies in the scene box), for a traversal that takes one.
    fn leaf_at(&self, p: Vec3) -> Option<u32>;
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
    /// See [`Tracer::leaf_at`].
    fn leaf_at(&self, _: Vec3) -> Option<u32> {
        None
    }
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
    fn leaf_at(&self, p: Vec3) -> Option<u32> {
        Traverse::leaf_at(self, p)
    }
}

/// Implements [`Traverse`] for a [`TraverseMailbox`] with no mailbox.
macro_rules! traverse_without_mailbox {
    ($t:ty) => {
        impl Traverse for $t {
            fn name(&self) -> &str {
                TraverseMailbox::name(self)
            }
            fn closest_with<C: Counters>(
                &self,
                ray: &Ray,
                start: Option<u32>,
                c: &mut C,
            ) -> Result<Traced, TraceError> {
                self.closest_in(ray, start, &mut NoMailbox, c)
            }
            fn occluded_with<C: Counters>(
                &self,
                ray: &Ray,
                start: Option<u32>,
                c: &mut C,
            ) -> Result<bool, TraceError> {
                self.occluded_in(ray, start, &mut NoMailbox, c)
            }
            fn leaf_at(&self, p: Vec3) -> Option<u32> {
                TraverseMailbox::leaf_at(self, p)
            }
        }
    };
}
pub(crate) use traverse_without_mailbox;

/// The stack traversal over a BSP tree.
pub struct StackTracer<'a>(pub BspView<'a>);

impl TraverseMailbox for StackTracer<'_> {
    fn name(&self) -> &str {
        "stack"
    }
    fn primitives(&self) -> usize {
        self.0.geometry.len()
    }
    fn closest_in<C: Counters, M: Mailbox>(
        &self,
        ray: &Ray,
        _: Option<u32>,
        mb: &mut M,
        c: &mut C,
    ) -> Result<Traced, TraceError> {
        Ok(Traced::without_leaves(stack::closest_in(&self.0, ray, mb, c)))
    }
    fn occluded_in<C: Counters, M: Mailbox>(
        &self,
        ray: &Ray,
        _: Option<u32>,
        mb: &mut M,
        c: &mut C,
    ) -> Result<bool, TraceError> {
        Ok(stack::occluded_in(&self.0, ray, mb, c))
    }
}

traverse_without_mailbox!(StackTracer<'_>);

/// The rope traversal over a BSP tree with ropes or rope trees.
pub struct RopeTracer<'a>(pub BspView<'a>);

impl TraverseMailbox for RopeTracer<'_> {
    fn name(&self) -> &str {
        match self.0.rope_mode {
            crate::view::RopeMode::Trees => "rope-trees",
            _ => "ropes",
        }
    }
    fn primitives(&self) -> usize {
        self.0.geometry.len()
    }
    fn closest_in<C: Counters, M: Mailbox>(
        &self,
        ray: &Ray,
        start: Option<u32>,
        mb: &mut M,
        c: &mut C,
    ) -> Result<Traced, TraceError> {
        rope::closest_in(&self.0, ray, start, mb, c)
    }
    fn occluded_in<C: Counters, M: Mailbox>(
        &self,
        ray: &Ray,
        start: Option<u32>,
        mb: &mut M,
        c: &mut C,
    ) -> Result<bool, TraceError> {
        rope::occluded_in(&self.0, ray, start, mb, c)
    }
    fn leaf_at(&self, p: Vec3) -> Option<u32> {
        rope::leaf_at(&self.0, p)
    }
}

traverse_without_mailbox!(RopeTracer<'_>);

/// Brute force: every primitive for every ray.
pub struct BruteTracer<'a>(pub GeometryView<'a>);

impl Traverse for BruteTracer<'_> {
    fn name(&self) -> &str {
        "brute"
    }
    fn closest_with<C: Counters>(&self, ray: &Ray, _: Option<u32>, c: &mut C) -> Result<Traced, TraceError> {
        Ok(Traced::without_leaves(brute::closest(&self.0, ray, c)))
    }
    fn occluded_with<C: Counters>(&self, ray: &Ray, _: Option<u32>, c: &mut C) -> Result<bool, TraceError> {
        Ok(brute::occluded(&self.0, ray, c))
    }
}
