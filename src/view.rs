//! [`BspView`] and [`GridView`]: the borrowed arrays that every traversal reads,
//! over a freshly built structure or a memory-mapped file alike.

use crate::geom::{Aabb, GeometryView};
use crate::layout::{GridHeader, Leaf, Node, PackedAabb, Rope, TriangleBlock};
use std::ops::Range;

/// The six ropes of a leaf, indexed by [`crate::layout::LeafFace`].
pub type LeafRopes = [Rope; 6];

/// What the indirect ropes of a tree point to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum RopeMode {
    /// No ropes.
    #[default]
    None,
    /// Indirect ropes point to interior BSP nodes (section 3, "Ropes").
    Ropes,
    /// Indirect ropes point to rope-tree roots (section 3, "Rope Trees").
    Trees,
}

/// A BSP tree with its primitives, borrowed.
///
/// Node 0 is the root. The arrays obey the invariants that `file::open` checks for
/// untrusted files: every index is in bounds and every child comes after its parent.
#[derive(Clone, Copy, Debug)]
pub struct BspView<'a> {
    /// The box of the root cell.
    pub bounds: Aabb,
    /// BSP nodes, root first.
    pub nodes: &'a [Node],
    /// Leaf records, by leaf index; empty where the leaves are inline (a tree
    /// without ropes: [`Node::inline_leaf`]).
    pub leaves: &'a [Leaf],
    /// Primitive references of all leaves.
    pub refs: &'a [u32],
    /// Six ropes per leaf (empty without ropes).
    pub ropes: &'a [LeafRopes],
    /// The cell box of every leaf (empty without ropes).
    pub leaf_boxes: &'a [PackedAabb],
    /// Rope-tree nodes (empty unless `rope_mode` is `Trees`).
    pub rope_nodes: &'a [Node],
    /// What indirect ropes point to.
    pub rope_mode: RopeMode,
    /// The references' triangles in blocks of eight lanes, reference `8b + i` in
    /// lane `i` of block `b` (`crate::build::triangle_blocks`); empty, and every
    /// leaf is tested one primitive at a time.
    pub triangle_blocks: &'a [TriangleBlock],
    /// The primitives.
    pub geometry: GeometryView<'a>,
}

impl<'a> BspView<'a> {
    /// Are the leaves inline ([`Node::inline_leaf`]): a tree with no leaf records?
    #[inline(always)]
    pub fn leaves_inline(&self) -> bool {
        self.leaves.is_empty() && !self.nodes.is_empty()
    }

    /// The primitive references of leaf `leaf`, by its record: of a tree with
    /// leaf records (one with ropes). [`BspView::node_refs`] reads either form.
    #[inline(always)]
    pub fn leaf_refs(&self, leaf: u32) -> &'a [u32] {
        &self.refs[self.leaf_range(leaf)]
    }

    /// Where in the references those of leaf `leaf` lie, by its record.
    #[inline(always)]
    pub fn leaf_range(&self, leaf: u32) -> Range<usize> {
        let l = self.leaves[leaf as usize];
        l.first as usize..l.first as usize + l.count as usize
    }

    /// The primitive references of the leaf node `leaf`, inline or by its record.
    #[inline(always)]
    pub fn node_refs(&self, leaf: Node) -> &'a [u32] {
        &self.refs[self.node_range(leaf)]
    }

    /// Where in the references those of the leaf node `leaf` lie, inline or by
    /// its record.
    #[inline(always)]
    pub fn node_range(&self, leaf: Node) -> Range<usize> {
        if self.leaves_inline() {
            let first = leaf.index() as usize;
            first..first + leaf.inline_count() as usize
        } else {
            self.leaf_range(leaf.index())
        }
    }

    /// The number of leaves.
    pub fn leaf_count(&self) -> usize {
        if self.leaves_inline() {
            self.nodes.iter().filter(|n| n.is_leaf()).count()
        } else {
            self.leaves.len()
        }
    }

    /// The bytes of each array, by name (the primitives not counted).
    pub fn arrays(&self) -> [(&'static str, usize); 7] {
        use std::mem::size_of_val;
        [
            ("nodes", size_of_val(self.nodes)),
            ("leaves", size_of_val(self.leaves)),
            ("references", size_of_val(self.refs)),
            ("ropes", size_of_val(self.ropes)),
            ("leaf boxes", size_of_val(self.leaf_boxes)),
            ("rope trees", size_of_val(self.rope_nodes)),
            ("triangle blocks", size_of_val(self.triangle_blocks)),
        ]
    }
}

/// A uniform grid with its primitives, borrowed (method G).
///
/// `cell_start` has one entry per cell and one more: the references of cell `i`
/// are `refs[cell_start[i] .. cell_start[i + 1]]`, sorted by primitive index. The
/// entries start at 0, never decrease and the last is `refs.len()`; every reference
/// is below the primitive count. `file::open` checks these invariants, and the
/// header's, for untrusted files.
#[derive(Clone, Copy, Debug)]
pub struct GridView<'a> {
    /// Box, resolution and cell size.
    pub header: GridHeader,
    /// Where each cell's references start, and the end of the last.
    pub cell_start: &'a [u32],
    /// Primitive references of all cells.
    pub refs: &'a [u32],
    /// The primitives.
    pub geometry: GeometryView<'a>,
}

impl<'a> GridView<'a> {
    /// The primitive references of cell `cell`.
    #[inline(always)]
    pub fn cell_refs(&self, cell: usize) -> &'a [u32] {
        &self.refs[self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize]
    }

    /// The bytes of each array, by name (the primitives not counted).
    pub fn arrays(&self) -> [(&'static str, usize); 3] {
        use std::mem::{size_of, size_of_val};
        [
            ("header", size_of::<GridHeader>()),
            ("cell starts", size_of_val(self.cell_start)),
            ("references", size_of_val(self.refs)),
        ]
    }
}
