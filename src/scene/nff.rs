//! The Neutral File Format (NFF) of Eric Haines' Standard Procedural Databases.
//!
//! Every entity of the format is read: `b` (background), the view block `v`,
//! `from`, `at`, `up`, `angle`, `hither`, `resolution`, `l` (light, with an
//! optional colour), `f` (surface), `c` (open cone or cylinder), `s` (sphere),
//! `p` (polygon), `pp` (polygonal patch: the normals are read and dropped) and
//! `#` comments. The reader works on whitespace-separated tokens, not lines, so
//! the `c` layout of the NFF document (8 numbers on two extra lines) and the one
//! of the SPD programs (all on the `c` line) are both accepted.
//!
//! Every error is a [`SceneError::Syntax`] naming the line, what was expected
//! and what stood there (a sphere or cone that reaches beyond `f32`'s range is
//! one), but a scene whose box is wider than `f32` holds, a
//! [`SceneError::Range`]. Polygons with no area, empty spheres and cones are
//! skipped, and negative radii and polygons whose vertices leave their plane
//! read as they are, each counted in a warning.

use super::{
    DEFAULT_MATERIAL, Scene, SceneBuilder, SceneError, planar, read_text, shown, skip_bom, within_range,
};
use crate::geom::{cone_bounds, sphere_bounds};
use crate::layout::{Camera, Cone, Light, Material, Sphere};
use crate::rays::Frame;
use glam::Vec3;
use std::ops::RangeInclusive;
use std::path::Path;

/// Reads the NFF file at `path`; the scene is named after the file stem.
pub fn load(path: &Path) -> Result<Scene, SceneError> {
    let (text, warning) = read_text(path)?;
    let mut scene = parse(&text, path)?;
    scene.warnings.splice(0..0, warning);
    scene.sources.insert(0, path.to_path_buf());
    Ok(scene)
}

/// Parses NFF `text`; `path` names the file in errors and gives the scene name.
/// A leading byte-order mark is skipped with a warning.
pub fn parse(text: &str, path: &Path) -> Result<Scene, SceneError> {
    let (text, bom) = skip_bom(text);
    let mut p = Parser {
        lex: Lexer { rest: text, line: 1, last_line: 1, peeked: None },
        path,
        b: SceneBuilder::default(),
        material: None,
        view: View::default(),
        tallies: Tallies::default(),
    };
    p.b.warnings.extend(bom);
    while let Some(t) = p.lex.next() {
        p.entity(t)?;
    }
    p.finish()
}

/// A token and the 1-based line it stands on.
#[derive(Clone, Copy)]
struct Token<'a> {
    text: &'a str,
    line: usize,
}

/// Splits the text into whitespace-separated tokens, dropping `#` comments.
struct Lexer<'a> {
    rest: &'a str,
    line: usize,
    /// The line of the last token handed out (where an early end of file is reported).
    last_line: usize,
    peeked: Option<Option<Token<'a>>>,
}

impl<'a> Lexer<'a> {
    fn next(&mut self) -> Option<Token<'a>> {
        let t = match self.peeked.take() {
            Some(t) => t,
            None => self.scan(),
        };
        if let Some(t) = t {
            self.last_line = t.line;
        }
        t
    }

    fn peek(&mut self) -> Option<Token<'a>> {
        if self.peeked.is_none() {
            self.peeked = Some(self.scan());
        }
        self.peeked.flatten()
    }

    fn scan(&mut self) -> Option<Token<'a>> {
        let b = self.rest.as_bytes();
        let mut i = 0;
        loop {
            match b.get(i) {
                None => {
                    self.rest = "";
                    return None;
                }
                Some(b'\n') => {
                    self.line += 1;
                    i += 1;
                }
                Some(b'#') => {
                    while i < b.len() && b[i] != b'\n' {
                        i += 1;
                    }
                }
                Some(&c) if is_blank(c) => i += 1,
                Some(_) => break,
            }
        }
        let start = i;
        while i < b.len() && !is_blank(b[i]) && b[i] != b'\n' && b[i] != b'#' {
            i += 1;
        }
        // `start` and `i` stand on ASCII bytes or at the end: both are char boundaries.
        let token = Token { text: &self.rest[start..i], line: self.line };
        self.rest = &self.rest[i..];
        Some(token)
    }
}

/// Spaces, tabs, CR, vertical tab and form feed.
fn is_blank(c: u8) -> bool {
    matches!(c, b' ' | b'\t' | b'\r' | 0x0b | 0x0c)
}

/// Why a token is not an acceptable number.
enum BadNumber {
    NotANumber,
    NotFinite,
    OutOfRange,
}

fn parse_number(s: &str) -> Result<f32, BadNumber> {
    let x: f64 = s.parse().map_err(|_| BadNumber::NotANumber)?;
    if !x.is_finite() {
        return Err(BadNumber::NotFinite);
    }
    let y = x as f32;
    if y.is_finite() { Ok(y) } else { Err(BadNumber::OutOfRange) }
}

/// The view block's lines, as far as they were read.
#[derive(Default)]
struct View {
    /// The line of the first view keyword (normally `v`).
    start: Option<usize>,
    from: Option<([f32; 3], usize)>,
    at: Option<([f32; 3], usize)>,
    up: Option<([f32; 3], usize)>,
    angle: Option<f32>,
    resolution: Option<[u32; 2]>,
}

/// How often something was skipped or assumed, and the first line it happened on.
#[derive(Default)]
struct Skipped {
    count: usize,
    first_line: usize,
}

impl Skipped {
    fn add(&mut self, line: usize) {
        if self.count == 0 {
            self.first_line = line;
        }
        self.count += 1;
    }

    fn report(&self, what: &str, warnings: &mut Vec<String>) {
        if self.count > 0 {
            warnings.push(format!("{what}: {} (first at line {})", self.count, self.first_line));
        }
    }
}

#[derive(Default)]
struct Tallies {
    flat_polygons: Skipped,
    bent_polygons: Skipped,
    empty_spheres: Skipped,
    inside_spheres: Skipped,
    empty_cones: Skipped,
    inside_cones: Skipped,
}

struct Parser<'a> {
    lex: Lexer<'a>,
    path: &'a Path,
    b: SceneBuilder,
    /// The current `f` surface, once one is needed.
    material: Option<u32>,
    view: View,
    tallies: Tallies,
}

/// `the {entity}`, with its line when that is not the line of the token at fault.
fn of(entity: &str, entity_line: usize, token_line: usize) -> String {
    if entity_line == token_line {
        format!("the {entity}")
    } else {
        format!("the {entity} at line {entity_line}")
    }
}

impl Parser<'_> {
    fn error(&self, line: usize, message: String) -> SceneError {
        SceneError::Syntax { path: self.path.to_path_buf(), line, message }
    }

    fn eof(&self, message: String) -> SceneError {
        self.error(self.lex.last_line, format!("unexpected end of file: {message}"))
    }

    /// The next number, `None` at the end of the file. `what` names the field, and
    /// is given the line of the token at fault.
    fn number_or_eof(&mut self, what: impl FnOnce(usize) -> String) -> Result<Option<f32>, SceneError> {
        let Some(t) = self.lex.next() else {
            return Ok(None);
        };
        parse_number(t.text).map(Some).map_err(|why| {
            let what = what(t.line);
            let message = match why {
                BadNumber::NotANumber => {
                    format!("expected a number for {what}, found '{}'", shown(t.text))
                }
                BadNumber::NotFinite => {
                    format!("expected a finite number for {what}, found '{}'", shown(t.text))
                }
                BadNumber::OutOfRange => {
                    format!("the number '{}' for {what} is out of range", shown(t.text))
                }
            };
            self.error(t.line, message)
        })
    }

    /// The next number, for field `field` of `entity` (which starts at `line`).
    fn number(&mut self, field: &str, entity: &str, line: usize) -> Result<f32, SceneError> {
        match self.number_or_eof(|at| format!("the {field} of {}", of(entity, line, at)))? {
            Some(x) => Ok(x),
            None => {
                Err(self.eof(format!("expected a number for the {field} of the {entity} at line {line}")))
            }
        }
    }

    fn numbers<const N: usize>(
        &mut self,
        fields: [&str; N],
        entity: &str,
        line: usize,
    ) -> Result<[f32; N], SceneError> {
        let mut out = [0.0; N];
        for (x, field) in out.iter_mut().zip(fields) {
            *x = self.number(field, entity, line)?;
        }
        Ok(out)
    }

    fn point(&mut self, entity: &str, line: usize) -> Result<[f32; 3], SceneError> {
        self.numbers(["x coordinate", "y coordinate", "z coordinate"], entity, line)
    }

    fn color(&mut self, entity: &str, line: usize) -> Result<[f32; 3], SceneError> {
        self.numbers(["red component", "green component", "blue component"], entity, line)
    }

    /// The next token as a whole number in `range`, for `what` (which says so).
    fn whole(&mut self, what: &str, range: RangeInclusive<u64>, line: usize) -> Result<u64, SceneError> {
        let Some(t) = self.lex.next() else {
            return Err(self.eof(format!("expected {what} for the entity at line {line}")));
        };
        match t.text.parse::<u64>() {
            Ok(n) if range.contains(&n) => Ok(n),
            _ => Err(self.error(t.line, format!("expected {what}, found '{}'", shown(t.text)))),
        }
    }

    fn current_material(&mut self) -> u32 {
        *self.material.get_or_insert_with(|| {
            self.b.materials.push(DEFAULT_MATERIAL);
            self.b.materials.len() as u32 - 1
        })
    }

    fn view_line(&mut self, line: usize) {
        self.view.start.get_or_insert(line);
    }

    fn entity(&mut self, t: Token<'_>) -> Result<(), SceneError> {
        let line = t.line;
        match t.text {
            "b" => self.b.background = self.color("background colour", line)?,
            "v" => self.view_line(line),
            "from" => {
                self.view_line(line);
                self.view.from = Some((self.point("eye position ('from')", line)?, line));
            }
            "at" => {
                self.view_line(line);
                self.view.at = Some((self.point("look-at point ('at')", line)?, line));
            }
            "up" => {
                self.view_line(line);
                self.view.up = Some((self.point("up vector ('up')", line)?, line));
            }
            "angle" => {
                self.view_line(line);
                let a = self.number("degrees", "field of view ('angle')", line)?;
                if !(a > 0.0 && a < 180.0) {
                    return Err(self.error(
                        line,
                        format!("expected a field of view between 0 and 180 degrees, found {a}"),
                    ));
                }
                self.view.angle = Some(a);
            }
            "hither" => {
                // A near-plane distance for z-buffers: read, and of no use to a ray caster.
                self.view_line(line);
                self.number("distance", "near plane ('hither')", line)?;
            }
            "resolution" => {
                self.view_line(line);
                const SIZE: RangeInclusive<u64> = 1..=1 << 16;
                let w = self.whole("the image width (a whole number from 1 to 65536)", SIZE, line)? as u32;
                let h = self.whole("the image height (a whole number from 1 to 65536)", SIZE, line)? as u32;
                self.view.resolution = Some([w, h]);
            }
            "l" => {
                let position = self.point("light", line)?;
                let color = match self.lex.peek() {
                    Some(n) if parse_number(n.text).is_ok() => self.color("light", line)?,
                    _ => [1.0; 3],
                };
                self.b.lights.push(Light { position, color });
            }
            "f" => {
                let [r, g, b, kd, ks, shine, transmittance, ior] = self.numbers(
                    [
                        "red component",
                        "green component",
                        "blue component",
                        "diffuse coefficient (Kd)",
                        "specular coefficient (Ks)",
                        "Phong exponent",
                        "transmittance",
                        "index of refraction",
                    ],
                    "surface ('f')",
                    line,
                )?;
                self.b.materials.push(Material { color: [r, g, b], kd, ks, shine, transmittance, ior });
                self.material = Some(self.b.materials.len() as u32 - 1);
            }
            "s" => {
                let [x, y, z, r] =
                    self.numbers(["x coordinate", "y coordinate", "z coordinate", "radius"], "sphere", line)?;
                let m = self.current_material();
                if r == 0.0 {
                    self.tallies.empty_spheres.add(line);
                } else {
                    if r < 0.0 {
                        self.tallies.inside_spheres.add(line);
                    }
                    let sphere = Sphere { center: [x, y, z], radius: r.abs() };
                    if !sphere_bounds(&sphere).is_finite() {
                        return Err(self.error(line, "the sphere reaches beyond the range of f32".into()));
                    }
                    self.b.sphere(sphere, m);
                }
            }
            "c" => {
                let [bx, by, bz, br, ax, ay, az, ar] = self.numbers(
                    [
                        "base x coordinate",
                        "base y coordinate",
                        "base z coordinate",
                        "base radius",
                        "apex x coordinate",
                        "apex y coordinate",
                        "apex z coordinate",
                        "apex radius",
                    ],
                    "cone",
                    line,
                )?;
                let m = self.current_material();
                let (base, apex) = ([bx, by, bz], [ax, ay, az]);
                // An axis whose squared length rounds to zero has no direction either.
                let axis = Vec3::from_array(apex) - Vec3::from_array(base);
                if axis.length_squared() == 0.0 || (br == 0.0 && ar == 0.0) {
                    self.tallies.empty_cones.add(line);
                } else {
                    if br < 0.0 || ar < 0.0 {
                        self.tallies.inside_cones.add(line);
                    }
                    let cone = Cone { base, base_radius: br.abs(), apex, apex_radius: ar.abs() };
                    if !cone_bounds(&cone).is_finite() {
                        return Err(self.error(line, "the cone reaches beyond the range of f32".into()));
                    }
                    self.b.cone(cone, m);
                }
            }
            "p" => self.polygon(line, false)?,
            "pp" => self.polygon(line, true)?,
            _ if parse_number(t.text).is_ok() => {
                return Err(self.error(
                    line,
                    format!(
                        "expected a keyword, found the number '{}' (too many numbers for the entity before it?)",
                        shown(t.text)
                    ),
                ));
            }
            _ => return Err(self.error(line, format!("unknown keyword '{}'", shown(t.text)))),
        }
        Ok(())
    }

    /// A `p` polygon, or with `patch` a `pp` patch (each vertex followed by a normal).
    fn polygon(&mut self, line: usize, patch: bool) -> Result<(), SceneError> {
        let entity = if patch { "polygonal patch ('pp')" } else { "polygon" };
        let what = format!("the vertex count of the {entity} (a whole number)");
        let n = self.whole(&what, 0..=u32::MAX.into(), line)? as usize;
        if n < 3 {
            return Err(self
                .error(line, format!("a {entity} needs at least 3 vertices, found a vertex count of {n}")));
        }
        let mut v = Vec::with_capacity(n.min(1 << 12));
        for k in 1..=n {
            let mut p = [0.0; 3];
            for (c, axis) in p.iter_mut().zip(["x", "y", "z"]) {
                let what = |at| format!("the {axis} coordinate of vertex {k} of {}", of(entity, line, at));
                *c = self.number_or_eof(what)?.ok_or_else(|| {
                    self.eof(format!("{entity} at line {line} with {n} vertices has only {}", k - 1))
                })?;
            }
            if patch {
                for axis in ["x", "y", "z"] {
                    let what = |at| {
                        format!(
                            "the {axis} component of the normal of vertex {k} of {}",
                            of(entity, line, at)
                        )
                    };
                    self.number_or_eof(what)?.ok_or_else(|| {
                        self.eof(format!("{entity} at line {line} with {n} vertices has only {}", k - 1))
                    })?;
                }
            }
            v.push(p);
        }
        let m = self.current_material();
        if !self.b.polygon(&v, m) {
            self.tallies.flat_polygons.add(line);
        } else if !planar(&v) {
            self.tallies.bent_polygons.add(line);
        }
        Ok(())
    }

    fn camera(&self) -> Result<Option<Camera>, SceneError> {
        let v = &self.view;
        let Some(start) = v.start else {
            return Ok(None);
        };
        let missing = |what: &str| self.error(start, format!("the view block has no '{what}' line"));
        let (from, _) = v.from.ok_or_else(|| missing("from"))?;
        let (at, at_line) = v.at.ok_or_else(|| missing("at"))?;
        let (up, up_line) = v.up.ok_or_else(|| missing("up"))?;
        let angle = v.angle.ok_or_else(|| missing("angle"))?;
        let resolution = v.resolution.ok_or_else(|| missing("resolution"))?;
        let dir = Vec3::from_array(at) - Vec3::from_array(from);
        if dir == Vec3::ZERO {
            return Err(
                self.error(at_line, "the look-at point ('at') equals the eye position ('from')".into())
            );
        }
        if Vec3::from_array(up).cross(dir) == Vec3::ZERO {
            return Err(self.error(up_line, "the up vector is zero or parallel to the view direction".into()));
        }
        let camera = Camera { from, at, up, angle, resolution };
        // The eye rays' frame normalises the view direction and the up vector: a
        // vector too short or too nearly parallel underflows there.
        let frame = Frame::new(&camera);
        if !frame.forward.is_finite() {
            return Err(self.error(
                at_line,
                "the look-at point ('at') is too close to the eye position ('from') to give a view direction"
                    .into(),
            ));
        }
        if !(frame.up.is_finite() && frame.right.is_finite()) {
            return Err(self.error(
                up_line,
                format!(
                    "the up vector {up:?} is too short, or too nearly parallel to the view direction, to \
                     normalise in f32"
                ),
            ));
        }
        Ok(Some(camera))
    }

    fn finish(mut self) -> Result<Scene, SceneError> {
        self.b.camera = self.camera()?;
        let t = &self.tallies;
        let w = &mut self.b.warnings;
        t.flat_polygons.report("polygons with no area skipped", w);
        t.bent_polygons.report("polygons not planar, traced in the plane through their first vertex", w);
        t.empty_spheres.report("spheres of radius 0 skipped", w);
        t.inside_spheres
            .report("spheres with a negative radius (inside visible) read as ordinary spheres", w);
        t.empty_cones.report("cones with no length or no radius skipped", w);
        t.inside_cones.report("cones with a negative radius (inside visible) read as ordinary cones", w);
        let name = self.path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        within_range(self.b.finish(name), self.path)
    }
}
