//! Intel Embree 3, through the raw bindings of the `embree` crate.
//!
//! All primitives form one Embree user geometry whose primitive index is the global
//! index: Embree builds its BVH over `padded_bounds` and calls back into
//! [`GeometryView::intersect`] on the caller's own [`Ray`], which the query carries
//! in an extended `RTCIntersectContext`. The scene is built with
//! `RTC_SCENE_FLAG_ROBUST`, on one build thread (`threads=1`, as every other
//! structure of `bspc bench` builds); `tnear` is `max(t_min, 0)`.
//!
//! Every build and query runs with the MXCSR flush-to-zero and denormals-are-zero
//! flags set, as Embree asks, and restores the caller's flags afterwards; the
//! intersection routines therefore see denormal intermediates as zero inside Embree.

use super::{BaselineError, keep_first, pad, padded_bounds};
use crate::geom::{GeometryView, Hit, Ray, next_up};
use crate::trace::{Stats, TraceError, Traced, Tracer};
use embree::sys::{
    RTCBounds, RTCBoundsFunctionArguments, RTCBuildQuality, RTCDevice, RTCError, RTCGeometryType, RTCHit,
    RTCIntersectContext, RTCIntersectContextFlags, RTCIntersectFunctionNArguments,
    RTCOccludedFunctionNArguments, RTCRay, RTCRayHit, RTCScene, RTCSceneFlags, rtcAttachGeometry,
    rtcCommitGeometry, rtcCommitScene, rtcGetDeviceError, rtcIntersect1, rtcNewDevice, rtcNewGeometry,
    rtcNewScene, rtcOccluded1, rtcReleaseDevice, rtcReleaseGeometry, rtcReleaseScene,
    rtcSetDeviceMemoryMonitorFunction, rtcSetGeometryBoundsFunction, rtcSetGeometryIntersectFunction,
    rtcSetGeometryOccludedFunction, rtcSetGeometryUserData, rtcSetGeometryUserPrimitiveCount,
    rtcSetSceneBuildQuality, rtcSetSceneFlags,
};
use std::ffi::c_void;
use std::sync::atomic::{AtomicIsize, Ordering};

/// Embree's build quality.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EmbreeQuality {
    /// `RTC_BUILD_QUALITY_MEDIUM`.
    Medium,
    /// `RTC_BUILD_QUALITY_HIGH`.
    High,
}

impl EmbreeQuality {
    /// Both qualities.
    pub const ALL: [EmbreeQuality; 2] = [EmbreeQuality::Medium, EmbreeQuality::High];

    fn rtc(self) -> RTCBuildQuality {
        match self {
            EmbreeQuality::Medium => RTCBuildQuality::MEDIUM,
            EmbreeQuality::High => RTCBuildQuality::HIGH,
        }
    }
}

/// An Embree scene over a borrowed geometry, with its own device.
pub struct Embree<'g> {
    device: RTCDevice,
    scene: RTCScene,
    /// The callbacks' view of the primitives, at a fixed address.
    geometry: Box<GeometryView<'g>>,
    /// The device's bytes, kept by its memory-monitor callback.
    memory: Box<DeviceMemory>,
    quality: EmbreeQuality,
}

// SAFETY: a committed Embree scene may be queried from many threads at once; the
// callbacks only read the geometry (itself `Sync`) and the per-query context, and
// the memory counters are atomic.
unsafe impl Send for Embree<'_> {}
unsafe impl Sync for Embree<'_> {}

impl<'g> Embree<'g> {
    /// Builds an Embree scene over `geometry` on a new device.
    pub fn build(geometry: &GeometryView<'g>, quality: EmbreeQuality) -> Result<Self, BaselineError> {
        for id in 0..geometry.len() as u32 {
            padded_bounds(geometry, id)?;
        }
        let count = u32::try_from(geometry.len()).map_err(|_| error("too many primitives"))?;
        let _flags = FlushDenormals::set();
        // SAFETY: plain Embree API use; every handle is checked before use and owned
        // by the returned value, which releases it; the pointers handed to Embree
        // (the boxed geometry and counters) live as long as the device.
        unsafe {
            // One build thread, as the other structures build on one.
            let device = rtcNewDevice(c"threads=1".as_ptr());
            if device.is_null() {
                return Err(error(&format!("no device: {:?}", rtcGetDeviceError(device))));
            }
            let mut embree = Embree {
                device,
                scene: std::ptr::null_mut(),
                geometry: Box::new(*geometry),
                memory: Box::default(),
                quality,
            };
            let memory: *const DeviceMemory = &*embree.memory;
            rtcSetDeviceMemoryMonitorFunction(device, Some(monitor), memory as *mut c_void);
            embree.scene = rtcNewScene(device);
            embree.check("scene")?;
            rtcSetSceneFlags(embree.scene, RTCSceneFlags::ROBUST);
            rtcSetSceneBuildQuality(embree.scene, quality.rtc());
            if count > 0 {
                let view: *const GeometryView<'g> = &*embree.geometry;
                let g = rtcNewGeometry(device, RTCGeometryType::USER);
                embree.check("geometry")?;
                rtcSetGeometryUserPrimitiveCount(g, count);
                // The bounds callback finds the view as the geometry's user data.
                rtcSetGeometryUserData(g, view as *mut c_void);
                rtcSetGeometryBoundsFunction(g, Some(bounds), std::ptr::null_mut());
                rtcSetGeometryIntersectFunction(g, Some(intersect));
                rtcSetGeometryOccludedFunction(g, Some(occluded));
                rtcCommitGeometry(g);
                rtcAttachGeometry(embree.scene, g);
                rtcReleaseGeometry(g);
            }
            rtcCommitScene(embree.scene);
            embree.check("commit")?;
            Ok(embree)
        }
    }

    /// The most bytes the device has held, building included (its memory-monitor
    /// callback's count).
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
    /// [`Tracer::closest`], with the ray–primitive tests it made.
    fn closest_counted(&self, ray: &Ray) -> (Option<Hit>, u64) {
        let _flags = FlushDenormals::set();
        let mut query = Query::new(&self.geometry, ray);
        let mut rayhit = RTCRayHit {
            ray: rtc_ray(ray),
            hit: RTCHit {
                Ng_x: 0.0,
                Ng_y: 0.0,
                Ng_z: 0.0,
                u: 0.0,
                v: 0.0,
                primID: u32::MAX,
                geomID: u32::MAX,
                instID: [u32::MAX],
            },
        };
        // SAFETY: the scene is committed; `query` starts with the context Embree
        // expects and outlives the call, as does `rayhit`.
        unsafe { rtcIntersect1(self.scene, query.context(), &mut rayhit) };
        (query.best, query.tests)
    }

    /// [`Tracer::occluded`], with the ray–primitive tests it made.
    fn occluded_counted(&self, ray: &Ray) -> (bool, u64) {
        let _flags = FlushDenormals::set();
        let mut query = Query::new(&self.geometry, ray);
        let mut r = rtc_ray(ray);
        // SAFETY: as in `closest`.
        unsafe { rtcOccluded1(self.scene, query.context(), &mut r) };
        (r.tfar == f32::NEG_INFINITY, query.tests)
    }
}

impl Tracer for Embree<'_> {
    fn name(&self) -> &str {
        match self.quality {
            EmbreeQuality::Medium => "embree-medium",
            EmbreeQuality::High => "embree-high",
        }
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
}

impl Embree<'_> {
    /// Bytes of the structure, by Embree's memory monitor.
    pub fn bytes(&self) -> usize {
        self.memory.now.load(Ordering::Relaxed).max(0) as usize
    }
}

/// An `RTCIntersectContext` extended by what the callbacks need: Embree hands the
/// same pointer back to them.
#[repr(C)]
struct Query<'q, 'g> {
    context: RTCIntersectContext,
    geometry: &'q GeometryView<'g>,
    ray: &'q Ray,
    best: Option<Hit>,
    /// The ray–primitive tests made: one add per test, on a line the callback
    /// reads anyway.
    tests: u64,
}

impl<'q, 'g> Query<'q, 'g> {
    fn new(geometry: &'q GeometryView<'g>, ray: &'q Ray) -> Self {
        Query {
            context: RTCIntersectContext {
                flags: RTCIntersectContextFlags::INCOHERENT,
                filter: None,
                instID: [u32::MAX],
            },
            geometry,
            ray,
            best: None,
            tests: 0,
        }
    }

    /// The context to hand Embree: a pointer to the whole query (its first field),
    /// through which the callbacks reach the rest of it.
    fn context(&mut self) -> *mut RTCIntersectContext {
        (self as *mut Self).cast()
    }
}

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

/// Embree's bounds callback: the padded box of one primitive.
unsafe extern "C" fn bounds(args: *const RTCBoundsFunctionArguments) {
    // SAFETY: Embree passes valid arguments; the user pointer is the boxed view.
    unsafe {
        let args = &*args;
        let geometry = &*(args.geometryUserPtr as *const GeometryView<'_>);
        let b = geometry.bounds(args.primID);
        // `build` checked every box, so padding cannot fail here.
        let b = pad(b).unwrap_or(b);
        *args.bounds_o = RTCBounds {
            lower_x: b.min.x,
            lower_y: b.min.y,
            lower_z: b.min.z,
            align0: 0.0,
            upper_x: b.max.x,
            upper_y: b.max.y,
            upper_z: b.max.z,
            align1: 0.0,
        };
    }
}

/// Embree's intersect callback: keeps the hit that comes first by `(t, prim)` and
/// lets Embree search on up to just past its `t`, so that ties are seen.
unsafe extern "C" fn intersect(args: *const RTCIntersectFunctionNArguments) {
    // SAFETY: only `rtcIntersect1` is called, so `N == 1` and the ray-hit is a plain
    // `RTCRayHit`; the context is the one `closest` passed, inside its `Query`.
    unsafe {
        let args = &*args;
        if args.N != 1 || *args.valid == 0 {
            return;
        }
        let query = &mut *(args.context as *mut Query<'_, '_>);
        query.tests += 1;
        if let Some(hit) = query.geometry.hit_before(args.primID, query.ray, query.best)
            && keep_first(&mut query.best, hit)
        {
            let rayhit = &mut *(args.rayhit as *mut RTCRayHit);
            rayhit.ray.tfar = next_up(hit.t);
            rayhit.hit.primID = args.primID;
            rayhit.hit.geomID = args.geomID;
        }
    }
}

/// Embree's occluded callback: any hit in the interval blocks.
unsafe extern "C" fn occluded(args: *const RTCOccludedFunctionNArguments) {
    // SAFETY: as in `intersect`, with a plain `RTCRay`.
    unsafe {
        let args = &*args;
        if args.N != 1 || *args.valid == 0 {
            return;
        }
        let query = &mut *(args.context as *mut Query<'_, '_>);
        query.tests += 1;
        if query.geometry.intersect(args.primID, query.ray).is_some() {
            (*(args.ray as *mut RTCRay)).tfar = f32::NEG_INFINITY;
        }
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

/// Sets the MXCSR flush-to-zero and denormals-are-zero flags for its lifetime.
struct FlushDenormals {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    saved: u32,
}

impl FlushDenormals {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    fn set() -> Self {
        /// FTZ (bit 15) and DAZ (bit 6).
        const FTZ_DAZ: u32 = 0x8040;
        let saved = mxcsr::get();
        mxcsr::put(saved | FTZ_DAZ);
        FlushDenormals { saved }
    }

    #[cfg(not(any(target_arch = "x86", target_arch = "x86_64")))]
    fn set() -> Self {
        FlushDenormals {}
    }
}

#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
impl Drop for FlushDenormals {
    fn drop(&mut self) {
        mxcsr::put(self.saved);
    }
}

#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
mod mxcsr {
    use std::arch::asm;

    pub fn get() -> u32 {
        let mut value = 0u32;
        // SAFETY: stores the SSE control register into a local.
        unsafe { asm!("stmxcsr [{}]", in(reg) &mut value, options(nostack, preserves_flags)) };
        value
    }

    pub fn put(value: u32) {
        // SAFETY: loads the SSE control register; only rounding and denormal
        // handling bits change meaning, and the caller restores them.
        unsafe { asm!("ldmxcsr [{}]", in(reg) &value, options(nostack, readonly, preserves_flags)) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Geometry;
    use crate::layout::Sphere;
    use glam::Vec3;

    fn one_sphere(center: [f32; 3]) -> Geometry {
        Geometry { spheres: vec![Sphere { center, radius: 1.0 }].into(), ..Geometry::default() }
    }

    #[test]
    fn queries_restore_the_callers_mxcsr() {
        let before = mxcsr::get();
        let g = one_sphere([3.0, 0.0, 0.0]);
        let embree = Embree::build(&g.view(), EmbreeQuality::High).unwrap();
        let ray = Ray::new(Vec3::ZERO, Vec3::X);
        assert_eq!(embree.closest(&ray, None, None).unwrap().hit, Some(Hit { t: 2.0, prim: 0 }));
        assert!(embree.occluded(&ray, None, None).unwrap());
        assert_eq!(mxcsr::get(), before);
        assert!(embree.bytes() > 0);
    }

    #[test]
    fn rejects_non_finite_bounds() {
        let g = one_sphere([f32::NAN, 0.0, 0.0]);
        assert!(matches!(
            Embree::build(&g.view(), EmbreeQuality::Medium),
            Err(BaselineError::NonFiniteBounds(0))
        ));
    }
}
