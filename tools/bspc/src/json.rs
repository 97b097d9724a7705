//! The commands' `--json` output (`docs/json.md`): typed objects written by
//! serde_json, one object per line, a float that is not finite written `null`.

use ropebsp::build::stats::{CellStats, TreeStats};
use ropebsp::file::{BspFile, SectionKind};
use ropebsp::view::{GridView, RopeMode};
use serde::{Serialize, Serializer};

/// A float written as a JSON number when finite, as `null` when NaN or infinite.
#[derive(Clone, Copy, Debug)]
pub struct Num<T>(pub T);

impl Serialize for Num<f64> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.0.is_finite() { s.serialize_f64(self.0) } else { s.serialize_none() }
    }
}

impl Serialize for Num<f32> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.0.is_finite() { s.serialize_f32(self.0) } else { s.serialize_none() }
    }
}

/// A point or a vector of three floats.
pub fn num3(v: [f32; 3]) -> [Num<f32>; 3] {
    v.map(Num)
}

/// Writes named values as one JSON object, in their order.
pub fn pairs<S: Serializer, K: Serialize, V: Serialize>(v: &[(K, V)], s: S) -> Result<S::Ok, S::Error> {
    s.collect_map(v.iter().map(|(k, v)| (k, v)))
}

/// A rope mode's name: none, ropes or trees.
pub fn rope_mode(m: RopeMode) -> String {
    format!("{m:?}").to_lowercase()
}

/// Prints `value` as one line of JSON.
pub fn print(value: &impl Serialize) -> Result<(), serde_json::Error> {
    println!("{}", serde_json::to_string(value)?);
    Ok(())
}

/// A tree's numbers.
#[derive(Serialize)]
pub struct Tree {
    nodes: usize,
    interior: usize,
    leaves: usize,
    empty_leaves: usize,
    empty_volume: Num<f64>,
    depth: usize,
    references: usize,
    references_per_primitive: Num<f64>,
    sah_cost: Num<f64>,
    neighbours_per_face: Option<Num<f64>>,
    rope_tree_interior: usize,
    rope_tree_per_interior_node: Num<f64>,
}

impl From<&TreeStats> for Tree {
    fn from(s: &TreeStats) -> Tree {
        Tree {
            nodes: s.nodes,
            interior: s.nodes - s.leaves,
            leaves: s.leaves,
            empty_leaves: s.empty_leaves,
            empty_volume: Num(s.empty_volume),
            depth: s.depth,
            references: s.refs,
            references_per_primitive: Num(s.refs_per_primitive()),
            sah_cost: Num(s.sah_cost),
            neighbours_per_face: s.neighbours().map(Num),
            rope_tree_interior: s.rope_tree_interior,
            rope_tree_per_interior_node: Num(s.rope_tree_ratio()),
        }
    }
}

/// A uniform grid's header and numbers.
#[derive(Serialize)]
pub struct Grid {
    resolution: [u32; 3],
    min: [Num<f32>; 3],
    max: [Num<f32>; 3],
    cell_size: [Num<f32>; 3],
    cells: usize,
    empty_cells: usize,
    empty_percent: Num<f64>,
    references: usize,
    references_per_primitive: Num<f64>,
    primitives_per_full_cell: Num<f64>,
}

impl Grid {
    pub fn of(g: &GridView<'_>) -> Grid {
        let h = g.header;
        let s = CellStats::of_grid(g);
        Grid {
            resolution: h.resolution,
            min: num3(h.min),
            max: num3(h.max),
            cell_size: num3(h.cell_size),
            cells: s.cells,
            empty_cells: s.empty_cells,
            empty_percent: Num(s.retnc()),
            references: s.refs,
            references_per_primitive: Num(s.refs as f64 / s.primitives.max(1) as f64),
            primitives_per_full_cell: Num(s.naoifc()),
        }
    }
}

/// One entry of a file's section table.
#[derive(Serialize)]
pub struct Section {
    kind: u32,
    name: &'static str,
    count: u64,
    offset: u64,
    bytes: u64,
}

impl Section {
    /// The section table of `f`.
    pub fn all(f: &BspFile) -> Vec<Section> {
        f.sections()
            .map(|e| Section {
                kind: e.kind,
                name: SectionKind(e.kind).name(),
                count: e.count,
                offset: e.offset,
                bytes: e.length,
            })
            .collect()
    }
}
