//! A BSP tree before it is packed, and its depth-first layout into a [`Bsp`]:
//! shared by every builder, so every tree has the same packed form.

use super::Bsp;
use crate::geom::Aabb;
use crate::layout::{Leaf, Node, PackedAabb};

/// A subtree before it is laid out.
pub(crate) enum Tree {
    /// A leaf with its primitives, sorted by index.
    Leaf(Vec<u32>),
    /// An interior node: the plane `x[axis] = pos`, the halves below and above it.
    Interior { axis: usize, pos: f32, children: Box<[Tree; 2]> },
}

/// Lays a tree out depth first: each first child right after its parent.
#[derive(Default)]
pub(crate) struct Layout {
    nodes: Vec<Node>,
    leaves: Vec<Leaf>,
    refs: Vec<u32>,
}

impl Layout {
    /// The packed tree of `tree`, whose root cell is `bounds`, its leaves inline
    /// ([`Bsp::inline_leaves`]).
    pub(crate) fn bsp(tree: Tree, bounds: Aabb) -> Bsp {
        let mut out = Layout::default();
        out.lay(tree);
        let mut bsp = Bsp {
            bounds: if bounds.is_empty() { PackedAabb::default() } else { bounds.into() },
            nodes: out.nodes.into(),
            leaves: out.leaves.into(),
            refs: out.refs.into(),
            ..Bsp::default()
        };
        bsp.inline_leaves();
        bsp
    }

    fn lay(&mut self, tree: Tree) {
        match tree {
            Tree::Leaf(prims) => {
                self.nodes.push(Node::leaf(self.leaves.len() as u32));
                self.leaves.push(Leaf { first: self.refs.len() as u32, count: prims.len() as u32 });
                self.refs.extend(prims);
            }
            Tree::Interior { axis, pos, children } => {
                let me = self.nodes.len();
                self.nodes.push(Node::default());
                let [below, above] = *children;
                self.lay(below);
                self.nodes[me] = Node::interior(axis, pos, self.nodes.len() as u32);
                self.lay(above);
            }
        }
    }
}
