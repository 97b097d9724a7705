//! `spd:tetra`: tetra.c, the Sierpinski tetrahedron.

use super::{builder, matte};
use crate::scene::SceneBuilder;

/// The Sierpinski tetrahedron in the cube `[-1, 1]³`: the tetrahedron with corners
/// A, B, C, D is replaced by four half-size copies, one at each corner, `size - 1`
/// times; each of the `4^(size-1)` small tetrahedra gives its four outward faces.
pub(super) fn tetra(size: u32) -> SceneBuilder {
    let mut b = builder(
        [1.02285, -3.17715, -2.17451],
        [-0.004103, -0.004103, 0.216539],
        [-0.816497, -0.816497, 0.816497],
        &[[2.0, -18.0, -5.0]],
    );
    b.materials.push(matte([1.0, 0.2, 0.2], 1.0, 0.0));
    // The coordinates are dyadic fractions: exact in f32 at every size offered.
    let corners = [[-1.0, -1.0, 1.0], [1.0, 1.0, 1.0], [1.0, -1.0, -1.0], [-1.0, 1.0, -1.0f32]];
    let edges = corners.map(|p| glam::Vec3::from_array(p) - glam::Vec3::from_array(corners[0]));
    fn split(b: &mut SceneBuilder, edges: &[glam::Vec3; 4], a: glam::Vec3, scale: f32, depth: u32) {
        if depth == 0 {
            let [a, bb, c, d] = edges.map(|e| (a + e * scale).to_array());
            for face in [[a, d, c], [bb, c, d], [c, bb, a], [d, a, bb]] {
                b.triangle(face, 0);
            }
            return;
        }
        // The copies at A, D, C, B, in the order the SPD program writes them.
        for k in [0, 3, 2, 1] {
            split(b, edges, a + edges[k] * (scale / 2.0), scale / 2.0, depth - 1);
        }
    }
    split(&mut b, &edges, glam::Vec3::from_array(corners[0]), 1.0, size - 1);
    b
}
