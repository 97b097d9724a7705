//! The NFF reader on small hand-written files: every entity, and errors that name
//! their line.

use ropebsp::layout::{Camera, Cone, Light, Material, Sphere};
use ropebsp::scene::{DEFAULT_MATERIAL, Scene, SceneError, nff};
use std::path::{Path, PathBuf};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

/// The line and message of a syntax error.
fn syntax(r: Result<Scene, SceneError>) -> (usize, String) {
    match r {
        Err(SceneError::Syntax { line, message, .. }) => (line, message),
        other => panic!("expected a syntax error, got {other:?}"),
    }
}

fn parse(text: &str) -> Result<Scene, SceneError> {
    nff::parse(text, Path::new("test.nff"))
}

#[test]
fn every_entity_with_crlf_tabs_comments_and_both_cone_layouts() {
    let s = nff::load(&data("all_entities.nff")).unwrap();
    assert_eq!(s.name, "all_entities");
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert_eq!(s.background, [0.1, 0.2, 0.3]);
    let camera = Camera {
        from: [0.0, -5.0, 1.0],
        at: [0.0; 3],
        up: [0.0, 0.0, 1.0],
        angle: 45.0,
        resolution: [64, 48],
    };
    assert_eq!(s.camera, Some(camera));
    let lights = [
        Light { position: [1.0, 2.0, 3.0], color: [1.0; 3] },
        Light { position: [4.0, 5.0, 6.0], color: [0.5; 3] },
    ];
    assert_eq!(s.lights, lights);
    let surface =
        Material { color: [1.0, 0.5, 0.0], kd: 0.8, ks: 0.2, shine: 10.0, transmittance: 0.0, ior: 1.5 };
    assert_eq!(s.materials, [DEFAULT_MATERIAL, surface]);

    let g = &s.geometry;
    // `p 3` and the 3-vertex `pp` are triangles; the quad stays a polygon.
    assert_eq!((g.triangles.len(), g.polygons.len(), g.spheres.len(), g.cones.len()), (2, 1, 1, 2));
    assert_eq!(g.triangles[0].v, [[0.0, 0.0, -1.0], [1.0, 0.0, -1.0], [0.0, 1.0, -1.0]]);
    assert_eq!(g.triangles[1].v, [[0.0, 0.0, 3.0], [1.0, 0.0, 3.0], [0.0, 1.0, 3.0]]);
    assert_eq!(g.polygons[0].count, 4);
    assert_eq!(g.polygons[0].normal, [0.0, 0.0, 1.0]);
    assert_eq!(g.spheres[0], Sphere { center: [0.0; 3], radius: 1.0 });
    let spd_layout = Cone { base: [0.0; 3], base_radius: 1.0, apex: [0.0, 0.0, 2.0], apex_radius: 0.5 };
    let document_layout =
        Cone { base: [1.0, 1.0, 0.0], base_radius: 0.25, apex: [1.0, 1.0, 1.0], apex_radius: 0.25 };
    assert_eq!(g.cones[..], [spd_layout, document_layout]);
    // Layout order is triangles, polygons, spheres, cones; the sphere came before any `f`.
    assert_eq!(s.material_of, [1, 1, 1, 0, 1, 1]);
}

#[test]
fn truncated_polygon_names_the_line() {
    let (line, message) = syntax(nff::load(&data("truncated_polygon.nff")));
    assert_eq!(line, 4);
    assert_eq!(message, "unexpected end of file: polygon at line 2 with 5 vertices has only 2");
    let err = nff::load(&data("truncated_polygon.nff")).unwrap_err().to_string();
    assert!(err.contains("truncated_polygon.nff:4:"), "{err}");
}

#[test]
fn letter_for_a_number_names_the_line_and_the_field() {
    let (line, message) = syntax(nff::load(&data("letter_for_number.nff")));
    assert_eq!(line, 5);
    assert_eq!(
        message,
        "expected a number for the y coordinate of vertex 2 of the polygon at line 3, found 'abc'"
    );
}

#[test]
fn unknown_keyword_names_the_line() {
    let (line, message) = syntax(nff::load(&data("unknown_keyword.nff")));
    assert_eq!((line, message.as_str()), (4, "unknown keyword 'q'"));
}

#[test]
fn comments_only_is_an_empty_scene() {
    let s = nff::load(&data("comments_only.nff")).unwrap();
    assert!(s.is_empty());
    assert_eq!(s.camera, None);
}

#[test]
fn comments_after_numbers_and_on_their_own_lines() {
    let s = parse("s 1 2 3 4 # a sphere\n# s 9 9 9 9\ns 0 0 0 1#tight\n").unwrap();
    assert_eq!(s.geometry.spheres.len(), 2);
}

#[test]
fn lights_with_and_without_colour() {
    let s = parse("l 1 2 3\nl 4 5 6 0.1 0.2 0.3\nl 7 8 9\ns 0 0 0 1").unwrap();
    let colors: Vec<[f32; 3]> = s.lights.iter().map(|l| l.color).collect();
    assert_eq!(colors, [[1.0; 3], [0.1, 0.2, 0.3], [1.0; 3]]);
}

#[test]
fn numbers_in_c_style() {
    let s = parse("s 12 -2.55836e-17 +.5 1E-1\n").unwrap();
    assert_eq!(s.geometry.spheres[0], Sphere { center: [12.0, -2.55836e-17, 0.5], radius: 0.1 });
}

#[test]
fn bad_numbers_are_errors() {
    assert_eq!(
        syntax(parse("s 0 0 0 nan")).1,
        "expected a finite number for the radius of the sphere, found 'nan'"
    );
    assert_eq!(
        syntax(parse("\ns 0 inf 0 1")),
        (2, "expected a finite number for the y coordinate of the sphere, found 'inf'".into())
    );
    assert_eq!(
        syntax(parse("s 0 0 0 1e39")).1,
        "the number '1e39' for the radius of the sphere is out of range"
    );
    assert_eq!(
        syntax(parse("s 0 0 0")),
        (1, "unexpected end of file: expected a number for the radius of the sphere at line 1".into())
    );
}

#[test]
fn polygon_counts() {
    let (line, message) = syntax(parse("s 0 0 0 1\np 2\n0 0 0\n1 0 0\n"));
    assert_eq!(
        (line, message.as_str()),
        (2, "a polygon needs at least 3 vertices, found a vertex count of 2")
    );
    let (line, message) = syntax(parse("p x\n"));
    assert_eq!(line, 1);
    assert!(message.starts_with("expected the vertex count of the polygon"), "{message}");
    // A vertex list cut short by the next entity.
    let (line, message) = syntax(parse("p 4\n0 0 0\n1 0 0\n1 1 0\ns 0 0 0 1\n"));
    assert_eq!(line, 5);
    assert_eq!(
        message,
        "expected a number for the x coordinate of vertex 4 of the polygon at line 1, found 's'"
    );
    let (line, message) = syntax(parse("pp 3\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0\n"));
    assert_eq!(
        (line, message.as_str()),
        (4, "unexpected end of file: polygonal patch ('pp') at line 1 with 3 vertices has only 2")
    );
}

#[test]
fn polygon_without_area_is_skipped_with_a_warning() {
    let s = parse("p 3\n0 0 0\n1 1 1\n2 2 2\np 3\n0 0 0\n1 0 0\n0 1 0\n").unwrap();
    assert_eq!(s.len(), 1);
    assert_eq!(s.warnings, ["polygons with no area skipped: 1 (first at line 1)"]);
}

/// A polygon far larger or smaller than 1 keeps its normal and is hit: Newell's
/// sum at ±1e10 overflows `f32`, at ±1e-25 it underflows.
#[test]
fn huge_and_tiny_polygons_keep_their_normal() {
    use glam::Vec3;
    use ropebsp::geom::Ray;
    for r in ["1e10", "1e30", "1e-25"] {
        let s = parse(&format!("p 4\n-{r} -{r} 0\n{r} -{r} 0\n{r} {r} 0\n-{r} {r} 0\n")).unwrap();
        assert!(s.warnings.is_empty(), "{r}: {:?}", s.warnings);
        let g = s.geometry.view();
        assert_eq!((g.len(), g.polygons[0].normal), (1, [0.0, 0.0, 1.0]), "{r}");
        let ray = Ray::new(Vec3::new(0.0, 0.0, 1.0), -Vec3::Z);
        assert_eq!(g.intersect(0, &ray), Some(1.0), "{r}");
    }
}

#[test]
fn polygons_out_of_their_plane_are_read_with_a_warning() {
    let s = parse("p 4\n0 0 0\n1 0 0\n1 1 0\n0 1 0\np 4\n-2 -2 -2\n2 -2 -2\n3 2 -2\n-2 2 27\n").unwrap();
    assert_eq!(s.len(), 2);
    assert_eq!(
        s.warnings,
        ["polygons not planar, traced in the plane through their first vertex: 1 (first at line 6)"]
    );
}

#[test]
fn too_many_numbers_are_reported() {
    let (line, message) = syntax(parse("s 0 0 0 1 2\n"));
    assert_eq!(line, 1);
    assert!(message.contains("found the number '2'"), "{message}");
}

#[test]
fn view_block_checks() {
    let view = "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 30\nhither 1\nresolution 10 10\n";
    assert!(parse(view).unwrap().camera.is_some());
    let (line, message) = syntax(parse(&view.replace("resolution 10 10\n", "")));
    assert_eq!((line, message.as_str()), (1, "the view block has no 'resolution' line"));
    let (line, message) = syntax(parse(&view.replace("angle 30", "angle 180")));
    assert_eq!(line, 5);
    assert!(message.contains("between 0 and 180"), "{message}");
    let (line, message) = syntax(parse(&view.replace("10 10", "10 0.5")));
    assert_eq!(line, 7);
    assert!(message.contains("the image height") && message.contains("'0.5'"), "{message}");
    let (line, message) = syntax(parse(&view.replace("up 0 1 0", "up 0 0 2")));
    assert_eq!((line, message.as_str()), (4, "the up vector is zero or parallel to the view direction"));
}

#[test]
fn odd_spheres_and_cones_warn() {
    let s = parse("s 0 0 0 0\ns 0 0 0 -1\nc 0 0 0 1 0 0 0 1\nc 0 0 0 -1 0 0 1 -1\n").unwrap();
    assert_eq!(s.geometry.spheres[..], [Sphere { center: [0.0; 3], radius: 1.0 }]);
    assert_eq!(s.geometry.cones.len(), 1);
    assert_eq!(s.geometry.cones[0].base_radius, 1.0);
    assert_eq!(s.warnings.len(), 4, "{:?}", s.warnings);
}

#[test]
fn missing_file_is_an_io_error() {
    assert!(matches!(nff::load(&data("no such file.nff")), Err(SceneError::Io { .. })));
}

#[test]
fn what_f32_cannot_hold_is_refused_or_skipped() {
    // A sphere or cone whose box overflows is an error at its line.
    assert_eq!(
        syntax(parse("s 0 0 0 1\ns 3e38 0 0 1e38\n")),
        (2, "the sphere reaches beyond the range of f32".into())
    );
    let (line, message) = syntax(parse("c 0 0 0 1 1e20 1e20 1e20 2\n"));
    assert_eq!((line, message.as_str()), (1, "the cone reaches beyond the range of f32"));
    // A cone whose axis is too short to square has no length: skipped, with a warning.
    let s = parse("s 0 0 0 1\nc 0 0 0 1 1e-30 0 0 1\n").unwrap();
    assert!(s.geometry.cones.is_empty() && s.bounds().is_finite());
    assert!(s.warnings.iter().any(|w| w.contains("cones with no length")), "{:?}", s.warnings);
    // Finite primitives whose box is wider than f32 holds.
    match parse("s -2e38 0 0 1\ns 2e38 0 0 1\n") {
        Err(SceneError::Range { message, .. }) => assert!(message.contains("on x"), "{message}"),
        other => panic!("expected a range error, got {other:?}"),
    }
}

#[test]
fn an_up_vector_that_underflows_when_normalised_is_refused() {
    let view = "v\nfrom 0 0 5\nat 0 0 0\nup 0 1e-30 0\nangle 30\nhither 1\nresolution 10 10\ns 0 0 0 1\n";
    let (line, message) = syntax(parse(view));
    assert_eq!(line, 4);
    assert!(message.contains("up vector") && message.contains("too short"), "{message}");
    // The same direction at a length f32 normalises is accepted.
    assert!(parse(&view.replace("1e-30", "1e-10")).unwrap().camera.is_some());
    let (line, message) =
        syntax(parse(&view.replace("from 0 0 5", "from 0 0 1e-30").replace("1e-30 0", "1 0")));
    assert_eq!(line, 3, "{message}");
    assert!(message.contains("too close to the eye position"), "{message}");
}

#[test]
fn a_byte_order_mark_is_skipped_with_a_note() {
    let s = parse("\u{feff}s 0 0 0 1\n").unwrap();
    assert_eq!(s.geometry.spheres.len(), 1);
    assert!(s.warnings.iter().any(|w| w.contains("byte-order mark")), "{:?}", s.warnings);
}

#[test]
fn a_huge_bad_token_is_cut_short_in_the_message() {
    let token = "x".repeat(1 << 20);
    for text in
        [format!("s 0 0 {token} 1\n"), format!("{token}\n"), format!("p 3\n0 0 0\n1 0 \x1b[2J{token}\n")]
    {
        let (_, message) = syntax(parse(&text));
        assert!(
            message.len() < 300 && message.contains("xxx…"),
            "{} bytes: {}",
            message.len(),
            &message[..300]
        );
        assert!(!message.contains('\x1b'), "{message}");
    }
}
