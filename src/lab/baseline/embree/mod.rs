//! Intel Embree 3, through the raw bindings of the `embree` crate, set up as its
//! users run it: triangles as Embree's native triangle mesh (a vertex and an index
//! buffer), spheres as its native sphere points (`x, y, z, r`), whose test solves
//! about the ray's point closest to the centre as ours does and, from inside, gives
//! the far hit as ours does; and only what Embree has no kind for (planar polygons
//! and open cones) as one user geometry calling back into this crate's
//! intersection routines ([`user`]). Hits carry the global primitive index.
//!
//! Embree's native tests are not ours bit for bit, so its answers agree with the
//! oracle's ties aside (`tests/engine/baseline.rs` says how ties are told), not exactly.
//! Counted queries count the user geometry's tests only: Embree's native tests
//! happen out of sight.
//!
//! Each scene has its own device with one build thread (`threads=1`, as every
//! other structure of `bspc bench` builds), the default scene flags or
//! `RTC_SCENE_FLAG_ROBUST`, and a build quality; `tnear` is `max(t_min, 0)`.
//! Besides the one-ray queries of [`Tracer`], [`Embree::intersect8`] and
//! [`Embree::occluded8`] trace packets of eight.
//!
//! Every build and query runs with the MXCSR flush-to-zero and denormals-are-zero
//! flags set, as Embree asks, and restores the caller's flags afterwards.

mod mxcsr;
mod packet;
mod user;

use super::{BaselineError, padded_bounds};
use crate::geom::{GeometryView, Hit, Ray};
use crate::trace::{Stats, TraceError, Traced, Tracer};
use embree::sys::{
    RTCBufferType, RTCBuildQuality, RTCDevice, RTCDeviceProperty, RTCError, RTCFormat, RTCGeometry,
    RTCGeometryType, RTCHit, RTCRay, RTCRayHit, RTCScene, RTCSceneFlags, rtcAttachGeometry,
    rtcCommitGeometry, rtcCommitScene, rtcGetDeviceError, rtcGetDeviceProperty, rtcIntersect1, rtcNewDevice,
    rtcNewGeometry, rtcNewScene, rtcOccluded1, rtcReleaseDevice, rtcReleaseGeometry, rtcReleaseScene,
    rtcSetDeviceMemoryMonitorFunction, rtcSetGeometryBoundsFunction, rtcSetGeometryIntersectFunction,
    rtcSetGeometryOccludedFunction, rtcSetGeometryUserData, rtcSetGeometryUserPrimitiveCount,
    rtcSetNewGeometryBuffer, rtcSetSceneBuildQuality, rtcSetSceneFlags,
};
use mxcsr::FlushDenormals;
use std::ffi::c_void;
use std::sync::atomic::{AtomicIsize, Ordering};
use user::{INVALID, Query, UserPrims};

/// Embree's build quality.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EmbreeQuality {
    /// `RTC_BUILD_QUALITY_MEDIUM`.
    Medium,
    /// `RTC_BUILD_QUALITY_HIGH`.
    High,
}

impl EmbreeQuality {
    fn rtc(self) -> RTCBuildQuality {
        match self {
            EmbreeQuality::Medium => RTCBuildQuality::MEDIUM,
            EmbreeQuality::High => RTCBuildQuality::HIGH,
        }
    }
}

/// How an Embree scene is built.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EmbreeOptions {
    /// The build quality.
    pub quality: EmbreeQuality,
    /// `RTC_SCENE_FLAG_ROBUST` rather than the default flags.
    pub robust: bool,
}

impl EmbreeOptions {
    /// Both qualities, each with the default flags and robust.
    pub const ALL: [EmbreeOptions; 4] = [
        EmbreeOptions { quality: EmbreeQuality::Medium, robust: false },
        EmbreeOptions { quality: EmbreeQuality::Medium, robust: true },
        EmbreeOptions { quality: EmbreeQuality::High, robust: false },
        EmbreeOptions { quality: EmbreeQuality::High, robust: true },
    ];

    /// `embree-medium`, `embree-medium-robust`, `embree-high`, `embree-high-robust`.
    pub fn name(self) -> &'static str {
        match (self.quality, self.robust) {
            (EmbreeQuality::Medium, false) => "embree-medium",
            (EmbreeQuality::Medium, true) => "embree-medium-robust",
            (EmbreeQuality::High, false) => "embree-high",
            (EmbreeQuality::High, true) => "embree-high-robust",
        }
    }
}

/// What an Embree geometry ID stands for.
#[derive(Clone, Copy, Debug)]
enum Part {
    /// Native primitives; primitive `i` has global index `base + i`.
    Native { base: u32 },
    /// The user geometry, whose hits the query keeps.
    User,
}

/// An Embree scene over a borrowed geometry, with its own device.
pub struct Embree<'g> {
    device: RTCDevice,
    scene: RTCScene,
    /// By geometry ID.
    parts: Vec<Part>,
    /// The user geometry's primitives, at a fixed address for its callbacks.
    user: Box<UserPrims<'g>>,
    /// The device's bytes, kept by its memory-monitor callback.
    memory: Box<DeviceMemory>,
    /// The bytes of the vertex and index buffers (Embree's copy of the geometry).
    buffer_bytes: usize,
    /// Does the device trace packets of eight natively?
    packets: bool,
    options: EmbreeOptions,
}

// SAFETY: a committed Embree scene may be queried from many threads at once; the
// callbacks only read the geometry (itself `Sync`) and the per-query context, and
// the memory counters are atomic.
unsafe impl Send for Embree<'_> {}
unsafe impl Sync for Embree<'_> {}

impl<'g> Embree<'g> {
    /// Builds an Embree scene over `geometry` on a new device.
    pub fn build(geometry: &GeometryView<'g>, options: EmbreeOptions) -> Result<Self, BaselineError> {
        for id in 0..geometry.len() as u32 {
            padded_bounds(geometry, id)?;
        }
        u32::try_from(geometry.len()).map_err(|_| error("too many primitives"))?;
        let _flags = FlushDenormals::set();
        // SAFETY: plain Embree API use; every handle is checked before use and owned
        // by the returned value, which releases it; the pointers handed to Embree
        // (the boxed user primitives and counters) live as long as the device.
        unsafe {
            // One build thread, as the other structures build on one.
            let device = rtcNewDevice(c"threads=1".as_ptr());
            if device.is_null() {
                return Err(error(&format!("no device: {:?}", rtcGetDeviceError(device))));
            }
            let mut embree = Embree {
                device,
                scene: std::ptr::null_mut(),
                parts: Vec::new(),
                user: Box::new(UserPrims::new(geometry)),
                memory: Box::default(),
                buffer_bytes: 0,
                packets: rtcGetDeviceProperty(device, RTCDeviceProperty::NATIVE_RAY8_SUPPORTED) != 0,
                options,
            };
            let memory: *const DeviceMemory = &*embree.memory;
            rtcSetDeviceMemoryMonitorFunction(device, Some(monitor), memory as *mut c_void);
            embree.scene = rtcNewScene(device);
            embree.check("scene")?;
            let flags = if options.robust { RTCSceneFlags::ROBUST } else { RTCSceneFlags::NONE };
            rtcSetSceneFlags(embree.scene, flags);
            rtcSetSceneBuildQuality(embree.scene, options.quality.rtc());
            let triangles = geometry.triangles;
            if !triangles.is_empty() {
                let g = embree.new_geometry(RTCGeometryType::TRIANGLE)?;
                let n = triangles.len();
                let vertices =
                    embree.buffer::<[f32; 3]>(g, RTCBufferType::VERTEX, RTCFormat::FLOAT3, 3 * n)?;
                for (v, t) in vertices.chunks_exact_mut(3).zip(triangles) {
                    v.copy_from_slice(&t.v);
                }
                let indices = embree.buffer::<[u32; 3]>(g, RTCBufferType::INDEX, RTCFormat::UINT3, n)?;
                for (i, tri) in indices.iter_mut().enumerate() {
                    let first = 3 * i as u32;
                    *tri = [first, first + 1, first + 2];
                }
                embree.attach(g, Part::Native { base: 0 })?;
            }
            let spheres = geometry.spheres;
            if !spheres.is_empty() {
                let g = embree.new_geometry(RTCGeometryType::SPHERE_POINT)?;
                let points =
                    embree.buffer::<[f32; 4]>(g, RTCBufferType::VERTEX, RTCFormat::FLOAT4, spheres.len())?;
                for (p, s) in points.iter_mut().zip(spheres) {
                    let [x, y, z] = s.center;
                    *p = [x, y, z, s.radius.abs()];
                }
                let base = (triangles.len() + geometry.polygons.len()) as u32;
                embree.attach(g, Part::Native { base })?;
            }
            if embree.user.count() > 0 {
                let g = embree.new_geometry(RTCGeometryType::USER)?;
                rtcSetGeometryUserPrimitiveCount(g, embree.user.count());
                // The callbacks find the primitives as the geometry's user data.
                let user: *const UserPrims<'g> = &*embree.user;
                rtcSetGeometryUserData(g, user as *mut c_void);
                rtcSetGeometryBoundsFunction(g, Some(user::bounds), std::ptr::null_mut());
                rtcSetGeometryIntersectFunction(g, Some(user::intersect));
                rtcSetGeometryOccludedFunction(g, Some(user::occluded));
                embree.attach(g, Part::User)?;
            }
            embree.buffer_bytes = embree.bytes();
            rtcCommitScene(embree.scene);
            embree.check("commit")?;
            Ok(embree)
        }
    }

    /// A new geometry of `kind` on the device.
    fn new_geometry(&self, kind: RTCGeometryType) -> Result<RTCGeometry, BaselineError> {
        // SAFETY: the device is valid for the life of `self`.
        let g = unsafe { rtcNewGeometry(self.device, kind) };
        self.check("geometry")?;
        Ok(g)
    }

    /// A new buffer of `count` items of `T` (in Embree's `format`) bound to `g`.
    ///
    /// # Safety
    /// `g` is a geometry of this device that is neither attached nor released, and
    /// `T` has the size of `format`.
    unsafe fn buffer<T>(
        &mut self,
        g: RTCGeometry,
        kind: RTCBufferType,
        format: RTCFormat,
        count: usize,
    ) -> Result<&mut [T], BaselineError> {
        // SAFETY: by the caller's promise; Embree returns memory for `count` items of
        // the stride, 16-byte aligned, that lives as long as the geometry, and no
        // one else writes it before the scene is committed.
        unsafe {
            let p = rtcSetNewGeometryBuffer(g, kind, 0, format, size_of::<T>(), count);
            self.check("buffer")?;
            if p.is_null() {
                return Err(error("no buffer"));
            }
            Ok(std::slice::from_raw_parts_mut(p.cast::<T>(), count))
        }
    }

    /// Commits `g`, attaches it to the scene as `part` and releases the caller's
    /// reference.
    ///
    /// # Safety
    /// `g` is a geometry of this device, not yet attached or released.
    unsafe fn attach(&mut self, g: RTCGeometry, part: Part) -> Result<(), BaselineError> {
        // SAFETY: by the caller's promise; the scene keeps its own reference.
        let id = unsafe {
            rtcCommitGeometry(g);
            let id = rtcAttachGeometry(self.scene, g);
            rtcReleaseGeometry(g);
            id
        };
        self.check("attach")?;
        // Geometry IDs are handed out from 0 in order of attachment.
        debug_assert_eq!(id as usize, self.parts.len());
        self.parts.push(part);
        Ok(())
    }

    /// The bytes the device holds: the structure and the vertex and index buffers
    /// (by its memory-monitor callback).
    pub fn bytes(&self) -> usize {
        self.memory.now.load(Ordering::Relaxed).max(0) as usize
    }

    /// The bytes of the vertex and index buffers: Embree's copy of the primitives,
    /// which stands in for this crate's geometry arrays.
    pub fn buffer_bytes(&self) -> usize {
        self.buffer_bytes
    }

    /// The bytes of the structure alone: [`bytes`](Self::bytes) less the buffers.
    pub fn structure_bytes(&self) -> usize {
        self.bytes().saturating_sub(self.buffer_bytes)
    }

    /// The most bytes the device has held, building included.
    pub fn peak_bytes(&self) -> usize {
        self.memory.peak.load(Ordering::Relaxed).max(0) as usize
    }

    /// The device's pending error, if any.
    fn check(&self, what: &str) -> Result<(), BaselineError> {
        // SAFETY: the device is valid for the life of `self`.
        match unsafe { rtcGetDeviceError(self.device) } {
            RTCError::NONE => Ok(()),
            e => Err(error(&format!("{what}: {e:?}"))),
        }
    }

    /// Our hit for Embree's answer on one ray: geometry and primitive ID, `t`, and
    /// the query's user-geometry hit.
    #[inline(always)]
    fn resolve(&self, geom: u32, prim: u32, t: f32, user: Option<Hit>) -> Option<Hit> {
        match self.parts.get(geom as usize)? {
            Part::Native { base } => Some(Hit { t, prim: base + prim }),
            Part::User => user,
        }
    }
}

impl Drop for Embree<'_> {
    fn drop(&mut self) {
        // SAFETY: the handles are owned; the monitor's counters outlive the device.
        unsafe {
            if !self.scene.is_null() {
                rtcReleaseScene(self.scene);
            }
            rtcReleaseDevice(self.device);
        }
    }
}

impl Embree<'_> {
    /// [`Tracer::closest`], with the user geometry's tests.
    fn closest_counted(&self, ray: &Ray) -> (Option<Hit>, u64) {
        let _flags = FlushDenormals::set();
        let mut query = Query::new(std::slice::from_ref(ray));
        let mut rayhit = RTCRayHit {
            ray: rtc_ray(ray),
            hit: RTCHit {
                Ng_x: 0.0,
                Ng_y: 0.0,
                Ng_z: 0.0,
                u: 0.0,
                v: 0.0,
                primID: INVALID,
                geomID: INVALID,
                instID: [INVALID],
            },
        };
        // SAFETY: the scene is committed; `query` starts with the context Embree
        // expects and outlives the call, as does `rayhit`, the ray of lane 0.
        unsafe { rtcIntersect1(self.scene, query.context(), &mut rayhit) };
        let hit = self.resolve(rayhit.hit.geomID, rayhit.hit.primID, rayhit.ray.tfar, query.best[0]);
        (hit, query.tests)
    }

    /// [`Tracer::occluded`], with the user geometry's tests.
    fn occluded_counted(&self, ray: &Ray) -> (bool, u64) {
        let _flags = FlushDenormals::set();
        let mut query = Query::new(std::slice::from_ref(ray));
        let mut r = rtc_ray(ray);
        // SAFETY: as in `closest_counted`.
        unsafe { rtcOccluded1(self.scene, query.context(), &mut r) };
        (r.tfar == f32::NEG_INFINITY, query.tests)
    }
}

impl Tracer for Embree<'_> {
    fn name(&self) -> &str {
        self.options.name()
    }

    fn closest(&self, ray: &Ray, _: Option<u32>, stats: Option<&mut Stats>) -> Result<Traced, TraceError> {
        let (hit, tests) = self.closest_counted(ray);
        if let Some(s) = stats {
            s.intersection_tests += tests;
        }
        Ok(Traced::without_leaves(hit))
    }

    fn occluded(&self, ray: &Ray, _: Option<u32>, stats: Option<&mut Stats>) -> Result<bool, TraceError> {
        let (blocked, tests) = self.occluded_counted(ray);
        if let Some(s) = stats {
            s.intersection_tests += tests;
        }
        Ok(blocked)
    }

    /// Its node visits happen inside Embree.
    fn counts_steps(&self) -> bool {
        false
    }

    /// `rtcIntersect8`, the start leaves ignored.
    fn closest_packet(&self, rays: &[Ray], _: &[Option<u32>], out: &mut [Traced]) -> Result<(), TraceError> {
        let mut hits = [None; 8];
        self.intersect8(rays, &mut hits[..rays.len()]);
        for (o, h) in out.iter_mut().zip(hits) {
            *o = Traced::without_leaves(h);
        }
        Ok(())
    }

    /// `rtcOccluded8`, the start leaves ignored.
    fn occluded_packet(&self, rays: &[Ray], _: &[Option<u32>], out: &mut [bool]) -> Result<(), TraceError> {
        self.occluded8(rays, out);
        Ok(())
    }
}

/// Embree's ray for `ray`, as lane 0.
fn rtc_ray(ray: &Ray) -> RTCRay {
    RTCRay {
        org_x: ray.origin.x,
        org_y: ray.origin.y,
        org_z: ray.origin.z,
        tnear: ray.t_min.max(0.0),
        dir_x: ray.dir.x,
        dir_y: ray.dir.y,
        dir_z: ray.dir.z,
        time: 0.0,
        tfar: ray.t_max,
        mask: u32::MAX,
        id: 0,
        flags: 0,
    }
}

/// The bytes a device holds, and the most it has held.
#[derive(Default)]
struct DeviceMemory {
    now: AtomicIsize,
    peak: AtomicIsize,
}

/// Embree's memory-monitor callback: adds the bytes allocated (or, negative, freed)
/// and keeps the most the device has held.
unsafe extern "C" fn monitor(memory: *mut c_void, bytes: isize, _post: bool) -> bool {
    // SAFETY: the user pointer is the device's boxed `DeviceMemory`.
    let m = unsafe { &*(memory as *const DeviceMemory) };
    let now = m.now.fetch_add(bytes, Ordering::Relaxed) + bytes;
    m.peak.fetch_max(now, Ordering::Relaxed);
    true
}

fn error(message: &str) -> BaselineError {
    BaselineError::Library { library: "Embree", message: message.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::{Cone, Sphere};
    use crate::scene::SceneBuilder;
    use glam::Vec3;

    const HIGH: EmbreeOptions = EmbreeOptions { quality: EmbreeQuality::High, robust: false };

    /// One primitive of each kind, each at `x = 0` across a lane `y = 3k` (k in
    /// global order: triangle, polygon, sphere, cone), and a ray down each lane.
    fn one_of_each() -> (crate::geom::Geometry, Vec<Ray>) {
        let mut b = SceneBuilder::default();
        // Added out of global order: the builder files each kind in its own array.
        b.sphere(Sphere { center: [0.0, 6.0, 0.0], radius: 1.0 }, 0);
        b.cone(Cone { base: [0.0, 9.0, -1.0], base_radius: 1.0, apex: [0.0, 9.0, 1.0], apex_radius: 1.0 }, 0);
        b.triangle([[0.0, -1.0, -1.0], [0.0, 1.0, -1.0], [0.0, 0.0, 1.0]], 0);
        b.polygon(&[[0.0, 2.0, -1.0], [0.0, 4.0, -1.0], [0.0, 4.0, 1.0], [0.0, 2.0, 1.0]], 0);
        let rays = (0..4).map(|k| Ray::new(Vec3::new(-5.0, 3.0 * k as f32, 0.0), Vec3::X)).collect();
        (b.finish("four").geometry, rays)
    }

    #[test]
    fn queries_restore_the_callers_mxcsr() {
        let before = mxcsr::get();
        let (g, rays) = one_of_each();
        let embree = Embree::build(&g.view(), HIGH).unwrap();
        assert!(embree.closest(&rays[0], None, None).unwrap().hit.is_some());
        assert!(embree.occluded(&rays[3], None, None).unwrap());
        let mut out = [None; 4];
        embree.intersect8(&rays, &mut out);
        assert_eq!(mxcsr::get(), before);
    }

    #[test]
    fn hits_carry_the_global_index_of_every_kind() {
        let (g, rays) = one_of_each();
        let v = g.view();
        for options in EmbreeOptions::ALL {
            let embree = Embree::build(&v, options).unwrap();
            assert_eq!(embree.name(), options.name());
            assert!(embree.bytes() > embree.structure_bytes() && embree.structure_bytes() > 0);
            // Triangle, polygon, sphere, cone: 5, 5, 4 and 4 units along their rays (the
            // native tests to within an ulp or so).
            let single: Vec<_> = rays.iter().map(|r| embree.closest(r, None, None).unwrap().hit).collect();
            for (k, (hit, t)) in single.iter().zip([5.0, 5.0, 4.0, 4.0]).enumerate() {
                let hit = hit.unwrap();
                assert_eq!(hit.prim, k as u32, "{}", options.name());
                assert!((hit.t - t).abs() < 1e-5, "{}: {hit:?}", options.name());
            }
            let mut packet = [None; 4];
            embree.intersect8(&rays, &mut packet);
            assert_eq!(packet.as_slice(), single.as_slice());
            // Stopped short of each primitive, and past it.
            let short: Vec<Ray> = rays.iter().map(|r| Ray::segment(r.origin, r.dir, 0.0, 3.5)).collect();
            let mut blocked = [true; 4];
            embree.occluded8(&short, &mut blocked);
            assert_eq!(blocked, [false; 4]);
            embree.occluded8(&rays, &mut blocked);
            assert_eq!(blocked, [true; 4]);
        }
    }

    #[test]
    fn counts_only_the_user_geometrys_tests() {
        let (g, rays) = one_of_each();
        let embree = Embree::build(&g.view(), HIGH).unwrap();
        let tests = |ray: &Ray| {
            let mut s = Stats::default();
            embree.closest(ray, None, Some(&mut s)).unwrap();
            s.intersection_tests
        };
        assert_eq!(rays.iter().map(tests).collect::<Vec<_>>(), [0, 1, 0, 1]);
    }

    #[test]
    fn rejects_non_finite_bounds() {
        let g = crate::geom::Geometry {
            spheres: vec![Sphere { center: [f32::NAN, 0.0, 0.0], radius: 1.0 }].into(),
            ..Default::default()
        };
        assert!(matches!(Embree::build(&g.view(), HIGH), Err(BaselineError::NonFiniteBounds(0))));
    }
}
