use super::{
    Aabb, Hit, Ray, cone_bounds, intersect_cone, intersect_polygon, intersect_sphere, intersect_triangle,
    polygon_bounds, sphere_bounds, triangle_bounds, v3,
};
use crate::aligned::AlignedVec;
use crate::layout::{Cone, Polygon, Sphere, Triangle};
use glam::Vec3;

/// The kind of a primitive, told by the range its global index falls in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PrimKind {
    /// A triangle.
    Triangle,
    /// A planar polygon with more than three vertices.
    Polygon,
    /// A sphere.
    Sphere,
    /// An open cone or cylinder.
    Cone,
}

/// The primitives of a scene in flat per-kind arrays, each 64-byte aligned.
#[derive(Clone, Debug, Default)]
pub struct Geometry {
    /// Triangles: global indices `0 .. T`.
    pub triangles: AlignedVec<Triangle>,
    /// Polygons: global indices `T .. T + P`.
    pub polygons: AlignedVec<Polygon>,
    /// The vertices of all polygons, each polygon a consecutive run.
    pub polygon_vertices: AlignedVec<[f32; 3]>,
    /// Spheres: the next `S` global indices.
    pub spheres: AlignedVec<Sphere>,
    /// Cones and cylinders: the last `C` global indices.
    pub cones: AlignedVec<Cone>,
}

impl Geometry {
    /// The borrowed view that traversal uses.
    pub fn view(&self) -> GeometryView<'_> {
        GeometryView::new(&self.triangles, &self.polygons, &self.polygon_vertices, &self.spheres, &self.cones)
    }
}

/// Borrowed primitive arrays (of a [`Geometry`] or of a mapped file) with the
/// global index ranges precomputed. The default view holds no primitive.
#[derive(Clone, Copy, Debug, Default)]
pub struct GeometryView<'a> {
    /// Triangles.
    pub triangles: &'a [Triangle],
    /// Polygons.
    pub polygons: &'a [Polygon],
    /// Polygon vertices.
    pub polygon_vertices: &'a [[f32; 3]],
    /// Spheres.
    pub spheres: &'a [Sphere],
    /// Cones.
    pub cones: &'a [Cone],
    /// End of the triangle range, and of the polygon and sphere ranges.
    ends: [u32; 3],
}

impl<'a> GeometryView<'a> {
    /// A view over the given arrays. Each polygon's vertex run must lie inside
    /// `polygon_vertices`, and there must be fewer than 2^32 primitives in all
    /// (the file loader checks both before it traverses a view).
    pub fn new(
        triangles: &'a [Triangle],
        polygons: &'a [Polygon],
        polygon_vertices: &'a [[f32; 3]],
        spheres: &'a [Sphere],
        cones: &'a [Cone],
    ) -> Self {
        let count = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        let t = count(triangles.len());
        let p = t.saturating_add(count(polygons.len()));
        let s = p.saturating_add(count(spheres.len()));
        GeometryView { triangles, polygons, polygon_vertices, spheres, cones, ends: [t, p, s] }
    }

    /// The number of primitives.
    pub fn len(&self) -> usize {
        self.ends[2] as usize + self.cones.len()
    }

    /// The bytes of each primitive array, by name.
    pub fn arrays(&self) -> [(&'static str, usize); 5] {
        use std::mem::size_of_val;
        [
            ("triangles", size_of_val(self.triangles)),
            ("polygons", size_of_val(self.polygons)),
            ("polygon vertices", size_of_val(self.polygon_vertices)),
            ("spheres", size_of_val(self.spheres)),
            ("cones", size_of_val(self.cones)),
        ]
    }

    /// The bytes of all primitive arrays.
    pub fn bytes(&self) -> usize {
        self.arrays().iter().map(|a| a.1).sum()
    }

    /// Is there no primitive at all?
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The kind of primitive `id` and its index in its own array.
    #[inline(always)]
    pub fn locate(&self, id: u32) -> (PrimKind, usize) {
        let [t, p, s] = self.ends;
        if id < t {
            (PrimKind::Triangle, id as usize)
        } else if id < p {
            (PrimKind::Polygon, (id - t) as usize)
        } else if id < s {
            (PrimKind::Sphere, (id - p) as usize)
        } else {
            (PrimKind::Cone, (id - s) as usize)
        }
    }

    /// The ray parameter of the closest hit of `ray` on primitive `id`.
    #[inline(always)]
    pub fn intersect(&self, id: u32, ray: &Ray) -> Option<f32> {
        self.intersect_before(id, ray, None)
    }

    /// [`intersect`](Self::intersect), a polygon as [`hit_before`](Self::hit_before)
    /// tests it.
    #[inline(always)]
    fn intersect_before(&self, id: u32, ray: &Ray, best: Option<Hit>) -> Option<f32> {
        match self.locate(id) {
            (PrimKind::Triangle, i) => intersect_triangle(&self.triangles[i], ray),
            (PrimKind::Polygon, i) => match best {
                Some(b) if b.prim == id => None,
                _ => {
                    let ray = best.map_or(*ray, |b| ray.through(b.t));
                    intersect_polygon(&self.polygons[i], self.polygon_vertices, &ray)
                }
            },
            (PrimKind::Sphere, i) => intersect_sphere(&self.spheres[i], ray),
            (PrimKind::Cone, i) => intersect_cone(&self.cones[i], ray),
        }
    }

    /// The hit of `ray` on primitive `id`, if it may come before `best` by
    /// `(t, prim)`; the answer of a closest-hit search is the same as with
    /// [`intersect`](Self::intersect). A polygon is tested over the interval cut
    /// just past `best`'s `t` (a tie is still seen), so that its test stops at the
    /// plane when the hit lies farther, before the crossing test of its edges; and
    /// not at all when it is `best`'s own primitive, whose hit `best` already is (a
    /// large polygon, such as a ground, reaches into many cells, and a search
    /// without a mailbox meets it again in each). The other kinds find `t` last or
    /// nearly so, and are tested as they are.
    #[inline(always)]
    pub fn hit_before(&self, id: u32, ray: &Ray, best: Option<Hit>) -> Option<Hit> {
        self.intersect_before(id, ray, best).map(|t| Hit { t, prim: id })
    }

    /// The bounding box of primitive `id`.
    pub fn bounds(&self, id: u32) -> Aabb {
        match self.locate(id) {
            (PrimKind::Triangle, i) => triangle_bounds(&self.triangles[i]),
            (PrimKind::Polygon, i) => polygon_bounds(&self.polygons[i], self.polygon_vertices),
            (PrimKind::Sphere, i) => sphere_bounds(&self.spheres[i]),
            (PrimKind::Cone, i) => cone_bounds(&self.cones[i]),
        }
    }

    /// The unit geometric normal of primitive `id` at the surface point `p`
    /// (for triangles and polygons, the front side's; for spheres and cones, outward).
    pub fn normal(&self, id: u32, p: Vec3) -> Vec3 {
        match self.locate(id) {
            (PrimKind::Triangle, i) => {
                let [a, b, c] = self.triangles[i].v.map(v3);
                (b - a).cross(c - a).normalize_or_zero()
            }
            (PrimKind::Polygon, i) => v3(self.polygons[i].normal),
            (PrimKind::Sphere, i) => (p - v3(self.spheres[i].center)).normalize_or_zero(),
            (PrimKind::Cone, i) => {
                let c = &self.cones[i];
                let (base, apex) = (v3(c.base), v3(c.apex));
                let h = (apex - base).length();
                let w = (apex - base) / h;
                let radial = {
                    let d = p - base;
                    (d - w * d.dot(w)).normalize_or_zero()
                };
                // The wall leans inward by the slope (r_b − r_a) / h along the axis.
                (radial + w * ((c.base_radius - c.apex_radius) / h)).normalize_or_zero()
            }
        }
    }

    /// The bounding box of all primitives.
    pub fn bounds_all(&self) -> Aabb {
        (0..self.len() as u32).fold(Aabb::EMPTY, |b, id| b.union(self.bounds(id)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two unit squares in the plane z = 0, one over the other (primitives 0 and 1).
    fn squares() -> (Vec<Polygon>, Vec<[f32; 3]>) {
        let square = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        let poly = |first| Polygon { normal: [0.0, 0.0, 1.0], offset: 0.0, first, count: 4 };
        (vec![poly(0), poly(4)], [square, square].concat())
    }

    #[test]
    fn a_polygon_is_tested_up_to_the_best_hit_and_not_again_when_it_is_best() {
        let (polygons, vertices) = squares();
        let g = GeometryView::new(&[], &polygons, &vertices, &[], &[]);
        let ray = Ray::new(Vec3::new(0.5, 0.5, 2.0), -Vec3::Z);
        let hit = |prim| Some(Hit { t: 2.0, prim });
        assert_eq!(g.hit_before(0, &ray, None), hit(0));
        // A tie at the best hit's t is seen, and broken by the primitive index.
        assert_eq!(g.hit_before(1, &ray, hit(0)), hit(1));
        assert_eq!(g.hit_before(0, &ray, hit(1)), hit(0));
        // Beyond the best hit: not a hit before it.
        assert_eq!(g.hit_before(0, &ray, Some(Hit { t: 1.5, prim: 1 })), None);
        // The best hit's own polygon: its hit would be the best hit itself.
        assert_eq!(g.hit_before(0, &ray, hit(0)), None);
        assert_eq!(g.intersect(0, &ray), Some(2.0));
    }
}
