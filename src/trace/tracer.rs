use super::{Stats, brute};
use super::{TraceError, Traced};
use crate::geom::{GeometryView, Ray};
use glam::Vec3;

/// The one query of every structure, ours ([`crate::Accel`]) and the baselines
/// alike, as renderers, checks, benchmarks and the measure use it.
///
/// `start` is the leaf where the parent ray terminated, or where a ray beside it
/// entered the scene ([`Traced::entry`]), if known; structures without leaves
/// ignore it. Given `stats`, the query counts its traversal steps and
/// intersection tests into it (a counted path of its own: uncounted, the query
/// pays nothing for counting).
pub trait Tracer: Sync {
    /// A short name for reports (`stack`, `ropes`, `rope-trees`, `grid`, …).
    fn name(&self) -> &str;
    /// The closest hit, ties broken by the smaller primitive index.
    fn closest(&self, ray: &Ray, start: Option<u32>, stats: Option<&mut Stats>)
    -> Result<Traced, TraceError>;
    /// Is the ray's interval blocked?
    fn occluded(&self, ray: &Ray, start: Option<u32>, stats: Option<&mut Stats>) -> Result<bool, TraceError>;
    /// The start leaf for rays from `p` (section 4: the viewpoint's leaf, for the
    /// eye rays when it lies in the scene box), for a structure that takes one.
    fn leaf_at(&self, _: Vec3) -> Option<u32> {
        None
    }
    /// Does a counted query count traversal steps? Not where they happen inside
    /// another library's call.
    fn counts_steps(&self) -> bool {
        true
    }
}

/// A structure shared between owners answers as the structure does.
impl<T: Tracer + Send + ?Sized> Tracer for std::sync::Arc<T> {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn closest(
        &self,
        ray: &Ray,
        start: Option<u32>,
        stats: Option<&mut Stats>,
    ) -> Result<Traced, TraceError> {
        (**self).closest(ray, start, stats)
    }
    fn occluded(&self, ray: &Ray, start: Option<u32>, stats: Option<&mut Stats>) -> Result<bool, TraceError> {
        (**self).occluded(ray, start, stats)
    }
    fn leaf_at(&self, p: Vec3) -> Option<u32> {
        (**self).leaf_at(p)
    }
    fn counts_steps(&self) -> bool {
        (**self).counts_steps()
    }
}

/// Brute force, every primitive for every ray: the oracle.
pub struct BruteTracer<'a>(pub GeometryView<'a>);

impl Tracer for BruteTracer<'_> {
    fn name(&self) -> &str {
        "brute"
    }
    fn closest(&self, ray: &Ray, _: Option<u32>, stats: Option<&mut Stats>) -> Result<Traced, TraceError> {
        Ok(Traced::without_leaves(match stats {
            Some(s) => brute::closest(&self.0, ray, s),
            None => brute::closest(&self.0, ray, &mut super::NoCounters),
        }))
    }
    fn occluded(&self, ray: &Ray, _: Option<u32>, stats: Option<&mut Stats>) -> Result<bool, TraceError> {
        Ok(match stats {
            Some(s) => brute::occluded(&self.0, ray, s),
            None => brute::occluded(&self.0, ray, &mut super::NoCounters),
        })
    }
}
