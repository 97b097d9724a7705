//! Opening a `.bsp` file: map it, check it once (`format/SPEC.md`, "What a reader
//! checks"), then hand out views over the mapped bytes with no copy.

use super::table::{header_crc, read_table};
use super::validate::{Checked, Parts, check};
use super::{ENTRY_LEN, FLAG_INLINE_LEAVES, FileError, HEADER_LEN, Section, SectionKind};
use crate::Accel;
use crate::aligned::AlignedVec;
use crate::geom::{Aabb, GeometryView};
use crate::layout::{BuildRecord, Camera, FileHeader, Light, Material, SectionEntry, TreeRecord};
use crate::scene::SceneView;
use crate::view::{BspView, GridView};
use memmap2::Mmap;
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
pub(super) type Ranges = [Option<Range<usize>>; SectionKind::KNOWN.len()];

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
            triangle_blocks: p.triangle_blocks,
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

    /// The scene, borrowing the file's bytes: primitives, materials, material
    /// indices, lights, camera and background.
    pub fn scene(&self) -> SceneView<'_> {
        SceneView {
            geometry: self.geometry(),
            materials: self.materials(),
            material_of: self.material_of(),
            lights: self.lights(),
            camera: self.camera(),
            background: self.tree.background,
        }
    }

    /// The acceleration structure, borrowing the file's bytes: the tree with the
    /// traversal its ropes call for, or the grid of a file without a tree.
    pub fn accel(&self) -> Accel<'_> {
        match (self.tree(), self.grid()) {
            (Some(t), _) => Accel::tree(t),
            (None, Some(g)) => Accel::grid(g),
            (None, None) => unreachable!("open accepts only files with a tree or a grid"),
        }
    }

    /// Every structure the file holds: the tree's and the grid's.
    pub fn accels(&self) -> Vec<Accel<'_>> {
        self.tree().map(Accel::tree).into_iter().chain(self.grid().map(Accel::grid)).collect()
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
            triangle_blocks: self.slice(SectionKind::TRIANGLE_BLOCKS),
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
