//! What a reader checks (`format/SPEC.md`, "What a reader checks"): the one O(n)
//! validation of every array traversal relies on, run by `open` on a file and by
//! `write` on what it is about to write, so that a file `write` writes always
//! opens and no file `open` accepts can make a traversal read out of bounds,
//! panic or loop.

use super::{FileError, Section, SectionKind};
use crate::build::grid::MAX_CELLS;
use crate::geom::{GeometryView, block_lane};
use crate::layout::{
    GridHeader, LANES, Leaf, MAX_DEPTH, Node, PackedAabb, ROPE_INDIRECT, Rope, TreeRecord, TriangleBlock,
};
use crate::view::{LeafRopes, RopeMode};
use rayon::prelude::*;
use std::ops::Range;

/// The arrays that [`check`] checks: of a file, or of what is about to be written.
pub(super) struct Parts<'a> {
    pub tree: TreeRecord,
    /// The header flag [`FLAG_INLINE_LEAVES`](super::FLAG_INLINE_LEAVES): the tree's leaves hold their
    /// ranges of references, and there are no leaf records.
    pub inline_leaves: bool,
    pub nodes: &'a [Node],
    pub leaves: &'a [Leaf],
    pub refs: &'a [u32],
    pub ropes: &'a [LeafRopes],
    pub leaf_boxes: &'a [PackedAabb],
    pub rope_nodes: &'a [Node],
    pub triangle_blocks: &'a [TriangleBlock],
    pub grid_headers: &'a [GridHeader],
    pub cell_start: &'a [u32],
    pub cell_refs: &'a [u32],
    pub geometry: GeometryView<'a>,
    pub material_of: &'a [u32],
    pub materials: usize,
    pub cameras: usize,
    pub builds: usize,
}

/// What [`check`] found.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Checked {
    /// Does the file hold a tree?
    pub tree: bool,
    /// What the tree's indirect ropes point to.
    pub rope_mode: RopeMode,
    /// The grid's header, if the file holds a grid.
    pub grid: Option<GridHeader>,
}

/// Checks everything traversal and intersection rely on (`format/SPEC.md`, "What
/// a reader checks"), in one pass over each array.
pub(super) fn check(p: &Parts<'_>) -> Result<Checked, FileError> {
    let data = Section::Data;
    let tree = data(SectionKind::TREE);
    if !finite_box(&p.tree.bounds) {
        return Err(FileError::value(
            tree,
            0,
            format!("the scene box {:?} is not finite and ordered", p.tree.bounds),
        ));
    }
    let mode = match p.tree.rope_mode {
        0 => RopeMode::None,
        1 => RopeMode::Ropes,
        2 => RopeMode::Trees,
        m => return Err(FileError::value(tree, 0, format!("rope mode {m}, expected 0, 1 or 2"))),
    };
    for (kind, n) in [(SectionKind::CAMERA, p.cameras), (SectionKind::BUILD, p.builds)] {
        if n > 1 {
            return Err(FileError::value(data(kind), 1, format!("{n} records, at most 1 allowed")));
        }
    }
    // A tree is its nodes; a grid is its header. A file holds one or both.
    let tree = !p.nodes.is_empty();
    let tree_arrays = [
        p.leaves.len(),
        p.refs.len(),
        p.ropes.len(),
        p.leaf_boxes.len(),
        p.rope_nodes.len(),
        p.triangle_blocks.len(),
    ];
    if !tree && (mode != RopeMode::None || tree_arrays.iter().any(|&n| n > 0)) {
        return Err(FileError::Missing { section: data(SectionKind::NODES) });
    }
    if p.grid_headers.is_empty() && !(p.cell_start.is_empty() && p.cell_refs.is_empty()) {
        return Err(FileError::Missing { section: data(SectionKind::GRID_HEADER) });
    }
    if !tree && p.grid_headers.is_empty() {
        return Err(FileError::NoStructure);
    }
    let leaves = p.leaves.len() as u64;
    if p.inline_leaves {
        let fault = if !tree {
            Some((Section::Header, 16, "inline leaves, but no tree".to_string()))
        } else if leaves > 0 {
            Some((data(SectionKind::LEAVES), 0, format!("{leaves} leaf records, but the leaves are inline")))
        } else if mode != RopeMode::None {
            Some((data(SectionKind::TREE), 0, format!("inline leaves, but rope mode {mode:?}")))
        } else {
            None
        };
        if let Some((section, offset, message)) = fault {
            return Err(FileError::value(section, offset, message));
        }
    }
    let bsp_leaves =
        if p.inline_leaves { Leaves::Inline { refs: p.refs.len() as u64 } } else { Leaves::Records(leaves) };
    // The rope-tree nodes (often the largest array), the BSP nodes and the other
    // arrays are checked in parallel; errors are reported in the order below.
    let (rope_nodes, (nodes, rest)) = rayon::join(
        || check_forest(p.rope_nodes, leaves),
        || rayon::join(|| check_nodes(p.nodes, bsp_leaves), || check_arrays(p, mode, leaves)),
    );
    nodes?;
    let prims = rest?;
    rope_nodes?;
    let grid = check_grid(p.grid_headers, p.cell_start, p.cell_refs, prims)?;

    if !p.material_of.is_empty() && p.material_of.len() as u64 != prims {
        let message = format!("{} entries for {prims} primitives", p.material_of.len());
        return Err(FileError::value(data(SectionKind::MATERIAL_OF), 0, message));
    }
    if let Some(i) = first_at_least(p.material_of, p.materials as u64) {
        return Err(bad_index(SectionKind::MATERIAL_OF, i, p.material_of[i] as u64, p.materials as u64));
    }
    check_triangle_blocks(p.triangle_blocks, p.refs, p.geometry.triangles)?;
    Ok(Checked { tree, rope_mode: mode, grid })
}

/// The triangle blocks (`format/SPEC.md`, "What a reader checks", 11): none, or
/// one per eight references, each lane what [`block_lane`] makes of its reference
/// (the triangle's `v0`, `e1`, `e2` bit for bit, zero for another kind or past the
/// last reference), so that a lane answers as the scalar test of its triangle.
/// Two NaNs count as equal: a lane with a NaN, like its triangle, hits nothing.
fn check_triangle_blocks(
    blocks: &[TriangleBlock],
    refs: &[u32],
    triangles: &[crate::layout::Triangle],
) -> Result<(), FileError> {
    let section = Section::Data(SectionKind::TRIANGLE_BLOCKS);
    if blocks.is_empty() {
        return Ok(());
    }
    let expected = refs.len().div_ceil(LANES);
    if blocks.len() != expected {
        let message = format!("{} blocks for {} references, expected {expected}", blocks.len(), refs.len());
        return Err(FileError::value(section, 0, message));
    }
    let same = |a: f32, b: f32| a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan());
    // The first lane of block `b` that differs: (lane, value index 0..9, found, expected).
    let fault = |b: usize| {
        (0..LANES).find_map(|i| {
            let lane = refs.get(b * LANES + i).map_or([[0.0; 3]; 3], |&prim| block_lane(triangles, prim));
            let found = blocks[b].lane(i);
            (0..9)
                .find(|&k| !same(found[k / 3][k % 3], lane[k / 3][k % 3]))
                .map(|k| (i, k, found[k / 3][k % 3], lane[k / 3][k % 3]))
        })
    };
    let Some(b) = (0..blocks.len()).into_par_iter().position_first(|b| fault(b).is_some()) else {
        return Ok(());
    };
    let (i, k, found, lane) = fault(b).expect("the block found faulty");
    let value = ["v0", "e1", "e2"][k / 3].to_string() + [".x", ".y", ".z"][k % 3];
    let of = match refs.get(b * LANES + i) {
        Some(&prim) if (prim as usize) < triangles.len() => {
            format!("reference {}, triangle {prim}", b * LANES + i)
        }
        Some(&prim) => format!("reference {}, primitive {prim}, not a triangle", b * LANES + i),
        None => "past the last reference".to_string(),
    };
    let byte = b * size_of::<TriangleBlock>() + (k / 3 * 3 + k % 3) * LANES * 4 + i * 4;
    let message = format!(
        "lane {i} ({of}), byte {byte} of the section: {value} is {found:?} ({:#010x}), expected {lane:?} ({:#010x})",
        found.to_bits(),
        lane.to_bits()
    );
    Err(FileError::value(section, b as u64, message))
}

/// The rope-tree nodes (`format/SPEC.md`, "What a reader checks", 8): each node
/// as [`node_fault`] checks it, so every descent moves forward to a leaf. A
/// descent needs no stack, so, unlike the BSP nodes, neither the trees' order nor
/// their depth matters; the check runs in parallel blocks, without a branch per node.
fn check_forest(nodes: &[Node], leaves: u64) -> Result<(), FileError> {
    let (n, leaves32) = (lane(nodes.len() as u64), lane(leaves));
    let Some(i) = first_where(nodes, move |next, node| !node_ok_lane(next, node, n, leaves32)) else {
        return Ok(());
    };
    let fault =
        node_fault(SectionKind::ROPE_NODES, i, &nodes[i], nodes.len() as u64, Leaves::Records(leaves));
    Err(fault.expect("a bad node"))
}

/// The checks of [`check`] besides the node arrays: leaves, references, polygons,
/// ropes and leaf boxes. Returns the primitive count.
fn check_arrays(p: &Parts<'_>, mode: RopeMode, leaves: u64) -> Result<u64, FileError> {
    let data = Section::Data;

    let refs = p.refs.len() as u64;
    let end = |l: &Leaf| l.first as u64 + l.count as u64;
    if let Some(i) = first_where(p.leaves, |_, l| end(l) > refs) {
        return Err(bad_index(SectionKind::LEAVES, i, end(&p.leaves[i]), refs + 1));
    }
    let g = &p.geometry;
    let prims = [g.triangles.len(), g.polygons.len(), g.spheres.len(), g.cones.len()]
        .iter()
        .map(|&n| n as u64)
        .sum::<u64>();
    if prims > u32::MAX as u64 {
        return Err(FileError::value(
            data(SectionKind::CONES),
            0,
            format!("{prims} primitives, at most 2^32 - 1"),
        ));
    }
    if let Some(i) = first_at_least(p.refs, prims) {
        return Err(bad_index(SectionKind::REFS, i, p.refs[i] as u64, prims));
    }
    let vertices = g.polygon_vertices.len() as u64;
    for (i, poly) in g.polygons.iter().enumerate() {
        if poly.count < 3 {
            return Err(FileError::value(
                data(SectionKind::POLYGONS),
                i as u64,
                format!("{} vertices", poly.count),
            ));
        }
        let end = poly.first as u64 + poly.count as u64;
        if end > vertices {
            return Err(bad_index(SectionKind::POLYGONS, i, end, vertices + 1));
        }
    }

    let rope_arrays = [
        (SectionKind::ROPES, p.ropes.len()),
        (SectionKind::LEAF_BOXES, p.leaf_boxes.len()),
        (SectionKind::ROPE_NODES, p.rope_nodes.len()),
    ];
    let wanted = |kind| match (mode, kind) {
        (RopeMode::None, _) => 0,
        (RopeMode::Ropes, SectionKind::ROPE_NODES) => 0,
        (RopeMode::Trees, SectionKind::ROPE_NODES) => p.rope_nodes.len(),
        _ => p.leaves.len(),
    };
    for (kind, n) in rope_arrays {
        if n != wanted(kind) {
            let message =
                format!("{n} elements, rope mode {mode:?} with {leaves} leaves needs {}", wanted(kind));
            return Err(FileError::value(data(kind), 0, message));
        }
    }
    let indirect_limit = match mode {
        RopeMode::Trees => p.rope_nodes.len(),
        _ => p.nodes.len(),
    } as u64;
    // Without a branch per element: whole blocks first, the element after.
    let rope_limit = |r: u32| if r & ROPE_INDIRECT == 0 { leaves } else { indirect_limit };
    let (leaf_lane, indirect_lane) = (lane(leaves), lane(indirect_limit));
    let bad_rope = move |&Rope(r): &Rope| {
        let (direct, k) = (r & ROPE_INDIRECT == 0, r & !ROPE_INDIRECT);
        (r != Rope::NONE.0) & ((direct & (k >= leaf_lane)) | (!direct & (k >= indirect_lane)))
    };
    let ropes: &[Rope] = p.ropes.as_flattened();
    if let Some(i) = first_where(ropes, |_, r| bad_rope(r)) {
        return Err(bad_index(SectionKind::ROPES, i, ropes[i].0 as u64, rope_limit(ropes[i].0)));
    }
    if let Some(i) = first_where(p.leaf_boxes, |_, b| !finite_box(b)) {
        let message = format!("the cell box {:?} is not finite and ordered", p.leaf_boxes[i]);
        return Err(FileError::value(data(SectionKind::LEAF_BOXES), i as u64, message));
    }
    Ok(prims)
}

/// Checks a uniform grid (`format/SPEC.md`, "What a reader checks"): one header,
/// one that the builder could have made (at least one cell per axis, one on a flat
/// axis, at most [`MAX_CELLS`], a finite ordered box, the cell size that
/// [`GridHeader::new`] computes); one cell start per cell and one more, from 0 to
/// the reference count, never decreasing; every reference below `prims`. Then
/// every cell's references are a range of the reference array, and the 3D-DDA's
/// cells and planes are those of a built grid.
fn check_grid(
    headers: &[GridHeader],
    cell_start: &[u32],
    refs: &[u32],
    prims: u64,
) -> Result<Option<GridHeader>, FileError> {
    let section = Section::Data(SectionKind::GRID_HEADER);
    let h = match headers {
        [] => return Ok(None),
        [h] => *h,
        _ => return Err(FileError::value(section, 1, format!("{} records, expected 1", headers.len()))),
    };
    let bad = |message: String| Err(FileError::value(section, 0, message));
    let res = h.resolution;
    if res.contains(&0) {
        return bad(format!("resolution {res:?}: every axis needs at least one cell"));
    }
    let cells = GridHeader::cell_count(res);
    if cells > MAX_CELLS as u64 {
        return bad(format!("resolution {res:?}: more than {MAX_CELLS} cells"));
    }
    if !finite_box(&PackedAabb { min: h.min, max: h.max }) {
        return bad(format!("the box {:?} .. {:?} is not finite and ordered", h.min, h.max));
    }
    let want = GridHeader::new(h.min, h.max, res).cell_size;
    for a in 0..3 {
        if h.min[a] == h.max[a] && res[a] != 1 {
            return bad(format!("axis {a} is flat and has {} cells; a flat axis has one", res[a]));
        }
        if !h.cell_size[a].is_finite() {
            return bad(format!("cell size {} on axis {a} is not finite", h.cell_size[a]));
        }
        if h.cell_size[a].to_bits() != want[a].to_bits() {
            return bad(format!(
                "cell size {} on axis {a}; the box and the resolution give {}",
                h.cell_size[a], want[a]
            ));
        }
    }
    let starts = Section::Data(SectionKind::GRID_CELL_STARTS);
    if cell_start.is_empty() {
        return Err(FileError::Missing { section: starts });
    }
    if cell_start.len() as u64 != cells + 1 {
        let message = format!("{} entries, the grid's {cells} cells need {}", cell_start.len(), cells + 1);
        return Err(FileError::value(starts, 0, message));
    }
    if cell_start[0] != 0 {
        return Err(FileError::value(
            starts,
            0,
            format!("the first cell starts at {}, not 0", cell_start[0]),
        ));
    }
    if let Some(i) = cell_start.windows(2).position(|w| w[1] < w[0]) {
        let message = format!("{} is below the entry before it, {}", cell_start[i + 1], cell_start[i]);
        return Err(FileError::value(starts, i as u64 + 1, message));
    }
    let end = cell_start[cells as usize];
    if end as usize != refs.len() {
        let message = format!("the cells end at reference {end}, the grid has {} references", refs.len());
        return Err(FileError::value(starts, cells, message));
    }
    if let Some(i) = first_at_least(refs, prims) {
        return Err(bad_index(SectionKind::GRID_CELL_REFS, i, refs[i] as u64, prims));
    }
    Ok(Some(h))
}

/// Checks the BSP nodes (`format/SPEC.md`, "Nodes") as [`check_tree`] does, the
/// two subtrees of a large tree in parallel; after a failure, once more in one
/// pass, for the first error in order.
fn check_nodes(nodes: &[Node], leaves: Leaves) -> Result<(), FileError> {
    const PARALLEL_ABOVE: usize = 1 << 15;
    fn valid(nodes: &[Node], range: Range<usize>, depth: usize, leaves: Leaves) -> bool {
        let (root, end) = (range.start, range.end);
        let node = &nodes[root];
        let above = node.index() as usize;
        // `node_ok` of an interior node, whatever its leaves point into.
        if end - root < PARALLEL_ABOVE
            || node.is_leaf()
            || depth >= MAX_DEPTH
            || !node_ok(root, node, end as u64, 0)
        {
            return check_tree(nodes, range, depth, leaves).is_ok();
        }
        let (below, above) = rayon::join(
            || valid(nodes, root + 1..above, depth + 1, leaves),
            || valid(nodes, above..end, depth + 1, leaves),
        );
        below & above
    }
    let all = 0..nodes.len();
    if nodes.is_empty() || valid(nodes, all.clone(), 0, leaves) {
        Ok(())
    } else {
        check_tree(nodes, all, 0, leaves)
    }
}

/// Checks that the nodes in `range` are one tree laid out depth first, its root
/// at `depth`: every node as [`node_fault`] checks it (indices below the range's
/// end); every interior node's second child right after its first child's
/// subtree; depth at most [`MAX_DEPTH`], the stack traversal's stack.
fn check_tree(
    nodes: &[Node],
    range: Range<usize>,
    mut depth: usize,
    leaves: Leaves,
) -> Result<(), FileError> {
    let kind = SectionKind::NODES;
    let n = range.end as u64;
    // The second children still to come, with their parent and depth; one entry per
    // ancestor of the current node, so never more than MAX_DEPTH.
    let mut pending = [(0u32, 0u32, 0u8); MAX_DEPTH];
    let mut top = 0;
    for (i, node) in range.clone().zip(&nodes[range]) {
        let fault = || Err(node_fault(kind, i, node, n, leaves).expect("a bad node"));
        if node.is_leaf() {
            if !leaves.holds(node) {
                return fault();
            }
            if top == 0 {
                if i as u64 + 1 != n {
                    let message =
                        format!("the tree ends here, {} nodes before the end of the array", n - i as u64 - 1);
                    return Err(FileError::value(Section::Data(kind), i as u64, message));
                }
                continue;
            }
            top -= 1;
            let (parent, above, d) = pending[top];
            if above as u64 != i as u64 + 1 {
                let message = format!(
                    "second child {above}: depth-first order puts it at {}, after its first child's subtree",
                    i + 1
                );
                return Err(FileError::value(Section::Data(kind), parent as u64, message));
            }
            depth = d as usize;
        } else {
            let above = node.index() as u64;
            if above >= n || above <= i as u64 + 1 || !node.split.is_finite() {
                return fault();
            }
            if depth >= MAX_DEPTH {
                let message = format!("deeper than {MAX_DEPTH}, the depth traversal supports");
                return Err(FileError::value(Section::Data(kind), i as u64, message));
            }
            pending[top] = (i as u32, above as u32, depth as u8 + 1);
            top += 1;
            depth += 1;
        }
    }
    if top != 0 {
        let (parent, above, _) = pending[top - 1];
        let message = format!("second child {above} is missing: the array ends at {n}");
        return Err(FileError::value(Section::Data(kind), parent as u64, message));
    }
    Ok(())
}

/// What every node of a node array must be, wherever it lies: a leaf index below
/// `leaves`; or a second child after the first child (node `i + 1`) and below
/// `n`, and a finite split. As one expression, without branches.
#[inline(always)]
fn node_ok(i: usize, node: &Node, n: u64, leaves: u64) -> bool {
    node_ok_lane(lane(i as u64 + 1), node, lane(n), lane(leaves))
}

/// [`node_ok`] in `u32` lanes, which vectorise: `next` is `lane(i + 1)`, the
/// bounds are `lane`s too. Exact, since a node's index has 30 bits.
#[inline(always)]
fn node_ok_lane(next: u32, node: &Node, n: u32, leaves: u32) -> bool {
    let (index, leaf) = (node.index(), node.is_leaf());
    (leaf & (index < leaves)) | (!leaf & (index > next) & (index < n) & node.split.is_finite())
}

/// A count or an index as a `u32` lane, saturated: comparisons of values below
/// `2^32 - 1` against it keep their result.
fn lane(v: u64) -> u32 {
    v.min(u32::MAX as u64) as u32
}

/// What the leaf nodes of a node array point into.
#[derive(Clone, Copy, Debug)]
enum Leaves {
    /// Leaf records, this many.
    Records(u64),
    /// The reference array, of this length: inline leaves hold a range of it.
    Inline { refs: u64 },
}

impl Leaves {
    /// Does the leaf node `leaf` point into them?
    fn holds(self, leaf: &Node) -> bool {
        match self {
            Leaves::Records(n) => (leaf.index() as u64) < n,
            Leaves::Inline { refs } => leaf.index() as u64 + leaf.inline_count() as u64 <= refs,
        }
    }
}

/// What is wrong with node `i` of a `kind` array, if anything: [`node_ok`]'s
/// checks, its leaves pointing into `leaves`.
fn node_fault(kind: SectionKind, i: usize, node: &Node, n: u64, leaves: Leaves) -> Option<FileError> {
    let index = node.index() as u64;
    let value = |message: String| Some(FileError::value(Section::Data(kind), i as u64, message));
    if node.is_leaf() {
        match leaves {
            _ if leaves.holds(node) => None,
            Leaves::Records(count) => Some(bad_index(kind, i, index, count)),
            Leaves::Inline { refs } => Some(bad_index(kind, i, index + node.inline_count() as u64, refs + 1)),
        }
    } else if index >= n {
        Some(bad_index(kind, i, index, n))
    } else if index <= i as u64 + 1 {
        value(format!("second child {index} does not come after the first child {}", i + 1))
    } else if !node.split.is_finite() {
        value(format!("split {}", node.split))
    } else {
        None
    }
}

/// A [`FileError::BadIndex`] in element `index` of a section.
fn bad_index(kind: SectionKind, index: usize, value: u64, limit: u64) -> FileError {
    FileError::BadIndex { section: Section::Data(kind), index: index as u64, value, limit }
}

/// Is the box finite, with `min <= max` on every axis?
fn finite_box(b: &PackedAabb) -> bool {
    (0..3).fold(true, |ok, a| ok & b.min[a].is_finite() & b.max[a].is_finite() & (b.min[a] <= b.max[a]))
}

/// The index of the first element `values[i]` for which `bad(lane(i + 1), element)`
/// holds, fast: blocks in parallel, each tested without a branch per element (in
/// vector lanes, where `bad` allows), then the element in the first bad block.
fn first_where<T: Sync>(values: &[T], bad: impl Fn(u32, &T) -> bool + Sync) -> Option<usize> {
    const BLOCK: usize = 1 << 12;
    // `lane(i + 1)` of a block's first element, saturated as a whole near 2^32,
    // where it only needs to exceed every 30-bit node index.
    let next = |b: usize| lane((b * BLOCK + 1) as u64).min(u32::MAX - BLOCK as u32);
    let any = |b: usize, c: &[T]| {
        let next = next(b);
        let mut any = false;
        for (k, v) in c.iter().enumerate() {
            any |= bad(next + k as u32, v);
        }
        any
    };
    let block = values.par_chunks(BLOCK).enumerate().position_first(|(b, c)| any(b, c))?;
    let i = (next(block)..).zip(&values[block * BLOCK..]).position(|(i, v)| bad(i, v))?;
    Some(block * BLOCK + i)
}

/// The first value not below `limit`.
fn first_at_least(values: &[u32], limit: u64) -> Option<usize> {
    let limit = u32::try_from(limit).ok()?;
    first_where(values, |_, &v| v >= limit)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::MAX_NODE_INDEX;

    #[test]
    fn first_where_finds_the_first_bad_element_across_blocks() {
        let values: Vec<u32> = (0..20_000).collect();
        assert_eq!(first_where(&values, |_, &v| v >= 4095 && v % 7 == 3), Some(4098));
        assert_eq!(first_where(&values, |_, &v| v == 19_999), Some(19_999));
        assert_eq!(first_where(&values, |_, _| false), None);
        // The lane handed in is i + 1.
        assert_eq!(first_where(&values, |next, &v| next != v + 1), None);
    }

    #[test]
    fn lanes_saturate_without_changing_a_comparison() {
        assert_eq!(lane(7), 7);
        assert_eq!(lane(u32::MAX as u64 + 5), u32::MAX);
        let values = [0u32, u32::MAX - 1, u32::MAX];
        assert_eq!(first_at_least(&values, u32::MAX as u64), Some(2));
        assert_eq!(first_at_least(&values, u32::MAX as u64 + 1), None);
        // An interior node whose second child is past the first, far along an array
        // longer than 2^32 nodes, and one whose first child would be at 2^32.
        let interior = Node::interior(0, 1.0, MAX_NODE_INDEX);
        assert!(node_ok(1 << 20, &interior, 1 << 34, 0));
        assert!(!node_ok(u32::MAX as usize, &interior, 1 << 34, 0));
        assert!(!node_ok(MAX_NODE_INDEX as usize - 1, &interior, 1 << 34, 0));
    }

    #[test]
    fn inline_ranges_are_summed_without_overflow() {
        let refs = Leaves::Inline { refs: MAX_NODE_INDEX as u64 + 10 };
        assert!(refs.holds(&Node::inline_leaf(MAX_NODE_INDEX, 10)));
        assert!(!refs.holds(&Node::inline_leaf(MAX_NODE_INDEX, 11)));
        assert!(!refs.holds(&Node::inline_leaf(MAX_NODE_INDEX, u32::MAX)));
        assert!(!refs.holds(&Node::inline_leaf(1, u32::MAX)));
        let fault = node_fault(SectionKind::NODES, 3, &Node::inline_leaf(1, u32::MAX), 8, refs);
        let limit = MAX_NODE_INDEX as u64 + 11;
        assert!(matches!(fault, Some(FileError::BadIndex { index: 3, value, limit: l, .. })
            if value == 1 + u32::MAX as u64 && l == limit));
    }
}
