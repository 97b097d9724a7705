//! [`SceneView`]: a scene as a renderer reads it, borrowed from a [`Scene`] or from
//! a mapped [`crate::BspFile`] with no copy.

use super::DEFAULT_MATERIAL;
use crate::geom::{Aabb, GeometryView};
use crate::layout::{Camera, Light, Material};
use crate::rays::default_camera;
use glam::Vec3;

/// The primitives, their surfaces, the lights and the view of a scene, borrowed.
#[derive(Clone, Copy, Debug)]
pub struct SceneView<'a> {
    /// The primitives, in one global index space.
    pub geometry: GeometryView<'a>,
    /// Surfaces, referred to by `material_of`.
    pub materials: &'a [Material],
    /// The material index of every primitive, by global index (empty: every
    /// primitive has material 0).
    pub material_of: &'a [u32],
    /// Point lights.
    pub lights: &'a [Light],
    /// The view, if the scene defines one.
    pub camera: Option<Camera>,
    /// Background colour.
    pub background: [f32; 3],
}

impl SceneView<'_> {
    /// The number of primitives.
    pub fn len(&self) -> usize {
        self.geometry.len()
    }

    /// Does the scene have no primitive?
    pub fn is_empty(&self) -> bool {
        self.geometry.is_empty()
    }

    /// The bounding box of all primitives.
    pub fn bounds(&self) -> Aabb {
        self.geometry.bounds_all()
    }

    /// The surface of primitive `prim`: its material, or [`DEFAULT_MATERIAL`]
    /// where the scene gives none.
    pub fn material(&self, prim: u32) -> Material {
        let m = self.material_of.get(prim as usize).copied().unwrap_or(0);
        self.materials.get(m as usize).copied().unwrap_or(DEFAULT_MATERIAL)
    }

    /// The camera renderers and checks use: the scene's, or one that looks at its
    /// box from outside.
    pub fn camera_or_default(&self) -> Camera {
        self.camera.unwrap_or_else(|| default_camera(&self.bounds()))
    }

    /// The light positions renderers and checks use: the scene's, or one at the
    /// camera when it has none.
    pub fn light_positions(&self) -> Vec<Vec3> {
        if self.lights.is_empty() {
            vec![Vec3::from_array(self.camera_or_default().from)]
        } else {
            self.lights.iter().map(|l| Vec3::from_array(l.position)).collect()
        }
    }

    /// The box that random rays are drawn about and offsets are scaled to: the
    /// scene box, or a unit box for an empty scene.
    pub fn ray_bounds(&self) -> Aabb {
        let b = self.bounds();
        if b.is_empty() { Aabb::new(Vec3::splat(-1.0), Vec3::ONE) } else { b }
    }
}
