//! The numbers of a built tree: the structure part of the <Λ,Δ> measure (Table 1)
//! and the rope statistics of section 6, and the structure part of Table 2 for
//! trees and grids ([`CellStats`]).

use super::ropes::{face_rect, neighbour_leaves, subtree_leaves};
use super::sah::halves;
use super::{Bsp, CostModel};
use crate::geom::{Aabb, GeometryView};
use crate::layout::{ROPE_INDIRECT, Rope};
use crate::view::{BspView, GridView, RopeMode};

/// The node visits per node that counting a tree's neighbour leaves may take. A
/// face's count visits its neighbour leaves and the nodes above them in its
/// subtree: 2.6–7.4 per node in the trees built for the SPD scenes and the
/// models, but quadratically many in a file whose ropes and leaf boxes do not
/// describe its tree.
pub const NEIGHBOUR_BUDGET: usize = 256;

/// What a tree is made of.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TreeStats {
    /// Primitives in the scene.
    pub primitives: usize,
    /// All nodes.
    pub nodes: usize,
    /// Leaves: NC, the number of cells.
    pub leaves: usize,
    /// Leaves with no primitive.
    pub empty_leaves: usize,
    /// The deepest leaf's depth (the root has depth 0).
    pub depth: usize,
    /// Primitive references in all leaves.
    pub refs: usize,
    /// The volume of the empty leaves over the volume of the scene box.
    pub empty_volume: f64,
    /// The tree's cost by formula 3, summed over all nodes and relative to the root.
    pub sah_cost: f64,
    /// Faces with a neighbour (not on the scene boundary), with ropes.
    pub rope_faces: usize,
    /// Neighbour leaves over all those faces (C(x) of Table 2 is their ratio);
    /// `None` where counting them took more than [`NEIGHBOUR_BUDGET`] node visits
    /// per node (only ropes that do not describe the tree can).
    pub neighbour_leaves: Option<usize>,
    /// Interior nodes of the rope trees of all faces, each face's tree counted
    /// whole, though faces share stored subtrees (as the paper counts them).
    pub rope_tree_interior: usize,
}

impl TreeStats {
    /// The statistics of `bsp`, built over `primitives` primitives, with `cost`.
    pub fn of(bsp: &Bsp, primitives: usize, cost: &CostModel) -> TreeStats {
        Self::of_view(&bsp.view(GeometryView::new(&[], &[], &[], &[], &[])), primitives, cost)
    }

    /// The statistics of the tree `bsp` borrows (of a [`Bsp`] or of a mapped file).
    pub fn of_view(bsp: &BspView<'_>, primitives: usize, cost: &CostModel) -> TreeStats {
        let mut s = TreeStats {
            primitives,
            nodes: bsp.nodes.len(),
            refs: bsp.refs.len(),
            neighbour_leaves: Some(0),
            ..Default::default()
        };
        let mut budget = NEIGHBOUR_BUDGET.saturating_mul(bsp.nodes.len());
        let root = bsp.bounds;
        let (area, volume) = (root.surface_area() as f64, root.volume() as f64);
        let mut todo = vec![(0u32, root, 0usize)];
        while let Some((i, cell, depth)) = todo.pop() {
            let n = bsp.nodes[i as usize];
            s.depth = s.depth.max(depth);
            let weight = if area > 0.0 { cell.surface_area() as f64 / area } else { 1.0 };
            if n.is_leaf() {
                let count = bsp.node_refs(n).len();
                s.leaves += 1;
                s.sah_cost += weight * cost.leaf(count) as f64;
                if count == 0 {
                    s.empty_leaves += 1;
                    s.empty_volume += cell.volume() as f64;
                }
            } else {
                s.sah_cost += weight * (cost.traversal + cost.parent) as f64;
                let (b, a) = halves(cell, n.axis(), n.split);
                todo.push((n.index(), a, depth + 1));
                todo.push((i + 1, b, depth + 1));
            }
        }
        if volume > 0.0 {
            s.empty_volume /= volume;
        }
        let tree_leaves = match bsp.rope_mode {
            RopeMode::Trees => subtree_leaves(bsp.rope_nodes),
            _ => Vec::new(),
        };
        for (ropes, cell) in bsp.ropes.iter().zip(bsp.leaf_boxes.iter()) {
            for (f, &rope) in ropes.iter().enumerate() {
                if rope == Rope::NONE {
                    continue;
                }
                s.rope_faces += 1;
                let k = rope.0 & !ROPE_INDIRECT;
                let leaves = if rope.0 & ROPE_INDIRECT == 0 {
                    Some(1)
                } else if bsp.rope_mode == RopeMode::Trees {
                    // A binary tree has one interior node fewer than leaves; what
                    // several faces share counts once for each, as in the paper.
                    let leaves = tree_leaves[k as usize];
                    s.rope_tree_interior = s.rope_tree_interior.saturating_add(leaves - 1);
                    Some(leaves)
                } else if s.neighbour_leaves.is_some() {
                    neighbour_leaves(bsp.nodes, k, &face_rect(Aabb::from(*cell), f), &mut budget)
                } else {
                    None
                };
                s.neighbour_leaves = s.neighbour_leaves.zip(leaves).map(|(a, b)| a.saturating_add(b));
            }
        }
        s
    }

    /// Average neighbour leaves per leaf face, the x of C(x) in Table 2, for a
    /// tree with ropes; `None` without, or where they were not counted.
    pub fn neighbours(&self) -> Option<f64> {
        let leaves = self.neighbour_leaves.filter(|_| self.rope_faces > 0)?;
        Some(leaves as f64 / self.rope_faces as f64)
    }

    /// Interior rope-tree nodes over interior BSP nodes (the paper: 3.77 to 6.27).
    pub fn rope_tree_ratio(&self) -> f64 {
        self.rope_tree_interior as f64 / (self.nodes - self.leaves).max(1) as f64
    }

    /// References per primitive.
    pub fn refs_per_primitive(&self) -> f64 {
        self.refs as f64 / self.primitives.max(1) as f64
    }
}

/// The structure part of Table 2, for a BSP tree or a grid alike.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CellStats {
    /// Primitives in the scene.
    pub primitives: usize,
    /// NC: cells (BSP leaves or grid cells).
    pub cells: usize,
    /// Cells with no primitive.
    pub empty_cells: usize,
    /// The volume of the empty cells over the volume of the scene box.
    pub empty_volume: f64,
    /// Primitive references in all cells.
    pub refs: usize,
}

impl CellStats {
    /// RETNC: the percentage of empty cells.
    pub fn retnc(&self) -> f64 {
        100.0 * self.empty_cells as f64 / self.cells.max(1) as f64
    }

    /// REVWV: the percentage of the scene box's volume in empty cells.
    pub fn revwv(&self) -> f64 {
        100.0 * self.empty_volume
    }

    /// NADC: references per primitive, minus one (the duplication); none in a
    /// scene without primitives.
    pub fn nadc(&self) -> f64 {
        if self.primitives == 0 { 0.0 } else { self.refs as f64 / self.primitives as f64 - 1.0 }
    }

    /// NAOIFC: the average number of primitives in a non-empty cell.
    pub fn naoifc(&self) -> f64 {
        self.refs as f64 / (self.cells - self.empty_cells).max(1) as f64
    }
}

impl From<&TreeStats> for CellStats {
    fn from(s: &TreeStats) -> CellStats {
        CellStats {
            primitives: s.primitives,
            cells: s.leaves,
            empty_cells: s.empty_leaves,
            empty_volume: s.empty_volume,
            refs: s.refs,
        }
    }
}

impl CellStats {
    /// The numbers of a grid, built or mapped from a file. Its cells are equal, so
    /// the empty volume is the share of empty cells.
    pub fn of_grid(grid: &GridView<'_>) -> CellStats {
        let cells = grid.header.cells();
        let empty_cells = grid.cell_start.windows(2).filter(|w| w[0] == w[1]).count();
        CellStats {
            primitives: grid.geometry.len(),
            cells,
            empty_cells,
            empty_volume: empty_cells as f64 / cells.max(1) as f64,
            refs: grid.refs.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_measures_of_cells_count_what_they_say() {
        let s = CellStats { primitives: 4, cells: 10, empty_cells: 4, empty_volume: 0.25, refs: 6 };
        assert_eq!((s.retnc(), s.revwv(), s.nadc(), s.naoifc()), (40.0, 25.0, 0.5, 1.0));
        // No primitive, one empty cell: nothing duplicated, nothing in a cell.
        let none = CellStats { primitives: 0, cells: 1, empty_cells: 1, empty_volume: 1.0, refs: 0 };
        assert_eq!((none.retnc(), none.nadc(), none.naoifc()), (100.0, 0.0, 0.0));
    }
}
