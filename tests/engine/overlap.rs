//! The primitive–box overlap tests never say "misses" where a dense sampling of the
//! primitive finds a point inside the box: random boxes and primitives, boxes that
//! touch a primitive only at a point or along an edge, thin cones through box
//! corners. And they are not vacuous: they reject boxes the primitive misses.
//! The clipped boxes of perfect splits hold every sampled point inside the box.

use glam::Vec3;
use ropebsp::geom::overlap::{clipped_bounds, overlaps};
use ropebsp::geom::{Aabb, GeometryView, Ray};
use ropebsp::layout::{Cone, Sphere};
use ropebsp::rays::Rng;
use ropebsp::scene::{Scene, SceneBuilder};

fn point(rng: &mut Rng, s: f32) -> Vec3 {
    Vec3::new(rng.range(-s, s), rng.range(-s, s), rng.range(-s, s))
}

/// Points on primitive `id`: a dense grid over its surface, with its vertices and edges.
fn samples(g: &GeometryView<'_>, id: u32) -> Vec<Vec3> {
    use ropebsp::geom::PrimKind;
    let mut out = Vec::new();
    match g.locate(id) {
        (PrimKind::Triangle, i) => {
            let [a, b, c] = g.triangles[i].v.map(Vec3::from_array);
            let n = 48;
            for u in 0..=n {
                for v in 0..=n - u {
                    let (u, v) = (u as f32 / n as f32, v as f32 / n as f32);
                    out.push(a + (b - a) * u + (c - a) * v);
                }
            }
        }
        (PrimKind::Polygon, i) => {
            let p = g.polygons[i];
            let verts: Vec<Vec3> = g.polygon_vertices[p.first as usize..][..p.count as usize]
                .iter()
                .map(|&v| v.into())
                .collect();
            let n = Vec3::from_array(p.normal);
            for k in 0..verts.len() {
                let (a, b) = (verts[k], verts[(k + 1) % verts.len()]);
                for s in 0..=32 {
                    out.push(a + (b - a) * (s as f32 / 32.0));
                }
            }
            // A grid in the polygon's plane about its centroid, kept where it holds the point.
            let c = verts.iter().copied().sum::<Vec3>() / verts.len() as f32;
            let reach = verts.iter().map(|v| v.distance(c)).fold(0.0, f32::max);
            let (u, v) = (n.any_orthonormal_vector(), n.cross(n.any_orthonormal_vector()));
            let m = 64;
            for i in 0..=m {
                for j in 0..=m {
                    let (a, b) = (i as f32 / m as f32 * 2.0 - 1.0, j as f32 / m as f32 * 2.0 - 1.0);
                    let q = c + (u * a + v * b) * reach;
                    let q = q - n * (n.dot(q) - p.offset);
                    if g.intersect(id, &Ray::new(q + n, -n)).is_some() {
                        out.push(q);
                    }
                }
            }
        }
        (PrimKind::Sphere, i) => {
            let s = g.spheres[i];
            let c = Vec3::from_array(s.center);
            for d in [Vec3::X, Vec3::Y, Vec3::Z, -Vec3::X, -Vec3::Y, -Vec3::Z] {
                out.push(c + d * s.radius);
            }
            let n = 3000;
            for k in 0..n {
                let z = 1.0 - 2.0 * (k as f32 + 0.5) / n as f32;
                let phi = k as f32 * 2.399_963;
                let r = (1.0 - z * z).sqrt();
                out.push(c + Vec3::new(r * phi.cos(), r * phi.sin(), z) * s.radius);
            }
        }
        (PrimKind::Cone, i) => {
            let c = g.cones[i];
            let (base, apex) = (Vec3::from_array(c.base), Vec3::from_array(c.apex));
            let w = (apex - base).normalize();
            let u = w.any_orthonormal_vector();
            let v = w.cross(u);
            for zi in 0..=40 {
                let s = zi as f32 / 40.0;
                let r = c.base_radius + (c.apex_radius - c.base_radius) * s;
                for k in 0..96 {
                    let phi = k as f32 / 96.0 * std::f32::consts::TAU;
                    out.push(base + (apex - base) * s + (u * phi.cos() + v * phi.sin()) * r);
                }
            }
        }
    }
    out
}

/// Checks every box against every primitive of `scene`; returns how many pairs
/// the test rejected.
fn check(scene: &Scene, boxes: &[Aabb]) -> usize {
    let g = scene.geometry.view();
    let mut rejected = 0;
    for id in 0..g.len() as u32 {
        let pts = samples(&g, id);
        for b in boxes {
            let meets = overlaps(&g, id, b);
            let (clipped, whole) = (clipped_bounds(&g, id, b), g.bounds(id));
            for p in pts.iter().filter(|p| b.contains(**p)) {
                assert!(meets, "primitive {id} ({:?}) misses {b:?}, but {p} on it is inside", g.locate(id));
                // A sample outside the primitive's own box is off it by the
                // rounding of the sampling, no more.
                let off = (whole.min - *p).max(*p - whole.max).max_element();
                let rounding = 1e-6 * whole.min.abs().max(whole.max.abs()).max_element().max(1.0);
                assert!(
                    off <= rounding,
                    "primitive {id} ({:?}): {p} on it is outside its box {whole:?}",
                    g.locate(id)
                );
                assert!(
                    clipped.is_some_and(|c| c.contains(*p)) || off > 0.0,
                    "primitive {id} ({:?}) clipped to {b:?} is {clipped:?}, without {p} on it",
                    g.locate(id)
                );
            }
            rejected += usize::from(!meets);
        }
    }
    rejected
}

/// Random boxes about the unit cube, and boxes with a corner on a sampled point of
/// each primitive (touching it there), of every size.
fn boxes(scene: &Scene, rng: &mut Rng, random: usize) -> Vec<Aabb> {
    let mut out: Vec<Aabb> = (0..random)
        .map(|_| {
            let c = point(rng, 1.2);
            let e = Vec3::new(rng.range(0.0, 0.6), rng.range(0.0, 0.6), rng.range(0.0, 0.6));
            Aabb::new(c - e, c + e)
        })
        .collect();
    let g = scene.geometry.view();
    for id in 0..g.len() as u32 {
        let pts = samples(&g, id);
        for _ in 0..6 {
            let p = pts[(rng.next_u64() % pts.len() as u64) as usize];
            let d = point(rng, 0.5);
            out.push(Aabb::new(p.min(p + d), p.max(p + d)));
        }
    }
    out
}

#[test]
fn triangles() {
    let mut rng = Rng::new(1);
    let mut b = SceneBuilder::default();
    for _ in 0..60 {
        b.triangle(
            [point(&mut rng, 1.0), point(&mut rng, 1.0), point(&mut rng, 1.0)].map(|p| p.to_array()),
            0,
        );
    }
    // Axis-aligned edges, which a box can touch along the whole edge; slivers.
    b.triangle([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.3, -0.7, 0.2]], 0);
    b.triangle([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]], 0);
    b.triangle([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [1.0, 1.0, 1.0001]], 0);
    let scene = b.finish("triangles");
    let mut bx = boxes(&scene, &mut rng, 400);
    bx.push(Aabb::new(Vec3::new(0.0, 0.0, -1.0), Vec3::new(1.0, 1.0, 1.0)));
    bx.push(Aabb::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::new(0.0, 1.0, 1.0)));
    let rejected = check(&scene, &bx);
    assert!(rejected > bx.len() * 10, "the test rejects too little: {rejected}");
}

#[test]
fn corner_miss_is_rejected() {
    let mut b = SceneBuilder::default();
    b.triangle([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 2.0, 0.0]], 0);
    let scene = b.finish("one");
    let g = scene.geometry.view();
    // Inside the triangle's box, beyond its hypotenuse.
    assert!(!overlaps(&g, 0, &Aabb::new(Vec3::new(1.5, 1.5, -0.1), Vec3::new(2.0, 2.0, 0.1))));
    assert!(overlaps(&g, 0, &Aabb::new(Vec3::new(1.0, 1.0, 0.0), Vec3::new(2.0, 2.0, 0.1))));
}

#[test]
fn polygons_convex_and_concave() {
    let mut rng = Rng::new(2);
    let mut b = SceneBuilder::default();
    for k in 0..30 {
        let (c, n) = (point(&mut rng, 0.8), rng.unit_vector());
        let u = n.any_orthonormal_vector();
        let v = n.cross(u);
        let count = 5 + k % 8;
        let star = k % 2 == 1;
        let verts: Vec<[f32; 3]> = (0..count)
            .map(|i| {
                let phi = i as f32 / count as f32 * std::f32::consts::TAU;
                let r = if star && i % 2 == 1 { 0.15 } else { 0.5 };
                (c + (u * phi.cos() + v * phi.sin()) * r).to_array()
            })
            .collect();
        b.polygon(&verts, 0);
    }
    // The concave notch of the polygon tests, axis-aligned.
    b.polygon(
        &[
            [0.0, 0.0, 0.5],
            [1.0, 0.0, 0.5],
            [1.0, 1.0, 0.5],
            [0.6, 1.0, 0.5],
            [0.5, 0.2, 0.5],
            [0.4, 1.0, 0.5],
            [0.0, 1.0, 0.5],
        ],
        0,
    );
    let scene = b.finish("polygons");
    let mut bx = boxes(&scene, &mut rng, 300);
    // In the notch, and touching its tip from above.
    let notch = Aabb::new(Vec3::new(0.47, 0.6, 0.4), Vec3::new(0.53, 0.9, 0.6));
    bx.push(notch);
    bx.push(Aabb::new(Vec3::new(0.45, 0.2, 0.4), Vec3::new(0.55, 0.9, 0.6)));
    let rejected = check(&scene, &bx);
    assert!(rejected > bx.len() * 5, "the test rejects too little: {rejected}");
    let g = scene.geometry.view();
    assert!(!overlaps(&g, g.len() as u32 - 1, &notch), "a box in the notch misses the polygon");
}

#[test]
fn spheres_hollow() {
    let mut rng = Rng::new(3);
    let mut b = SceneBuilder::default();
    for _ in 0..40 {
        b.sphere(Sphere { center: point(&mut rng, 0.8).to_array(), radius: rng.range(0.01, 0.7) }, 0);
    }
    let scene = b.finish("spheres");
    let mut bx = boxes(&scene, &mut rng, 400);
    // Inside a sphere: misses the surface.
    let inside = Aabb::new(Vec3::splat(-0.01), Vec3::splat(0.01));
    let mut one = SceneBuilder::default();
    one.sphere(Sphere { center: [0.0; 3], radius: 0.5 }, 0);
    let one = one.finish("one");
    assert!(!overlaps(&one.geometry.view(), 0, &inside));
    // Tangent at the pole.
    assert!(overlaps(
        &one.geometry.view(),
        0,
        &Aabb::new(Vec3::new(-0.1, -0.1, 0.5), Vec3::new(0.1, 0.1, 0.9))
    ));
    bx.push(inside);
    let rejected = check(&scene, &bx);
    assert!(rejected > bx.len() * 10, "the test rejects too little: {rejected}");
}

#[test]
fn cones_and_cylinders_thin_and_through_corners() {
    let mut rng = Rng::new(4);
    let mut b = SceneBuilder::default();
    let mut corners = Vec::new();
    for k in 0..40 {
        let base = point(&mut rng, 0.8);
        let apex = base + rng.unit_vector() * rng.range(0.1, 1.2);
        let (rb, ra) = match k % 4 {
            0 => (0.3, 0.3),
            1 => (0.4, 0.0),
            2 => (1e-3, 2e-3),
            _ => (rng.range(0.0, 0.5), rng.range(0.0, 0.5)),
        };
        b.cone(Cone { base: base.to_array(), base_radius: rb, apex: apex.to_array(), apex_radius: ra }, 0);
        // A box whose corner the thin cone's axis passes through.
        let mid = (base + apex) * 0.5;
        corners.push(Aabb::new(mid, mid + Vec3::splat(0.3)));
        corners.push(Aabb::new(mid - Vec3::splat(0.2), mid));
    }
    let scene = b.finish("cones");
    let mut bx = boxes(&scene, &mut rng, 300);
    bx.extend(corners);
    let rejected = check(&scene, &bx);
    assert!(rejected > bx.len() * 10, "the test rejects too little: {rejected}");
    // Inside a cylinder, away from its wall: misses.
    let mut one = SceneBuilder::default();
    one.cone(Cone { base: [0.0; 3], base_radius: 1.0, apex: [0.0, 0.0, 2.0], apex_radius: 1.0 }, 0);
    let one = one.finish("cylinder");
    assert!(!overlaps(
        &one.geometry.view(),
        0,
        &Aabb::new(Vec3::new(-0.3, -0.3, 0.5), Vec3::new(0.3, 0.3, 1.5))
    ));
    assert!(!overlaps(
        &one.geometry.view(),
        0,
        &Aabb::new(Vec3::new(0.8, 0.8, 0.5), Vec3::new(1.0, 1.0, 1.5))
    ));
    assert!(overlaps(
        &one.geometry.view(),
        0,
        &Aabb::new(Vec3::new(0.0, 0.0, 0.5), Vec3::new(1.0, 1.0, 1.5))
    ));
}

#[test]
fn perfect_splits_cut_spheres_and_cones_to_the_box() {
    let mut b = SceneBuilder::default();
    b.sphere(Sphere { center: [0.0; 3], radius: 1.0 }, 0);
    let d = 0.05;
    b.cone(Cone { base: [0.0; 3], base_radius: d, apex: [1.0, 1.0, 1.0], apex_radius: d }, 0);
    let scene = b.finish("sphere and cylinder");
    let g = scene.geometry.view();
    let near = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 1e-4;
    // The ball's corner in the octant's far corner: x, y, z up to √(1 − 2 · 0.25).
    let corner = Aabb::new(Vec3::splat(0.5), Vec3::splat(2.0));
    let c = clipped_bounds(&g, 0, &corner).unwrap();
    assert!(near(c.min, Vec3::splat(0.5)) && near(c.max, Vec3::splat(0.5f32.sqrt())), "{c:?}");
    // A slab across the diagonal cylinder's foot: only the foot's heights reach it.
    let slab = Aabb::new(Vec3::new(-1.0, -1.0, 0.0), Vec3::new(2.0, 2.0, 0.2));
    let c = clipped_bounds(&g, 1, &slab).unwrap();
    let reach = 0.2 + d * (2.0f32 / 3.0).sqrt();
    assert!(c.max.x < reach + d && c.max.y < reach + d && c.max.z < 0.2 + 1e-4, "{c:?}");
    assert!(c.min.x > -d - 1e-4 && c.min.z > -1e-4, "{c:?}");
    // Inside both boxes, away from both surfaces: no part.
    let off = Aabb::new(Vec3::new(0.6, -0.1, -0.1), Vec3::new(0.7, 0.1, 0.1));
    assert!(clipped_bounds(&g, 1, &off).is_none());
    let inside = Aabb::new(Vec3::splat(-0.1), Vec3::splat(0.1));
    assert!(clipped_bounds(&g, 0, &inside).is_none());
}

/// Cones along an axis, with a tip, an hourglass waist, a slight tilt and a flat
/// annulus; spheres far from the origin and tiny: boxes on their rims, tips and
/// tangent lines, where a bound that is a few ulps short loses the hit.
#[test]
fn cones_and_spheres_at_their_edges() {
    let z = |rb, ra| Cone { base: [0.0; 3], base_radius: rb, apex: [0.0, 0.0, 2.0], apex_radius: ra };
    let mut b = SceneBuilder::default();
    b.cone(z(1.0, 1.0), 0);
    b.cone(z(1.0, 0.0), 0);
    b.cone(z(1.0, -1.0), 0);
    b.cone(Cone { base: [0.0; 3], base_radius: 1.0, apex: [1e-4, 0.0, 1.0], apex_radius: 1.0 }, 0);
    b.cone(Cone { base: [0.0; 3], base_radius: 1.0, apex: [0.0, 0.0, 1e-3], apex_radius: 2.0 }, 0);
    b.sphere(Sphere { center: [0.0; 3], radius: 1.0 }, 0);
    b.sphere(Sphere { center: [1000.0, 0.0, 0.0], radius: 0.5 }, 0);
    b.sphere(Sphere { center: [1.0, 1.0, 1.0], radius: 1e-6 }, 0);
    // Laid out by kind: the spheres are 0–2, the cones 3–7.
    let scene = b.finish("edges");
    let g = scene.geometry.view();
    let bx = |lo: [f32; 3], hi: [f32; 3]| Aabb::new(Vec3::from_array(lo), Vec3::from_array(hi));
    let meet = [
        (3, bx([-2.0, -2.0, -1.0], [2.0, 2.0, 0.0]), [1.0, 0.0, 0.0]),
        (3, bx([-2.0, -2.0, 2.0], [2.0, 2.0, 3.0]), [0.0, -1.0, 2.0]),
        (3, bx([1.0, -0.5, 0.5], [2.0, 0.5, 1.5]), [1.0, 0.0, 1.0]),
        (3, bx([0.999, -0.1, 0.5], [2.0, 0.1, 1.5]), [1.0, 0.0, 0.7]),
        (4, bx([-1e-3, -1e-3, 2.0], [1e-3, 1e-3, 3.0]), [0.0, 0.0, 2.0]),
        (5, bx([-0.01, -0.01, 0.99], [0.01, 0.01, 1.01]), [0.0, 0.0, 1.0]),
        (5, bx([0.9, -0.1, 1.9], [1.1, 0.1, 2.0]), [1.0, 0.0, 2.0]),
        (6, bx([-2.0, -2.0, -1.0], [2.0, 2.0, -5e-5]), [1.0, 0.0, -1e-4]),
        (7, bx([1.4, -0.1, -1.0], [1.6, 0.1, 1.0]), [1.5, 0.0, 5e-4]),
        (0, bx([1.0, -1.0, -1.0], [2.0, 1.0, 1.0]), [1.0, 0.0, 0.0]),
        (0, bx([-0.5, -0.5, -0.5], [2.0, 0.5, 0.5]), [1.0, 0.0, 0.0]),
        (1, bx([1000.5, -1.0, -1.0], [1001.0, 1.0, 1.0]), [1000.5, 0.0, 0.0]),
        (1, bx([999.0, 0.0, 0.0], [1000.0, 1.0, 1.0]), [1000.0, 0.5, 0.0]),
        (2, bx([1.0, 1.0, 1.0], [2.0, 2.0, 2.0]), [1.0, 1.0, 1.0 + 1e-6]),
    ];
    for (id, b, p) in meet {
        let p = Vec3::from_array(p);
        assert!(overlaps(&g, id, &b), "primitive {id} misses {b:?}");
        let c = clipped_bounds(&g, id, &b);
        assert!(c.is_some_and(|c| c.contains(p)), "primitive {id} clipped to {b:?} is {c:?}, without {p}");
    }
    for (id, b) in
        [(3, bx([1.01, -2.0, 0.0], [2.0, 2.0, 2.0])), (3, bx([-2.0, -2.0, 2.001], [2.0, 2.0, 3.0]))]
    {
        assert!(clipped_bounds(&g, id, &b).is_none(), "primitive {id} meets {b:?}");
    }
    // Sampled rims, tips and poles, with boxes cornered on them.
    let mut rng = Rng::new(5);
    let bx = boxes(&scene, &mut rng, 0);
    check(&scene, &bx);
}
