//! Packets of eight rays through `rtcIntersect8` and `rtcOccluded8`, a short
//! packet's unused lanes masked off.

use super::Embree;
use super::mxcsr::FlushDenormals;
use super::user::{INVALID, LANES, Query};
use crate::geom::{Hit, Ray};
use embree::sys::{RTCRay8, RTCRayHit8, rtcIntersect8, rtcOccluded8};

/// A packet's valid mask (`-1` on, `0` off), aligned as Embree loads it.
#[repr(C, align(32))]
struct Valid([i32; LANES]);

impl Valid {
    fn first(n: usize) -> Valid {
        Valid(std::array::from_fn(|i| if i < n { -1 } else { 0 }))
    }
}

/// Embree's packet for up to eight rays, lane `i` with id `i`; unused lanes zero.
fn rtc_ray8(rays: &[Ray]) -> RTCRay8 {
    let mut r = RTCRay8 {
        org_x: [0.0; LANES],
        org_y: [0.0; LANES],
        org_z: [0.0; LANES],
        tnear: [0.0; LANES],
        dir_x: [0.0; LANES],
        dir_y: [0.0; LANES],
        dir_z: [0.0; LANES],
        time: [0.0; LANES],
        tfar: [0.0; LANES],
        mask: [u32::MAX; LANES],
        id: std::array::from_fn(|i| i as u32),
        flags: [0; LANES],
    };
    for (i, ray) in rays.iter().enumerate() {
        r.org_x[i] = ray.origin.x;
        r.org_y[i] = ray.origin.y;
        r.org_z[i] = ray.origin.z;
        r.tnear[i] = ray.t_min.max(0.0);
        r.dir_x[i] = ray.dir.x;
        r.dir_y[i] = ray.dir.y;
        r.dir_z[i] = ray.dir.z;
        r.tfar[i] = ray.t_max;
    }
    r
}

impl Embree<'_> {
    /// The closest hit of each ray, as [`closest`](crate::Tracer::closest) finds it,
    /// traced in packets of eight (the last one partial); ray for ray into `out`.
    /// A device without native eight-wide packets traces the rays one by one.
    ///
    /// # Panics
    /// If `rays` and `out` differ in length.
    pub fn intersect8(&self, rays: &[Ray], out: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), out.len(), "one answer per ray");
        if !self.packets {
            for (ray, o) in rays.iter().zip(out) {
                *o = self.closest_counted(ray).0;
            }
            return;
        }
        let _flags = FlushDenormals::set();
        for (rays, out) in rays.chunks(LANES).zip(out.chunks_mut(LANES)) {
            let valid = Valid::first(rays.len());
            let mut query = Query::new(rays);
            let mut rayhit = RTCRayHit8 { ray: rtc_ray8(rays), hit: no_hit8() };
            // SAFETY: the scene is committed; the valid mask and packet are aligned
            // to 32 bytes as Embree asks; the valid lanes' ids are lanes of `rays`,
            // which `query` carries; everything outlives the call.
            unsafe { rtcIntersect8(valid.0.as_ptr(), self.scene, query.context(), &mut rayhit) };
            let h = &rayhit.hit;
            for (i, o) in out.iter_mut().enumerate() {
                *o = self.resolve(h.geomID[i], h.primID[i], rayhit.ray.tfar[i], query.best[i]);
            }
        }
    }

    /// Whether each ray's interval is blocked, as
    /// [`occluded`](crate::Tracer::occluded) finds it, traced in packets of eight
    /// (the last one partial); ray for ray into `out`.
    ///
    /// # Panics
    /// If `rays` and `out` differ in length.
    pub fn occluded8(&self, rays: &[Ray], out: &mut [bool]) {
        assert_eq!(rays.len(), out.len(), "one answer per ray");
        if !self.packets {
            for (ray, o) in rays.iter().zip(out) {
                *o = self.occluded_counted(ray).0;
            }
            return;
        }
        let _flags = FlushDenormals::set();
        for (rays, out) in rays.chunks(LANES).zip(out.chunks_mut(LANES)) {
            let valid = Valid::first(rays.len());
            let mut query = Query::new(rays);
            let mut packet = rtc_ray8(rays);
            // SAFETY: as in `intersect8`.
            unsafe { rtcOccluded8(valid.0.as_ptr(), self.scene, query.context(), &mut packet) };
            for (i, o) in out.iter_mut().enumerate() {
                *o = packet.tfar[i] == f32::NEG_INFINITY;
            }
        }
    }
}

/// No hit in any lane.
fn no_hit8() -> embree::sys::RTCHit8 {
    embree::sys::RTCHit8 {
        Ng_x: [0.0; LANES],
        Ng_y: [0.0; LANES],
        Ng_z: [0.0; LANES],
        u: [0.0; LANES],
        v: [0.0; LANES],
        primID: [INVALID; LANES],
        geomID: [INVALID; LANES],
        instID: [[INVALID; LANES]],
    }
}
