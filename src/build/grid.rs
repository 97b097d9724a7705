//! The uniform grid (method G of Table 2): the scene box divided into equal cells,
//! each holding the primitives whose boxes overlap it, traversed by the 3D-DDA of
//! Amanatides and Woo ([`crate::trace::grid`]).
//!
//! Cells are closed: a box that ends on a cell plane is in the cells on both sides,
//! so a traversal that reaches a point of the ray through either cell finds every
//! primitive there. The resolution is given, or follows from a density K (about
//! K·N cells, as cubic as the box allows: "const · n^(1/3) per side"), or is the
//! density of least counted cost on sample rays ([`crate::method::GridChoice`]; the paper chose its
//! grids by measured time, section 6).

use super::Boxes;
use crate::aligned::AlignedVec;
use crate::geom::{Aabb, GeometryView};
use crate::layout::GridHeader;
use crate::view::GridView;

/// The most cells a grid may have.
pub const MAX_CELLS: usize = 1 << 27;

/// A built uniform grid: the packed arrays, owned.
#[derive(Clone, Debug, Default)]
pub struct Grid {
    /// Box, resolution and cell size.
    pub header: GridHeader,
    /// Where each cell's references start; one entry per cell and one more.
    pub cell_start: AlignedVec<u32>,
    /// Primitive references, each cell's sorted by primitive index.
    pub refs: AlignedVec<u32>,
}

/// How many cells a grid has.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Resolution {
    /// Cells per axis.
    Cells([u32; 3]),
    /// About `K · N` cells for `N` primitives, per axis in proportion to the
    /// scene box's extents.
    Density(f32),
}

/// Why a grid cannot be built.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum GridError {
    /// A resolution with a zero axis or too many cells.
    #[error("grid resolution {0:?}: each axis needs at least 1 cell and the grid at most {MAX_CELLS} cells")]
    Resolution([u32; 3]),
    /// A density that is not a positive finite number.
    #[error("grid density {0} is not a positive number")]
    Density(f32),
    /// More references than a `u32` index can address.
    #[error("the grid would hold {0} primitive references, more than 2^32 - 1")]
    TooManyReferences(u64),
    /// A box whose extent `f32` cannot hold on some axis.
    #[error("the primitives' box spans {0:e} .. {1:e} on an axis, wider than f32 can hold")]
    Extent(f32, f32),
    /// A search for the fastest density was given none to try.
    #[error("no grid density to try")]
    NoDensity,
}

impl Grid {
    /// The view that traversal reads, over `geometry` (the primitives it was built on).
    pub fn view<'a>(&'a self, geometry: GeometryView<'a>) -> GridView<'a> {
        GridView { header: self.header, cell_start: &self.cell_start, refs: &self.refs, geometry }
    }
}

/// The closed box of cell `c` of a grid.
pub fn cell_box(h: &GridHeader, c: [u32; 3]) -> Aabb {
    let lo = std::array::from_fn(|a| h.plane(a, c[a]));
    let hi = std::array::from_fn(|a| h.plane(a, c[a] + 1));
    Aabb::new(lo.into(), hi.into())
}

/// Builds the grid over `geometry`. Primitives whose box is not finite are left out.
pub fn build(geometry: &GeometryView<'_>, resolution: Resolution) -> Result<Grid, GridError> {
    let Boxes { boxes, prims, bounds } = Boxes::of(geometry);
    let res = match resolution {
        Resolution::Cells(r) => r,
        Resolution::Density(k) => density_resolution(&bounds, prims.len(), k)?,
    };
    if res.contains(&0) || GridHeader::cell_count(res) > MAX_CELLS as u64 {
        return Err(GridError::Resolution(res));
    }
    let (min, max) =
        if bounds.is_empty() { (glam::Vec3::ZERO, glam::Vec3::ZERO) } else { (bounds.min, bounds.max) };
    if let Some(a) = (0..3).find(|&a| !(max[a] - min[a]).is_finite()) {
        return Err(GridError::Extent(min[a], max[a]));
    }
    // A flat axis has one cell of size zero.
    let res: [u32; 3] = std::array::from_fn(|a| if max[a] > min[a] { res[a] } else { 1 });
    let header = GridHeader::new(min.to_array(), max.to_array(), res);
    let ranges: Vec<[(u32, u32); 3]> = prims
        .iter()
        .map(|&p| {
            let b = boxes[p as usize];
            std::array::from_fn(|a| header.cell_range(a, b.min[a], b.max[a]))
        })
        .collect();
    let mut counts = vec![0u32; header.cells() + 1];
    let mut total = 0u64;
    for r in &ranges {
        total += r.iter().map(|&(lo, hi)| (hi - lo + 1) as u64).product::<u64>();
        if total > u32::MAX as u64 {
            return Err(GridError::TooManyReferences(total));
        }
        each_cell(&header, r, |c| counts[c + 1] += 1);
    }
    for i in 1..counts.len() {
        counts[i] += counts[i - 1];
    }
    let mut fill = counts.clone();
    let mut refs = vec![0u32; total as usize];
    for (&p, r) in prims.iter().zip(&ranges) {
        each_cell(&header, r, |c| {
            refs[fill[c] as usize] = p;
            fill[c] += 1;
        });
    }
    Ok(Grid { header, cell_start: counts.into(), refs: refs.into() })
}

/// Calls `f` with the index of every cell of the block `r` (per axis, first and
/// last cell).
fn each_cell(h: &GridHeader, r: &[(u32, u32); 3], mut f: impl FnMut(usize)) {
    for k in r[2].0..=r[2].1 {
        for j in r[1].0..=r[1].1 {
            for i in r[0].0..=r[0].1 {
                f(h.cell_index([i, j, k]));
            }
        }
    }
}

/// The resolution of about `k · n` cells over `bounds`: `s · extent` cells per
/// axis, with `s` such that the product is `k · n`, over the axes on which the box
/// is not flat; at least 1 and in all at most [`MAX_CELLS`]. An axis too short
/// for one cell gets one, and `s` is found again over the others, so that a box
/// far longer on one axis than on the rest still gets about `k · n` cells.
pub fn density_resolution(bounds: &Aabb, n: usize, k: f32) -> Result<[u32; 3], GridError> {
    if !(k.is_finite() && k > 0.0) {
        return Err(GridError::Density(k));
    }
    // In `f64`: the extent of a finite `f32` box may overflow `f32`.
    let e: [f64; 3] = std::array::from_fn(|a| bounds.max[a] as f64 - bounds.min[a] as f64);
    let mut axes: Vec<usize> = (0..3).filter(|&a| e[a] > 0.0).collect();
    if axes.is_empty() || n == 0 {
        return Ok([1; 3]);
    }
    let cells = (k as f64 * n as f64).min(MAX_CELLS as f64);
    let mut res = [1u32; 3];
    while !axes.is_empty() {
        let volume: f64 = axes.iter().map(|&a| e[a]).product();
        let s = (cells / volume).powf(1.0 / axes.len() as f64);
        let wide = axes.iter().filter(|&&a| e[a] * s >= 1.0).count();
        if wide == axes.len() || wide == 0 {
            for &a in &axes {
                res[a] = (e[a] * s).round().clamp(1.0, MAX_CELLS as f64) as u32;
            }
            break;
        }
        axes.retain(|&a| e[a] * s >= 1.0);
    }
    // Rounding up on every axis may overshoot the bound; shrink the longest.
    while GridHeader::cell_count(res) > MAX_CELLS as u64 {
        let a = (0..3).max_by_key(|&a| res[a]).unwrap_or(0);
        res[a] = (res[a] / 2).max(1);
    }
    Ok(res)
}

/// The densities the fastest grid is chosen among: 1 to 32 cells per primitive.
pub const DENSITIES: [f32; 6] = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0];

/// A density for a grid built without measuring, in the middle of
/// [`DENSITIES`]: unlike a timed choice, it gives the same grid on every run.
pub const DEFAULT_DENSITY: f32 = 8.0;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::Sphere;
    use crate::scene::SceneBuilder;

    #[test]
    fn boxes_on_cell_planes_are_in_both_cells() {
        let mut b = SceneBuilder::default();
        b.sphere(Sphere { center: [1.0, 1.0, 1.0], radius: 1.0 }, 0);
        b.sphere(Sphere { center: [3.0, 1.0, 1.0], radius: 1.0 }, 0);
        let scene = b.finish("two");
        let grid = build(&scene.geometry.view(), Resolution::Cells([4, 1, 1])).unwrap();
        assert_eq!(grid.header.cell_size, [1.0, 2.0, 2.0]);
        let cells: Vec<&[u32]> = (0..4).map(|c| grid.view(scene.geometry.view()).cell_refs(c)).collect();
        assert_eq!(cells, [&[0][..], &[0, 1], &[0, 1], &[1]]);
    }

    #[test]
    fn density_follows_the_extents_and_flat_axes_get_one_cell() {
        let b = Aabb::new(glam::Vec3::ZERO, glam::Vec3::new(4.0, 2.0, 1.0));
        assert_eq!(density_resolution(&b, 8, 8.0).unwrap(), [8, 4, 2]);
        let flat = Aabb::new(glam::Vec3::ZERO, glam::Vec3::new(4.0, 1.0, 0.0));
        assert_eq!(density_resolution(&flat, 4, 4.0).unwrap(), [8, 2, 1]);
        assert!(density_resolution(&b, 8, 0.0).is_err());
        assert!(density_resolution(&b, 8, f32::NAN).is_err());
        let huge = density_resolution(&b, 1 << 30, 1e9).unwrap();
        assert!(GridHeader::cell_count(huge) <= MAX_CELLS as u64);
        // Far longer on y than on x: x gets one cell, y the rest (not 2^27).
        let long = Aabb::new(glam::Vec3::ZERO, glam::Vec3::new(4.0, 6.7e30, 0.0));
        assert_eq!(density_resolution(&long, 8, 8.0).unwrap(), [1, 64, 1]);
        let wide = Aabb::new(glam::Vec3::splat(-3e38), glam::Vec3::splat(3e38));
        assert_eq!(density_resolution(&wide, 8, 8.0).unwrap(), [4, 4, 4]);
        let needle = Aabb::new(glam::Vec3::ZERO, glam::Vec3::new(1e-3, 1e-3, 1e3));
        assert_eq!(density_resolution(&needle, 100, 10.0).unwrap(), [1, 1, 1000]);
    }

    #[test]
    fn a_box_wider_than_f32_holds_is_an_error() {
        let mut b = SceneBuilder::default();
        b.sphere(Sphere { center: [-2e38, 0.0, 0.0], radius: 1.0 }, 0);
        b.sphere(Sphere { center: [2e38, 0.0, 0.0], radius: 1.0 }, 0);
        let scene = b.finish("wide");
        assert!(matches!(
            build(&scene.geometry.view(), Resolution::Cells([2, 1, 1])),
            Err(GridError::Extent(..))
        ));
    }

    #[test]
    fn bad_resolutions_are_errors() {
        let scene = SceneBuilder::default().finish("empty");
        assert!(build(&scene.geometry.view(), Resolution::Cells([0, 1, 1])).is_err());
        assert!(build(&scene.geometry.view(), Resolution::Cells([1 << 10, 1 << 10, 1 << 10])).is_err());
        assert!(build(&scene.geometry.view(), Resolution::Cells([u32::MAX; 3])).is_err());
        assert_eq!(GridHeader::cell_count([u32::MAX; 3]), u64::MAX);
        let grid = build(&scene.geometry.view(), Resolution::Cells([3, 3, 3])).unwrap();
        assert_eq!(grid.header.resolution, [1, 1, 1]);
        assert_eq!((grid.cell_start.len(), grid.refs.len()), (2, 0));
    }
}
