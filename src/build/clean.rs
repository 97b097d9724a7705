//! Cleaning up (section 5): a structure built on bounding boxes references a
//! primitive in every cell its box overlaps; cleaning removes it from each cell
//! (BSP leaf or grid cell, as a closed box) that the primitive itself does not
//! meet, by the exact tests of [`crate::geom::overlap`]. The shape stays: only the
//! leaves' ranges (or cell starts) and the reference array are rebuilt, compactly.

use super::Bsp;
use super::grid::{Grid, cell_box};
use super::sah::halves;
use crate::geom::{Aabb, GeometryView, overlap::overlaps};
use crate::layout::Leaf;
use rayon::prelude::*;

/// Removes from every leaf of `bsp` the primitives that do not meet its cell;
/// returns the number of references removed. Ropes stay valid.
pub fn clean_bsp(bsp: &mut Bsp, geometry: &GeometryView<'_>) -> usize {
    bsp.index_leaves();
    let mut cells = vec![Aabb::EMPTY; bsp.leaves.len()];
    let mut todo = vec![(0u32, Aabb::from(bsp.bounds))];
    while let Some((i, cell)) = todo.pop() {
        let Some(&n) = bsp.nodes.get(i as usize) else { continue };
        if n.is_leaf() {
            if let Some(c) = cells.get_mut(n.index() as usize) {
                *c = cell;
            }
        } else {
            let (b, a) = halves(cell, n.axis(), n.split);
            todo.push((n.index(), a));
            todo.push((i + 1, b));
        }
    }
    let kept: Vec<Vec<u32>> = bsp
        .leaves
        .par_iter()
        .zip(cells.par_iter())
        .map(|(l, cell)| {
            let refs = &bsp.refs[l.first as usize..][..l.count as usize];
            refs.iter().copied().filter(|&p| overlaps(geometry, p, cell)).collect()
        })
        .collect();
    let before = bsp.refs.len();
    let mut refs = Vec::with_capacity(before);
    let leaves: Vec<Leaf> = kept
        .into_iter()
        .map(|k| {
            let leaf = Leaf { first: refs.len() as u32, count: k.len() as u32 };
            refs.extend(k);
            leaf
        })
        .collect();
    bsp.leaves = leaves.into();
    bsp.refs = refs.into();
    bsp.inline_leaves();
    before - bsp.refs.len()
}

/// Removes from every cell of `grid` the primitives that do not meet it; returns
/// the number of references removed.
pub fn clean_grid(grid: &mut Grid, geometry: &GeometryView<'_>) -> usize {
    let h = grid.header;
    let [nx, ny, _] = h.resolution;
    let kept: Vec<Vec<u32>> = (0..h.cells())
        .into_par_iter()
        .map(|c| {
            let (i, j, k) = (c as u32 % nx, (c as u32 / nx) % ny, c as u32 / (nx * ny));
            let cell = cell_box(&h, [i, j, k]);
            let refs = &grid.refs[grid.cell_start[c] as usize..grid.cell_start[c + 1] as usize];
            refs.iter().copied().filter(|&p| overlaps(geometry, p, &cell)).collect()
        })
        .collect();
    let before = grid.refs.len();
    let mut refs = Vec::with_capacity(before);
    let mut start = Vec::with_capacity(kept.len() + 1);
    start.push(0u32);
    for k in kept {
        refs.extend(k);
        start.push(refs.len() as u32);
    }
    grid.cell_start = start.into();
    grid.refs = refs.into();
    before - grid.refs.len()
}
