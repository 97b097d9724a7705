//! [`Accel`]: a scene's acceleration structure — a kd-tree traversed as its ropes
//! call for, or a uniform grid — borrowed from a mapped file or from a structure
//! built in memory, and queried through [`Tracer`].

use crate::build::CostModel;
use crate::build::stats::{CellStats, TreeStats};
use crate::geom::{Aabb, GeometryView, Hit, Ray};
use crate::trace::mailbox::{HASHED_ENTRIES, HashedMailbox, with_stamps};
use crate::trace::packet::{self, MAX_LANES, stream};
use crate::trace::tracer::{one_by_one, packet_one_by_one};
use crate::trace::{
    Counters, Mailbox, MailboxKind, NoCounters, NoMailbox, Stats, TraceError, Traced, Tracer, grid, rope,
    stack,
};
use crate::view::{BspView, GridView, RopeMode};
use glam::Vec3;

/// An acceleration structure over borrowed arrays, with the traversal that fits
/// it: the stack traversal (section 2, Havran's TA_B^rec) for a tree without
/// ropes, the rope walk (section 4, figure 5) for one with ropes or rope trees, the
/// 3D-DDA for a grid; optionally with a mailbox (section 6).
///
/// It is `Copy`: every array is borrowed, from a [`crate::BspFile`]'s mapping or
/// from a structure built in memory (`Accel::build`, [`crate::method`]).
#[derive(Clone, Copy, Debug)]
pub struct Accel<'a> {
    walk: Walk<'a>,
    mailbox: Option<MailboxKind>,
}

/// A structure and its traversal.
#[derive(Clone, Copy, Debug)]
enum Walk<'a> {
    Stack(BspView<'a>),
    Rope(BspView<'a>),
    Grid(GridView<'a>),
}

impl<'a> Accel<'a> {
    /// A tree, traversed by its ropes if it has them, else by the stack traversal.
    pub fn tree(tree: BspView<'a>) -> Accel<'a> {
        let walk = if tree.rope_mode == RopeMode::None { Walk::Stack(tree) } else { Walk::Rope(tree) };
        Accel { walk, mailbox: None }
    }

    /// A tree traversed by the stack traversal, whatever ropes it has.
    pub fn stack(tree: BspView<'a>) -> Accel<'a> {
        Accel { walk: Walk::Stack(tree), mailbox: None }
    }

    /// A uniform grid, traversed by the 3D-DDA (Amanatides and Woo).
    pub fn grid(grid: GridView<'a>) -> Accel<'a> {
        Accel { walk: Walk::Grid(grid), mailbox: None }
    }

    /// The same structure, each primitive tested at most once per ray.
    pub fn with_mailbox(self, mailbox: MailboxKind) -> Accel<'a> {
        Accel { mailbox: Some(mailbox), ..self }
    }

    /// The mailbox, if any.
    pub fn mailbox(&self) -> Option<MailboxKind> {
        self.mailbox
    }

    /// The tree, if this is one.
    pub fn as_tree(&self) -> Option<&BspView<'a>> {
        match &self.walk {
            Walk::Stack(t) | Walk::Rope(t) => Some(t),
            Walk::Grid(_) => None,
        }
    }

    /// The grid, if this is one.
    pub fn as_grid(&self) -> Option<&GridView<'a>> {
        match &self.walk {
            Walk::Grid(g) => Some(g),
            _ => None,
        }
    }

    /// Does its traversal start from a given leaf (the rope walk)? The others
    /// ignore the start leaf.
    pub fn takes_start(&self) -> bool {
        matches!(self.walk, Walk::Rope(_))
    }

    /// The primitives.
    pub fn geometry(&self) -> GeometryView<'a> {
        match &self.walk {
            Walk::Stack(t) | Walk::Rope(t) => t.geometry,
            Walk::Grid(g) => g.geometry,
        }
    }

    /// The bytes of each array, by name (the primitives not counted).
    pub fn arrays(&self) -> Vec<(&'static str, usize)> {
        match &self.walk {
            Walk::Stack(t) | Walk::Rope(t) => t.arrays().to_vec(),
            Walk::Grid(g) => g.arrays().to_vec(),
        }
    }

    /// The bytes of the structure (the primitives not counted).
    pub fn bytes(&self) -> usize {
        self.arrays().iter().map(|a| a.1).sum()
    }

    /// The structure columns of Table 2, and the x of C(x) (neighbour leaves
    /// per leaf face) for a tree; `cost` is the tree's cost model.
    pub fn cells(&self, cost: &CostModel) -> (CellStats, Option<f64>) {
        match &self.walk {
            Walk::Stack(t) | Walk::Rope(t) => {
                let stats = TreeStats::of_view(t, t.geometry.len(), cost);
                (CellStats::from(&stats), stats.neighbours())
            }
            Walk::Grid(g) => (CellStats::of_grid(g), None),
        }
    }

    /// The closest hits of a packet of rays (at most `N`: 4 or 8, up to
    /// [`MAX_LANES`]) traced together, into `out`: `out[i]` is what
    /// [`closest`](Tracer::closest)`(&rays[i], starts[i], None)` answers, the same
    /// primitive, `t` and leaves. `starts` is empty or holds one start leaf per
    /// ray. The stack traversal and the rope walk trace packets (module
    /// [`crate::trace::packet`]); a grid or a mailbox traces the rays one by one.
    /// Packets pay off where the rays run together: eye rays of a tile of pixels,
    /// or the shadow rays of such a tile's hits toward one light.
    ///
    /// # Panics
    /// If `rays` holds more than `N` rays, `out` differs from it in length, or
    /// `starts` is neither empty nor as long.
    pub fn closest_packet<const N: usize>(
        &self,
        rays: &[Ray],
        starts: &[Option<u32>],
        out: &mut [Traced],
    ) -> Result<(), TraceError> {
        check_packet::<N>(rays.len(), starts.len(), out.len());
        match (&self.walk, self.mailbox) {
            _ if rays.is_empty() => Ok(()),
            (Walk::Stack(t), None) => {
                packet::stack_closest::<N>(t, rays, out);
                Ok(())
            }
            (Walk::Rope(t), None) => packet::rope_closest::<N>(t, rays, starts, out),
            _ => one_by_one(rays, starts, out, |r, s| self.closest(r, s, None)),
        }
    }

    /// Whether each ray of a packet is blocked, into `out`; as
    /// [`closest_packet`](Self::closest_packet) for [`occluded`](Tracer::occluded).
    ///
    /// # Panics
    /// As [`closest_packet`](Self::closest_packet).
    pub fn occluded_packet<const N: usize>(
        &self,
        rays: &[Ray],
        starts: &[Option<u32>],
        out: &mut [bool],
    ) -> Result<(), TraceError> {
        check_packet::<N>(rays.len(), starts.len(), out.len());
        match (&self.walk, self.mailbox) {
            _ if rays.is_empty() => Ok(()),
            (Walk::Stack(t), None) => {
                packet::stack_occluded::<N>(t, rays, out);
                Ok(())
            }
            (Walk::Rope(t), None) => packet::rope_occluded::<N>(t, rays, starts, out),
            _ => one_by_one(rays, starts, out, |r, s| self.occluded(r, s, None)),
        }
    }

    /// [`Tracer::closest_many`] with the leaves of each answer, as
    /// [`closest`](Tracer::closest) gives them from no start leaf.
    ///
    /// # Panics
    /// If `rays` and `out` differ in length.
    pub fn closest_stream(&self, rays: &[Ray], out: &mut [Traced]) -> Result<(), TraceError> {
        assert_eq!(rays.len(), out.len(), "one answer per ray");
        self.closest_streamed(rays, |i, a| out[i] = a)
    }

    /// The stream query for closest hits, each answer into `put(index, answer)`.
    fn closest_streamed(&self, rays: &[Ray], put: impl FnMut(usize, Traced)) -> Result<(), TraceError> {
        self.stream(
            rays,
            |p, a: &mut [Traced]| Accel::closest_packet::<MAX_LANES>(self, p, &[], a),
            |r| self.closest(r, None, None),
            put,
        )
    }

    /// The stream query: where packets pay, the rays grouped and traced by
    /// `packet` where coherent ([`stream::trace`]); else all by `single`.
    fn stream<T: Copy + Default>(
        &self,
        rays: &[Ray],
        packet: impl FnMut(&[Ray], &mut [T]) -> Result<(), TraceError>,
        mut single: impl FnMut(&Ray) -> Result<T, TraceError>,
        mut put: impl FnMut(usize, T),
    ) -> Result<(), TraceError> {
        if !self.packets_pay() {
            for (i, r) in rays.iter().enumerate() {
                put(i, single(r)?);
            }
            return Ok(());
        }
        stream::trace(rays, self.spread(), packet, single, put)
    }

    /// Do packets trace faster than single rays here? For the stack traversal (eye
    /// rays in tiles of `bspc bench`: 1.1–2.6× the rays per second); not for the
    /// rope walk, whose lanes each follow their own ropes (0.71–1.43×, slower on
    /// seven of eleven scenes), nor for a grid or with a mailbox, which trace
    /// packets one ray at a time.
    /// [`Tracer::closest_packet`] and the stream query use packets only here;
    /// [`Accel::closest_packet`] always does.
    pub fn packets_pay(&self) -> bool {
        matches!((&self.walk, self.mailbox), (Walk::Stack(_), None))
    }

    /// How far apart the origins of a stream's packet may lie on each axis: a
    /// sixteenth of the scene box's largest side.
    fn spread(&self) -> f32 {
        let bounds = match &self.walk {
            Walk::Stack(t) | Walk::Rope(t) => t.bounds,
            Walk::Grid(g) => Aabb::new(g.header.min.into(), g.header.max.into()),
        };
        bounds.extent().max_element() / 16.0
    }

    /// Runs `q` with this structure's mailbox and the counters `stats` asks for.
    #[inline(always)]
    fn run<Q: Query>(&self, q: Q, stats: Option<&mut Stats>) -> Result<Q::Out, TraceError> {
        match stats {
            Some(s) => self.boxed(q, s),
            None => self.boxed(q, &mut NoCounters),
        }
    }

    #[inline(always)]
    fn boxed<Q: Query, C: Counters>(&self, q: Q, c: &mut C) -> Result<Q::Out, TraceError> {
        match self.mailbox {
            None => q.run(&self.walk, &mut NoMailbox, c),
            Some(MailboxKind::Hashed) => {
                q.run(&self.walk, &mut HashedMailbox::<HASHED_ENTRIES>::default(), c)
            }
            Some(MailboxKind::Stamps) => with_stamps(self.geometry().len(), |mb| q.run(&self.walk, mb, c)),
        }
    }
}

/// A query, generic over the counters and the mailbox.
trait Query {
    type Out;
    fn run<C: Counters, M: Mailbox>(
        self,
        walk: &Walk<'_>,
        mb: &mut M,
        c: &mut C,
    ) -> Result<Self::Out, TraceError>;
}

/// The closest hit.
struct Closest<'r>(&'r Ray, Option<u32>);

impl Query for Closest<'_> {
    type Out = Traced;
    #[inline(always)]
    fn run<C: Counters, M: Mailbox>(
        self,
        walk: &Walk<'_>,
        mb: &mut M,
        c: &mut C,
    ) -> Result<Traced, TraceError> {
        let Closest(ray, start) = self;
        match walk {
            Walk::Stack(t) => Ok(Traced::without_leaves(stack::closest_in(t, ray, mb, c))),
            Walk::Rope(t) => rope::closest_in(t, ray, start, mb, c),
            Walk::Grid(g) => Ok(Traced::without_leaves(grid::closest_in(g, ray, mb, c))),
        }
    }
}

/// Occlusion.
struct Occluded<'r>(&'r Ray, Option<u32>);

impl Query for Occluded<'_> {
    type Out = bool;
    #[inline(always)]
    fn run<C: Counters, M: Mailbox>(
        self,
        walk: &Walk<'_>,
        mb: &mut M,
        c: &mut C,
    ) -> Result<bool, TraceError> {
        let Occluded(ray, start) = self;
        match walk {
            Walk::Stack(t) => Ok(stack::occluded_in(t, ray, mb, c)),
            Walk::Rope(t) => rope::occluded_in(t, ray, start, mb, c),
            Walk::Grid(g) => Ok(grid::occluded_in(g, ray, mb, c)),
        }
    }
}

impl Tracer for Accel<'_> {
    fn name(&self) -> &str {
        let walk = match &self.walk {
            Walk::Stack(_) => 0,
            Walk::Rope(t) if t.rope_mode == RopeMode::Ropes => 1,
            Walk::Rope(_) => 2,
            Walk::Grid(_) => 3,
        };
        let mailbox = match self.mailbox {
            None => 0,
            Some(MailboxKind::Hashed) => 1,
            Some(MailboxKind::Stamps) => 2,
        };
        const NAMES: [[&str; 3]; 4] = [
            ["stack", "stack+hashed", "stack+stamps"],
            ["ropes", "ropes+hashed", "ropes+stamps"],
            ["rope-trees", "rope-trees+hashed", "rope-trees+stamps"],
            ["grid", "grid+hashed", "grid+stamps"],
        ];
        NAMES[walk][mailbox]
    }

    fn closest(
        &self,
        ray: &Ray,
        start: Option<u32>,
        stats: Option<&mut Stats>,
    ) -> Result<Traced, TraceError> {
        self.run(Closest(ray, start), stats)
    }

    fn occluded(&self, ray: &Ray, start: Option<u32>, stats: Option<&mut Stats>) -> Result<bool, TraceError> {
        self.run(Occluded(ray, start), stats)
    }

    fn leaf_at(&self, p: Vec3) -> Option<u32> {
        match &self.walk {
            Walk::Rope(t) => rope::leaf_at(t, p),
            _ => None,
        }
    }

    /// A packet of eight ([`Accel::closest_packet`]) where packets pay
    /// ([`Accel::packets_pay`]), else the rays one by one.
    fn closest_packet(
        &self,
        rays: &[Ray],
        starts: &[Option<u32>],
        out: &mut [Traced],
    ) -> Result<(), TraceError> {
        match self.packets_pay() {
            true => Accel::closest_packet::<MAX_LANES>(self, rays, starts, out),
            false => packet_one_by_one(rays, starts, out, |r, s| self.closest(r, s, None)),
        }
    }

    /// [`Tracer::closest_packet`] for occlusion.
    fn occluded_packet(
        &self,
        rays: &[Ray],
        starts: &[Option<u32>],
        out: &mut [bool],
    ) -> Result<(), TraceError> {
        match self.packets_pay() {
            true => Accel::occluded_packet::<MAX_LANES>(self, rays, starts, out),
            false => packet_one_by_one(rays, starts, out, |r, s| self.occluded(r, s, None)),
        }
    }

    /// Groups the rays by the octant of their directions and traces each group of
    /// eight whose rays run together as a packet ([`Accel::closest_packet`]), the
    /// others one by one; where packets do not pay, all one by one.
    fn closest_many(&self, rays: &[Ray], out: &mut [Option<Hit>]) -> Result<(), TraceError> {
        assert_eq!(rays.len(), out.len(), "one answer per ray");
        self.closest_streamed(rays, |i, a| out[i] = a.hit)
    }

    /// [`closest_many`](Tracer::closest_many) for occlusion.
    fn occluded_many(&self, rays: &[Ray], out: &mut [bool]) -> Result<(), TraceError> {
        assert_eq!(rays.len(), out.len(), "one answer per ray");
        self.stream(
            rays,
            |p, a: &mut [bool]| Accel::occluded_packet::<MAX_LANES>(self, p, &[], a),
            |r| self.occluded(r, None, None),
            |i, a| out[i] = a,
        )
    }
}

/// Panics unless a packet of `N` fits its slices.
fn check_packet<const N: usize>(rays: usize, starts: usize, out: usize) {
    assert!(rays <= N, "{rays} rays do not fit in a packet of {N}");
    crate::trace::tracer::check_packet(rays, starts, out);
}
