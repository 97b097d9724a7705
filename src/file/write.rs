//! Writing a `.bsp` file: the arrays as they are in memory, each on a 64-byte
//! boundary with zero padding between (`format/SPEC.md`), atomically.

use super::open::{Parts, check, header_crc};
use super::{
    ENDIAN_MARK, ENTRY_LEN, FileError, HEADER_LEN, MAGIC, SectionKind, VERSION_MAJOR, VERSION_MINOR,
};
use crate::aligned::ALIGN;
use crate::build::Bsp;
use crate::layout::{BuildRecord, FileHeader, SectionEntry, TreeRecord};
use crate::scene::Scene;
use crate::view::RopeMode;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use zerocopy::IntoBytes;

/// Writes `bsp` over the primitives, materials, lights and camera of `scene`, with
/// `build`, to `path`.
///
/// The bytes go to a temporary file in the same folder, which is flushed, synced
/// and renamed to `path`: a failure at any point (a full disk, a crash) leaves
/// whatever was at `path` before untouched, and the temporary file is removed on
/// error. The same input gives the same bytes. The arrays are checked as `open`
/// checks them first, so a file that `write` writes always opens.
pub fn write(path: impl AsRef<Path>, bsp: &Bsp, scene: &Scene, build: &BuildRecord) -> Result<(), FileError> {
    let path = path.as_ref();
    let tree = tree_record(bsp, scene);
    let plan = Plan::new(bsp, scene, build, &tree)?;
    let io = |source| FileError::Io { path: path.to_path_buf(), source };
    let name =
        path.file_name().ok_or_else(|| io(io::Error::new(io::ErrorKind::InvalidInput, "no file name")))?;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let tmp = dir.join(format!(".{}.{}-{n}.tmp", name.to_string_lossy(), std::process::id()));
    let result = (|| {
        let file = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        plan.write_to(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(io(e));
    }
    // Make the rename itself durable; not every platform can sync a folder.
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// The bytes [`write()`] writes.
pub fn to_bytes(bsp: &Bsp, scene: &Scene, build: &BuildRecord) -> Result<Vec<u8>, FileError> {
    let tree = tree_record(bsp, scene);
    let plan = Plan::new(bsp, scene, build, &tree)?;
    let mut out = Vec::with_capacity(plan.header.file_length as usize);
    plan.write_to(&mut out).map_err(|source| FileError::Io { path: "memory".into(), source })?;
    Ok(out)
}

fn tree_record(bsp: &Bsp, scene: &Scene) -> TreeRecord {
    let rope_mode = match bsp.rope_mode {
        RopeMode::None => 0,
        RopeMode::Ropes => 1,
        RopeMode::Trees => 2,
    };
    TreeRecord { bounds: bsp.bounds, rope_mode, background: scene.background }
}

/// The header, the table and the bytes of every section, laid out.
struct Plan<'a> {
    header: FileHeader,
    table: Vec<SectionEntry>,
    data: Vec<&'a [u8]>,
}

impl<'a> Plan<'a> {
    fn new(
        bsp: &'a Bsp,
        scene: &'a Scene,
        build: &'a BuildRecord,
        tree: &'a TreeRecord,
    ) -> Result<Self, FileError> {
        if cfg!(target_endian = "big") {
            return Err(FileError::BigEndian);
        }
        let g = &scene.geometry;
        let camera = scene.camera.as_slice();
        check(&Parts {
            tree: *tree,
            nodes: &bsp.nodes,
            leaves: &bsp.leaves,
            refs: &bsp.refs,
            ropes: &bsp.ropes,
            leaf_boxes: &bsp.leaf_boxes,
            rope_nodes: &bsp.rope_nodes,
            geometry: g.view(),
            material_of: &scene.material_of,
            materials: scene.materials.len(),
            cameras: camera.len(),
            builds: 1,
        })?;
        let sections: [(SectionKind, usize, &[u8]); SectionKind::KNOWN.len()] = [
            (SectionKind::TREE, 1, tree.as_bytes()),
            (SectionKind::BUILD, 1, build.as_bytes()),
            (SectionKind::NODES, bsp.nodes.len(), bsp.nodes.as_bytes()),
            (SectionKind::LEAVES, bsp.leaves.len(), bsp.leaves.as_bytes()),
            (SectionKind::REFS, bsp.refs.len(), bsp.refs.as_bytes()),
            (SectionKind::ROPES, bsp.ropes.len(), bsp.ropes.as_bytes()),
            (SectionKind::LEAF_BOXES, bsp.leaf_boxes.len(), bsp.leaf_boxes.as_bytes()),
            (SectionKind::ROPE_NODES, bsp.rope_nodes.len(), bsp.rope_nodes.as_bytes()),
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
        let mut header = FileHeader {
            magic: MAGIC,
            major: VERSION_MAJOR,
            minor: VERSION_MINOR,
            endian: ENDIAN_MARK,
            flags: 0,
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
