//! Building the structures: BSP trees by the surface-area heuristic ([`sah`]) or
//! the spatial median ([`median`]), the uniform grid ([`grid`]), cleaning up
//! ([`clean`]), ropes and rope trees ([`ropes`]); and the owned [`Bsp`] whose packed
//! arrays a [`BspView`] borrows.

pub mod clean;
pub mod grid;
pub mod median;
pub mod ropes;
pub mod sah;
pub mod stats;
mod tree;

use crate::aligned::AlignedVec;
use crate::geom::{Aabb, GeometryView, block_lane};
use crate::layout::{LANES, Leaf, MAX_DEPTH, MAX_NODE_INDEX, Node, PackedAabb, Triangle, TriangleBlock};
use crate::view::{BspView, LeafRopes, RopeMode};

/// The constants of the cost model, formula 3 of the paper:
/// `C_new = T_P + (S_L/S) n_L T_i + (S_R/S) n_R T_i + T_T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CostModel {
    /// `T_T`: the time of one traversal step.
    pub traversal: f32,
    /// `T_i`: the time of one ray–primitive intersection test.
    pub intersection: f32,
    /// `T_P`: the time of the decision step in the parent node.
    pub parent: f32,
}

impl CostModel {
    /// The costs of the paper's termination (method B): `T_T = 1`, `T_i = 1.5`
    /// (the paper gives no values for formula 3's constants).
    pub const PAPER: CostModel = CostModel { traversal: 1.0, intersection: 1.5, parent: 0.0 };

    /// The costs of the automatic termination: `T_T = 1`, `T_i = 0.75`. A
    /// traversal step of this engine costs more, relative to a test, than the
    /// paper's ratio says: against 1.5, this ratio halves the tree's bytes at the
    /// same speed (`docs/bench.md`, "The cost ratio").
    pub const AUTO: CostModel = CostModel { traversal: 1.0, intersection: 0.75, parent: 0.0 };

    /// The cost of a leaf with `n` primitives, formula 2.
    pub fn leaf(&self, n: usize) -> f32 {
        n as f32 * self.intersection
    }

    /// The cost of splitting a cell of area `s` into cells of areas `s_l`, `s_r`
    /// holding `n_l` and `n_r` primitives, formula 3.
    pub fn split(&self, s: f32, s_l: f32, n_l: usize, s_r: f32, n_r: usize) -> f32 {
        self.parent + self.traversal + self.intersection * (s_l / s * n_l as f32 + s_r / s * n_r as f32)
    }
}

/// When a node becomes a leaf. Under both, a node whose best split would not lower
/// the cost of formula 3 below that of a leaf stays a leaf.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Termination {
    /// The paper's (section 6): maximum depth 18, and a node with at most 2
    /// primitives becomes a leaf.
    Paper,
    /// Only the cost decides, with the depth bound `8 + 1.3 log2 N`.
    Auto,
}

impl Termination {
    /// The maximum depth for a scene of `n` primitives.
    pub fn max_depth(self, n: usize) -> usize {
        match self {
            Termination::Paper => 18,
            Termination::Auto => (8.0 + 1.3 * (n.max(1) as f64).log2()).round() as usize,
        }
        .min(MAX_DEPTH)
    }

    /// The cost model the termination builds with unless told otherwise.
    pub fn cost(self) -> CostModel {
        match self {
            Termination::Paper => CostModel::PAPER,
            Termination::Auto => CostModel::AUTO,
        }
    }

    /// The largest primitive count that always makes a leaf.
    pub fn leaf_size(self) -> usize {
        match self {
            Termination::Paper => 2,
            Termination::Auto => 1,
        }
    }
}

/// The bounding boxes of a scene's primitives, and those that a structure holds:
/// primitives whose box is empty or not finite are left out.
pub(crate) struct Boxes {
    /// The box of every primitive, by global index.
    pub boxes: Vec<Aabb>,
    /// The primitives kept, in index order.
    pub prims: Vec<u32>,
    /// The union of their boxes (empty when none is kept).
    pub bounds: Aabb,
}

impl Boxes {
    /// The boxes of `geometry`.
    pub fn of(geometry: &GeometryView<'_>) -> Boxes {
        let boxes: Vec<Aabb> = (0..geometry.len() as u32).map(|id| geometry.bounds(id)).collect();
        let prims: Vec<u32> = (0..geometry.len() as u32)
            .filter(|&id| {
                let b = boxes[id as usize];
                b.is_finite() && !b.is_empty()
            })
            .collect();
        let bounds = prims.iter().fold(Aabb::EMPTY, |b, &id| b.union(boxes[id as usize]));
        Boxes { boxes, prims, bounds }
    }
}

/// A built BSP tree: the packed arrays, owned.
#[derive(Clone, Debug, Default)]
pub struct Bsp {
    /// The box of the root cell.
    pub bounds: PackedAabb,
    /// BSP nodes, root first, each first child right after its parent.
    pub nodes: AlignedVec<Node>,
    /// Leaf records, or empty where the leaves are inline ([`Bsp::inline_leaves`]).
    pub leaves: AlignedVec<Leaf>,
    /// Primitive references, each leaf's sorted by primitive index.
    pub refs: AlignedVec<u32>,
    /// Six ropes per leaf, or empty.
    pub ropes: AlignedVec<LeafRopes>,
    /// Leaf cell boxes, or empty.
    pub leaf_boxes: AlignedVec<PackedAabb>,
    /// Rope-tree nodes, or empty.
    pub rope_nodes: AlignedVec<Node>,
    /// What indirect ropes point to.
    pub rope_mode: RopeMode,
    /// The references' triangles in blocks of eight lanes ([`triangle_blocks`]),
    /// or empty: then every leaf is tested one primitive at a time.
    pub triangle_blocks: AlignedVec<TriangleBlock>,
}

/// The [`TriangleBlock`]s of `refs`, lane `i` of block `b` for reference `8b + i`:
/// what the traversals test a leaf's triangles from, eight at a time. Built last,
/// since cleaning changes the references.
pub fn triangle_blocks(refs: &[u32], triangles: &[Triangle]) -> AlignedVec<TriangleBlock> {
    let mut blocks = AlignedVec::<TriangleBlock>::zeroed(refs.len().div_ceil(LANES));
    for (block, refs) in blocks.as_mut_slice().iter_mut().zip(refs.chunks(LANES)) {
        for (i, &prim) in refs.iter().enumerate() {
            block.set_lane(i, block_lane(triangles, prim));
        }
    }
    blocks
}

impl Bsp {
    /// Adds the [`triangle_blocks`] of the references over `triangles` (those
    /// the tree was built on), or replaces them; none where there are no
    /// triangles, whose blocks would all be empty lanes.
    pub fn add_triangle_blocks(&mut self, triangles: &[Triangle]) {
        self.triangle_blocks = match triangles.is_empty() {
            true => AlignedVec::zeroed(0),
            false => triangle_blocks(&self.refs, triangles),
        };
    }

    /// The bytes of each array, by name ([`BspView::arrays`]).
    pub fn arrays(&self) -> [(&'static str, usize); 7] {
        self.view(GeometryView::default()).arrays()
    }

    /// The bytes of all arrays.
    pub fn bytes(&self) -> usize {
        self.arrays().iter().map(|a| a.1).sum()
    }

    /// Without ropes, moves every leaf's range of references into its node
    /// ([`Node::inline_leaf`]) and drops the leaf records, which only ropes need;
    /// a tree with ropes, or with more references than a node can index, keeps them.
    pub fn inline_leaves(&mut self) {
        if self.rope_mode != RopeMode::None
            || self.leaves.is_empty()
            || self.refs.len() > MAX_NODE_INDEX as usize
        {
            return;
        }
        for n in self.nodes.as_mut_slice().iter_mut().filter(|n| n.is_leaf()) {
            let l = self.leaves[n.index() as usize];
            *n = Node::inline_leaf(l.first, l.count);
        }
        self.leaves = AlignedVec::new();
    }

    /// The leaf records of inline leaves ([`Bsp::inline_leaves`]), numbered in the
    /// order of the nodes, as the builders number them.
    pub fn index_leaves(&mut self) {
        if !self.leaves.is_empty() || self.nodes.is_empty() {
            return;
        }
        let mut leaves = Vec::new();
        for n in self.nodes.as_mut_slice().iter_mut().filter(|n| n.is_leaf()) {
            leaves.push(Leaf { first: n.index(), count: n.inline_count() });
            *n = Node::leaf(leaves.len() as u32 - 1);
        }
        self.leaves = leaves.into();
    }

    /// Are the leaves inline ([`BspView::leaves_inline`])?
    pub fn leaves_inline(&self) -> bool {
        self.view(GeometryView::default()).leaves_inline()
    }

    /// The number of leaves.
    pub fn leaf_count(&self) -> usize {
        self.view(GeometryView::default()).leaf_count()
    }

    /// The view that traversal reads, over `geometry` (the primitives it was built on).
    pub fn view<'a>(&'a self, geometry: GeometryView<'a>) -> BspView<'a> {
        BspView {
            bounds: Aabb::from(self.bounds),
            nodes: &self.nodes,
            leaves: &self.leaves,
            refs: &self.refs,
            ropes: &self.ropes,
            leaf_boxes: &self.leaf_boxes,
            rope_nodes: &self.rope_nodes,
            rope_mode: self.rope_mode,
            triangle_blocks: &self.triangle_blocks,
            geometry,
        }
    }
}
