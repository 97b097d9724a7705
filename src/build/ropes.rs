//! Ropes and rope trees (section 3).
//!
//! Every leaf face gets a rope to its neighbour node: the smallest node whose cell
//! holds the whole face, or [`Rope::NONE`] on the scene boundary. The ropes are
//! built top-down, carrying the six ropes of a cell to its children and pushing each
//! one down the neighbour subtree while the face lies on one side of its splitting
//! plane — the paper's search from the root, done once per level instead of once
//! per face. An indirect rope (one that points to an interior node) can then be
//! replaced by a rope tree: the neighbour subtree pruned by the constrained
//! depth-first search of section 3 to the splitting planes that cut the face,
//! clipped to it (figure 4). Equal pruned subtrees, within a face's tree or
//! across faces, are stored once where the node encoding allows.

use ahash::RandomState;
use hashbrown::HashTable;

use super::Bsp;
use super::sah::halves;
use crate::aligned::AlignedVec;
use crate::geom::Aabb;
use crate::layout::{LeafFace, Node, PackedAabb, ROPE_INDIRECT, Rope};
use crate::view::{LeafRopes, RopeMode};

/// "No node": a face on the scene boundary, while building.
const NO_NODE: u32 = u32::MAX;

/// Gives `bsp` the ropes `mode` says: ropes (`RopeMode::Ropes`) or rope trees
/// (`RopeMode::Trees`), with the cell box of every leaf and the leaf records they
/// index, or none (`RopeMode::None`), the leaves inline.
pub fn set_ropes(bsp: &mut Bsp, mode: RopeMode) {
    if mode == RopeMode::None {
        (bsp.ropes, bsp.leaf_boxes, bsp.rope_nodes) = Default::default();
        bsp.rope_mode = mode;
        bsp.inline_leaves();
        return;
    }
    bsp.index_leaves();
    let nodes: &[Node] = &bsp.nodes;
    let mut ropes = vec![[NO_NODE; 6]; bsp.leaves.len()];
    let mut boxes = vec![PackedAabb::default(); bsp.leaves.len()];
    if !nodes.is_empty() {
        descend(nodes, 0, Aabb::from(bsp.bounds), [NO_NODE; 6], &mut ropes, &mut boxes);
    }
    let mut forest = Forest::default();
    let mut leaf_ropes: Vec<LeafRopes> = ropes
        .iter()
        .zip(&boxes)
        .map(|(faces, &cell)| {
            std::array::from_fn(|f| match faces[f] {
                NO_NODE => Rope::NONE,
                n if nodes[n as usize].is_leaf() => Rope::leaf(nodes[n as usize].index()),
                // The tree's id until `Forest::finish` stores the trees.
                n if mode == RopeMode::Trees => {
                    Rope::node(forest.rope_tree(nodes, n, &face_rect(cell.into(), f)))
                }
                n => Rope::node(n),
            })
        })
        .collect();
    if mode == RopeMode::Trees {
        bsp.rope_nodes = forest.finish(nodes, &mut leaf_ropes);
    } else {
        bsp.rope_nodes = Default::default();
    }
    bsp.ropes = leaf_ropes.into();
    bsp.leaf_boxes = boxes.into();
    bsp.rope_mode = mode;
}

/// The face `f` of `cell` as a flat box.
pub fn face_rect(cell: Aabb, f: LeafFace) -> Aabb {
    let (axis, at_max) = (f / 2, f % 2 == 1);
    let mut r = cell;
    let plane = if at_max { cell.max[axis] } else { cell.min[axis] };
    r.min[axis] = plane;
    r.max[axis] = plane;
    r
}

/// Carries the ropes of the cell of `node` down to its leaves.
fn descend(
    nodes: &[Node],
    node: u32,
    cell: Aabb,
    faces: [u32; 6],
    ropes: &mut [[u32; 6]],
    boxes: &mut [PackedAabb],
) {
    let n = nodes[node as usize];
    if n.is_leaf() {
        ropes[n.index() as usize] = faces;
        boxes[n.index() as usize] = cell.into();
        return;
    }
    let axis = n.axis();
    let (below, above) = (node + 1, n.index());
    let cells = halves(cell, axis, n.split);
    for (child, cell, across, face) in
        [(below, cells.0, above, 2 * axis + 1), (above, cells.1, below, 2 * axis)]
    {
        let refined = std::array::from_fn(|f| {
            let start = if f == face { across } else { faces[f] };
            neighbour(nodes, start, &face_rect(cell, f))
        });
        descend(nodes, child, cell, refined, ropes, boxes);
    }
}

/// The smallest node in the subtree of `node` whose cell holds the whole face
/// `rect`: down while the face lies on one side of the splitting plane.
fn neighbour(nodes: &[Node], mut node: u32, rect: &Aabb) -> u32 {
    while node != NO_NODE {
        let n = nodes[node as usize];
        if n.is_leaf() {
            break;
        }
        let axis = n.axis();
        if rect.max[axis] <= n.split {
            node += 1;
        } else if rect.min[axis] >= n.split {
            node = n.index();
        } else {
            break;
        }
    }
    node
}

/// The rope trees while they are built: every distinct pruned subtree, by id,
/// found again by its shape.
#[derive(Default)]
struct Forest {
    /// The id of every distinct subtree so far, found by its shape: 4 bytes an
    /// entry, the shape itself kept once, in `shapes`.
    ids: HashTable<u32>,
    hasher: RandomState,
    /// By id: the subtree's root and its children's ids.
    shapes: Vec<Shape>,
}

/// A subtree: the BSP node at its root and its children's ids (`u32::MAX` for a
/// leaf). The node alone does not tell it: a rope tree keeps a node's splitting
/// plane and prunes its children to the face.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
struct Shape {
    node: u32,
    below: u32,
    above: u32,
}

impl Forest {
    /// The id of the rope tree of the face `rect` whose neighbour is `node`: a
    /// splitting plane is kept only where it cuts the face (a plane parallel to
    /// the face, or one that misses it, leaves the face on one side), and the face
    /// is clipped by every plane kept.
    fn rope_tree(&mut self, nodes: &[Node], node: u32, rect: &Aabb) -> u32 {
        let node = neighbour(nodes, node, rect);
        let n = nodes[node as usize];
        if n.is_leaf() {
            return self.intern(Shape { node, below: u32::MAX, above: u32::MAX });
        }
        let (below, above) = halves(*rect, n.axis(), n.split);
        let below = self.rope_tree(nodes, node + 1, &below);
        let above = self.rope_tree(nodes, n.index(), &above);
        self.intern(Shape { node, below, above })
    }

    fn intern(&mut self, shape: Shape) -> u32 {
        let Forest { ids, hasher, shapes } = self;
        let hash = hasher.hash_one(shape);
        let entry =
            ids.entry(hash, |&id| shapes[id as usize] == shape, |&id| hasher.hash_one(shapes[id as usize]));
        *entry
            .or_insert_with(|| {
                shapes.push(shape);
                shapes.len() as u32 - 1
            })
            .get()
    }

    /// The rope-tree nodes of the trees whose ids the indirect ropes in `ropes`
    /// hold, with those ropes turned to their roots. Rope-tree nodes use the
    /// [`Node`] encoding; a leaf holds a BSP leaf index.
    ///
    /// Every distinct subtree is stored once where the encoding allows it: a rope
    /// or a second child may point to any node after its parent, but a first child
    /// is the node right after it, so a subtree met again as a first child is
    /// stored again (its own second children still shared). The nodes are laid
    /// out once counted, in an array of their exact size, back to front, so that
    /// what is shared lies after what points to it.
    fn finish(self, nodes: &[Node], ropes: &mut [LeafRopes]) -> AlignedVec<Node> {
        let indirect = |r: &Rope| r.0 & ROPE_INDIRECT != 0 && *r != Rope::NONE;
        let mut layout = Layout {
            shapes: &self.shapes,
            nodes,
            stored: vec![NOT_STORED; self.shapes.len()],
            len: 0,
            out: &mut [],
        };
        drop(self.ids);
        for r in ropes.iter().flatten().filter(|r| indirect(r)) {
            layout.place(r.0 & !ROPE_INDIRECT);
        }
        let mut out = AlignedVec::zeroed(layout.len as usize);
        layout.stored.fill(NOT_STORED);
        (layout.len, layout.out) = (0, out.as_mut_slice());
        for r in ropes.iter_mut().flatten().filter(|r| indirect(r)) {
            let at = layout.place(r.0 & !ROPE_INDIRECT);
            *r = Rope::node(layout.index(at));
        }
        drop(layout);
        out
    }
}

/// Where the subtrees are stored: a first pass counts the nodes (`out` empty),
/// a second writes them.
struct Layout<'a> {
    shapes: &'a [Shape],
    /// The BSP nodes.
    nodes: &'a [Node],
    /// By id: the subtree's position in the order stored, or [`NOT_STORED`].
    stored: Vec<u32>,
    /// The nodes stored so far.
    len: u32,
    /// The rope-tree nodes; the node stored at position `p` goes to
    /// [`Layout::index`]`(p)`.
    out: &'a mut [Node],
}

/// Where a subtree is stored: not yet.
const NOT_STORED: u32 = u32::MAX;

impl Layout<'_> {
    /// The index in `out` of the node stored at position `p`.
    fn index(&self, p: u32) -> u32 {
        self.out.len() as u32 - 1 - p
    }

    /// Where subtree `id` is stored, storing it first if it is not.
    fn place(&mut self, id: u32) -> u32 {
        match self.stored[id as usize] {
            NOT_STORED => self.store(id),
            at => at,
        }
    }

    /// Stores subtree `id`: its second child where it is (or first), then its
    /// first child, again, then its root, which so comes right before the first
    /// child in `out`.
    fn store(&mut self, id: u32) -> u32 {
        let Shape { node, below, above } = self.shapes[id as usize];
        let n = self.nodes[node as usize];
        let (axis, split, above) = if n.is_leaf() {
            (usize::MAX, 0.0, n.index())
        } else {
            let above = self.place(above);
            self.store(below);
            (n.axis(), n.split, above)
        };
        let here = self.len;
        self.len += 1;
        if !self.out.is_empty() {
            let at = self.index(here) as usize;
            self.out[at] =
                if axis == usize::MAX { n } else { Node::interior(axis, split, self.index(above)) };
        }
        let at = &mut self.stored[id as usize];
        if *at == NOT_STORED {
            *at = here;
        }
        here
    }
}

/// The number of leaves of the subtree of `node` whose cells share some area with
/// the face `rect` (not those meeting it along an edge or at a corner only): the
/// leaves of the face's rope tree. Each node passed takes one from `budget`;
/// `None` once it is spent (a file's ropes can make this count quadratic).
pub fn neighbour_leaves(nodes: &[Node], node: u32, rect: &Aabb, budget: &mut usize) -> Option<usize> {
    let node = neighbour(nodes, node, rect);
    *budget = budget.checked_sub(1)?;
    let n = nodes[node as usize];
    if n.is_leaf() {
        return Some(1);
    }
    let (below, above) = halves(*rect, n.axis(), n.split);
    Some(
        neighbour_leaves(nodes, node + 1, &below, budget)?
            + neighbour_leaves(nodes, n.index(), &above, budget)?,
    )
}

/// The number of leaves below each node of `nodes`, in one pass from the last
/// node. Every second child lies after its first child (as `open` checks
/// rope-tree nodes), so no recursion is needed; a subtree that two parents share
/// counts under both, saturating.
pub fn subtree_leaves(nodes: &[Node]) -> Vec<usize> {
    let mut leaves = vec![0usize; nodes.len()];
    for (i, n) in nodes.iter().enumerate().rev() {
        leaves[i] = if n.is_leaf() { 1 } else { leaves[i + 1].saturating_add(leaves[n.index() as usize]) };
    }
    leaves
}
