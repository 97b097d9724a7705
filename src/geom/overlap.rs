//! Does a primitive's surface meet a closed box? The tests that cleaning up
//! (section 5) uses to drop references whose bounding box overlaps a cell while
//! the primitive itself does not.
//!
//! Every test is exact or conservative: it may say "meets" for a primitive that
//! misses the box, never "misses" for one that meets it. All arithmetic is in
//! `f64` on the `f32` data, and the box is inflated by a few `f32` ulps of the
//! coordinates involved, so that the rounding of the intersection routines (whose
//! hit points lie within that distance of the true surface) is covered too.
//!
//! - triangle: the separating axis theorem with the 13 axes of Akenine-Möller;
//! - polygon: the same axes for its vertices (sound for any polygon: a separating
//!   axis of the vertices separates their convex hull); a concave polygon that no
//!   axis separates is clipped against the box (Sutherland–Hodgman);
//! - sphere: Arvo's squared distances, for the hollow sphere: the box meets the
//!   surface iff its nearest point is inside and its farthest outside;
//! - open cone or cylinder: the wall is subdivided into patches (a height range ×
//!   an angle range) whose exact bounding boxes are tested against the box; a patch
//!   with a point in the box proves a meeting, one whose box misses it is dropped,
//!   and a patch too small or too many to go on counts as meeting.

use super::{Aabb, GeometryView, PrimKind, v3};
use crate::layout::{Cone, Polygon, Triangle};
use glam::DVec3;

/// How many `f32` ulps of the largest coordinate the box is inflated by.
const ULPS: f64 = 16.0;

/// A closed box in `f64`, inflated for rounding.
#[derive(Clone, Copy, Debug)]
struct Cell {
    lo: DVec3,
    hi: DVec3,
}

impl Cell {
    /// `b` inflated by [`ULPS`] ulps of the largest of its coordinates and `scale`.
    fn new(b: &Aabb, scale: f64) -> Cell {
        let (lo, hi) = (b.min.as_dvec3(), b.max.as_dvec3());
        let size = lo.abs().max(hi.abs()).max_element().max(scale);
        let m = DVec3::splat(ULPS * f32::EPSILON as f64 * size + f32::MIN_POSITIVE as f64);
        Cell { lo: lo - m, hi: hi + m }
    }

    fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.lo).all() && p.cmple(self.hi).all()
    }

    fn meets(&self, lo: DVec3, hi: DVec3) -> bool {
        lo.cmple(self.hi).all() && hi.cmpge(self.lo).all()
    }
}

/// Does the surface of primitive `id` meet the closed box `b`? Primitives with
/// non-finite or degenerate data always do (they are never dropped).
pub fn overlaps(geometry: &GeometryView<'_>, id: u32, b: &Aabb) -> bool {
    match geometry.locate(id) {
        (PrimKind::Triangle, i) => triangle_overlaps(&geometry.triangles[i], b),
        (PrimKind::Polygon, i) => polygon_overlaps(&geometry.polygons[i], geometry.polygon_vertices, b),
        (PrimKind::Sphere, i) => {
            let s = &geometry.spheres[i];
            sphere_overlaps(v3(s.center).as_dvec3(), s.radius as f64, b)
        }
        (PrimKind::Cone, i) => cone_overlaps(&geometry.cones[i], b),
    }
}

/// The largest absolute coordinate of some points.
fn scale_of(points: &[DVec3]) -> f64 {
    points.iter().fold(0.0, |s, p| s.max(p.abs().max_element()))
}

/// Is there an axis among the 13 of Akenine-Möller (box normals, the polygon's
/// normal, edge × box normal) along which the vertices `v` and the box separate?
fn separated(v: &[DVec3], normal: DVec3, cell: &Cell) -> bool {
    let c = (cell.lo + cell.hi) * 0.5;
    let e = (cell.hi - cell.lo) * 0.5;
    let apart = |axis: DVec3| {
        let r = e.dot(axis.abs());
        let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            let d = (*p - c).dot(axis);
            (lo.min(d), hi.max(d))
        });
        lo > r || hi < -r
    };
    if DVec3::AXES.into_iter().any(apart) || apart(normal) {
        return true;
    }
    (0..v.len()).any(|i| {
        let f = v[(i + 1) % v.len()] - v[i];
        DVec3::AXES.into_iter().any(|a| apart(a.cross(f)))
    })
}

/// Does the triangle meet the closed box? Exact (the separating axis theorem).
pub fn triangle_overlaps(tri: &Triangle, b: &Aabb) -> bool {
    let v = tri.v.map(|p| v3(p).as_dvec3());
    if !v.iter().all(|p| p.is_finite()) {
        return true;
    }
    let cell = Cell::new(b, scale_of(&v));
    !separated(&v, (v[1] - v[0]).cross(v[2] - v[0]), &cell)
}

/// Does the polygon meet the closed box? Exact for convex polygons; for concave
/// ones, conservative where clipping leaves only edges that bridge a notch.
pub fn polygon_overlaps(poly: &Polygon, vertices: &[[f32; 3]], b: &Aabb) -> bool {
    let Some((v, n)) = polygon_points(poly, vertices) else { return true };
    let cell = Cell::new(b, scale_of(&v));
    if separated(&v, n, &cell) {
        return false;
    }
    is_convex(&v, n) || !clip(&v, &cell).is_empty()
}

/// The polygon's vertices in its plane (the dropped coordinate solved from
/// `normal · x = offset`, as the intersection routine sees them) and its normal;
/// `None` for degenerate or non-finite data.
fn polygon_points(poly: &Polygon, vertices: &[[f32; 3]]) -> Option<(Vec<DVec3>, DVec3)> {
    let verts = vertices.get(poly.first as usize..)?.get(..poly.count as usize)?;
    let n = v3(poly.normal).as_dvec3();
    let drop = v3(poly.normal).abs().max_position();
    if !(n.is_finite() && n[drop] != 0.0 && (poly.offset as f64).is_finite()) {
        return None;
    }
    let v: Vec<DVec3> = verts
        .iter()
        .map(|&p| {
            let mut p = v3(p).as_dvec3();
            p[drop] = 0.0;
            p[drop] = (poly.offset as f64 - n.dot(p)) / n[drop];
            p
        })
        .collect();
    (v.len() >= 3 && v.iter().all(|p| p.is_finite())).then_some((v, n))
}

/// The box of the part of primitive `id` inside the closed box `b`, for the
/// "perfect splits" of Wald and Havran (2006): `None` when the primitive does not
/// meet `b`. Computed against `b` inflated as [`overlaps`] inflates it:
/// - a triangle or polygon: the bounds of its clip to the box (Sutherland–Hodgman;
///   an empty clip proves a miss);
/// - a sphere whose surface meets the box ([`sphere_overlaps`]): the bounds of the
///   solid ball's part in the box;
/// - a cone: the bounds of the piece of it whose heights reach the box;
/// - a degenerate primitive: its whole box.
///
/// The bounds are widened by the box's inflation and rounded outward to `f32`:
/// never smaller than the part inside `b`, never larger than the whole box.
pub fn clipped_bounds(geometry: &GeometryView<'_>, id: u32, b: &Aabb) -> Option<Aabb> {
    let whole = geometry.bounds(id);
    let part = match geometry.locate(id) {
        (PrimKind::Triangle, i) => {
            let v = geometry.triangles[i].v.map(|p| v3(p).as_dvec3());
            v.iter().all(|p| p.is_finite()).then(|| polygon_part(&v, b))
        }
        (PrimKind::Polygon, i) => {
            polygon_points(&geometry.polygons[i], geometry.polygon_vertices).map(|(v, _)| polygon_part(&v, b))
        }
        (PrimKind::Sphere, i) => {
            let s = &geometry.spheres[i];
            sphere_part(v3(s.center).as_dvec3(), s.radius as f64, b)
        }
        (PrimKind::Cone, i) => cone_part(&geometry.cones[i], b),
    };
    let Some(part) = part else { return Some(whole) };
    let (lo, hi, cell) = part?;
    // Widened by the cell's margin (points within rounding of the surface), then
    // rounded outward to `f32`.
    let margin = cell.hi - b.max.as_dvec3();
    let out = |x: f64, dir: f32| {
        let f = x as f32;
        f + dir * (f.abs() * f32::EPSILON + f32::MIN_POSITIVE)
    };
    let lo = glam::Vec3::from_array((lo - margin).to_array().map(|x| out(x, -1.0)));
    let hi = glam::Vec3::from_array((hi + margin).to_array().map(|x| out(x, 1.0)));
    Some(Aabb::new(lo, hi).intersection(whole))
}

/// The bounds of a part of a primitive inside a box (`None`: it misses the
/// box), with the inflated box they were computed in.
type Part = Option<(DVec3, DVec3, Cell)>;

/// The bounds of the polygon's clip to the inflated box.
fn polygon_part(v: &[DVec3], b: &Aabb) -> Part {
    let cell = Cell::new(b, scale_of(v));
    let clipped = clip(v, &cell);
    let (lo, hi) =
        clipped.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    (!clipped.is_empty()).then_some((lo, hi, cell))
}

/// The bounds of the solid ball's part in the inflated box, if the sphere's
/// surface meets it; `None` from the outer option for non-finite data. On axis
/// `i` some point of the box with coordinate `x` lies in the ball iff `(x − c_i)²`
/// plus the squared distance from the centre to the box's extent on the other two
/// axes is at most `r²`.
fn sphere_part(center: DVec3, radius: f64, b: &Aabb) -> Option<Part> {
    if !(center.is_finite() && radius.is_finite()) {
        return None;
    }
    if !sphere_overlaps(center, radius, b) {
        return Some(None);
    }
    let scale = center.abs().max_element() + radius.abs();
    let cell = Cell::new(b, scale);
    let r = radius.abs() + ULPS * f32::EPSILON as f64 * scale;
    let gap = center - center.clamp(cell.lo, cell.hi);
    let gap2 = gap * gap;
    let (mut lo, mut hi) = (cell.lo, cell.hi);
    for i in 0..3 {
        let reach = (r * r - (gap2.element_sum() - gap2[i])).max(0.0).sqrt();
        lo[i] = lo[i].max(center[i] - reach);
        hi[i] = hi[i].min(center[i] + reach);
    }
    Some(Some((lo, hi, cell)))
}

/// The bounds of the piece of the cone whose heights reach the inflated box;
/// `None` from the outer option for degenerate data. A wall point at height `z`
/// lies within `|r(z)| √(1 − w_i²)` of the axis point `base + z w` on axis `i`, so
/// only heights whose axis point lies in the box widened by that much, at the
/// larger radius, can meet it; the piece over those heights is bounded as a whole
/// cone is ([`cone_bounds`](super::cone::cone_bounds)), by its two end circles.
fn cone_part(c: &Cone, b: &Aabb) -> Option<Part> {
    let ConeAxis { base, w, h, rb, ra, scale } = cone_axis(c)?;
    let spread = (DVec3::ONE - w * w).max(DVec3::ZERO);
    let spread = DVec3::new(spread.x.sqrt(), spread.y.sqrt(), spread.z.sqrt());
    let cell = Cell::new(b, scale);
    let slack = ULPS * f32::EPSILON as f64 * scale;
    // The heights whose axis point lies in the widened box.
    let reach = spread * (rb.abs().max(ra.abs()) + slack) + DVec3::splat(slack);
    let (lo, hi) = (cell.lo - reach, cell.hi + reach);
    let (mut z0, mut z1) = (0.0f64, h);
    for i in 0..3 {
        if w[i] == 0.0 {
            if base[i] < lo[i] || base[i] > hi[i] {
                return Some(None);
            }
            continue;
        }
        let (a, e) = ((lo[i] - base[i]) / w[i], (hi[i] - base[i]) / w[i]);
        z0 = z0.max(a.min(e));
        z1 = z1.min(a.max(e));
    }
    // A little of the height beyond the interval, for the rounding of its ends.
    let (z0, z1) = ((z0 - slack).max(0.0), (z1 + slack).min(h));
    if z0 > z1 {
        return Some(None);
    }
    let k = (ra - rb) / h;
    let circle = |z: f64| {
        let (p, r) = (base + w * z, (rb + k * z).abs() + slack);
        (p - spread * r, p + spread * r)
    };
    let ((lo0, hi0), (lo1, hi1)) = (circle(z0), circle(z1));
    let (lo, hi) = (lo0.min(lo1).max(cell.lo), hi0.max(hi1).min(cell.hi));
    Some(lo.cmple(hi).all().then_some((lo, hi, cell)))
}

/// Do all turns of the polygon go the same way about `n`?
fn is_convex(v: &[DVec3], n: DVec3) -> bool {
    let k = v.len();
    let turns = (0..k).map(|i| (v[(i + 1) % k] - v[i]).cross(v[(i + 2) % k] - v[(i + 1) % k]).dot(n));
    let (mut left, mut right) = (false, false);
    for t in turns {
        left |= t > 0.0;
        right |= t < 0.0;
    }
    !(left && right)
}

/// The polygon clipped to the closed box (Sutherland–Hodgman): empty iff it misses
/// the box. For a concave polygon the result may hold edges that bridge a notch
/// along a box face, never fewer points than the true clipped region.
fn clip(v: &[DVec3], cell: &Cell) -> Vec<DVec3> {
    let mut poly = v.to_vec();
    for a in 0..3 {
        for (plane, keep_above) in [(cell.lo[a], true), (cell.hi[a], false)] {
            let inside = |p: &DVec3| if keep_above { p[a] >= plane } else { p[a] <= plane };
            let mut out = Vec::with_capacity(poly.len() + 4);
            for i in 0..poly.len() {
                let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
                let (pin, qin) = (inside(&p), inside(&q));
                if pin {
                    out.push(p);
                }
                if pin != qin {
                    let s = (plane - p[a]) / (q[a] - p[a]);
                    let mut x = p + (q - p) * s;
                    x[a] = plane;
                    out.push(x);
                }
            }
            poly = out;
            if poly.is_empty() {
                return poly;
            }
        }
    }
    poly
}

/// Does the sphere's surface meet the closed box? Arvo's test for the hollow
/// sphere: the nearest point of the box within the radius, the farthest not.
pub fn sphere_overlaps(center: DVec3, radius: f64, b: &Aabb) -> bool {
    if !(center.is_finite() && radius.is_finite()) {
        return true;
    }
    let r = radius.abs();
    let cell = Cell::new(b, center.abs().max_element() + r);
    let near = (center - center.clamp(cell.lo, cell.hi)).length();
    let far = (center - cell.lo).abs().max((center - cell.hi).abs()).length();
    let slack = ULPS * f32::EPSILON as f64 * (center.abs().max_element() + r);
    near <= r + slack && far >= r - slack
}

/// A cone's axis in `f64`: its base, unit direction and height, its two radii,
/// and the scale of its coordinates (for the inflation of a [`Cell`]).
struct ConeAxis {
    base: DVec3,
    w: DVec3,
    h: f64,
    rb: f64,
    ra: f64,
    scale: f64,
}

/// The axis of the cone; `None` for one of no height or with non-finite data.
fn cone_axis(c: &Cone) -> Option<ConeAxis> {
    let (base, apex) = (v3(c.base).as_dvec3(), v3(c.apex).as_dvec3());
    let axis = apex - base;
    let h = axis.length();
    let (rb, ra) = (c.base_radius as f64, c.apex_radius as f64);
    let scale = base.abs().max_element().max(apex.abs().max_element()) + rb.abs().max(ra.abs());
    (h > 0.0 && h.is_finite() && rb.is_finite() && ra.is_finite()).then(|| ConeAxis {
        base,
        w: axis / h,
        h,
        rb,
        ra,
        scale,
    })
}

/// The most patches the cone test examines before it gives up and says "meets".
const CONE_PATCHES: usize = 4096;

/// Does the wall of the open cone or cylinder meet the closed box? Conservative.
pub fn cone_overlaps(c: &Cone, b: &Aabb) -> bool {
    let Some(ConeAxis { base, w, h, rb, ra, scale }) = cone_axis(c) else { return true };
    let u = w.any_orthonormal_vector();
    let wall = Wall { base, w, u, v: w.cross(u), rb, k: (ra - rb) / h };
    let cell = Cell::new(b, scale);
    let mut budget = CONE_PATCHES;
    wall.meets(&cell, [0.0, h], [0.0, std::f64::consts::TAU], &mut budget)
}

/// The wall of a cone: `base + z w + r(z) (u cos φ + v sin φ)`, `r(z) = rb + k z`.
struct Wall {
    base: DVec3,
    w: DVec3,
    u: DVec3,
    v: DVec3,
    rb: f64,
    k: f64,
}

impl Wall {
    fn point(&self, z: f64, phi: f64) -> DVec3 {
        let (s, c) = phi.sin_cos();
        self.base + self.w * z + (self.u * c + self.v * s) * (self.rb + self.k * z)
    }

    /// The exact box of the arc at height `z` over angles `phi`, a little widened
    /// for the rounding of the trigonometry.
    fn arc_box(&self, z: f64, phi: [f64; 2]) -> (DVec3, DVec3) {
        let center = self.base + self.w * z;
        let r = self.rb + self.k * z;
        let (mut lo, mut hi) = (center, center);
        for a in 0..3 {
            // u_a cos φ + v_a sin φ peaks at φ* = atan2(v_a, u_a), bottoms at φ* + π.
            let peak = self.v[a].atan2(self.u[a]);
            let mut candidates = [phi[0], phi[1], f64::NAN, f64::NAN, f64::NAN, f64::NAN];
            let mut k = 2;
            for base in [peak, peak + std::f64::consts::PI] {
                for turn in [-1.0, 0.0, 1.0, 2.0] {
                    let x = base + turn * std::f64::consts::TAU;
                    if x > phi[0] && x < phi[1] && k < candidates.len() {
                        candidates[k] = x;
                        k += 1;
                    }
                }
            }
            let (mut fmin, mut fmax) = (f64::INFINITY, f64::NEG_INFINITY);
            for &x in &candidates[..k] {
                let f = r * (self.u[a] * x.cos() + self.v[a] * x.sin());
                fmin = fmin.min(f);
                fmax = fmax.max(f);
            }
            let slack = 1e-12 * r.abs();
            lo[a] += fmin - slack;
            hi[a] += fmax + slack;
        }
        (lo, hi)
    }

    /// Does the patch of heights `z` and angles `phi` meet the cell?
    fn meets(&self, cell: &Cell, z: [f64; 2], phi: [f64; 2], budget: &mut usize) -> bool {
        if *budget == 0 {
            return true;
        }
        *budget -= 1;
        // The wall is linear in z for each φ, so the patch's box is that of its two arcs.
        let (lo0, hi0) = self.arc_box(z[0], phi);
        let (lo1, hi1) = self.arc_box(z[1], phi);
        if !cell.meets(lo0.min(lo1), hi0.max(hi1)) {
            return false;
        }
        let zm = (z[0] + z[1]) * 0.5;
        let pm = (phi[0] + phi[1]) * 0.5;
        let probes = [(z[0], phi[0]), (z[0], phi[1]), (z[1], phi[0]), (z[1], phi[1]), (zm, pm)];
        if probes.iter().any(|&(z, p)| cell.contains(self.point(z, p))) {
            return true;
        }
        // Halve the patch's longer side: its height, or its arc at the wider end.
        let r = (self.rb + self.k * z[0]).abs().max((self.rb + self.k * z[1]).abs());
        if (z[1] - z[0]).max(r * (phi[1] - phi[0])) <= (cell.hi - cell.lo).max_element() * 1e-9 {
            return true;
        }
        if z[1] - z[0] >= r * (phi[1] - phi[0]) {
            self.meets(cell, [z[0], zm], phi, budget) || self.meets(cell, [zm, z[1]], phi, budget)
        } else {
            self.meets(cell, z, [phi[0], pm], budget) || self.meets(cell, z, [pm, phi[1]], budget)
        }
    }
}
