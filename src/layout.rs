//! The packed `#[repr(C)]` types: the one place the binary layout is defined.
//!
//! Every type here is plain old data (`bytemuck::Pod` and zerocopy's `FromBytes`,
//! `IntoBytes`, `KnownLayout`, `Immutable`), so arrays of them can be written to a
//! file as they are and traversed in place from a memory mapping. `format/SPEC.md`
//! describes the same types byte by byte; a test holds the two together.

use bytemuck::{Pod, Zeroable};
use zerocopy::{FromBytes, Immutable, IntoBytes, KnownLayout};

/// Derives for a packed type.
macro_rules! packed {
    ($(#[$m:meta])* pub struct $name:ident { $($(#[$fm:meta])* pub $f:ident : $t:ty),* $(,)? }) => {
        $(#[$m])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable, FromBytes, IntoBytes, KnownLayout, Immutable)]
        pub struct $name { $($(#[$fm])* pub $f: $t),* }
    };
}

/// The low two bits of [`Node::bits`] that mark a leaf (0, 1, 2 are the split axes).
pub const LEAF_TAG: u32 = 3;

packed! {
    /// A node of a BSP tree or of a rope tree: 8 bytes, after pbrt's `KdAccelNode`.
    ///
    /// An interior node splits its cell by the plane `x[axis] = split`. Its first child
    /// (the half below the plane) is the next node in the array; `bits >> 2` is the
    /// index of its second child (the half above). A leaf has `bits & 3 == 3` and
    /// `bits >> 2` is its leaf index (into [`Leaf`], the ropes and the leaf boxes);
    /// its `split` is zero. In a tree without ropes whose leaves are inline
    /// ([`Node::inline_leaf`]) a leaf holds its references' range itself instead.
    pub struct Node {
        /// The splitting plane's coordinate on `axis` (interior nodes).
        pub split: f32,
        /// Axis (0, 1, 2) or [`LEAF_TAG`] in the low two bits; a child or leaf index above.
        pub bits: u32,
    }
}

/// The deepest tree any builder makes and any reader accepts: a format limit, the
/// size of the traversal stacks.
pub const MAX_DEPTH: usize = 60;

/// The largest index a [`Node`] can hold (30 bits).
pub const MAX_NODE_INDEX: u32 = (1 << 30) - 1;

impl TriangleBlock {
    /// Lane `i`: `v0`, `e1`, `e2`.
    pub fn lane(&self, i: usize) -> [[f32; 3]; 3] {
        [self.v0, self.e1, self.e2].map(|a| a.map(|axis| axis[i]))
    }

    /// Sets lane `i` to `v0`, `e1`, `e2`.
    pub fn set_lane(&mut self, i: usize, lane: [[f32; 3]; 3]) {
        for (array, value) in [&mut self.v0, &mut self.e1, &mut self.e2].into_iter().zip(lane) {
            for (axis, x) in array.iter_mut().zip(value) {
                axis[i] = x;
            }
        }
    }
}

impl Node {
    /// An interior node splitting on `axis` at `split`, whose second child is `above`.
    pub fn interior(axis: usize, split: f32, above: u32) -> Node {
        debug_assert!(axis < 3 && above <= MAX_NODE_INDEX);
        Node { split, bits: (above << 2) | axis as u32 }
    }

    /// A leaf with leaf index `leaf`.
    pub fn leaf(leaf: u32) -> Node {
        debug_assert!(leaf <= MAX_NODE_INDEX);
        Node { split: 0.0, bits: (leaf << 2) | LEAF_TAG }
    }

    /// A leaf that holds its range of the reference array itself, `first ..
    /// first + count`: `first` in `bits >> 2`, `count` in the bits of `split`. The
    /// leaves of a tree without ropes, which needs no leaf records.
    pub fn inline_leaf(first: u32, count: u32) -> Node {
        debug_assert!(first <= MAX_NODE_INDEX);
        Node { split: f32::from_bits(count), bits: (first << 2) | LEAF_TAG }
    }

    /// The reference count of an inline leaf ([`Node::inline_leaf`]); its first
    /// reference is [`Node::index`].
    #[inline(always)]
    pub fn inline_count(self) -> u32 {
        self.split.to_bits()
    }

    /// Is this node a leaf?
    #[inline(always)]
    pub fn is_leaf(self) -> bool {
        self.bits & 3 == LEAF_TAG
    }

    /// The split axis of an interior node.
    #[inline(always)]
    pub fn axis(self) -> usize {
        (self.bits & 3) as usize
    }

    /// The second child of an interior node, or the leaf index of a leaf.
    #[inline(always)]
    pub fn index(self) -> u32 {
        self.bits >> 2
    }
}

packed! {
    /// A BSP leaf: the range `first .. first + count` of the primitive-reference array.
    pub struct Leaf {
        /// First primitive reference.
        pub first: u32,
        /// Number of primitive references.
        pub count: u32,
    }
}

packed! {
    /// An axis-aligned box as stored: a leaf cell or the scene box.
    pub struct PackedAabb {
        /// Minimum corner.
        pub min: [f32; 3],
        /// Maximum corner.
        pub max: [f32; 3],
    }
}

packed! {
    /// The header of a uniform grid (method G): its box, its resolution and the
    /// size of a cell. Cell `(i, j, k)` has index `i + nx (j + ny k)`; on axis `a`
    /// its lower plane is `min[a] + i · cell_size[a]` (the grid's `max[a]` for
    /// `i = resolution[a]`), computed so in every builder and traversal.
    pub struct GridHeader {
        /// Minimum corner of the grid's box.
        pub min: [f32; 3],
        /// Maximum corner of the grid's box.
        pub max: [f32; 3],
        /// Cells per axis (at least 1).
        pub resolution: [u32; 3],
        /// Side lengths of a cell: `(max − min) / resolution` (zero on a flat axis).
        pub cell_size: [f32; 3],
    }
}

impl GridHeader {
    /// The header of a grid over the box `min ..= max` with `resolution` cells per
    /// axis: its cell size is `(max − min) / resolution`, computed here for the
    /// builder and for `file::open`, which refuses any other.
    pub fn new(min: [f32; 3], max: [f32; 3], resolution: [u32; 3]) -> GridHeader {
        let cell_size = std::array::from_fn(|a| (max[a] - min[a]) / resolution[a] as f32);
        GridHeader { min, max, resolution, cell_size }
    }

    /// The number of cells of a resolution, `u64::MAX` if more (any three `u32`s).
    pub fn cell_count(resolution: [u32; 3]) -> u64 {
        resolution.iter().try_fold(1u64, |cells, &n| cells.checked_mul(n as u64)).unwrap_or(u64::MAX)
    }

    /// The number of cells (which the builder and `file::open` bound).
    pub fn cells(&self) -> usize {
        GridHeader::cell_count(self.resolution) as usize
    }

    /// The lower plane of cell `i` on `axis` (the upper plane of cell `i − 1`).
    #[inline(always)]
    pub fn plane(&self, axis: usize, i: u32) -> f32 {
        if i >= self.resolution[axis] {
            self.max[axis]
        } else {
            self.min[axis] + i as f32 * self.cell_size[axis]
        }
    }

    /// The index of cell `(i, j, k)`.
    #[inline(always)]
    pub fn cell_index(&self, c: [u32; 3]) -> usize {
        let [nx, ny, _] = self.resolution.map(|n| n as usize);
        c[0] as usize + nx * (c[1] as usize + ny * c[2] as usize)
    }

    /// The cells that hold the interval `[lo, hi]` on `axis`, as closed cells: the
    /// first whose upper plane is at or above `lo`, the last whose lower plane is
    /// at or below `hi` (clamped to the grid).
    #[inline]
    pub fn cell_range(&self, axis: usize, lo: f32, hi: f32) -> (u32, u32) {
        let n = self.resolution[axis];
        let guess = |x: f32| {
            let size = self.cell_size[axis];
            let g = if size > 0.0 { ((x - self.min[axis]) / size).floor() } else { 0.0 };
            // NaN and out-of-range guesses clamp (`as` saturates, NaN to 0).
            (g.max(0.0) as u32).min(n.saturating_sub(1))
        };
        let mut first = guess(lo);
        while first > 0 && self.plane(axis, first) >= lo {
            first -= 1;
        }
        while first + 1 < n && self.plane(axis, first + 1) < lo {
            first += 1;
        }
        let mut last = guess(hi);
        while last + 1 < n && self.plane(axis, last + 1) <= hi {
            last += 1;
        }
        while last > 0 && self.plane(axis, last) > hi {
            last -= 1;
        }
        (first, last)
    }
}

/// A rope (section 3): the link from a leaf face to the neighbour node.
///
/// [`Rope::NONE`] marks a face on the scene boundary. Otherwise the top bit tells a
/// direct rope ("leaf k") from an indirect one ("node k": an interior BSP node for
/// plain ropes, the root of a rope tree for rope trees).
#[repr(transparent)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable, FromBytes, IntoBytes, KnownLayout, Immutable)]
pub struct Rope(pub u32);

/// The top bit of an indirect [`Rope`].
pub const ROPE_INDIRECT: u32 = 1 << 31;

impl Rope {
    /// No neighbour: the face lies on the scene boundary.
    pub const NONE: Rope = Rope(u32::MAX);

    /// A direct rope to leaf `k`.
    pub fn leaf(k: u32) -> Rope {
        debug_assert!(k < ROPE_INDIRECT);
        Rope(k)
    }

    /// An indirect rope to node `k` (a BSP node, or a rope-tree root).
    pub fn node(k: u32) -> Rope {
        debug_assert!(k < ROPE_INDIRECT - 1);
        Rope(ROPE_INDIRECT | k)
    }
}

/// A leaf face: `2 * axis` is the face at the box minimum on `axis`, `2 * axis + 1`
/// the face at the maximum. Ropes are stored per leaf in this order.
pub type LeafFace = usize;

packed! {
    /// A triangle, by its three vertices.
    pub struct Triangle {
        /// The vertices, in the order read (counter-clockwise seen from the front).
        pub v: [[f32; 3]; 3],
    }
}

/// The lanes of a [`TriangleBlock`].
pub const LANES: usize = 8;

packed! {
    /// Eight triangles of the references in structure-of-arrays form, for testing a
    /// leaf's triangles in SIMD lanes: lane `i` of block `b` is reference `8b + i`.
    /// For a reference to triangle `(a, b, c)` the lane holds `v0 = a`, `e1 = b − a`
    /// and `e2 = c − a`, computed in `f32` as the scalar test computes them; every
    /// other lane (a reference to another kind, or past the last) is zero. 288 bytes.
    pub struct TriangleBlock {
        /// The first vertex: x, y, z, each by lane.
        pub v0: [[f32; LANES]; 3],
        /// The first edge, `v1 − v0`.
        pub e1: [[f32; LANES]; 3],
        /// The second edge, `v2 − v0`.
        pub e2: [[f32; LANES]; 3],
    }
}

packed! {
    /// A planar polygon with any number of vertices, convex or concave.
    ///
    /// Its vertices are `count` consecutive entries of the polygon-vertex array from
    /// `first`; its plane is `normal · x = offset`.
    pub struct Polygon {
        /// Unit normal (from the first three vertices, which face the front).
        pub normal: [f32; 3],
        /// Plane offset: `normal · v` for any vertex `v`.
        pub offset: f32,
        /// First vertex in the polygon-vertex array.
        pub first: u32,
        /// Number of vertices (at least 3).
        pub count: u32,
    }
}

packed! {
    /// A sphere.
    pub struct Sphere {
        /// Centre.
        pub center: [f32; 3],
        /// Radius (positive).
        pub radius: f32,
    }
}

packed! {
    /// An open truncated cone or cylinder (NFF `c`): no end caps.
    pub struct Cone {
        /// Centre of the base circle.
        pub base: [f32; 3],
        /// Radius of the base circle.
        pub base_radius: f32,
        /// Centre of the apex circle.
        pub apex: [f32; 3],
        /// Radius of the apex circle.
        pub apex_radius: f32,
    }
}

packed! {
    /// A surface (NFF `f`): colour, diffuse and specular coefficients, Phong
    /// exponent, transmittance and index of refraction.
    pub struct Material {
        /// Colour, 0 to 1 per channel.
        pub color: [f32; 3],
        /// Diffuse coefficient Kd.
        pub kd: f32,
        /// Specular coefficient Ks.
        pub ks: f32,
        /// Phong exponent.
        pub shine: f32,
        /// Transmittance T.
        pub transmittance: f32,
        /// Index of refraction.
        pub ior: f32,
    }
}

packed! {
    /// A positional point light.
    pub struct Light {
        /// Position.
        pub position: [f32; 3],
        /// Colour (1, 1, 1 when the scene gives none).
        pub color: [f32; 3],
    }
}

packed! {
    /// The NFF view: eye, look-at point, up vector, full field of view in degrees,
    /// image resolution.
    pub struct Camera {
        /// Eye position.
        pub from: [f32; 3],
        /// Look-at point (the image centre).
        pub at: [f32; 3],
        /// Up direction (not necessarily unit or perpendicular to the view).
        pub up: [f32; 3],
        /// Full field of view, degrees, the same horizontally and vertically.
        pub angle: f32,
        /// Image width and height in pixels.
        pub resolution: [u32; 2],
    }
}

packed! {
    /// The fixed 64-byte header at the start of a `.bsp` file (`format/SPEC.md`, "Header").
    pub struct FileHeader {
        /// `b"ROPEBSP\0"`.
        pub magic: [u8; 8],
        /// Major version: a reader refuses a major version it does not know.
        pub major: u16,
        /// Minor version: a reader reads any minor version of a major it knows.
        pub minor: u16,
        /// `0x0102_0304`, so a file written in the other byte order is told apart.
        pub endian: u32,
        /// Low 16 bits: optional features (ignored when unknown); high 16 bits:
        /// required features (a reader refuses a file with one it does not know).
        pub flags: u32,
        /// Entries in the section table that follows the header.
        pub section_count: u32,
        /// The length of the whole file in bytes.
        pub file_length: u64,
        /// CRC32C of the header (with this field zero) followed by the section table.
        pub header_crc: u32,
        /// Zero.
        pub reserved: [u8; 28],
    }
}

packed! {
    /// One entry of the section table (`format/SPEC.md`, "Section table"): 40 bytes.
    pub struct SectionEntry {
        /// What the section holds (`file::SectionKind`).
        pub kind: u32,
        /// The size of one element in bytes.
        pub element_size: u32,
        /// The number of elements.
        pub count: u64,
        /// Byte offset from the start of the file, a multiple of 64.
        pub offset: u64,
        /// Byte length: `count * element_size`.
        pub length: u64,
        /// CRC32C of the section's bytes.
        pub checksum: u32,
        /// Zero.
        pub reserved: u32,
    }
}

packed! {
    /// The tree record (`format/SPEC.md`, section kind 1), in every file: what the
    /// arrays alone do not say. A file without a tree has rope mode 0 and the
    /// grid's box here.
    pub struct TreeRecord {
        /// The box of the root cell (of the grid, in a file without a tree).
        pub bounds: PackedAabb,
        /// What indirect ropes point to: 0 no ropes, 1 BSP nodes, 2 rope-tree roots.
        pub rope_mode: u32,
        /// The scene's background colour.
        pub background: [f32; 3],
    }
}

packed! {
    /// How the file's tree or grid was built (`format/SPEC.md`, section kind 36).
    /// It holds no time or date, so that the same input always gives the same file.
    pub struct BuildRecord {
        /// 1: surface-area heuristic (method B); 2: spatial median (method A);
        /// 3: uniform grid (method G), in a file without a tree; 4: surface-area
        /// heuristic with perfect splits.
        pub method: u32,
        /// 1: the paper's termination; 2: automatic.
        pub termination: u32,
        /// `T_T` of formula 3.
        pub cost_traversal: f32,
        /// `T_i` of formula 3.
        pub cost_intersection: f32,
        /// `T_P` of formula 3.
        pub cost_parent: f32,
        /// The depth bound the builder used.
        pub max_depth: u32,
        /// The primitives the tree was built over.
        pub primitives: u32,
        /// The largest primitive count that always made a leaf.
        pub leaf_size: u32,
        /// The name and version of the writing tool, UTF-8, at most 15 bytes,
        /// zero-padded.
        pub tool: [u8; 16],
        /// The grid's cells per axis; zero without a grid.
        pub grid_resolution: [u32; 3],
        /// The density K the grid's resolution came from (about K · N cells),
        /// given or chosen as the fastest; zero when the cells were given.
        pub grid_density: f32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn node_packs_axis_and_index() {
        let n = Node::interior(2, 1.5, 12345);
        assert!(!n.is_leaf());
        assert_eq!((n.axis(), n.index(), n.split), (2, 12345, 1.5));
        let l = Node::leaf(MAX_NODE_INDEX);
        assert!(l.is_leaf());
        assert_eq!(l.index(), MAX_NODE_INDEX);
    }

    #[test]
    fn sizes_are_fixed() {
        use std::mem::size_of;
        assert_eq!(size_of::<Node>(), 8);
        assert_eq!(size_of::<Leaf>(), 8);
        assert_eq!(size_of::<Rope>(), 4);
        assert_eq!(size_of::<PackedAabb>(), 24);
        assert_eq!(size_of::<Triangle>(), 36);
        assert_eq!(size_of::<TriangleBlock>(), 288);
        assert_eq!(size_of::<Polygon>(), 24);
        assert_eq!(size_of::<Sphere>(), 16);
        assert_eq!(size_of::<Cone>(), 32);
        assert_eq!(size_of::<Material>(), 32);
        assert_eq!(size_of::<Light>(), 24);
        assert_eq!(size_of::<Camera>(), 48);
        assert_eq!(size_of::<FileHeader>(), 64);
        assert_eq!(size_of::<SectionEntry>(), 40);
        assert_eq!(size_of::<TreeRecord>(), 40);
        assert_eq!(size_of::<BuildRecord>(), 64);
        assert_eq!(size_of::<GridHeader>(), 48);
    }
}
