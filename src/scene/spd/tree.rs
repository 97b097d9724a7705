//! `spd:tree`: tree.c, a tree of branching truncated cones on a field.

use super::{builder, matte};
use crate::layout::{Cone, Sphere};
use crate::scene::SceneBuilder;
use glam::{DAffine3, DMat3, DVec3};

/// A branch's width over its length.
const WIDTH_HEIGHT_RATIO: f64 = 0.15;
/// A child branch's radius and scale over its parent's.
const BRANCH_DIAMETER: f64 = 0.67;

/// Aono and Kunii's botanical tree, as tree.c grows it: a trunk of height 1 on a
/// 100 × 100 field at z = 0, and `size` levels of two branches on every branch.
///
/// Each branch is a truncated cone from the origin to (0, 0, 1) of its frame, of
/// base radius 0.15 × its scale and apex radius 0.67 times that, with a sphere of
/// the apex radius on its tip. A child's frame is its parent's after a rotation
/// about x by the branching angle (40° and 25°), one about z by the divergence
/// (90° and 230°), a contraction (0.65 and 0.70) and a step of 1 along z; its
/// scale is 0.67 of its parent's. That makes `2^(size+1) − 1` cones and spheres,
/// written depth first, the first child's subtree before the second's.
pub(super) fn tree(size: u32) -> SceneBuilder {
    let mut b = builder(
        [4.5, 0.4, 2.0],
        [0.0, 0.0, 1.5],
        [0.0, 0.0, 1.0],
        &[
            [-5.0, 5.0, 50.0],
            [30.0, -30.0, 30.0],
            [-40.0, -30.0, 20.0],
            [10.0, 30.0, 40.0],
            [-30.0, 40.0, 10.0],
            [50.0, 25.0, 20.0],
            [-10.0, -60.0, 30.0],
        ],
    );
    b.materials.push(matte([0.2, 0.7, 0.2], 1.0, 0.0));
    b.materials.push(matte([0.55, 0.4, 0.2], 1.0, 0.0));
    b.polygon(&[[50.0, 50.0, 0.0], [-50.0, 50.0, 0.0], [-50.0, -50.0, 0.0], [50.0, -50.0, 0.0]], 0);

    let branch = |angle: f64, divergence: f64, contraction: f64| {
        let turn =
            DMat3::from_rotation_z(divergence.to_radians()) * DMat3::from_rotation_x(angle.to_radians());
        DAffine3 { matrix3: turn * contraction, translation: DVec3::Z }
    };
    let children = [branch(40.0, 90.0, 0.65), branch(25.0, 140.0 + 90.0, 0.70)];
    fn grow(b: &mut SceneBuilder, children: &[DAffine3; 2], frame: DAffine3, scale: f64, depth: u32) {
        let (base, apex) = (frame.translation, frame.transform_point3(DVec3::Z));
        let base_radius = scale * WIDTH_HEIGHT_RATIO;
        let apex_radius = base_radius * BRANCH_DIAMETER;
        let (base, apex) = (base.as_vec3().to_array(), apex.as_vec3().to_array());
        let (base_radius, apex_radius) = (base_radius as f32, apex_radius as f32);
        b.cone(Cone { base, base_radius, apex, apex_radius }, 1);
        b.sphere(Sphere { center: apex, radius: apex_radius }, 1);
        if depth > 0 {
            for child in children {
                grow(b, children, frame * *child, scale * BRANCH_DIAMETER, depth - 1);
            }
        }
    }
    grow(&mut b, &children, DAffine3::IDENTITY, 1.0, size);
    b
}
