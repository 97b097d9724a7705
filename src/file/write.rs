//! Writing a `.bsp` file: the arrays as they are in memory, each on a 64-byte
//! boundary with zero padding between (`format/SPEC.md`), atomically.

use super::table::header_crc;
use super::validate::{Parts, check};
use super::{
    ENDIAN_MARK, ENTRY_LEN, FLAG_CLEANED, FLAG_INLINE_LEAVES, FLAG_SHARED_SUBTREES, FileError, HEADER_LEN,
    MAGIC, SectionKind, VERSION_MAJOR, VERSION_MINOR,
};
use crate::aligned::ALIGN;
use crate::build::{Bsp, grid::Grid};
use crate::layout::{
    BuildRecord, FileHeader, Leaf, Node, PackedAabb, SectionEntry, TreeRecord, TriangleBlock,
};
use crate::method::Structure;
use crate::scene::SceneView;
use crate::view::{LeafRopes, RopeMode};
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use zerocopy::IntoBytes;

/// What a `.bsp` file holds: the primitives, materials, lights and camera of a
/// scene, a tree over them, a uniform grid over them, or both (at least one), and
/// how they were built.
#[derive(Clone, Copy, Debug)]
pub struct Contents<'a> {
    /// The scene the structures were built over.
    pub scene: SceneView<'a>,
    /// The BSP tree with its ropes, if any.
    pub tree: Option<&'a Bsp>,
    /// The uniform grid, if any.
    pub grid: Option<&'a Grid>,
    /// How they were built.
    pub build: &'a BuildRecord,
    /// Whether they were cleaned up (section 5): the header flag [`FLAG_CLEANED`].
    pub cleaned: bool,
}

impl<'a> Contents<'a> {
    /// A file with a tree.
    pub fn of_tree(scene: SceneView<'a>, tree: &'a Bsp, build: &'a BuildRecord) -> Contents<'a> {
        Contents { scene, tree: Some(tree), grid: None, build, cleaned: false }
    }

    /// A file with a grid.
    pub fn of_grid(scene: SceneView<'a>, grid: &'a Grid, build: &'a BuildRecord) -> Contents<'a> {
        Contents { scene, tree: None, grid: Some(grid), build, cleaned: false }
    }

    /// A file with a structure built in memory ([`crate::Accel::build`]).
    pub fn of_structure(scene: SceneView<'a>, s: &'a Structure, build: &'a BuildRecord) -> Contents<'a> {
        match s {
            Structure::Tree(tree) => Contents::of_tree(scene, tree, build),
            Structure::Grid(grid) => Contents::of_grid(scene, grid, build),
        }
    }

    /// The same contents, marked as cleaned up or not.
    pub fn cleaned(self, cleaned: bool) -> Contents<'a> {
        Contents { cleaned, ..self }
    }

    /// The tree record: the tree's box and rope mode, or the grid's box and rope
    /// mode 0 without a tree; the scene's background.
    fn tree_record(&self) -> TreeRecord {
        let (bounds, rope_mode) = match (self.tree, self.grid) {
            (Some(bsp), _) => (
                bsp.bounds,
                match bsp.rope_mode {
                    RopeMode::None => 0,
                    RopeMode::Ropes => 1,
                    RopeMode::Trees => 2,
                },
            ),
            (None, Some(g)) => (PackedAabb { min: g.header.min, max: g.header.max }, 0),
            (None, None) => (PackedAabb::default(), 0),
        };
        TreeRecord { bounds, rope_mode, background: self.scene.background }
    }
}

/// Writes `contents` to `path`, atomically ([`write_atomically`]). The same input
/// gives the same bytes. The arrays are checked as `open` checks them first, so a
/// file that `write` writes always opens.
pub fn write(path: impl AsRef<Path>, contents: &Contents<'_>) -> Result<(), FileError> {
    let path = path.as_ref();
    let tree = contents.tree_record();
    let plan = Plan::new(contents, &tree)?;
    write_atomically(path, |w| plan.write_to(w))
        .map_err(|source| FileError::Io { path: path.to_path_buf(), source })
}

/// Writes to `path` what `fill` writes: to a new temporary file in the same
/// folder, which is flushed, synced and renamed to `path`, the folder then synced
/// where the platform can. A `path` that is a symbolic link is followed
/// ([`resolve_links`]): the file it points to is replaced, in its own folder, and
/// the link stays. A failure at any point (a full disk, a crash) leaves whatever
/// was at `path` before untouched, and the temporary file is removed on error. A
/// target that exists and is not a regular file (a folder, a device, a pipe),
/// which the rename would replace, is refused.
///
/// The temporary file is named `.NAME.bspc-tmp.PID-N` after the target, the
/// process and a count; such files of processes that no longer run (left by a
/// killed writer) are removed from the folder first.
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let path = &resolve_links(path)?;
    match fs::metadata(path) {
        Ok(m) if m.is_dir() => return Err(io::ErrorKind::IsADirectory.into()),
        Ok(m) if !m.is_file() => return Err(io::Error::new(io::ErrorKind::InvalidInput, NOT_A_FILE)),
        _ => {}
    }
    let name = path.file_name().ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "no file name"))?;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    remove_stale_temporaries(dir);
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(".{}{TEMPORARY}{}-{n}", name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let file = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        // The target may have become something else while we wrote.
        match fs::symlink_metadata(path) {
            Ok(m) if !m.is_file() => return Err(io::Error::new(io::ErrorKind::InvalidInput, NOT_A_FILE)),
            _ => {}
        }
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(e);
    }
    // Make the rename itself durable; not every platform can sync a folder.
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// Why [`write_atomically`] refuses a path that is not a regular file.
const NOT_A_FILE: &str = "exists and is not a regular file (a device or a pipe), which writing would replace";

/// What marks the name of a temporary file of [`write_atomically`], before the PID.
const TEMPORARY: &str = ".bspc-tmp.";

/// The most symbolic links [`resolve_links`] follows, as the kernel does.
const MAX_LINKS: usize = 40;

/// The path that `path` names once every symbolic link it ends in is followed (a
/// relative link read from the link's folder), whether or not the last target
/// exists; `path` itself when it is no link.
pub fn resolve_links(path: &Path) -> io::Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let target = fs::read_link(&p)?;
                p = match p.parent() {
                    Some(dir) if target.is_relative() => dir.join(target),
                    _ => target,
                };
            }
            _ => return Ok(p),
        }
    }
    Err(io::Error::new(io::ErrorKind::InvalidInput, format!("more than {MAX_LINKS} symbolic links")))
}

/// Removes from `dir` the temporary files of [`write_atomically`] whose process
/// no longer runs. Errors are ignored: this is tidying, not part of the write.
fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(temporary_pid) else { continue };
        if pid != std::process::id() && !process_runs(pid) && entry.file_type().is_ok_and(|t| t.is_file()) {
            let _ = fs::remove_file(entry.path());
        }
    }
}

/// The PID in the name of a temporary file of [`write_atomically`]
/// (`.NAME.bspc-tmp.PID-N`), `None` for any other name.
fn temporary_pid(name: &str) -> Option<u32> {
    let (head, tail) = name.rsplit_once(TEMPORARY)?;
    let (pid, n) = tail.split_once('-')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if head.len() > 1 && head.starts_with('.') && digits(pid) && digits(n) { pid.parse().ok() } else { None }
}

/// Does process `pid` run (or might it: any answer but "no such process")?
fn process_runs(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else { return true };
        if pid <= 0 {
            return true;
        }
        // SAFETY: signal 0 checks that the process exists and sends nothing.
        let r = unsafe { libc::kill(pid, 0) };
        r == 0 || io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

/// The bytes [`write()`] writes.
pub fn to_bytes(contents: &Contents<'_>) -> Result<Vec<u8>, FileError> {
    let tree = contents.tree_record();
    let plan = Plan::new(contents, &tree)?;
    let mut out = Vec::with_capacity(plan.header.file_length as usize);
    plan.write_to(&mut out).map_err(|source| FileError::Io { path: "memory".into(), source })?;
    Ok(out)
}

/// The header, the table and the bytes of every section, laid out.
struct Plan<'a> {
    header: FileHeader,
    table: Vec<SectionEntry>,
    data: Vec<&'a [u8]>,
}

impl<'a> Plan<'a> {
    fn new(c: &'a Contents<'_>, tree: &'a TreeRecord) -> Result<Self, FileError> {
        if cfg!(target_endian = "big") {
            return Err(FileError::BigEndian);
        }
        let (scene, build) = (&c.scene, c.build);
        let nodes: &[Node] = c.tree.map_or(&[], |b| &b.nodes);
        let leaves: &[Leaf] = c.tree.map_or(&[], |b| &b.leaves);
        let refs: &[u32] = c.tree.map_or(&[], |b| &b.refs);
        let ropes: &[LeafRopes] = c.tree.map_or(&[], |b| &b.ropes);
        let leaf_boxes: &[PackedAabb] = c.tree.map_or(&[], |b| &b.leaf_boxes);
        let rope_nodes: &[Node] = c.tree.map_or(&[], |b| &b.rope_nodes);
        let blocks: &[TriangleBlock] = c.tree.map_or(&[], |b| &b.triangle_blocks);
        let grid_header = c.grid.map(|g| std::slice::from_ref(&g.header)).unwrap_or_default();
        let (cell_start, cell_refs) = c.grid.map_or((&[][..], &[][..]), |g| (&g.cell_start[..], &g.refs[..]));
        let g = &scene.geometry;
        let camera = scene.camera.as_slice();
        let inline = c.tree.is_some_and(|b| b.leaves_inline());
        check(&Parts {
            tree: *tree,
            inline_leaves: inline,
            nodes,
            leaves,
            refs,
            ropes,
            leaf_boxes,
            rope_nodes,
            triangle_blocks: blocks,
            grid_headers: grid_header,
            cell_start,
            cell_refs,
            geometry: *g,
            material_of: scene.material_of,
            materials: scene.materials.len(),
            cameras: camera.len(),
            builds: 1,
        })?;
        let sections: [(SectionKind, usize, &[u8]); SectionKind::KNOWN.len()] = [
            (SectionKind::TREE, 1, tree.as_bytes()),
            (SectionKind::BUILD, 1, build.as_bytes()),
            (SectionKind::NODES, nodes.len(), nodes.as_bytes()),
            (SectionKind::LEAVES, leaves.len(), leaves.as_bytes()),
            (SectionKind::REFS, refs.len(), refs.as_bytes()),
            (SectionKind::ROPES, ropes.len(), ropes.as_bytes()),
            (SectionKind::LEAF_BOXES, leaf_boxes.len(), leaf_boxes.as_bytes()),
            (SectionKind::ROPE_NODES, rope_nodes.len(), rope_nodes.as_bytes()),
            (SectionKind::TRIANGLE_BLOCKS, blocks.len(), blocks.as_bytes()),
            (SectionKind::GRID_HEADER, grid_header.len(), grid_header.as_bytes()),
            (SectionKind::GRID_CELL_STARTS, cell_start.len(), cell_start.as_bytes()),
            (SectionKind::GRID_CELL_REFS, cell_refs.len(), cell_refs.as_bytes()),
            (SectionKind::TRIANGLES, g.triangles.len(), g.triangles.as_bytes()),
            (SectionKind::POLYGONS, g.polygons.len(), g.polygons.as_bytes()),
            (SectionKind::POLYGON_VERTICES, g.polygon_vertices.len(), g.polygon_vertices.as_bytes()),
            (SectionKind::SPHERES, g.spheres.len(), g.spheres.as_bytes()),
            (SectionKind::CONES, g.cones.len(), g.cones.as_bytes()),
            (SectionKind::MATERIAL_OF, scene.material_of.len(), scene.material_of.as_bytes()),
            (SectionKind::MATERIALS, scene.materials.len(), scene.materials.as_bytes()),
            (SectionKind::LIGHTS, scene.lights.len(), scene.lights.as_bytes()),
            (SectionKind::CAMERA, camera.len(), camera.as_bytes()),
        ];
        // Empty sections are left out (a reader takes an absent section as empty).
        let present: Vec<_> = sections.into_iter().filter(|s| s.1 > 0).collect();
        let mut offset = align(HEADER_LEN + present.len() * ENTRY_LEN);
        let mut table = Vec::with_capacity(present.len());
        let mut data = Vec::with_capacity(present.len());
        for &(kind, count, bytes) in &present {
            table.push(SectionEntry {
                kind: kind.0,
                element_size: (bytes.len() / count) as u32,
                count: count as u64,
                offset: offset as u64,
                length: bytes.len() as u64,
                checksum: crc32c::crc32c(bytes),
                reserved: 0,
            });
            data.push(bytes);
            offset = align(offset + bytes.len());
        }
        let end =
            table.last().map_or(HEADER_LEN + present.len() * ENTRY_LEN, |e| (e.offset + e.length) as usize);
        // Triangle blocks are 1.5; inline leaves 1.4; the cleaned-up flag 1.3; rope-tree nodes share
        // subtrees (1.2); a grid is 1.1; a file with none of these uses nothing
        // after 1.0, and is a 1.0 file.
        let shared = c.tree.is_some_and(|t| !t.rope_nodes.is_empty());
        let minor = [
            (!blocks.is_empty(), VERSION_MINOR),
            (inline, 4),
            (c.cleaned, 3),
            (shared, 2),
            (c.grid.is_some(), 1),
        ];
        let mut header = FileHeader {
            magic: MAGIC,
            major: VERSION_MAJOR,
            minor: minor.iter().find(|m| m.0).map_or(0, |m| m.1),
            endian: ENDIAN_MARK,
            flags: if shared { FLAG_SHARED_SUBTREES } else { 0 }
                | if inline { FLAG_INLINE_LEAVES } else { 0 }
                | if c.cleaned { FLAG_CLEANED } else { 0 },
            section_count: table.len() as u32,
            file_length: end as u64,
            header_crc: 0,
            reserved: [0; 28],
        };
        let mut head = header.as_bytes().to_vec();
        head.extend_from_slice(table.as_bytes());
        header.header_crc = header_crc(&head);
        Ok(Plan { header, table, data })
    }

    fn write_to(&self, w: &mut impl Write) -> io::Result<()> {
        w.write_all(self.header.as_bytes())?;
        w.write_all(self.table.as_bytes())?;
        let mut at = HEADER_LEN + self.table.len() * ENTRY_LEN;
        const ZEROS: [u8; ALIGN] = [0; ALIGN];
        for (e, bytes) in self.table.iter().zip(&self.data) {
            w.write_all(&ZEROS[..e.offset as usize - at])?;
            w.write_all(bytes)?;
            at = (e.offset + e.length) as usize;
        }
        w.flush()
    }
}

/// `n` rounded up to a multiple of 64.
fn align(n: usize) -> usize {
    n.next_multiple_of(ALIGN)
}
