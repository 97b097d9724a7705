//! Uniform grids in `.bsp` files: the mapped grid answers every ray as the grid in
//! memory and brute force do, with and without mailboxes; the same input gives
//! the same bytes with any thread count; a file holds a tree, a grid or both, and
//! never neither.

use crate::common;

use ropebsp::Accel;
use ropebsp::build::clean::clean_grid;
use ropebsp::build::grid::{self, DEFAULT_DENSITY, Grid, Resolution};
use ropebsp::build::{ropes::set_ropes, sah};
use ropebsp::file::{self, BspFile, Contents, FileError};
use ropebsp::geom::Ray;
use ropebsp::lab::check::{Workload, check};
use ropebsp::layout::BuildRecord;
use ropebsp::scene::{Scene, spd};
use ropebsp::trace::mailbox::StampMailbox;
use ropebsp::trace::{MailboxKind, NoCounters, Tracer, grid as dda, rope, stack};
use ropebsp::view::{GridView, RopeMode};

/// The grids of a scene: by density, by cells on every axis, and cleaned.
fn grids(scene: &Scene) -> Vec<(String, Grid, Option<f32>)> {
    let g = scene.geometry.view();
    let by_density = grid::build(&g, Resolution::Density(DEFAULT_DENSITY)).unwrap();
    let by_cells = grid::build(&g, Resolution::Cells([7, 5, 3])).unwrap();
    let mut cleaned = by_density.clone();
    clean_grid(&mut cleaned, &g);
    vec![
        ("density".into(), by_density, Some(DEFAULT_DENSITY)),
        ("7x5x3".into(), by_cells, None),
        ("cleaned".into(), cleaned, Some(DEFAULT_DENSITY)),
    ]
}

fn record(scene: &Scene, grid: &Grid, density: Option<f32>) -> BuildRecord {
    BuildRecord::grid(grid.header.resolution, density, scene.len(), "test")
}

/// Every ray of `work`: eye, random, shadow and reflection.
fn rays(work: &Workload) -> Vec<Ray> {
    let eye = work.eye.iter().map(|w| w.0);
    let random = work.random.iter().map(|w| w.0);
    let shadow = work.shadow.iter().map(|w| w.0);
    eye.chain(random).chain(shadow).chain(work.reflection.iter().map(|w| w.0)).collect()
}

/// The mapped grid agrees with brute force on every ray of `work` (closest and
/// any hit), plain and with each mailbox, and with the built grid ray for ray.
fn same_answers(label: &str, built: &GridView<'_>, mapped: &GridView<'_>, work: &Workload) {
    assert_eq!(mapped.header, built.header, "{label}");
    assert_eq!(mapped.cell_start, built.cell_start, "{label}");
    assert_eq!(mapped.refs, built.refs, "{label}");
    let tracers: Vec<Box<dyn Tracer + '_>> = vec![
        Box::new(Accel::grid(*mapped)),
        Box::new(Accel::grid(*mapped).with_mailbox(MailboxKind::Hashed)),
        Box::new(Accel::grid(*mapped).with_mailbox(MailboxKind::Stamps)),
    ];
    for tracer in &tracers {
        for t in check(tracer.as_ref(), work) {
            assert_eq!((t.disagreements, t.errors), (0, 0), "{label}, {}: {:?}", t.kind.name(), t.first);
        }
    }
    let mut stamps = StampMailbox::new(mapped.geometry.len());
    for r in rays(work) {
        let c = &mut NoCounters;
        assert_eq!(dda::closest(mapped, &r, c), dda::closest(built, &r, c), "{label} {r:?}");
        assert_eq!(dda::occluded(mapped, &r, c), dda::occluded(built, &r, c), "{label} {r:?}");
        let mailboxed = dda::occluded_in(mapped, &r, &mut stamps, c);
        assert_eq!(mailboxed, dda::occluded(built, &r, c), "{label} {r:?}");
    }
}

/// Writes each grid of `scene` to a file, maps it and compares.
fn round_trip(scene: &Scene, work: &Workload) {
    let dir = tempdir(&scene.name.replace(':', "_"));
    for (name, grid, density) in grids(scene) {
        let rec = record(scene, &grid, density);
        let path = dir.join(format!("{name}.bsp"));
        file::write(&path, &Contents::of_grid(scene.view(), &grid, &rec)).unwrap();
        let f = file::open(&path).unwrap();
        f.verify().unwrap();
        assert!(f.tree().is_none());
        assert_eq!((f.header().major, f.header().minor), (1, 1));
        assert_eq!(f.build_record(), Some(rec));
        assert_eq!(f.build_record().unwrap().grid_parameters(), Some((grid.header.resolution, density)));
        assert_eq!(f.material_of(), &scene.material_of[..]);
        assert_eq!(f.camera(), scene.camera);
        assert_eq!(f.tree_record().background, scene.background);
        assert_eq!(f.bytes().as_ptr() as usize % 64, 0);
        let label = format!("{} {name}", scene.name);
        same_answers(&label, &grid.view(scene.geometry.view()), &f.grid().unwrap(), work);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn mapped_grids_trace_like_memory_and_brute_force() {
    let scenes = [
        spd::generate("balls", 2).unwrap(),
        spd::generate("tetra", 4).unwrap(),
        common::every_kind(),
        common::lattice(),
    ];
    for scene in scenes {
        let work = common::workload(&scene, 48, 3000, 11);
        round_trip(&scene, &work);
    }
}

#[test]
fn shared_grids_round_trip() {
    let Some(shared) = common::shared_dir("shared_grids_round_trip") else { return };
    // Polygons (gears), spheres and cones (rings), on fewer rays than a full check.
    for name in ["spd/gears.nff", "spd/rings.nff"] {
        let scene = ropebsp::scene::load(shared.join(name).to_str().unwrap()).unwrap();
        let work = common::workload(&scene, 24, 1000, 3);
        round_trip(&scene, &work);
    }
}

#[test]
fn grid_files_are_byte_identical_with_any_thread_count() {
    let scene = spd::generate("balls", 2).unwrap();
    let bytes = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut grid = grid::build(&scene.geometry.view(), Resolution::Density(DEFAULT_DENSITY)).unwrap();
            clean_grid(&mut grid, &scene.geometry.view());
            let rec = record(&scene, &grid, Some(DEFAULT_DENSITY));
            file::to_bytes(&Contents::of_grid(scene.view(), &grid, &rec)).unwrap()
        })
    };
    let one = bytes(1);
    assert_eq!(one, bytes(1));
    assert_eq!(one, bytes(2));
    assert_eq!(one, bytes(4));
    let dir = tempdir("identical");
    let grid = grid::build(&scene.geometry.view(), Resolution::Density(DEFAULT_DENSITY)).unwrap();
    let rec = record(&scene, &grid, Some(DEFAULT_DENSITY));
    for name in ["a.bsp", "b.bsp"] {
        file::write(dir.join(name), &Contents::of_grid(scene.view(), &grid, &rec)).unwrap();
    }
    let a = std::fs::read(dir.join("a.bsp")).unwrap();
    assert_eq!(a, std::fs::read(dir.join("b.bsp")).unwrap());
    assert_eq!(a, file::to_bytes(&Contents::of_grid(scene.view(), &grid, &rec)).unwrap());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_file_holds_a_tree_and_a_grid() {
    let scene = spd::generate("balls", 2).unwrap();
    let g = scene.geometry.view();
    let opts = sah::SahOptions::default();
    let mut bsp = sah::build(&g, &opts);
    set_ropes(&mut bsp, RopeMode::Trees);
    let grid = grid::build(&g, Resolution::Cells([9, 9, 2])).unwrap();
    let rec = BuildRecord::sah(&opts, scene.len(), "test").with_grid(grid.header.resolution, None);
    let contents =
        Contents { scene: scene.view(), tree: Some(&bsp), grid: Some(&grid), build: &rec, cleaned: false };
    let bytes = file::to_bytes(&contents).unwrap();
    assert_eq!(bytes, file::to_bytes(&contents).unwrap());
    let f = BspFile::from_bytes(&bytes).unwrap();
    f.verify().unwrap();
    // Rope trees that share subtrees make it 1.2, with the flag that says so.
    assert_eq!((f.header().minor, f.header().flags), (2, file::FLAG_SHARED_SUBTREES));
    let record = f.build_record().unwrap();
    assert_eq!(record.method_name(), "sah-perfect-splits");
    assert_eq!(record.grid_parameters(), Some(([9, 9, 2], None)));
    assert_eq!(f.tree_record().bounds, bsp.bounds);
    let (tree, mapped) = (f.tree().unwrap(), f.grid().unwrap());
    assert_eq!(tree.nodes, &bsp.nodes[..]);
    let work = common::workload(&scene, 32, 2000, 5);
    same_answers("tree and grid", &grid.view(g), &mapped, &work);
    let built = bsp.view(g);
    for r in rays(&work) {
        let c = &mut NoCounters;
        assert_eq!(stack::closest(&tree, &r, c), stack::closest(&built, &r, c), "{r:?}");
        assert_eq!(rope::closest(&tree, &r, None, c), rope::closest(&built, &r, None, c), "{r:?}");
    }
    // The same tree without rope trees, alone, is a 1.0 file; with its grid, 1.1.
    let mut plain = bsp.clone();
    set_ropes(&mut plain, RopeMode::Ropes);
    let tree_rec = BuildRecord::sah(&opts, scene.len(), "test");
    let alone =
        BspFile::from_bytes(&file::to_bytes(&Contents::of_tree(scene.view(), &plain, &tree_rec)).unwrap());
    let header = alone.unwrap().header();
    assert_eq!((header.minor, header.flags), (0, 0));
    let both =
        Contents { scene: scene.view(), tree: Some(&plain), grid: Some(&grid), build: &rec, cleaned: false };
    let header = BspFile::from_bytes(&file::to_bytes(&both).unwrap()).unwrap().header();
    assert_eq!((header.minor, header.flags), (1, 0));
    // Marked cleaned up, any of them is 1.3 with the optional flag, the arrays the same.
    for (contents, flags) in
        [(Contents::of_tree(scene.view(), &plain, &tree_rec), 0), (contents, file::FLAG_SHARED_SUBTREES)]
    {
        let plain = BspFile::from_bytes(&file::to_bytes(&contents).unwrap()).unwrap();
        let cleaned = BspFile::from_bytes(&file::to_bytes(&contents.cleaned(true)).unwrap()).unwrap();
        assert!(!plain.cleaned() && cleaned.cleaned());
        assert_eq!((cleaned.header().minor, cleaned.header().flags), (3, flags | file::FLAG_CLEANED));
        assert_eq!(cleaned.tree().unwrap().nodes, plain.tree().unwrap().nodes);
        assert_eq!(cleaned.tree().unwrap().refs, plain.tree().unwrap().refs);
        cleaned.verify().unwrap();
    }
}

#[test]
fn a_file_with_neither_is_refused() {
    let scene = spd::generate("tetra", 2).unwrap();
    let rec = BuildRecord::sah(&Default::default(), scene.len(), "test");
    let neither = Contents { scene: scene.view(), tree: None, grid: None, build: &rec, cleaned: false };
    let e = file::to_bytes(&neither).unwrap_err();
    assert!(matches!(e, FileError::NoStructure));
    let message = e.to_string();
    assert!(message.contains("nodes section (kind 2)") && message.contains("grid header section (kind 64)"));
}

#[test]
fn a_1_0_build_record_has_no_grid_fields() {
    // A 1.0 writer could fill all 32 bytes of the tool name; bytes 48..64 are the
    // grid fields of 1.1 and must not read as a grid in a 1.0 file.
    // A tree with plain ropes uses nothing after 1.0 (a bare one's leaves are inline).
    let scene = spd::generate("tetra", 2).unwrap();
    let mut bsp = sah::build(&scene.geometry.view(), &Default::default());
    set_ropes(&mut bsp, RopeMode::Ropes);
    let rec = BuildRecord::sah(&Default::default(), scene.len(), "test");
    let mut bytes = file::to_bytes(&Contents::of_tree(scene.view(), &bsp, &rec)).unwrap();
    let f = BspFile::from_bytes(&bytes).unwrap();
    assert_eq!(f.header().minor, 0);
    let at = f.sections().find(|e| e.kind == 36).unwrap().offset as usize;
    bytes[at + 32..at + 64].copy_from_slice(b"a tool of 1.0 with a long name..");
    let f = BspFile::from_bytes(&bytes).unwrap();
    let record = f.build_record().unwrap();
    assert_eq!(record.grid_parameters(), None);
    assert_eq!(record.tool_name(), "a tool of 1.0 wi");
    // The same bytes in a 1.1 file are grid fields.
    bytes[10..12].copy_from_slice(&1u16.to_le_bytes());
    assert!(BspFile::from_bytes(&bytes).unwrap().build_record().unwrap().grid_parameters().is_some());
}

/// A fresh folder under the target directory.
fn tempdir(name: &str) -> std::path::PathBuf {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("file_grid-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
