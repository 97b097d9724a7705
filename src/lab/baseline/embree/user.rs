//! The primitives Embree has no kind for (planar polygons and open cones), as one
//! user geometry whose callbacks run this crate's intersection routines on the
//! caller's own [`Ray`], which the query carries in an extended
//! `RTCIntersectContext`.
//!
//! The callbacks take packets of any width: a ray's `id` is its lane in the
//! caller's packet, which Embree keeps however it regroups the rays.

use crate::geom::{GeometryView, Hit, Ray, next_up};
use crate::lab::baseline::pad;
use embree::sys::{
    RTCBounds, RTCBoundsFunctionArguments, RTCIntersectContext, RTCIntersectContextFlags,
    RTCIntersectFunctionNArguments, RTCOccludedFunctionNArguments,
};
use std::ffi::c_void;

/// Embree's invalid geometry and primitive ID.
pub(super) const INVALID: u32 = u32::MAX;

/// The widest packet a query takes.
pub(super) const LANES: usize = 8;

/// The polygons and cones, numbered polygons first: the user geometry's
/// primitives, with their global indices.
pub(super) struct UserPrims<'g> {
    geometry: GeometryView<'g>,
    /// Global index of the first polygon, and of the first cone.
    polygon_base: u32,
    cone_base: u32,
}

impl<'g> UserPrims<'g> {
    pub(super) fn new(geometry: &GeometryView<'g>) -> Self {
        let polygon_base = geometry.triangles.len() as u32;
        let cone_base = polygon_base + (geometry.polygons.len() + geometry.spheres.len()) as u32;
        UserPrims { geometry: *geometry, polygon_base, cone_base }
    }

    pub(super) fn count(&self) -> u32 {
        (self.geometry.polygons.len() + self.geometry.cones.len()) as u32
    }

    /// The global index of user primitive `local`.
    #[inline(always)]
    fn global(&self, local: u32) -> u32 {
        let polygons = self.geometry.polygons.len() as u32;
        if local < polygons { self.polygon_base + local } else { self.cone_base + (local - polygons) }
    }
}

/// An `RTCIntersectContext` extended by what the callbacks need: Embree hands the
/// same pointer back to them.
#[repr(C)]
pub(super) struct Query<'q> {
    context: RTCIntersectContext,
    /// The caller's rays, by lane.
    rays: &'q [Ray],
    /// Per lane, the first user-geometry hit by `(t, prim)`; the answer when
    /// Embree's hit is in the user geometry.
    pub(super) best: [Option<Hit>; LANES],
    /// The ray–primitive tests made through the callbacks.
    pub(super) tests: u64,
}

impl<'q> Query<'q> {
    /// A query of up to [`LANES`] rays, Embree's default context otherwise.
    pub(super) fn new(rays: &'q [Ray]) -> Self {
        debug_assert!(rays.len() <= LANES);
        Query {
            context: RTCIntersectContext {
                flags: RTCIntersectContextFlags::INCOHERENT,
                filter: None,
                instID: [INVALID],
            },
            rays,
            best: [None; LANES],
            tests: 0,
        }
    }

    /// The context to hand Embree: a pointer to the whole query (its first field),
    /// through which the callbacks reach the rest of it.
    pub(super) fn context(&mut self) -> *mut RTCIntersectContext {
        (self as *mut Self).cast()
    }
}

/// Words of Embree's SOA ray (`RTCRayN`) and ray-hit (`RTCRayHitN`) layouts: field
/// `k` of lane `i` in a packet of `n` is word `k·n + i`; the hit follows the 12
/// words of the ray.
const TFAR: usize = 8;
const ID: usize = 10;
const PRIM_ID: usize = 12 + 5;
const GEOM_ID: usize = 12 + 6;

/// Field `field` of lane `i` in an SOA packet of `n` at `base`.
///
/// # Safety
/// `base` points to a packet of `n` lanes with at least `field + 1` fields.
#[inline(always)]
unsafe fn word(base: *mut c_void, n: usize, field: usize, i: usize) -> *mut u32 {
    // SAFETY: in bounds, by the caller's promise.
    unsafe { base.cast::<u32>().add(field * n + i) }
}

/// Embree's bounds callback: the padded box of one primitive.
pub(super) unsafe extern "C" fn bounds(args: *const RTCBoundsFunctionArguments) {
    // SAFETY: Embree passes valid arguments; the user pointer is the boxed
    // `UserPrims`.
    unsafe {
        let args = &*args;
        let user = &*(args.geometryUserPtr as *const UserPrims<'_>);
        let b = user.geometry.bounds(user.global(args.primID));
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

/// Embree's intersect callback: takes a hit that comes before the ray's current
/// one, by `(t, prim)` against the user geometry's own best hit, or by `t` against
/// a native hit (at `tfar`, a tie going to the user primitive); sets `tfar` just
/// past it, so that ties are still seen.
pub(super) unsafe extern "C" fn intersect(args: *const RTCIntersectFunctionNArguments) {
    // SAFETY: Embree passes `N` valid flags and an `RTCRayHitN` of `N` lanes, whose
    // ids are lanes of the query's rays; the context is the one the query passed,
    // inside its `Query`; the user pointer is the boxed `UserPrims`.
    unsafe {
        let args = &*args;
        let user = &*(args.geometryUserPtr as *const UserPrims<'_>);
        let query = &mut *(args.context as *mut Query<'_>);
        let (n, rayhit) = (args.N as usize, args.rayhit.cast::<c_void>());
        let prim = user.global(args.primID);
        for i in 0..n {
            if *args.valid.add(i) == 0 {
                continue;
            }
            let lane = *word(rayhit, n, ID, i) as usize;
            query.tests += 1;
            let tfar = word(rayhit, n, TFAR, i).cast::<f32>();
            let geom = word(rayhit, n, GEOM_ID, i);
            let bound = match *geom {
                INVALID => None,
                g if g == args.geomID => query.best[lane],
                _ => Some(Hit { t: *tfar, prim: u32::MAX }),
            };
            if let Some(hit) = user.geometry.hit_before(prim, &query.rays[lane], bound)
                && bound.is_none_or(|b| hit.before(&b))
            {
                query.best[lane] = Some(hit);
                *tfar = next_up(hit.t);
                *geom = args.geomID;
                *word(rayhit, n, PRIM_ID, i) = args.primID;
            }
        }
    }
}

/// Embree's occluded callback: any hit in the interval blocks.
pub(super) unsafe extern "C" fn occluded(args: *const RTCOccludedFunctionNArguments) {
    // SAFETY: as in `intersect`, with an `RTCRayN` of `N` lanes.
    unsafe {
        let args = &*args;
        let user = &*(args.geometryUserPtr as *const UserPrims<'_>);
        let query = &mut *(args.context as *mut Query<'_>);
        let (n, ray) = (args.N as usize, args.ray.cast::<c_void>());
        let prim = user.global(args.primID);
        for i in 0..n {
            if *args.valid.add(i) == 0 {
                continue;
            }
            let lane = *word(ray, n, ID, i) as usize;
            query.tests += 1;
            if user.geometry.intersect(prim, &query.rays[lane]).is_some() {
                *word(ray, n, TFAR, i).cast::<f32>() = f32::NEG_INFINITY;
            }
        }
    }
}
