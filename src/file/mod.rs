//! The versioned binary `.bsp` file: a tree with its ropes, a uniform grid, or
//! both, and their scene, as the packed arrays of [`crate::layout`] written as they
//! are, each on a 64-byte boundary.
//!
//! `format/SPEC.md` describes the file byte by byte. In short: a 64-byte
//! [`FileHeader`](crate::layout::FileHeader), a table of 40-byte [`SectionEntry`](crate::layout::SectionEntry)s, then the sections.
//! [`write()`] writes a file atomically; [`open`] maps one and checks, once and in
//! O(n), everything traversal relies on, so that a [`BspFile`] hands out a
//! [`BspView`](crate::view::BspView) and a [`GridView`](crate::view::GridView) over
//! the mapping with no copy; [`BspFile::verify`] also checks the CRC32C checksums.

mod open;
mod table;
mod validate;
mod write;

pub use open::{BspFile, open, open_regular};
pub use write::{Contents, resolve_links, to_bytes, write, write_atomically};

use crate::build::{CostModel, Termination, median::MedianOptions, sah::SahOptions};
use crate::layout::BuildRecord;
use std::fmt;
use std::path::PathBuf;

/// The first eight bytes of every `.bsp` file.
pub const MAGIC: [u8; 8] = *b"ROPEBSP\0";
/// The major version this crate reads and writes.
pub const VERSION_MAJOR: u16 = 1;
/// The newest minor version this crate writes: 1.1 adds the uniform grid, 1.2 rope
/// trees that share subtrees ([`FLAG_SHARED_SUBTREES`]), 1.3 the optional flag
/// [`FLAG_CLEANED`], 1.4 inline leaves ([`FLAG_INLINE_LEAVES`]), 1.5 the optional
/// triangle blocks ([`SectionKind::TRIANGLE_BLOCKS`]). A file is
/// written with the oldest minor version that holds what it uses: one that uses
/// none of these is a 1.0 file, byte for byte.
pub const VERSION_MINOR: u16 = 5;
/// The endianness mark, `0x0102_0304`: the bytes `04 03 02 01` in a little-endian file.
pub const ENDIAN_MARK: u32 = 0x0102_0304;
/// The header flags a reader must understand (the high 16 bits).
pub const REQUIRED_FLAGS: u32 = 0xffff_0000;
/// The required flag of 1.2: rope trees may share subtrees, a rope-tree node's
/// second child lying anywhere after its first child. A 1.0 or 1.1 reader, which
/// takes the rope trees as depth-first trees one after another, refuses the file.
pub const FLAG_SHARED_SUBTREES: u32 = 1 << 16;
/// The optional flag of 1.3: the structures were cleaned up (section 5), every
/// leaf's or grid cell's references cut to the primitives that meet its cell.
/// It says how the file was built and changes nothing a reader does.
pub const FLAG_CLEANED: u32 = 1;
/// The required flag of 1.4: the tree has no ropes and no leaf records, its leaf
/// nodes holding their ranges of references ([`crate::layout::Node::inline_leaf`]).
/// A reader before 1.4 would take those ranges for leaf indices.
pub const FLAG_INLINE_LEAVES: u32 = 1 << 17;
/// The required flags this reader knows.
pub const KNOWN_REQUIRED_FLAGS: u32 = FLAG_SHARED_SUBTREES | FLAG_INLINE_LEAVES;
/// The size of the header, where the section table starts.
pub const HEADER_LEN: usize = 64;
/// The size of one section-table entry.
pub const ENTRY_LEN: usize = 40;

/// What a section holds: its `kind` number in the section table (`format/SPEC.md`,
/// "Section kinds"). A reader skips a kind it does not know.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SectionKind(pub u32);

/// The one table of the section kinds this version reads, in the order it writes
/// them: the constant, its `kind` number, its name (as reports and
/// `format/SPEC.md` give it), and its element type. A new section is one line
/// here, its type in `layout`, and its row in `format/SPEC.md`.
macro_rules! section_kinds {
    ($($(#[$doc:meta])* $kind:ident = $number:literal, $name:literal, $element:ty;)*) => {
        impl SectionKind {
            $($(#[$doc])* pub const $kind: SectionKind = SectionKind($number);)*

            /// Every kind this version reads, in the order it writes them.
            pub const KNOWN: [SectionKind; [$($number),*].len()] = [$(Self::$kind),*];

            /// The section's name, as reports and `format/SPEC.md` give it.
            pub fn name(self) -> &'static str {
                match self {
                    $(Self::$kind => $name,)*
                    _ => "unknown",
                }
            }

            /// The element size of a kind this version reads.
            pub fn element_size(self) -> Option<usize> {
                match self {
                    $(Self::$kind => Some(std::mem::size_of::<$element>()),)*
                    _ => None,
                }
            }
        }
    };
}

section_kinds! {
    /// One [`crate::layout::TreeRecord`] (required).
    TREE = 1, "tree", crate::layout::TreeRecord;
    /// One [`BuildRecord`].
    BUILD = 36, "build record", BuildRecord;
    /// BSP nodes (at least one in a file with a tree).
    NODES = 2, "nodes", crate::layout::Node;
    /// Leaf records.
    LEAVES = 3, "leaves", crate::layout::Leaf;
    /// Primitive references (`u32`).
    REFS = 4, "references", u32;
    /// Six ropes per leaf.
    ROPES = 5, "ropes", crate::view::LeafRopes;
    /// The cell box of every leaf.
    LEAF_BOXES = 6, "leaf boxes", crate::layout::PackedAabb;
    /// Rope-tree nodes.
    ROPE_NODES = 7, "rope-tree nodes", crate::layout::Node;
    /// The references' triangles in blocks of eight lanes (1.5, optional).
    TRIANGLE_BLOCKS = 8, "triangle blocks", crate::layout::TriangleBlock;
    /// The uniform grid's [`GridHeader`](crate::layout::GridHeader) (one in a
    /// file with a grid).
    GRID_HEADER = 64, "grid header", crate::layout::GridHeader;
    /// Where each grid cell's references start (`u32`, the cell count plus one).
    GRID_CELL_STARTS = 65, "grid cell starts", u32;
    /// The grid cells' primitive references (`u32`).
    GRID_CELL_REFS = 66, "grid cell references", u32;
    /// Triangles.
    TRIANGLES = 16, "triangles", crate::layout::Triangle;
    /// Polygons.
    POLYGONS = 17, "polygons", crate::layout::Polygon;
    /// Polygon vertices (`[f32; 3]`).
    POLYGON_VERTICES = 18, "polygon vertices", [f32; 3];
    /// Spheres.
    SPHERES = 19, "spheres", crate::layout::Sphere;
    /// Cones.
    CONES = 20, "cones", crate::layout::Cone;
    /// The material index of every primitive (`u32`).
    MATERIAL_OF = 32, "material indices", u32;
    /// Materials.
    MATERIALS = 33, "materials", crate::layout::Material;
    /// Point lights.
    LIGHTS = 34, "lights", crate::layout::Light;
    /// The camera (at most one).
    CAMERA = 35, "camera", crate::layout::Camera;
}

impl SectionKind {
    /// Its place in [`SectionKind::KNOWN`], if this version reads it.
    fn slot(self) -> Option<usize> {
        Self::KNOWN.iter().position(|&k| k == self)
    }
}

/// Where in a file something is wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    /// The fixed header.
    Header,
    /// The section table.
    Table,
    /// A section.
    Data(SectionKind),
}

/// Where in `section` a bad value lies: a byte offset in the header and the
/// table, an element elsewhere.
fn place(section: &Section, index: &u64) -> String {
    match section {
        Section::Header | Section::Table => format!("byte {index}"),
        Section::Data(_) => format!("element {index}"),
    }
}

impl fmt::Display for Section {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Section::Header => write!(f, "header"),
            Section::Table => write!(f, "section table"),
            Section::Data(k) => write!(f, "{} section (kind {})", k.name(), k.0),
        }
    }
}

/// Why a file could not be written, opened or verified.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// Reading, writing or mapping the file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file does not start with [`MAGIC`].
    #[error("not a .bsp file: the first bytes are {found:02x?}, expected {MAGIC:02x?}")]
    Magic {
        /// The first eight bytes.
        found: [u8; 8],
    },
    /// This machine is big-endian; the format is little-endian only.
    #[error(".bsp files are little-endian and this machine is big-endian")]
    BigEndian,
    /// The endianness mark is not [`ENDIAN_MARK`] read little-endian.
    #[error("header: endianness mark {found:#010x}, expected {ENDIAN_MARK:#010x}")]
    Endian {
        /// The mark as read.
        found: u32,
    },
    /// A major version this reader does not know.
    #[error("format version {found}.x, this reader knows only {expected}.x")]
    Version {
        /// The major version read.
        expected: u16,
        /// The file's major version.
        found: u16,
    },
    /// A required-feature flag this reader does not know.
    #[error("header: flags {flags:#010x} require features this reader does not have")]
    Flags {
        /// The flags word.
        flags: u32,
    },
    /// Something ends past the end of the file.
    #[error("{section}: needs {needed} bytes, the file has {available}")]
    Truncated {
        /// What is cut off.
        section: Section,
        /// The bytes it needs (from the start of the file).
        needed: u64,
        /// The bytes there are.
        available: u64,
    },
    /// A section does not start on a 64-byte boundary.
    #[error("{section}: offset {offset} is not a multiple of 64")]
    Misaligned {
        /// The section.
        section: Section,
        /// Its byte offset.
        offset: u64,
    },
    /// A known section's element size is not the one this version defines.
    #[error("{section}: element size {found}, expected {expected}")]
    ElementSize {
        /// The section.
        section: Section,
        /// The size this version defines.
        expected: u64,
        /// The size in the table.
        found: u64,
    },
    /// A section that must be there is not.
    #[error("{section}: missing")]
    Missing {
        /// The section.
        section: Section,
    },
    /// A section kind appears twice.
    #[error("{section}: appears twice")]
    Duplicate {
        /// The section.
        section: Section,
    },
    /// The file holds neither a tree nor a grid.
    #[error(
        "the file holds neither a tree ({} missing) nor a grid ({} missing)",
        Section::Data(SectionKind::NODES),
        Section::Data(SectionKind::GRID_HEADER)
    )]
    NoStructure,
    /// An index that points outside the array it indexes, or not after its parent.
    #[error("{section}: element {index} holds {value}, which must be below {limit}")]
    BadIndex {
        /// The section of the element.
        section: Section,
        /// The element's index.
        index: u64,
        /// The value read.
        value: u64,
        /// The bound it breaks (exclusive).
        limit: u64,
    },
    /// A value that breaks a rule of the format other than an index bound.
    #[error("{section}: {}: {message}", place(.section, .index))]
    BadValue {
        /// The section.
        section: Section,
        /// The element (or byte offset, for the header and table).
        index: u64,
        /// What is wrong.
        message: String,
    },
    /// A checksum does not match the bytes.
    #[error("{section}: checksum {found:#010x}, the bytes give {computed:#010x}")]
    Checksum {
        /// The section whose bytes changed (the header covers the section table).
        section: Section,
        /// The checksum stored.
        found: u32,
        /// The checksum of the bytes.
        computed: u32,
    },
}

impl FileError {
    /// A [`FileError::BadValue`].
    fn value(section: Section, index: u64, message: impl Into<String>) -> FileError {
        FileError::BadValue { section, index, message: message.into() }
    }
}

impl BuildRecord {
    /// `method` of a SAH tree (method B).
    pub const SAH: u32 = 1;
    /// `method` of a spatial-median tree (method A).
    pub const MEDIAN: u32 = 2;
    /// `method` of a uniform grid (method G) in a file without a tree.
    pub const GRID: u32 = 3;
    /// `method` of a SAH tree built with perfect splits.
    pub const SAH_PERFECT_SPLITS: u32 = 4;

    /// The record of a SAH build over `primitives` primitives by `tool`
    /// (truncated to 15 bytes).
    pub fn sah(opts: &SahOptions, primitives: usize, tool: &str) -> BuildRecord {
        BuildRecord {
            method: if opts.perfect_splits { Self::SAH_PERFECT_SPLITS } else { Self::SAH },
            termination: match opts.termination {
                Termination::Paper => 1,
                Termination::Auto => 2,
            },
            cost_traversal: opts.cost.traversal,
            cost_intersection: opts.cost.intersection,
            cost_parent: opts.cost.parent,
            max_depth: opts.termination.max_depth(primitives) as u32,
            leaf_size: opts.termination.leaf_size() as u32,
            ..BuildRecord::of(primitives, tool)
        }
    }

    /// The record of a spatial-median build (Kaplan, method A) by `tool`; it has
    /// no cost model, and the paper's termination.
    pub fn median(opts: &MedianOptions, primitives: usize, tool: &str) -> BuildRecord {
        BuildRecord {
            method: Self::MEDIAN,
            termination: 1,
            max_depth: opts.max_depth as u32,
            leaf_size: opts.leaf_size as u32,
            ..BuildRecord::of(primitives, tool)
        }
    }

    /// The record of a uniform grid (method G, section 6) of `resolution` cells
    /// per axis, from `density` when it came from one, in a file without a tree.
    pub fn grid(resolution: [u32; 3], density: Option<f32>, primitives: usize, tool: &str) -> BuildRecord {
        BuildRecord { method: Self::GRID, ..BuildRecord::of(primitives, tool) }.with_grid(resolution, density)
    }

    /// This record with the grid's resolution and density added, for a file that
    /// holds a grid beside its tree.
    pub fn with_grid(self, resolution: [u32; 3], density: Option<f32>) -> BuildRecord {
        BuildRecord { grid_resolution: resolution, grid_density: density.unwrap_or(0.0), ..self }
    }

    /// A record with only the primitive count and the tool's name: at most 15
    /// bytes of it, cut at a character boundary, so that a zero byte ends it.
    fn of(primitives: usize, tool: &str) -> BuildRecord {
        let mut n = tool.len().min(15);
        while !tool.is_char_boundary(n) {
            n -= 1;
        }
        let mut name = [0u8; 16];
        name[..n].copy_from_slice(&tool.as_bytes()[..n]);
        BuildRecord { primitives: primitives.min(u32::MAX as usize) as u32, tool: name, ..Default::default() }
    }

    /// The cost model of formula 3 the builder used.
    pub fn cost(&self) -> CostModel {
        CostModel {
            traversal: self.cost_traversal,
            intersection: self.cost_intersection,
            parent: self.cost_parent,
        }
    }

    /// The method's name.
    pub fn method_name(&self) -> &'static str {
        match self.method {
            Self::SAH => "sah",
            Self::MEDIAN => "median",
            Self::GRID => "grid",
            Self::SAH_PERFECT_SPLITS => "sah-perfect-splits",
            _ => "unknown",
        }
    }

    /// The termination mode's name.
    pub fn termination_name(&self) -> &'static str {
        match self.termination {
            0 => "none",
            1 => "paper",
            2 => "auto",
            _ => "unknown",
        }
    }

    /// The grid's resolution and density (`None` when the cells were given), if
    /// the record describes a grid.
    pub fn grid_parameters(&self) -> Option<([u32; 3], Option<f32>)> {
        (self.grid_resolution != [0; 3])
            .then(|| (self.grid_resolution, (self.grid_density != 0.0).then_some(self.grid_density)))
    }

    /// The writing tool, up to its first zero byte (invalid UTF-8 replaced).
    pub fn tool_name(&self) -> String {
        let end = self.tool.iter().position(|&b| b == 0).unwrap_or(self.tool.len());
        String::from_utf8_lossy(&self.tool[..end]).into_owned()
    }
}
