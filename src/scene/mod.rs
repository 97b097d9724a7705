//! Scenes: flat primitive arrays with materials, point lights and an optional camera.
//!
//! [`load`] reads a scene from an NFF or OBJ file, or generates one of the built-in
//! SPD scenes from a name like `spd:balls:4`.

pub mod nff;
pub mod obj;
pub mod spd;
mod view;

pub use view::SceneView;

use crate::geom::{Aabb, Geometry};
use crate::layout::{Camera, Cone, Light, Material, Polygon, Sphere, Triangle};
use glam::{DVec3, Vec3};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Reads or generates the scene that `spec` names: `spd:NAME` or `spd:NAME:SIZE`
/// for a built-in generator (see [`spd::GENERATORS`]), or the path of an `.nff`
/// or `.obj` file (the extension in any case).
pub fn load(spec: &str) -> Result<Scene, SceneError> {
    if let Some(rest) = spec.strip_prefix("spd:") {
        let (name, size) = match rest.split_once(':') {
            Some((name, size)) => (name, size.parse().map_err(|_| bad_size(spec, name, size))?),
            None => (rest, spd::default_size(rest)?),
        };
        return spd::generate(name, size);
    }
    let path = Path::new(spec);
    let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("nff") => nff::load(path),
        Some("obj") => obj::load(path),
        _ => Err(SceneError::Spec(format!(
            "scene '{}': expected a file ending in .nff or .obj, or a generator spd:NAME[:SIZE] ({})",
            shown(spec),
            spd::known()
        ))),
    }
}

/// The error for a generator spec whose size is no size the generator takes.
fn bad_size(spec: &str, name: &str, size: &str) -> SceneError {
    match spd::find(name) {
        Ok(g) => SceneError::Spec(format!(
            "scene '{}': '{}' is {} of {name}: its sizes are {} to {}",
            shown(spec),
            shown(size),
            if size.parse::<i128>().is_ok() { "no size" } else { "not a whole number, so no size" },
            g.min_size,
            g.max_size
        )),
        Err(e) => e,
    }
}

/// The surface of primitives that a file gives none for: white, purely diffuse.
pub const DEFAULT_MATERIAL: Material =
    Material { color: [1.0; 3], kd: 1.0, ks: 0.0, shine: 0.0, transmittance: 0.0, ior: 1.0 };

/// The most characters of a token that a message shows.
const SHOWN_CHARS: usize = 60;

/// `token` as a message shows it: control characters escaped, and cut after
/// [`SHOWN_CHARS`] characters with "…" (a bad token may be megabytes long).
pub(crate) fn shown(token: &str) -> String {
    let mut out = String::new();
    for (i, c) in token.chars().enumerate() {
        if i == SHOWN_CHARS {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// The bytes of the regular file at `path`, read up to the length its open
/// descriptor reports ([`crate::file::open_regular`]: a FIFO or a device is
/// refused at once, not read without end).
pub(crate) fn read_regular(path: &Path) -> std::io::Result<Vec<u8>> {
    let (file, len) = crate::file::open_regular(path)?;
    let mut bytes = Vec::new();
    bytes.try_reserve_exact(len as usize).map_err(|_| std::io::ErrorKind::OutOfMemory)?;
    file.take(len).read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// The text of the file at `path`, and a warning if it was not valid UTF-8 (the
/// invalid bytes are replaced, so that they show in any error about them). A
/// compressed or binary file (the gzip magic, a NUL byte) is refused.
fn read_text(path: &Path) -> Result<(String, Option<String>), SceneError> {
    let bytes = read_regular(path).map_err(|source| SceneError::Io { path: path.to_path_buf(), source })?;
    let binary = |line, message: String| SceneError::Syntax { path: path.to_path_buf(), line, message };
    if bytes.starts_with(&[0x1f, 0x8b]) {
        return Err(binary(
            1,
            "a gzip-compressed file (it starts with 1f 8b), not text: decompress it first".into(),
        ));
    }
    if let Some(at) = bytes.iter().position(|&b| b == 0) {
        let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
        return Err(binary(line, format!("a NUL byte at byte offset {at}: a binary file, not text")));
    }
    match String::from_utf8(bytes) {
        Ok(text) => Ok((text, None)),
        Err(e) => {
            let text = String::from_utf8_lossy(e.as_bytes()).into_owned();
            Ok((text, Some("not valid UTF-8; the invalid bytes were replaced".to_string())))
        }
    }
}

/// `text` without a leading UTF-8 byte-order mark, and a note if it had one.
fn skip_bom(text: &str) -> (&str, Option<String>) {
    match text.strip_prefix('\u{feff}') {
        Some(rest) => (rest, Some("a UTF-8 byte-order mark at the start was skipped".to_string())),
        None => (text, None),
    }
}

/// A scene: the primitives and what a renderer needs besides them.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// A short name (the file stem, or the generator spec).
    pub name: String,
    /// The primitives, in one global index space.
    pub geometry: Geometry,
    /// Surfaces, referred to by `material_of`.
    pub materials: Vec<Material>,
    /// The material index of every primitive, by global index.
    pub material_of: Vec<u32>,
    /// Point lights.
    pub lights: Vec<Light>,
    /// The view, if the scene defines one.
    pub camera: Option<Camera>,
    /// Background colour.
    pub background: [f32; 3],
    /// What the reader skipped or assumed, one line each.
    pub warnings: Vec<String>,
    /// The files read: the scene file, then the material libraries it names.
    pub sources: Vec<PathBuf>,
}

impl Scene {
    /// The scene, borrowed, as a renderer reads it.
    pub fn view(&self) -> SceneView<'_> {
        SceneView {
            geometry: self.geometry.view(),
            materials: &self.materials,
            material_of: &self.material_of,
            lights: &self.lights,
            camera: self.camera,
            background: self.background,
        }
    }

    /// The number of primitives.
    pub fn len(&self) -> usize {
        self.material_of.len()
    }

    /// Does the scene have no primitive?
    pub fn is_empty(&self) -> bool {
        self.material_of.is_empty()
    }

    /// The bounding box of all primitives.
    pub fn bounds(&self) -> Aabb {
        self.geometry.view().bounds_all()
    }
}

/// What went wrong reading or generating a scene.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The file's text is not what its format allows.
    #[error("{path}:{line}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The 1-based line.
        line: usize,
        /// What was expected, and what stood there.
        message: String,
    },
    /// The OBJ reader refused the file.
    #[error("{path}: {message}")]
    Obj {
        /// The file.
        path: PathBuf,
        /// The reader's message.
        message: String,
    },
    /// The scene's box is wider than `f32` can hold.
    #[error("{path}: {message}")]
    Range {
        /// The file.
        path: PathBuf,
        /// Which extent overflows.
        message: String,
    },
    /// A scene spec that names no known file type or generator.
    #[error("{0}")]
    Spec(String),
}

/// Collects primitives of any kind, each with a material, in the order read, and
/// lays them out by kind in [`SceneBuilder::finish`].
#[derive(Default)]
pub struct SceneBuilder {
    triangles: Vec<(Triangle, u32)>,
    /// Vertices, material and unit normal.
    polygons: Vec<(Vec<[f32; 3]>, u32, Vec3)>,
    spheres: Vec<(Sphere, u32)>,
    cones: Vec<(Cone, u32)>,
    /// Materials so far.
    pub materials: Vec<Material>,
    /// Lights so far.
    pub lights: Vec<Light>,
    /// The view, if one was read.
    pub camera: Option<Camera>,
    /// Background colour.
    pub background: [f32; 3],
    /// Warnings so far.
    pub warnings: Vec<String>,
    /// The files read so far.
    pub sources: Vec<PathBuf>,
}

impl SceneBuilder {
    /// A triangle with material `m`.
    pub fn triangle(&mut self, v: [[f32; 3]; 3], m: u32) {
        self.triangles.push((Triangle { v }, m));
    }

    /// A planar polygon with material `m`: three vertices make a triangle, more a
    /// polygon. Returns `false` (and adds nothing) when it has no area.
    pub fn polygon(&mut self, v: &[[f32; 3]], m: u32) -> bool {
        let Some(normal) = polygon_normal(v) else { return false };
        match v {
            [a, b, c] => self.triangle([*a, *b, *c], m),
            _ => self.polygons.push((v.to_vec(), m, normal)),
        }
        true
    }

    /// A sphere with material `m`.
    pub fn sphere(&mut self, s: Sphere, m: u32) {
        self.spheres.push((s, m));
    }

    /// A cone with material `m`.
    pub fn cone(&mut self, c: Cone, m: u32) {
        self.cones.push((c, m));
    }

    /// The scene, primitives laid out by kind (triangles, polygons, spheres, cones),
    /// each kind in the order added.
    pub fn finish(self, name: impl Into<String>) -> Scene {
        let mut material_of = Vec::new();
        let mut polygons = Vec::with_capacity(self.polygons.len());
        let mut vertices = Vec::new();
        material_of.extend(self.triangles.iter().map(|t| t.1));
        for (v, m, n) in &self.polygons {
            polygons.push(Polygon {
                normal: n.to_array(),
                offset: n.dot(Vec3::from_array(v[0])),
                first: vertices.len() as u32,
                count: v.len() as u32,
            });
            vertices.extend_from_slice(v);
            material_of.push(*m);
        }
        material_of.extend(self.spheres.iter().map(|s| s.1));
        material_of.extend(self.cones.iter().map(|c| c.1));
        let geometry = Geometry {
            triangles: self.triangles.iter().map(|t| t.0).collect(),
            polygons: polygons.into(),
            polygon_vertices: vertices.into(),
            spheres: self.spheres.iter().map(|s| s.0).collect(),
            cones: self.cones.iter().map(|c| c.0).collect(),
        };
        Scene {
            name: name.into(),
            geometry,
            materials: self.materials,
            material_of,
            lights: self.lights,
            camera: self.camera,
            background: self.background,
            warnings: self.warnings,
            sources: self.sources,
        }
    }
}

/// `scene`, if the extent of its box is finite on every axis: the builders and
/// traversals compute differences of coordinates, which must not overflow.
fn within_range(scene: Scene, path: &Path) -> Result<Scene, SceneError> {
    if scene.is_empty() {
        return Ok(scene);
    }
    let b = scene.bounds();
    match (0..3).find(|&a| !(b.max[a] - b.min[a]).is_finite()) {
        Some(a) => Err(SceneError::Range {
            path: path.to_path_buf(),
            message: format!(
                "the scene's box spans {:e} .. {:e} on {}, wider than f32 can hold",
                b.min[a],
                b.max[a],
                ["x", "y", "z"][a]
            ),
        }),
        None => Ok(scene),
    }
}

/// Do the vertices lie in the plane through the first one, with the Newell
/// normal, within 1e-4 of the polygon's size?
fn planar(v: &[[f32; 3]]) -> bool {
    let Some(n) = polygon_normal(v) else { return false };
    let p = v.iter().map(|&p| Vec3::from_array(p));
    let (lo, hi) = p.clone().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| (lo.min(p), hi.max(p)));
    let d0 = n.dot(Vec3::from_array(v[0]));
    p.map(|p| (n.dot(p) - d0).abs()).fold(0.0, f32::max) <= 1e-4 * (hi - lo).max_element()
}

/// The unit normal of a polygon by Newell's method, `None` for a polygon of no
/// area. Summed in `f64`: in `f32` the sum overflows for coordinates near 1e10,
/// and underflows for tiny ones.
pub fn polygon_normal(v: &[[f32; 3]]) -> Option<Vec3> {
    let mut n = DVec3::ZERO;
    for (i, a) in v.iter().enumerate() {
        let (a, b) = (Vec3::from_array(*a).as_dvec3(), Vec3::from_array(v[(i + 1) % v.len()]).as_dvec3());
        n += DVec3::new((a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y));
    }
    let unit = n.try_normalize()?.as_vec3();
    (unit != Vec3::ZERO).then_some(unit)
}
