//! [`Accel`]: a scene's acceleration structure — a kd-tree traversed as its ropes
//! call for, or a uniform grid — borrowed from a mapped file or from a structure
//! built in memory, and queried through [`Tracer`].

use crate::build::CostModel;
use crate::build::stats::{CellStats, TreeStats};
use crate::geom::{GeometryView, Ray};
use crate::trace::mailbox::{HASHED_ENTRIES, HashedMailbox, with_stamps};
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
}
