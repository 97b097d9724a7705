//! Opening a `.bsp` file: map it, check it once (`format/SPEC.md`, "What a reader
//! checks"), then hand out views over the mapped bytes with no copy.

use super::{
    ENDIAN_MARK, ENTRY_LEN, FLAG_INLINE_LEAVES, FileError, HEADER_LEN, KNOWN_REQUIRED_FLAGS, MAGIC,
    REQUIRED_FLAGS, Section, SectionKind, VERSION_MAJOR,
};
use crate::aligned::{ALIGN, AlignedVec};
use crate::build::MAX_DEPTH;
use crate::build::grid::MAX_CELLS;
use crate::geom::{Aabb, Geometry, GeometryView};
use crate::layout::{
    BuildRecord, Camera, FileHeader, GridHeader, Leaf, Light, Material, Node, PackedAabb, ROPE_INDIRECT,
    Rope, SectionEntry, TreeRecord,
};
use crate::scene::Scene;
use crate::view::{BspView, GridView, LeafRopes, RopeMode};
use memmap2::Mmap;
use rayon::prelude::*;
use std::fs::{File, OpenOptions};
use std::io;
use std::ops::Range;
use std::path::Path;
use zerocopy::{FromBytes, Immutable, KnownLayout};

/// The bytes of an opened file: a read-only mapping, or an aligned copy.
enum Bytes {
    Mapped(Mmap),
    Owned(AlignedVec<u8>),
}

impl Bytes {
    fn get(&self) -> &[u8] {
        match self {
            Bytes::Mapped(m) => m,
            Bytes::Owned(v) => v,
        }
    }
}

/// The byte range of each known section, by its place in [`SectionKind::KNOWN`].
type Ranges = [Option<Range<usize>>; SectionKind::KNOWN.len()];

/// An opened `.bsp` file whose structure has been checked: every view it hands out
/// borrows its bytes, and no traversal over them can read out of bounds, panic or
/// loop. It holds a tree ([`BspFile::tree`]), a grid ([`BspFile::grid`]) or both.
pub struct BspFile {
    bytes: Bytes,
    header: FileHeader,
    ranges: Ranges,
    tree: TreeRecord,
    checked: Checked,
}

/// Opens `path` for reading without waiting (`O_NONBLOCK`, so that a FIFO with
/// no writer does not block) and checks through the open descriptor that it is a
/// regular file, refusing a folder, a FIFO, a device or a socket at once; returns
/// the file and its length.
pub fn open_regular(path: &Path) -> io::Result<(File, u64)> {
    let mut options = OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    let meta = file.metadata()?;
    if meta.is_dir() {
        return Err(io::ErrorKind::IsADirectory.into());
    }
    if !meta.is_file() {
        let kind = special_kind(&meta.file_type());
        return Err(io::Error::new(io::ErrorKind::InvalidInput, format!("not a regular file ({kind})")));
    }
    Ok((file, meta.len()))
}

/// What kind of special file `t` is, in words.
fn special_kind(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a FIFO";
        } else if t.is_char_device() || t.is_block_device() {
            return "a device";
        } else if t.is_socket() {
            return "a socket";
        }
    }
    let _ = t;
    "a special file"
}

/// Maps the file at `path` and checks its structure (not its checksums: see
/// [`BspFile::verify`]). Takes O(n) time and no memory proportional to the file.
/// A FIFO, a device or a folder is refused at once ([`open_regular`]).
///
/// The file must not be changed by anyone while it is mapped: the checks hold for
/// the bytes as they were when it was opened, and a file truncated in place while
/// mapped kills the process with `SIGBUS` on its next read. Replace a file by
/// writing a new one and renaming it over the old, as [`super::write`] does.
pub fn open(path: impl AsRef<Path>) -> Result<BspFile, FileError> {
    let path = path.as_ref();
    let io = |source| FileError::Io { path: path.to_path_buf(), source };
    let (file, len) = open_regular(path).map_err(io)?;
    if len < HEADER_LEN as u64 {
        return Err(FileError::Truncated {
            section: Section::Header,
            needed: HEADER_LEN as u64,
            available: len,
        });
    }
    // SAFETY: the mapping is read-only and private to this process; as documented
    // above (and in `format/SPEC.md`), the file must not be modified while mapped.
    let map = unsafe { Mmap::map(&file) }.map_err(io)?;
    BspFile::new(Bytes::Mapped(map))
}

impl BspFile {
    /// Checks the file held in `bytes`, copied into 64-byte aligned memory.
    pub fn from_bytes(bytes: &[u8]) -> Result<BspFile, FileError> {
        BspFile::new(Bytes::Owned(AlignedVec::from(bytes)))
    }

    fn new(bytes: Bytes) -> Result<BspFile, FileError> {
        if cfg!(target_endian = "big") {
            return Err(FileError::BigEndian);
        }
        let (header, ranges) = read_table(bytes.get())?;
        let mut file =
            BspFile { bytes, header, ranges, tree: TreeRecord::default(), checked: Checked::default() };
        let trees: &[TreeRecord] = file.slice(SectionKind::TREE);
        let [tree] = trees else {
            return Err(match trees.len() {
                0 => FileError::Missing { section: Section::Data(SectionKind::TREE) },
                n => {
                    FileError::value(Section::Data(SectionKind::TREE), 0, format!("{n} records, expected 1"))
                }
            });
        };
        file.tree = *tree;
        file.checked = check(&file.parts())?;
        Ok(file)
    }

    /// The tree, borrowing the file's bytes; `None` if the file holds only a grid.
    pub fn tree(&self) -> Option<BspView<'_>> {
        let p = self.parts();
        self.checked.tree.then(|| BspView {
            bounds: Aabb::from(self.tree.bounds),
            nodes: p.nodes,
            leaves: p.leaves,
            refs: p.refs,
            ropes: p.ropes,
            leaf_boxes: p.leaf_boxes,
            rope_nodes: p.rope_nodes,
            rope_mode: self.checked.rope_mode,
            geometry: p.geometry,
        })
    }

    /// The uniform grid, borrowing the file's bytes; `None` if the file holds only
    /// a tree.
    pub fn grid(&self) -> Option<GridView<'_>> {
        let p = self.parts();
        self.checked.grid.map(|header| GridView {
            header,
            cell_start: p.cell_start,
            refs: p.cell_refs,
            geometry: p.geometry,
        })
    }

    /// The primitives, borrowing the file's bytes.
    pub fn geometry(&self) -> GeometryView<'_> {
        GeometryView::new(
            self.slice(SectionKind::TRIANGLES),
            self.slice(SectionKind::POLYGONS),
            self.slice(SectionKind::POLYGON_VERTICES),
            self.slice(SectionKind::SPHERES),
            self.slice(SectionKind::CONES),
        )
    }

    /// The material index of every primitive (empty if the file has none).
    pub fn material_of(&self) -> &[u32] {
        self.slice(SectionKind::MATERIAL_OF)
    }

    /// The materials.
    pub fn materials(&self) -> &[Material] {
        self.slice(SectionKind::MATERIALS)
    }

    /// The point lights.
    pub fn lights(&self) -> &[Light] {
        self.slice(SectionKind::LIGHTS)
    }

    /// The camera, if the file has one.
    pub fn camera(&self) -> Option<Camera> {
        self.slice::<Camera>(SectionKind::CAMERA).first().copied()
    }

    /// How the tree or the grid was built, if the file says. In a 1.0 file the
    /// grid fields are the rest of a tool name of up to 32 bytes: they read as
    /// zero, and the name as its first 16 bytes.
    pub fn build_record(&self) -> Option<BuildRecord> {
        let record = self.slice::<BuildRecord>(SectionKind::BUILD).first().copied()?;
        Some(match self.header.minor {
            0 => BuildRecord { grid_resolution: [0; 3], grid_density: 0.0, ..record },
            _ => record,
        })
    }

    /// The tree record: scene box, rope mode, background (in every file).
    pub fn tree_record(&self) -> TreeRecord {
        self.tree
    }

    /// The header.
    pub fn header(&self) -> FileHeader {
        self.header
    }

    /// Were the structures cleaned up (section 5)? The header flag
    /// [`FLAG_CLEANED`](super::FLAG_CLEANED), which files before 1.3 never set.
    pub fn cleaned(&self) -> bool {
        self.header.flags & super::FLAG_CLEANED != 0
    }

    /// Every entry of the section table, known kinds and others, in file order.
    pub fn sections(&self) -> impl Iterator<Item = SectionEntry> + '_ {
        let table = &self.bytes()[HEADER_LEN..][..self.header.section_count as usize * ENTRY_LEN];
        table.chunks_exact(ENTRY_LEN).filter_map(|e| SectionEntry::read_from_bytes(e).ok())
    }

    /// The whole file.
    pub fn bytes(&self) -> &[u8] {
        self.bytes.get()
    }

    /// A scene holding a copy of the file's primitives, materials, lights, camera
    /// and background (for code that needs an owned [`Scene`], such as an oracle).
    pub fn to_scene(&self, name: &str) -> Scene {
        let g = self.geometry();
        let material_of = self.material_of();
        Scene {
            name: name.to_string(),
            geometry: Geometry {
                triangles: g.triangles.into(),
                polygons: g.polygons.into(),
                polygon_vertices: g.polygon_vertices.into(),
                spheres: g.spheres.into(),
                cones: g.cones.into(),
            },
            materials: self.materials().to_vec(),
            material_of: if material_of.is_empty() { vec![0; g.len()] } else { material_of.to_vec() },
            lights: self.lights().to_vec(),
            camera: self.camera(),
            background: self.tree.background,
            warnings: Vec::new(),
            sources: Vec::new(),
        }
    }

    /// Checks the CRC32C checksums of the header with the section table, and of
    /// every section (`format/SPEC.md`, "Checksums"). O(n); reads the whole file.
    pub fn verify(&self) -> Result<(), FileError> {
        let bytes = self.bytes();
        let table_end = HEADER_LEN + self.header.section_count as usize * ENTRY_LEN;
        let computed = header_crc(&bytes[..table_end]);
        if computed != self.header.header_crc {
            return Err(FileError::Checksum {
                section: Section::Header,
                found: self.header.header_crc,
                computed,
            });
        }
        for e in self.sections() {
            // `open` checked that every section lies inside the file.
            let data = &bytes[e.offset as usize..][..e.length as usize];
            let computed = crc32c::crc32c(data);
            if computed != e.checksum {
                let section = Section::Data(SectionKind(e.kind));
                return Err(FileError::Checksum { section, found: e.checksum, computed });
            }
        }
        Ok(())
    }

    /// The elements of a known section (empty if it is absent). `open` checked
    /// that the bytes are aligned and a whole number of elements, so the cast
    /// always succeeds.
    fn slice<T: FromBytes + Immutable + KnownLayout>(&self, kind: SectionKind) -> &[T] {
        kind.slot()
            .and_then(|s| self.ranges[s].clone())
            .and_then(|r| self.bytes().get(r))
            .and_then(|b| <[T]>::ref_from_bytes(b).ok())
            .unwrap_or(&[])
    }

    fn parts(&self) -> Parts<'_> {
        Parts {
            tree: self.tree,
            inline_leaves: self.header.flags & FLAG_INLINE_LEAVES != 0,
            nodes: self.slice(SectionKind::NODES),
            leaves: self.slice(SectionKind::LEAVES),
            refs: self.slice(SectionKind::REFS),
            ropes: self.slice(SectionKind::ROPES),
            leaf_boxes: self.slice(SectionKind::LEAF_BOXES),
            rope_nodes: self.slice(SectionKind::ROPE_NODES),
            grid_headers: self.slice(SectionKind::GRID_HEADER),
            cell_start: self.slice(SectionKind::GRID_CELL_STARTS),
            cell_refs: self.slice(SectionKind::GRID_CELL_REFS),
            geometry: self.geometry(),
            material_of: self.material_of(),
            materials: self.materials().len(),
            cameras: self.slice::<Camera>(SectionKind::CAMERA).len(),
            builds: self.slice::<BuildRecord>(SectionKind::BUILD).len(),
        }
    }
}

/// The CRC32C of the header (with its checksum field read as zero) and the table.
pub(super) fn header_crc(header_and_table: &[u8]) -> u32 {
    let crc = crc32c::crc32c(&header_and_table[..32]);
    let crc = crc32c::crc32c_append(crc, &[0; 4]);
    crc32c::crc32c_append(crc, &header_and_table[36..])
}

/// Reads and checks the header and the section table: every section inside the
/// file, on a 64-byte boundary, after the table and the section before it.
fn read_table(bytes: &[u8]) -> Result<(FileHeader, Ranges), FileError> {
    let available = bytes.len() as u64;
    let truncated = |section, needed| FileError::Truncated { section, needed, available };
    let Ok((header, _)) = FileHeader::read_from_prefix(bytes) else {
        return Err(truncated(Section::Header, HEADER_LEN as u64));
    };
    if header.magic != MAGIC {
        return Err(FileError::Magic { found: header.magic });
    }
    if header.endian != ENDIAN_MARK {
        return Err(FileError::Endian { found: header.endian });
    }
    if header.major != VERSION_MAJOR {
        return Err(FileError::Version { expected: VERSION_MAJOR, found: header.major });
    }
    if header.flags & REQUIRED_FLAGS & !KNOWN_REQUIRED_FLAGS != 0 {
        return Err(FileError::Flags { flags: header.flags });
    }
    if !(bytes.as_ptr() as usize).is_multiple_of(ALIGN) {
        return Err(FileError::Misaligned { section: Section::Header, offset: bytes.as_ptr() as u64 });
    }
    let table_end = HEADER_LEN as u64 + header.section_count as u64 * ENTRY_LEN as u64;
    if table_end > available {
        return Err(truncated(Section::Table, table_end));
    }
    let mut ranges = Ranges::default();
    let mut end = table_end;
    let table = &bytes[HEADER_LEN..table_end as usize];
    for (i, raw) in table.chunks_exact(ENTRY_LEN).enumerate() {
        let Ok(e) = SectionEntry::read_from_bytes(raw) else {
            return Err(truncated(Section::Table, table_end));
        };
        let kind = SectionKind(e.kind);
        let section = Section::Data(kind);
        let entry = (HEADER_LEN + i * ENTRY_LEN) as u64;
        if let Some(size) = kind.element_size()
            && size as u64 != e.element_size as u64
        {
            return Err(FileError::ElementSize {
                section,
                expected: size as u64,
                found: e.element_size as u64,
            });
        }
        if e.count.checked_mul(e.element_size as u64) != Some(e.length) {
            let message =
                format!("length {} is not {} elements of {} bytes", e.length, e.count, e.element_size);
            return Err(FileError::value(Section::Table, entry, message));
        }
        if e.offset % ALIGN as u64 != 0 {
            return Err(FileError::Misaligned { section, offset: e.offset });
        }
        if e.offset < end {
            let message =
                format!("{section} at offset {} overlaps what comes before it (up to {end})", e.offset);
            return Err(FileError::value(Section::Table, entry, message));
        }
        end = e.offset.checked_add(e.length).ok_or_else(|| truncated(section, u64::MAX))?;
        if end > available {
            return Err(truncated(section, end));
        }
        if let Some(slot) = kind.slot() {
            if ranges[slot].is_some() {
                return Err(FileError::Duplicate { section });
            }
            ranges[slot] = Some(e.offset as usize..end as usize);
        }
    }
    if header.file_length != available || end != available {
        let message = format!(
            "the header gives the file length {}, the sections end at {end}, the file has {available} bytes",
            header.file_length
        );
        return Err(FileError::value(Section::Header, 24, message));
    }
    Ok((header, ranges))
}

/// The arrays that [`check`] checks: of a file, or of what is about to be written.
pub(super) struct Parts<'a> {
    pub tree: TreeRecord,
    /// The header flag [`FLAG_INLINE_LEAVES`]: the tree's leaves hold their
    /// ranges of references, and there are no leaf records.
    pub inline_leaves: bool,
    pub nodes: &'a [Node],
    pub leaves: &'a [Leaf],
    pub refs: &'a [u32],
    pub ropes: &'a [LeafRopes],
    pub leaf_boxes: &'a [PackedAabb],
    pub rope_nodes: &'a [Node],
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
    let tree_arrays = [p.leaves.len(), p.refs.len(), p.ropes.len(), p.leaf_boxes.len(), p.rope_nodes.len()];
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
    Ok(Checked { tree, rope_mode: mode, grid })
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
