//! The OBJ reader on small hand-written files: quirks it accepts, materials, and
//! errors that name the file and line.

use ropebsp::layout::Material;
use ropebsp::scene::{DEFAULT_MATERIAL, Scene, SceneError, obj};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

fn has_warning(s: &Scene, part: &str) -> bool {
    s.warnings.iter().any(|w| w.contains(part))
}

#[test]
fn negative_indices_crlf_ngons_short_and_flat_faces() {
    let s = obj::load(&data("quirks.obj")).unwrap();
    assert_eq!(s.name, "quirks");
    // A planar pentagon (one polygon), a zero-area triangle (kept), a triangle; `f 1 2`,
    // a bare `f` and `l` skipped; one vertex with a colour among vertices without.
    assert_eq!(s.geometry.triangles.len(), 2);
    assert_eq!(s.geometry.polygons.len(), 1);
    assert_eq!(s.len(), 3);
    let (a, b, c, d, e) =
        ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.5, 1.5, 0.0], [0.0, 1.0, 0.0]);
    assert_eq!(&s.geometry.polygon_vertices[..], [a, b, c, d, e]);
    assert_eq!(s.geometry.polygons[0].normal, [0.0, 0.0, 1.0]);
    assert_eq!(s.geometry.triangles[0].v, [[2.0, 0.0, 0.0], [3.0, 0.0, 0.0], [4.0, 0.0, 0.0]]);
    assert!(has_warning(&s, "missing.mtl not read"), "{:?}", s.warnings);
    assert!(has_warning(&s, "1 material(s) not found, the default used (the first, 'nowhere', at line 9)"));
    assert!(has_warning(&s, "faces with fewer than 3 vertices skipped: 2"), "{:?}", s.warnings);
    assert!(has_warning(&s, "triangles with no area kept (no ray hits them): 1"), "{:?}", s.warnings);
    assert!(has_warning(&s, "polylines ('l') ignored: 1"), "{:?}", s.warnings);
    assert_eq!(s.camera, None);
    assert!(s.lights.is_empty());
    assert_eq!(s.materials, [DEFAULT_MATERIAL]);
    assert!(s.material_of.iter().all(|&m| m == 0));
}

/// A fresh folder for the files of test `name`.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("obj").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

#[test]
fn a_byte_order_mark_no_longer_drops_the_first_line() {
    let s = obj::parse(&format!("\u{feff}{TRIANGLE}"), Path::new("bom.obj")).unwrap();
    assert_eq!(s.geometry.triangles.len(), 1, "{:?}", s.warnings);
    assert_eq!(s.geometry.triangles[0].v, [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
    assert!(has_warning(&s, "byte-order mark at the start was skipped"), "{:?}", s.warnings);
}

#[test]
fn a_missing_mtl_is_one_warning_with_the_count_of_materials_that_fell_back() {
    let text =
        format!("mtllib gone.mtl\n{TRIANGLE}usemtl a\nf 1 2 3\nusemtl b\nf 1 2 3\nusemtl a\nf 1 2 3\n");
    let s = obj::parse(&text, &scratch("missing_mtl").join("m.obj")).unwrap();
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    let w = &s.warnings[0];
    assert!(w.contains("gone.mtl not read") && w.contains("2 material(s) not found"), "{w}");
    assert!(w.contains("'a', at line 6"), "{w}");
}

#[test]
fn a_gzipped_or_binary_obj_is_an_error_not_an_empty_scene() {
    let dir = scratch("binary");
    let gz = dir.join("mesh.obj");
    std::fs::write(&gz, [0x1f, 0x8b, 0x08, 0x00, b'v', b' ', b'1', 0x00, 0x03]).unwrap();
    let (path, line, message) = syntax(obj::load(&gz));
    assert_eq!((path, line), (gz, 1));
    assert!(message.contains("gzip"), "{message}");
    let bin = dir.join("binary.obj");
    std::fs::write(&bin, b"# a header\nv 0 0 0\n\x00\x01\x02").unwrap();
    let (_, line, message) = syntax(obj::load(&bin));
    assert_eq!(line, 3);
    assert!(message.contains("NUL byte at byte offset 19"), "{message}");
}

/// `load(path)` on another thread, failing the test (instead of hanging it) when
/// it takes more than 10 s.
#[cfg(unix)]
fn within_10_s(path: PathBuf) -> Result<Scene, SceneError> {
    let (done, answer) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = done.send(ropebsp::scene::load(path.to_str().unwrap()));
    });
    answer.recv_timeout(std::time::Duration::from_secs(10)).expect("the reader blocked or read without end")
}

#[cfg(unix)]
#[test]
fn an_mtllib_naming_dev_zero_or_a_fifo_is_refused_at_once() {
    let dir = scratch("special_mtl");
    assert!(std::process::Command::new("mkfifo").arg(dir.join("fifo.mtl")).status().unwrap().success());
    for (library, kind) in [("/dev/zero", "a device"), ("fifo.mtl", "a FIFO")] {
        let path = dir.join("m.obj");
        std::fs::write(&path, format!("mtllib {library}\n{TRIANGLE}")).unwrap();
        let s = within_10_s(path).unwrap();
        assert_eq!(s.len(), 1);
        assert!(has_warning(&s, &format!("not a regular file ({kind})")), "{library}: {:?}", s.warnings);
    }
}

#[cfg(unix)]
#[test]
fn a_scene_linked_to_dev_zero_or_a_fifo_is_refused_at_once() {
    let dir = scratch("special_scene");
    std::os::unix::fs::symlink("/dev/zero", dir.join("zero.obj")).unwrap();
    assert!(std::process::Command::new("mkfifo").arg(dir.join("fifo.obj")).status().unwrap().success());
    for (name, kind) in [("zero.obj", "a device"), ("fifo.obj", "a FIFO")] {
        match within_10_s(dir.join(name)) {
            Err(e @ SceneError::Io { .. }) => {
                let e = e.to_string();
                assert!(e.contains(name) && e.contains(&format!("not a regular file ({kind})")), "{e}");
            }
            other => panic!("{name}: expected an I/O error, got {other:?}"),
        }
    }
}

#[test]
fn a_large_planar_face_is_one_polygon_not_a_fan_of_slivers() {
    let n = 30_000;
    let mut text = String::new();
    for i in 0..n {
        let a = i as f32 / n as f32 * std::f32::consts::TAU;
        text += &format!("v {} {} 0\n", a.cos(), a.sin());
    }
    text += "f";
    for i in 1..=n {
        text += &format!(" {i}");
    }
    let s = obj::parse(&text, Path::new("face.obj")).unwrap();
    assert_eq!((s.geometry.polygons.len(), s.geometry.triangles.len()), (1, 0), "{:?}", s.warnings);
    assert_eq!(s.geometry.polygons[0].count, n);
    // A bent face stays a fan, a convex planar quad two triangles, a concave one a polygon.
    let quads = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 1\nv 0 1 0\nv 0.2 0.2 0\n\
                 f 1 2 3 4\nf 1 2 3 5\nf 1 2 3 6\n";
    let s = obj::parse(quads, Path::new("quads.obj")).unwrap();
    assert_eq!((s.geometry.polygons.len(), s.geometry.triangles.len()), (1, 4));
    assert_eq!(s.geometry.polygons[0].count, 4);
}

#[test]
fn mtl_diffuse_colours_become_materials() {
    let s = obj::load(&data("colored.obj")).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let red =
        Material { color: [1.0, 0.0, 0.0], kd: 1.0, ks: 0.5, shine: 20.0, transmittance: 0.0, ior: 1.0 };
    let blue =
        Material { color: [0.0, 0.0, 1.0], kd: 1.0, ks: 0.0, shine: 0.0, transmittance: 0.75, ior: 1.3 };
    assert_eq!(s.materials, [DEFAULT_MATERIAL, red, blue]);
    assert_eq!(s.material_of, [0, 1, 2]);
}

#[test]
fn broken_mtl_is_a_warning() {
    let s = obj::load(&data("broken_mtl.obj")).unwrap();
    assert_eq!(s.len(), 1);
    assert!(has_warning(&s, "broken.mtl not read"), "{:?}", s.warnings);
    assert_eq!(s.material_of, [0]);
}

fn syntax(r: Result<Scene, SceneError>) -> (PathBuf, usize, String) {
    match r {
        Err(SceneError::Syntax { path, line, message }) => (path, line, message),
        other => panic!("expected a syntax error, got {other:?}"),
    }
}

#[test]
fn index_out_of_range_names_file_and_line() {
    let file = data("bad_index.obj");
    let (path, line, message) = syntax(obj::load(&file));
    assert_eq!((path, line), (file.clone(), 8));
    assert_eq!(message, "face vertex 3 refers to vertex 5, but the file defines only 4 vertices");
    let shown = obj::load(&file).unwrap_err().to_string();
    assert!(shown.contains("bad_index.obj:8:"), "{shown}");
}

/// A positive index may name a vertex defined after its face: the fault is the
/// index past the file's last vertex, or 0, wherever it lies.
#[test]
fn forward_references_are_read_and_the_index_at_fault_is_named() {
    let p = Path::new("fwd.obj");
    let s = obj::parse("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", p).unwrap();
    assert_eq!(s.len(), 1);
    let (_, line, message) = syntax(obj::parse("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", p));
    assert_eq!(
        (line, message.as_str()),
        (5, "face vertex 3 refers to vertex 9, but the file defines only 3 vertices")
    );
    let (_, line, message) = syntax(obj::parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 0 2 3\n", p));
    assert_eq!(line, 5);
    assert!(message.starts_with("face vertex 1: vertex index 0"), "{message}");
}

#[test]
fn negative_index_out_of_range_names_file_and_line() {
    let file = data("bad_negative.obj");
    let (path, line, message) = syntax(obj::load(&file));
    assert_eq!((path, line), (file, 4));
    assert_eq!(
        message,
        "face vertex 3 refers to vertex -4, but only 3 vertices are defined before this line"
    );
}

#[test]
fn bad_number_names_the_line() {
    let (_, line, message) = syntax(obj::load(&data("bad_number.obj")));
    assert_eq!(line, 3);
    assert!(message.starts_with("expected 3 numbers after 'v'"), "{message}");
}

#[test]
fn missing_file_is_an_io_error() {
    assert!(matches!(obj::load(&data("absent.obj")), Err(SceneError::Io { .. })));
}

#[test]
fn infinite_coordinate_names_the_line() {
    let (_, line, message) = syntax(obj::load(&data("infinite.obj")));
    assert_eq!((line, message.as_str()), (2, "a vertex coordinate is not a finite number"));
}

#[test]
fn box_wider_than_f32_holds_is_an_error() {
    let text = "v -2e38 0 0\nv 2e38 0 0\nv 0 1 0\nf 1 2 3\n";
    let err = obj::parse(text, Path::new("wide.obj")).unwrap_err();
    assert!(matches!(err, SceneError::Range { .. }), "{err:?}");
    assert!(err.to_string().starts_with("wide.obj: the scene's box spans -2e38 .. 2e38 on x"), "{err}");
}
