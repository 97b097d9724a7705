//! The plain C structs of the API.
//!
//! The scene's arrays are handed out in place: each struct here that describes
//! one of their elements has the layout of the library's type, which the
//! compile-time checks at the end of this module hold together.

use engine::layout;
use std::mem::{align_of, offset_of, size_of};

/// A handle to an open `.bsp` file, from `rbsp_open`. 0 is never a valid handle.
///
/// Handles are checked on every call: one that was closed, or never handed out,
/// gives `RBSP_ERR_HANDLE`.
pub type rbsp_file = u64;

/// The handle no file has: `rbsp_open` stores it on failure, and `rbsp_close`
/// accepts it and does nothing.
pub const RBSP_NO_FILE: rbsp_file = 0;

/// `rbsp_hit.prim` of a ray that hits nothing.
pub const RBSP_NO_PRIM: u32 = u32::MAX;

/// `rbsp_hit.leaf` when the traversal knows no leaf (a miss, or a grid).
pub const RBSP_NO_LEAF: u32 = u32::MAX;

/// What a call did: `RBSP_OK`, or why it failed (then `rbsp_last_error` says more).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum rbsp_status {
    /// Success.
    RBSP_OK = 0,
    /// A pointer argument that must not be NULL was NULL.
    RBSP_ERR_NULL = 1,
    /// The handle is not that of an open file: it was closed, or never opened.
    RBSP_ERR_HANDLE = 2,
    /// An argument is out of range: a ray with a non-finite origin or a zero or
    /// non-finite direction, a NaN interval bound, too small an output array, a
    /// misaligned pointer.
    RBSP_ERR_ARG = 3,
    /// The file could not be read: missing, unreadable, not a regular file.
    RBSP_ERR_IO = 4,
    /// The file is not a valid `.bsp` file: truncated, corrupt, or of a format
    /// version this library does not read.
    RBSP_ERR_FORMAT = 5,
    /// A traversal could not answer: the file's ropes do not describe its tree.
    RBSP_ERR_TRACE = 6,
    /// An internal error in the library, caught before it reached the caller.
    RBSP_ERR_INTERNAL = 7,
}

/// A ray `origin + t * dir`, for `t` in the open interval `(tmin, tmax)`; set
/// `tmax` to `INFINITY` for a ray without end.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct rbsp_ray {
    /// Origin (finite).
    pub origin: [f32; 3],
    /// Direction (finite and not zero; need not be of unit length).
    pub dir: [f32; 3],
    /// Hits at `t <= tmin` are ignored.
    pub tmin: f32,
    /// Hits at `t >= tmax` are ignored.
    pub tmax: f32,
}

/// The closest hit of a ray.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct rbsp_hit {
    /// Ray parameter of the hit; `INFINITY` for a miss.
    pub t: f32,
    /// Global index of the primitive hit (see `rbsp_scene`); `RBSP_NO_PRIM` for a miss.
    pub prim: u32,
    /// The leaf of the tree that holds the hit point, or `RBSP_NO_LEAF`.
    pub leaf: u32,
    /// 1 if the ray hit a primitive, 0 if not.
    pub hit: u32,
}

/// A triangle, by its three vertices (counter-clockwise seen from the front).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct rbsp_triangle {
    /// The vertices.
    pub v: [[f32; 3]; 3],
}

/// A planar polygon: `count` vertices of `rbsp_scene.polygon_vertices` from
/// `first`, in the plane `normal . x = offset`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct rbsp_polygon {
    /// Unit normal.
    pub normal: [f32; 3],
    /// Plane offset: `normal . v` for any vertex `v`.
    pub offset: f32,
    /// First vertex in `rbsp_scene.polygon_vertices`.
    pub first: u32,
    /// Number of vertices (at least 3).
    pub count: u32,
}

/// A sphere.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct rbsp_sphere {
    /// Centre.
    pub center: [f32; 3],
    /// Radius (positive).
    pub radius: f32,
}

/// An open truncated cone or cylinder, without end caps.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct rbsp_cone {
    /// Centre of the base circle.
    pub base: [f32; 3],
    /// Radius of the base circle.
    pub base_radius: f32,
    /// Centre of the apex circle.
    pub apex: [f32; 3],
    /// Radius of the apex circle.
    pub apex_radius: f32,
}

/// A surface, as NFF gives it.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct rbsp_material {
    /// Colour, 0 to 1 per channel.
    pub color: [f32; 3],
    /// Diffuse coefficient.
    pub kd: f32,
    /// Specular coefficient.
    pub ks: f32,
    /// Phong exponent.
    pub shine: f32,
    /// Transmittance.
    pub transmittance: f32,
    /// Index of refraction.
    pub ior: f32,
}

/// A point light.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct rbsp_light {
    /// Position.
    pub position: [f32; 3],
    /// Colour.
    pub color: [f32; 3],
}

/// A view, as NFF gives it.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct rbsp_camera {
    /// Eye position.
    pub from: [f32; 3],
    /// Look-at point (the image centre).
    pub at: [f32; 3],
    /// Up direction (not necessarily unit or perpendicular to the view).
    pub up: [f32; 3],
    /// Full field of view in degrees, the same horizontally and vertically.
    pub angle: f32,
    /// Image width and height in pixels.
    pub resolution: [u32; 2],
}

/// The scene of an open file, from `rbsp_get_scene`.
///
/// The arrays point into the file's mapping: they are valid until the file is
/// closed, and must not be written. An empty array is NULL with a count of 0.
///
/// Primitives share one global index space, the `prim` of `rbsp_hit`: the
/// triangles come first, then the polygons, the spheres and the cones, so that
/// sphere `i` is primitive `triangle_count + polygon_count + i`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct rbsp_scene {
    /// The number of primitives of all kinds.
    pub primitive_count: usize,
    /// Triangles.
    pub triangles: *const rbsp_triangle,
    /// The number of triangles.
    pub triangle_count: usize,
    /// Polygons.
    pub polygons: *const rbsp_polygon,
    /// The number of polygons.
    pub polygon_count: usize,
    /// The vertices of the polygons.
    pub polygon_vertices: *const [f32; 3],
    /// The number of polygon vertices.
    pub polygon_vertex_count: usize,
    /// Spheres.
    pub spheres: *const rbsp_sphere,
    /// The number of spheres.
    pub sphere_count: usize,
    /// Cones and cylinders.
    pub cones: *const rbsp_cone,
    /// The number of cones.
    pub cone_count: usize,
    /// Surfaces, referred to by `material_of`.
    pub materials: *const rbsp_material,
    /// The number of materials.
    pub material_count: usize,
    /// The material index of each primitive, by global index; when
    /// `material_of_count` is 0, every primitive has material 0.
    pub material_of: *const u32,
    /// The number of material indices: 0, or `primitive_count`.
    pub material_of_count: usize,
    /// Point lights.
    pub lights: *const rbsp_light,
    /// The number of lights.
    pub light_count: usize,
    /// The file's camera when `has_camera` is 1; else the camera that
    /// `rbsp_eye_rays` uses, which looks at the scene's box from outside.
    pub camera: rbsp_camera,
    /// 1 if the file has a camera, 0 if not.
    pub has_camera: u32,
    /// Background colour.
    pub background: [f32; 3],
}

/// Asserts at compile time that `$c` has the layout of `$r`, field by field.
macro_rules! same_layout {
    ($c:ty, $r:ty, $($f:ident),+) => {
        const _: () = {
            assert!(size_of::<$c>() == size_of::<$r>());
            assert!(align_of::<$c>() == align_of::<$r>());
            $(assert!(offset_of!($c, $f) == offset_of!($r, $f));)+
        };
    };
}

same_layout!(rbsp_triangle, layout::Triangle, v);
same_layout!(rbsp_polygon, layout::Polygon, normal, offset, first, count);
same_layout!(rbsp_sphere, layout::Sphere, center, radius);
same_layout!(rbsp_cone, layout::Cone, base, base_radius, apex, apex_radius);
same_layout!(rbsp_material, layout::Material, color, kd, ks, shine, transmittance, ior);
same_layout!(rbsp_light, layout::Light, position, color);
same_layout!(rbsp_camera, layout::Camera, from, at, up, angle, resolution);

impl From<layout::Camera> for rbsp_camera {
    fn from(c: layout::Camera) -> rbsp_camera {
        rbsp_camera { from: c.from, at: c.at, up: c.up, angle: c.angle, resolution: c.resolution }
    }
}
