//! Wavefront OBJ meshes, read with `tobj`.
//!
//! A face of three vertices is a triangle. A larger face that is planar (within
//! 1e-4 of its size) is one polygon primitive, which a concave face needs and
//! which keeps a face of thousands of vertices one primitive, not thousands of
//! slivers; a planar convex quad is two triangles, the same surface at less cost
//! per test; a face that is not planar is fan-triangulated (n − 2 triangles).
//! Negative (relative) indices, CRLF line ends and a leading byte-order mark (with
//! a warning) are accepted. The `.mtl` diffuse colours become materials, one per
//! material in the libraries plus a default (index 0) for faces without one; a
//! missing or broken library, and the materials that fall back to the default, are
//! one warning. Faces with fewer than three vertices are skipped and zero-area
//! triangles kept (no ray hits them), each counted in a warning. An OBJ file has
//! no camera and no lights.

use super::{
    DEFAULT_MATERIAL, Scene, SceneBuilder, SceneError, planar, polygon_normal, read_regular, read_text,
    shown, skip_bom, within_range,
};
use crate::layout::Material;
use glam::Vec3;
use std::cell::RefCell;
use std::collections::HashSet;
use std::path::Path;
use tobj::LoadError;

/// Reads the OBJ file at `path` and the material libraries it names; the scene
/// is named after the file stem.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    let (text, utf8_warning) = read_text(path)?;
    let mut scene = parse(&text, path)?;
    scene.warnings.splice(0..0, utf8_warning);
    scene.sources.insert(0, path.to_path_buf());
    Ok(scene)
}

/// Parses OBJ `text`; `path` names the file in errors, gives the scene name, and
/// its folder holds the material libraries the text names.
pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
    let mut b = SceneBuilder::default();
    let (text, bom) = skip_bom(text);
    b.warnings.extend(bom);

    // tobj reads polylines (`l`) as faces: blank those lines, keeping the numbering.
    // It also refuses a file where only some vertices carry a colour: drop colours.
    let mut polylines = 0;
    let mut filtered = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("l") => polylines += 1,
            Some("v") if words.clone().count() == 6 => {
                let xyz: Vec<&str> = words.take(3).collect();
                filtered.push_str("v ");
                filtered.push_str(&xyz.join(" "));
            }
            _ => {
                filtered.push_str(line);
                continue;
            }
        }
        if line.ends_with('\n') {
            filtered.push('\n');
        }
    }
    if polylines > 0 {
        b.warnings.push(format!("polylines ('l') ignored: {polylines}"));
    }

    let dir = path.parent().unwrap_or(Path::new(""));
    let unread = RefCell::new(Vec::new());
    let sources = RefCell::new(Vec::new());
    // The libraries are read as the scene is: regular files only, up to their length.
    let read_library = |name: &Path| {
        let file = dir.join(name);
        let result = match read_regular(&file) {
            Ok(bytes) => {
                sources.borrow_mut().push(file.clone());
                tobj::load_mtl_buf(&mut String::from_utf8_lossy(&bytes).as_bytes()).map_err(|e| e.to_string())
            }
            Err(e) => Err(e.to_string()),
        };
        result.map_err(|why| {
            unread.borrow_mut().push(format!("material library {} not read ({why})", file.display()));
            LoadError::MaterialParseError
        })
    };
    // Not `triangulate`: faces are kept whole (see the module documentation), and
    // tobj would turn faces of 1 or 2 vertices into triangles with repeated
    // corners, and fail on an `f` with none.
    let options = tobj::LoadOptions { single_index: true, triangulate: false, ..Default::default() };
    let (models, materials) = tobj::load_obj_buf(&mut filtered.as_bytes(), &options, read_library)
        .map_err(|e| obj_error(path, text, e))?;
    b.sources = sources.into_inner();
    // An error here was already reported by `read_library`.
    let materials = materials.unwrap_or_default();

    b.materials.push(DEFAULT_MATERIAL);
    b.materials.extend(materials.iter().map(material));
    b.warnings.extend(missing_materials(text, &materials, unread.into_inner()));

    let (mut short, mut degenerate) = (0usize, 0usize);
    let mut corners = Vec::new();
    for model in &models {
        let mesh = &model.mesh;
        if mesh.positions.iter().any(|x| !x.is_finite()) {
            let infinite = |x: &&str| x.parse::<f32>().is_ok_and(|x| !x.is_finite());
            let line = find_line(text, |k, f| k == "v" && f.iter().any(infinite));
            return Err(fault(path, line, "a vertex coordinate is not a finite number".into()));
        }
        let m = mesh.material_id.filter(|&i| i < materials.len()).map_or(0, |i| i as u32 + 1);
        let pos = |i: u32| {
            let i = 3 * i as usize;
            [mesh.positions[i], mesh.positions[i + 1], mesh.positions[i + 2]]
        };
        let arities: Box<dyn Iterator<Item = usize>> = if mesh.face_arities.is_empty() {
            Box::new(std::iter::repeat_n(3, mesh.indices.len() / 3))
        } else {
            Box::new(mesh.face_arities.iter().map(|&n| n as usize))
        };
        let mut start = 0;
        for n in arities {
            let face = &mesh.indices[start..start + n];
            start += n;
            if n < 3 {
                short += 1;
                continue;
            }
            corners.clear();
            corners.extend(face.iter().map(|&i| pos(i)));
            if n > 3 && !convex_quad(&corners) && planar(&corners) && b.polygon(&corners, m) {
                continue;
            }
            for k in 1..n - 1 {
                let v = [corners[0], corners[k], corners[k + 1]];
                let [a, p, q] = v.map(Vec3::from_array);
                if (p - a).cross(q - a) == Vec3::ZERO {
                    degenerate += 1;
                }
                b.triangle(v, m);
            }
        }
    }
    if short > 0 {
        b.warnings.push(format!("faces with fewer than 3 vertices skipped: {short}"));
    }
    if degenerate > 0 {
        b.warnings.push(format!("triangles with no area kept (no ray hits them): {degenerate}"));
    }
    let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    within_range(b.finish(name), path)
}

/// Is `v` a planar, strictly convex quad (whose fan of two triangles covers it
/// exactly)?
fn convex_quad(v: &[[f32; 3]]) -> bool {
    let [a, b, c, d] = v else { return false };
    let Some(n) = polygon_normal(v) else { return false };
    let p = [a, b, c, d].map(|p| Vec3::from_array(*p));
    planar(v) && (0..4).all(|i| (p[(i + 1) % 4] - p[i]).cross(p[(i + 2) % 4] - p[(i + 1) % 4]).dot(n) > 0.0)
}

/// One warning for the material libraries not read (`unread`) and the `usemtl`
/// names that none of `materials` has, which fall back to the default; none when
/// all were found.
fn missing_materials(text: &str, materials: &[tobj::Material], unread: Vec<String>) -> Option<String> {
    let known: HashSet<&str> = materials.iter().map(|m| m.name.as_str()).collect();
    let mut missing = HashSet::new();
    let mut first = None;
    for (i, line) in text.lines().enumerate() {
        if let Some(("usemtl", name)) = line.trim().split_once(char::is_whitespace) {
            let name = name.trim();
            if !known.contains(name) && missing.insert(name) && first.is_none() {
                first = Some((name, i + 1));
            }
        }
    }
    let fallback = match first {
        Some((name, line)) => format!(
            "{} material(s) not found, the default used (the first, '{}', at line {line})",
            missing.len(),
            shown(name)
        ),
        None => "no material falls back to the default".to_string(),
    };
    match (unread.is_empty(), first.is_some()) {
        (true, false) => None,
        (true, true) => Some(fallback),
        (false, _) => Some(format!("{}; {fallback}", unread.join("; "))),
    }
}

/// An `.mtl` material: the diffuse colour with Kd 1; Ks the mean specular
/// colour; the Phong exponent Ns; transmittance 1 − d; index of refraction Ni.
fn material(m: &tobj::Material) -> Material {
    let d = DEFAULT_MATERIAL;
    let finite = |x: f32, default: f32| if x.is_finite() { x } else { default };
    let color = m.diffuse.map_or(d.color, |c| c.map(|x| finite(x, 1.0)));
    Material {
        color,
        kd: d.kd,
        ks: m.specular.map_or(d.ks, |s| finite((s[0] + s[1] + s[2]) / 3.0, d.ks)),
        shine: m.shininess.map_or(d.shine, |x| finite(x, d.shine)),
        transmittance: m.dissolve.map_or(d.transmittance, |x| finite(1.0 - x, d.transmittance)),
        ior: m.optical_density.map_or(d.ior, |x| finite(x, d.ior)),
    }
}

/// The error for a file tobj refused, with the line at fault when it can be found.
fn obj_error(path: &Path, text: &str, e: LoadError) -> SceneError {
    let fault = match e {
        LoadError::FaceVertexOutOfBounds => bad_index(text, 0, "v", ["vertex", "vertices"]),
        LoadError::FaceTexCoordOutOfBounds => {
            bad_index(text, 1, "vt", ["texture coordinate", "texture coordinates"])
        }
        LoadError::FaceNormalOutOfBounds => bad_index(text, 2, "vn", ["normal", "normals"]),
        LoadError::PositionParseError | LoadError::ScalingByZeroError | LoadError::ColorParseError => {
            find_line(text, |k, f| k == "v" && !valid_vertex(f)).map(|l| {
                (l, "expected 3 numbers after 'v', then optionally a nonzero w or an r g b colour".into())
            })
        }
        LoadError::TexcoordParseError => find_line(text, |k, f| k == "vt" && !numbers(f, 2))
            .map(|l| (l, "expected at least 2 numbers after 'vt'".into())),
        LoadError::NormalParseError => find_line(text, |k, f| k == "vn" && !numbers(f, 3))
            .map(|l| (l, "expected 3 numbers after 'vn'".into())),
        LoadError::FaceParseError => find_line(text, |k, f| {
            k == "f" && !f.iter().all(|v| valid_face_vertex(v))
        })
        .map(|l| (l, "expected face vertices of the form v, v/vt, v//vn or v/vt/vn (whole numbers)".into())),
        LoadError::MaterialParseError => find_line(text, |k, f| k == "usemtl" && f.is_empty())
            .map(|l| (l, "expected a material name after 'usemtl'".into())),
        _ => None,
    };
    match fault {
        Some((line, message)) => SceneError::Syntax { path: path.to_path_buf(), line, message },
        None => SceneError::Obj { path: path.to_path_buf(), message: e.to_string() },
    }
}

/// A syntax error at `line` if it is known, else an error naming only the file.
fn fault(path: &Path, line: Option<usize>, message: String) -> SceneError {
    match line {
        Some(line) => SceneError::Syntax { path: path.to_path_buf(), line, message },
        None => SceneError::Obj { path: path.to_path_buf(), message },
    }
}

/// The 1-based number of the first line whose keyword and fields satisfy `bad`.
fn find_line(text: &str, bad: impl Fn(&str, &[&str]) -> bool) -> Option<usize> {
    text.lines().enumerate().find_map(|(i, line)| {
        let mut words = line.split_whitespace();
        let keyword = words.next()?;
        let fields: Vec<&str> = words.collect();
        bad(keyword, &fields).then_some(i + 1)
    })
}

/// Do the first `n` fields exist and parse as numbers?
fn numbers(f: &[&str], n: usize) -> bool {
    f.len() >= n && f[..n].iter().all(|x| x.parse::<f32>().is_ok())
}

/// A `v` line as tobj accepts it: `x y z`, `x y z w` with w ≠ 0, or `x y z r g b`.
fn valid_vertex(f: &[&str]) -> bool {
    numbers(f, 3)
        && match f.len() {
            3 | 6 => true,
            4 => f[3].parse::<f32>().is_ok_and(|w| w != 0.0),
            _ => false,
        }
}

fn valid_face_vertex(v: &str) -> bool {
    let parts: Vec<&str> = v.split('/').collect();
    parts.len() <= 3 && parts.iter().all(|p| p.is_empty() || p.parse::<isize>().is_ok())
}

/// The first face line with an index (part `slot` of `v/vt/vn`) that names no
/// element of kind `keyword` (`one`, `many` in words), and a message saying so. A
/// positive index may name any element of the file, a negative one counts back
/// from the last defined before its line, and 0 names none.
fn bad_index(text: &str, slot: usize, keyword: &str, [one, many]: [&str; 2]) -> Option<(usize, String)> {
    let is_element = |line: &str| line.split_whitespace().next() == Some(keyword);
    let total = text.lines().filter(|l| is_element(l)).count() as i64;
    let mut defined = 0i64;
    for (i, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some(k) if k == keyword => defined += 1,
            Some("f") => {
                for (n, v) in words.enumerate() {
                    let Some(Ok(x)) = v.split('/').nth(slot).filter(|s| !s.is_empty()).map(str::parse::<i64>)
                    else {
                        continue;
                    };
                    let vertex = n + 1;
                    let message = match x {
                        0 => format!(
                            "face vertex {vertex}: {one} index 0 (indices start at 1, or at -1 counting back)"
                        ),
                        x if x > total => {
                            format!(
                                "face vertex {vertex} refers to {one} {x}, but the file defines only {total} {many}"
                            )
                        }
                        x if -x > defined => format!(
                            "face vertex {vertex} refers to {one} {x}, but only {defined} {many} are defined before this line"
                        ),
                        _ => continue,
                    };
                    return Some((i + 1, message));
                }
            }
            _ => {}
        }
    }
    None
}
