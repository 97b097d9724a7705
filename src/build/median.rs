//! Kaplan's BSP tree (method A of Table 2): every cell is split at its spatial
//! median, the axes taken in turn x → y → z by depth, with the paper's termination
//! (section 6: maximum depth 18, a node with at most 2 primitives is a leaf) and no
//! cost function. The tree has the packed form of every [`Bsp`], so the stack,
//! rope and rope-tree traversals run on it unchanged.

use super::tree::{Layout, Tree};
use super::{Boxes, Bsp, Termination};
use crate::geom::{Aabb, GeometryView};
use crate::layout::MAX_DEPTH;

/// How to build a spatial-median tree.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MedianOptions {
    /// The deepest leaf (at most [`MAX_DEPTH`]).
    pub max_depth: usize,
    /// A node with at most this many primitives is a leaf.
    pub leaf_size: usize,
    /// Cells with at least this many primitives build their two halves in
    /// parallel. The tree does not depend on it, nor on the thread count.
    pub parallel_above: usize,
    /// The root cell is the scene box with its maximum corner moved out by this
    /// fraction of its extent (0: the box itself), so that the median planes of a
    /// scene whose vertices lie on them (the Sierpinski tetrahedron) miss its
    /// vertices; grown on both sides, the box would keep its centre.
    pub box_epsilon: f32,
}

impl Default for MedianOptions {
    /// The paper's termination.
    fn default() -> Self {
        let t = Termination::Paper;
        MedianOptions {
            max_depth: t.max_depth(0),
            leaf_size: t.leaf_size(),
            parallel_above: 4096,
            box_epsilon: 0.0,
        }
    }
}

/// Builds the spatial-median tree over `geometry`. Primitives whose box is not
/// finite are left out.
pub fn build(geometry: &GeometryView<'_>, opts: &MedianOptions) -> Bsp {
    let Boxes { boxes, prims, mut bounds } = Boxes::of(geometry);
    if opts.box_epsilon > 0.0 && !bounds.is_empty() {
        bounds = Aabb::new(bounds.min, bounds.max + bounds.extent() * opts.box_epsilon);
    }
    let opts = MedianOptions { max_depth: opts.max_depth.min(MAX_DEPTH), ..*opts };
    let tree = subdivide(&boxes, prims, bounds, 0, &opts);
    Layout::bsp(tree, bounds)
}

/// The subtree of the cell `cell` holding `prims`, at `depth`.
fn subdivide(boxes: &[Aabb], mut prims: Vec<u32>, cell: Aabb, depth: usize, opts: &MedianOptions) -> Tree {
    let n = prims.len();
    let split = (n > opts.leaf_size && depth < opts.max_depth).then(|| plane(&cell, depth)).flatten();
    let Some((axis, pos)) = split else {
        prims.sort_unstable();
        return Tree::Leaf(prims);
    };
    // A box that ends at the plane (or lies flat in it) is below, one that starts
    // there is above, one that crosses it is in both halves: as in `sah`.
    let (mut below, mut above) = (Vec::new(), Vec::new());
    for &p in &prims {
        let b = &boxes[p as usize];
        if b.max[axis] <= pos {
            below.push(p);
        } else if b.min[axis] >= pos {
            above.push(p);
        } else {
            below.push(p);
            above.push(p);
        }
    }
    drop(prims);
    let (cb, ca) = super::sah::halves(cell, axis, pos);
    let children = if n >= opts.parallel_above {
        let (b, a) = rayon::join(
            || subdivide(boxes, below, cb, depth + 1, opts),
            || subdivide(boxes, above, ca, depth + 1, opts),
        );
        [b, a]
    } else {
        [subdivide(boxes, below, cb, depth + 1, opts), subdivide(boxes, above, ca, depth + 1, opts)]
    };
    Tree::Interior { axis, pos, children: Box::new(children) }
}

/// The splitting plane of a cell at `depth`: the middle of axis `depth mod 3`, or
/// of the next axis in turn on which the cell is not flat; `None` when no axis has
/// a representable plane strictly inside the cell.
fn plane(cell: &Aabb, depth: usize) -> Option<(usize, f32)> {
    (0..3).map(|k| (depth + k) % 3).find_map(|axis| {
        let (lo, hi) = (cell.min[axis], cell.max[axis]);
        let pos = lo * 0.5 + hi * 0.5;
        (pos > lo && pos < hi).then_some((axis, pos))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::SceneBuilder;

    #[test]
    fn splits_at_the_middle_cyclically() {
        let mut b = SceneBuilder::default();
        for i in 0..8 {
            let x = i as f32;
            b.triangle([[x, 0.0, 0.0], [x + 0.5, 1.0, 0.0], [x, 0.0, 1.0]], 0);
        }
        let scene = b.finish("row");
        let bsp = build(&scene.geometry.view(), &MedianOptions::default());
        let root = bsp.nodes[0];
        assert_eq!((root.axis(), root.split), (0, 3.75));
        // The second level splits y.
        assert_eq!(bsp.nodes[1].axis(), 1);
    }

    #[test]
    fn flat_and_empty_scenes() {
        let empty = SceneBuilder::default().finish("empty");
        let bsp = build(&empty.geometry.view(), &MedianOptions::default());
        assert_eq!((bsp.nodes.len(), bsp.leaf_count(), bsp.refs.len()), (1, 1, 0));
        let mut b = SceneBuilder::default();
        for i in 0..10 {
            let x = i as f32;
            b.triangle([[x, 0.0, 0.0], [x + 1.0, 0.0, 0.0], [x, 2.0, 0.0]], 0);
        }
        let flat = b.finish("flat");
        let bsp = build(&flat.geometry.view(), &MedianOptions::default());
        // Never split on the flat z axis.
        assert!(bsp.nodes.iter().all(|n| n.is_leaf() || n.axis() != 2));
    }
}
