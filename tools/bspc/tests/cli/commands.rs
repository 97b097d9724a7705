//! The commands' work and their failures on bad scenes, end to end: `render`
//! writes an image of the scene and a heatmap with its colour bar, `check` of a
//! `.bsp` file agrees with brute force, and `build` of a malformed scene says
//! which file and line is wrong and writes nothing.

use crate::{bspc, tempdir};
use std::path::Path;

/// The width, height and RGB bytes of a PNG file.
fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut rgb = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut rgb).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    rgb.truncate(info.buffer_size());
    (info.width, info.height, rgb)
}

/// The number of distinct colours among the pixels.
fn colours(rgb: &[u8]) -> usize {
    let mut c: Vec<&[u8]> = rgb.chunks(3).collect();
    c.sort();
    c.dedup();
    c.len()
}

#[test]
fn render_writes_the_scene_and_a_heatmap() {
    let dir = tempdir("commands-render");
    let image = dir.join("balls.png");
    let o = bspc(&["render", "spd:balls:2", "-o", image.to_str().unwrap(), "--size", "32", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (w, h, rgb) = read_png(&image);
    assert_eq!((w, h), (32, 32));
    // Floor, spheres, shading and background: many colours, not a blank image.
    assert!(colours(&rgb) > 50, "{} colours", colours(&rgb));
    let heat = dir.join("steps.png");
    let heat_path = heat.to_str().unwrap();
    let o =
        bspc(&["render", "spd:balls:2", "-o", heat_path, "--size", "32", "--quiet", "--heatmap", "steps"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (w, h, rgb) = read_png(&heat);
    // The image, with the labelled colour bar below it.
    assert!(w == 32 && h > 32, "{w} x {h}");
    assert!(colours(&rgb[..32 * 32 * 3]) > 5, "a heatmap of one colour");
}

/// A `.bsp` file renders in place, to the same bytes as its scene: the image
/// depends on the hits alone, and every traversal finds brute force's.
#[test]
fn render_of_a_file_is_the_render_of_its_scene() {
    let dir = tempdir("commands-render-file");
    let (file, a, b, c) = (dir.join("balls.bsp"), dir.join("a.png"), dir.join("b.png"), dir.join("c.png"));
    let path = |p: &Path| p.to_str().unwrap().to_string();
    let o = bspc(&["build", "spd:balls:2", "-o", &path(&file), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for (scene, out, extra) in
        [(path(&file), &a, None), ("spd:balls:2".to_string(), &b, None), (path(&file), &c, Some("stack"))]
    {
        let mut args = vec!["render", &scene, "-o", out.to_str().unwrap(), "--size", "48", "--quiet"];
        if let Some(t) = extra {
            args.extend(["--traversal", t]);
        }
        let o = bspc(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(stdout.contains("heap at most"), "{stdout}");
    }
    let bytes = |p: &Path| std::fs::read(p).unwrap();
    assert!(colours(&read_png(&a).2) > 50);
    assert_eq!(bytes(&a), bytes(&b), "the file's image and the scene's differ");
    assert_eq!(bytes(&a), bytes(&c), "the file's stack traversal draws another image");
    // Rope traversals need the ropes the file lacks.
    let bare = dir.join("bare.bsp");
    let o = bspc(&["build", "spd:balls:2", "--ropes", "none", "-o", &path(&bare), "--quiet"]);
    assert!(o.status.success());
    let o = bspc(&["render", &path(&bare), "-o", &path(&dir.join("d.png")), "--traversal", "rope-trees"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("ropes"), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn check_traces_a_file_in_place() {
    let dir = tempdir("commands-check");
    let file = dir.join("tetra.bsp");
    let o = bspc(&["build", "spd:tetra:3", "-o", file.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = bspc(&["check", file.to_str().unwrap(), "--size", "24", "--rays", "500", "--quiet"]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{out}{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("tree (file)") && out.contains("all methods agree with brute force"), "{out}");
}

#[test]
fn a_malformed_scene_is_named_with_its_line_and_nothing_is_written() {
    let dir = tempdir("commands-malformed");
    let out = dir.join("never.bsp");
    for (name, text, says) in [
        ("sphere.nff", "v\nfrom 0 0 5\ns 0 0 0\n", "radius of the sphere"),
        ("face.obj", "v 0 0 0\nv 1 0 0\nf 1 2 9\n", "refers to vertex 9"),
    ] {
        let scene = dir.join(name);
        std::fs::write(&scene, text).unwrap();
        let o = bspc(&["build", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--quiet"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{name} was accepted");
        assert!(err.contains(&format!("{}:3:", scene.display())) && err.contains(says), "{name}: {err}");
        assert!(!out.exists(), "{name}: a file was written");
    }
}

/// A scene of comments only is built into a file of one empty leaf, with a
/// warning, and its box and bytes per primitive are shown as absent, not as
/// infinities or the file's whole size.
#[test]
fn an_empty_scene_is_built_with_a_warning() {
    let dir = tempdir("commands-empty");
    let scene = dir.join("empty.nff");
    std::fs::write(&scene, "# nothing here\n").unwrap();
    let out = dir.join("empty.bsp");
    let o = bspc(&["build", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--quiet"]);
    let (stdout, stderr) = (String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("holds no primitives"), "{stderr}");
    assert!(stdout.contains("0 primitives (none), no box") && !stdout.contains("inf"), "{stdout}");
    assert!(stdout.contains("- bytes per primitive"), "{stdout}");
    let o = bspc(&["check", out.to_str().unwrap(), "--size", "8", "--rays", "100", "--quiet"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("all methods agree"));
}

/// A file whose bytes changed after it was written can still be accepted (its
/// primitives are not checked against its tree, only its checksums tell) and
/// answer wrongly: `check` says so and points to `info --verify`.
#[test]
fn a_corrupt_file_that_answers_wrongly_is_pointed_to_verify() {
    let dir = tempdir("corrupt-verify");
    let file = dir.join("tetra.bsp");
    let path = file.to_str().unwrap();
    // Without triangle blocks, which would no longer match the triangles moved
    // below, and open would refuse the file.
    let o = bspc(&["build", "spd:tetra:3", "-o", path, "--quiet", "--no-triangle-blocks"]);
    assert!(o.status.success());
    let mut bytes = std::fs::read(&file).unwrap();
    let f = ropebsp::file::BspFile::from_bytes(&bytes).unwrap();
    let triangles = f.sections().find(|s| s.kind == ropebsp::file::SectionKind::TRIANGLES.0).unwrap();
    // Every vertex of the first eight triangles moved far to +x.
    for k in 0..8 * 9 {
        let at = triangles.offset as usize + 4 * k;
        if k % 3 == 0 {
            bytes[at..at + 4].copy_from_slice(&5.0f32.to_le_bytes());
        }
    }
    drop(f);
    std::fs::write(&file, &bytes).unwrap();
    let o = bspc(&["check", path, "--size", "32", "--rays", "2000", "--quiet", "--sah-only"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "the corrupt file agreed: {}", String::from_utf8_lossy(&o.stdout));
    assert!(err.contains("--verify"), "{err}");
}

#[test]
fn build_writes_triangle_blocks_unless_told_not_to() {
    let dir = tempdir("triangle-blocks");
    let (with, without) = (dir.join("with.bsp"), dir.join("without.bsp"));
    let path = |p: &Path| p.to_str().unwrap().to_string();
    for (out, extra) in [(&with, None), (&without, Some("--no-triangle-blocks"))] {
        let mut args =
            vec!["build".to_string(), "spd:tetra:3".into(), "-o".into(), path(out), "--quiet".into()];
        args.extend(extra.map(String::from));
        let o = bspc(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(o.status.success(), "{}", crate::text(&o));
        assert_eq!(crate::text(&o).contains("triangle blocks"), extra.is_none(), "{}", crate::text(&o));
    }
    let f = ropebsp::file::open(&with).unwrap();
    assert_eq!(f.header().minor, 5);
    assert!(!f.tree().unwrap().triangle_blocks.is_empty());
    let g = ropebsp::file::open(&without).unwrap();
    assert!(g.tree().unwrap().triangle_blocks.is_empty());
    for file in [&with, &without] {
        let o = bspc(&["check", file.to_str().unwrap(), "--size", "24", "--rays", "500", "--quiet"]);
        assert!(o.status.success(), "{}", crate::text(&o));
    }
    let o = bspc(&["mem", with.to_str().unwrap()]);
    assert!(crate::text(&o).contains("bytes per triangle"), "{}", crate::text(&o));
    let o =
        bspc(&["build", "spd:tetra:2", "-o", &path(&without), "--structure", "grid", "--no-triangle-blocks"]);
    assert!(!o.status.success() && crate::text(&o).contains("--no-triangle-blocks applies to trees"));
}
