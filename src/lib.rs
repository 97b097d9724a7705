//! Ray casting with axis-aligned BSP trees (kd-trees) and rope trees, after Havran,
//! Bittner and Žára, "Ray Tracing with Rope Trees".
//!
//! A renderer opens a `.bsp` file (written by `bspc build scene.obj -o scene.bsp`)
//! and traces its scene in place: [`open`] maps and checks the file once, and
//! [`BspFile::scene`] and [`BspFile::accel`] borrow the mapping with no copy. The
//! same [`SceneView`] and [`Accel`] come from a scene built in memory.
//!
//! ```
//! use ropebsp::glam::Vec3;
//! use ropebsp::{Ray, Tracer, file::Contents, method};
//!
//! // A scene: a file, a built-in SPD generator, or one of your own (`SceneBuilder`).
//! let scene = ropebsp::scene::load("spd:tetra:4")?;
//! // Method C of Table 2: the SAH tree with rope trees, built in memory …
//! let settings = method::Settings::default();
//! let c = method::find("C")?.build(&scene.view(), &settings)?;
//! let accel = c.structure.accel(scene.view().geometry);
//! # let path = std::env::temp_dir().join(format!("ropebsp-doc-{}.bsp", std::process::id()));
//! // … and written to a file (what `bspc build` does), then mapped.
//! let record = c.record(&settings, scene.len(), "my-tool");
//! ropebsp::file::write(&path, &Contents::of_structure(scene.view(), &c.structure, &record))?;
//! let file = ropebsp::open(&path)?;
//! let (view, mapped) = (file.scene(), file.accel());
//!
//! // Trace: the closest hit, and the leaf it lies in, where rays spawned there start.
//! let ray = Ray::new(Vec3::new(0.1, 0.2, -3.0), Vec3::Z);
//! let traced = mapped.closest(&ray, None, None)?;
//! let hit = traced.hit.expect("the ray meets the tetrahedron");
//! assert_eq!(Some(hit), accel.closest(&ray, None, None)?.hit);
//! let light = ray.at(hit.t) - 0.001 * ray.dir;
//! let to_light = Vec3::new(0.0, 5.0, 0.0) - light;
//! let shadow = Ray::segment(light, to_light, 0.0, 1.0);
//! let _blocked = mapped.occluded(&shadow, traced.leaf, None)?;
//! println!("{} primitives, material {:?}", view.len(), view.material(hit.prim));
//! # drop(file);
//! # std::fs::remove_file(&path)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The engine: [`scene`] (NFF, OBJ, the SPD generators), [`build`] (the trees of
//! sections 2–3, the grid, cleaning, ropes), [`layout`] and [`view`] (the packed
//! arrays), [`trace`] (the traversals), [`file`](mod@file) (the `.bsp` format), [`render`]
//! (Whitted ray tracing by the SPD rules), [`method`] (the methods of Table 2).
//! The experiment harness is [`lab`].

pub mod accel;
pub mod aligned;
pub mod build;
pub mod file;
pub mod geom;
pub mod lab;
pub mod layout;
pub mod method;
pub mod rays;
pub mod render;
pub mod scene;
pub mod trace;
pub mod view;

pub use accel::Accel;
pub use file::{BspFile, open};
pub use geom::{Hit, Ray};
pub use glam;
pub use scene::{Scene, SceneView};
pub use trace::{Stats, TraceError, Traced, Tracer};

/// The README's code, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
