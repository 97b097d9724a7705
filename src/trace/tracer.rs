use super::packet::MAX_LANES;
use super::{Stats, brute};
use super::{TraceError, Traced};
use crate::geom::{GeometryView, Hit, Ray};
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
    /// The closest hits of a packet of at most [`MAX_LANES`] rays traced together
    /// (eye rays of a tile of pixels, say), into `out`: `out[i]` is what
    /// [`closest`](Self::closest)`(&rays[i], starts[i], None)` answers. `starts` is
    /// empty or holds one start leaf per ray. By default the rays are traced one
    /// by one.
    ///
    /// # Panics
    /// If `rays` holds more than [`MAX_LANES`] rays, `out` differs from it in
    /// length, or `starts` is neither empty nor as long.
    fn closest_packet(
        &self,
        rays: &[Ray],
        starts: &[Option<u32>],
        out: &mut [Traced],
    ) -> Result<(), TraceError> {
        packet_one_by_one(rays, starts, out, |r, s| self.closest(r, s, None))
    }
    /// Whether each ray of a packet is blocked, into `out`; as
    /// [`closest_packet`](Self::closest_packet) for [`occluded`](Self::occluded).
    ///
    /// # Panics
    /// As [`closest_packet`](Self::closest_packet).
    fn occluded_packet(
        &self,
        rays: &[Ray],
        starts: &[Option<u32>],
        out: &mut [bool],
    ) -> Result<(), TraceError> {
        packet_one_by_one(rays, starts, out, |r, s| self.occluded(r, s, None))
    }
    /// The closest hit of each of `rays`, in any order, into `out` (ray for ray, as
    /// [`closest`](Self::closest) answers it from no start leaf): the stream
    /// query, for a renderer that does not form packets itself. A structure may
    /// group the rays and trace them in packets; by default they are traced one
    /// by one.
    ///
    /// # Panics
    /// If `rays` and `out` differ in length.
    fn closest_many(&self, rays: &[Ray], out: &mut [Option<Hit>]) -> Result<(), TraceError> {
        assert_eq!(rays.len(), out.len(), "one answer per ray");
        one_by_one(rays, &[], out, |r, _| Ok(self.closest(r, None, None)?.hit))
    }
    /// Whether each of `rays` is blocked, into `out`; as
    /// [`closest_many`](Self::closest_many) for [`occluded`](Self::occluded).
    ///
    /// # Panics
    /// If `rays` and `out` differ in length.
    fn occluded_many(&self, rays: &[Ray], out: &mut [bool]) -> Result<(), TraceError> {
        assert_eq!(rays.len(), out.len(), "one answer per ray");
        one_by_one(rays, &[], out, |r, _| self.occluded(r, None, None))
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
    fn closest_packet(
        &self,
        rays: &[Ray],
        starts: &[Option<u32>],
        out: &mut [Traced],
    ) -> Result<(), TraceError> {
        (**self).closest_packet(rays, starts, out)
    }
    fn occluded_packet(
        &self,
        rays: &[Ray],
        starts: &[Option<u32>],
        out: &mut [bool],
    ) -> Result<(), TraceError> {
        (**self).occluded_packet(rays, starts, out)
    }
    fn closest_many(&self, rays: &[Ray], out: &mut [Option<Hit>]) -> Result<(), TraceError> {
        (**self).closest_many(rays, out)
    }
    fn occluded_many(&self, rays: &[Ray], out: &mut [bool]) -> Result<(), TraceError> {
        (**self).occluded_many(rays, out)
    }
}

/// `query` of each ray from its start leaf (`starts` empty, or one per ray), into
/// `out`, ray for ray: how a structure without packets answers the packet and
/// stream queries.
pub(crate) fn one_by_one<T>(
    rays: &[Ray],
    starts: &[Option<u32>],
    out: &mut [T],
    mut query: impl FnMut(&Ray, Option<u32>) -> Result<T, TraceError>,
) -> Result<(), TraceError> {
    for (i, (r, o)) in rays.iter().zip(out).enumerate() {
        *o = query(r, starts.get(i).copied().flatten())?;
    }
    Ok(())
}

/// A packet's rays traced one by one ([`one_by_one`]), once its slices are
/// checked to fit together ([`check_packet`]): the packet queries of a structure
/// that has no packets of its own, or where they do not pay.
pub(crate) fn packet_one_by_one<T>(
    rays: &[Ray],
    starts: &[Option<u32>],
    out: &mut [T],
    query: impl FnMut(&Ray, Option<u32>) -> Result<T, TraceError>,
) -> Result<(), TraceError> {
    check_packet(rays.len(), starts.len(), out.len());
    one_by_one(rays, starts, out, query)
}

/// Panics unless a packet's slices fit together.
pub(crate) fn check_packet(rays: usize, starts: usize, out: usize) {
    assert!(rays <= MAX_LANES, "{rays} rays do not fit in a packet of {MAX_LANES}");
    assert_eq!(rays, out, "one answer per ray");
    assert!(starts == 0 || starts == rays, "no start leaves, or one per ray");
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
