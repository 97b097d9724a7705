//! A C ABI for ropebsp: open a `.bsp` file, read its scene in place, and trace
//! rays through its tree or grid. `include/ropebsp.h` is generated from this
//! crate by cbindgen (see `tests/header.rs`).
//!
//! Every function returns an `rbsp_status` and never unwinds into the caller:
//! bad arguments, unreadable or corrupt files and internal errors become a status
//! and a message for `rbsp_last_error`. Every function may be called from any
//! thread, on the same handle at once.

#![allow(non_camel_case_types)]

mod handles;
mod types;

pub use types::*;

use engine::file::FileError;
use engine::glam::Vec3;
use engine::rays::Frame;
use engine::{Accel, BspFile, Ray, Traced, Tracer};
use std::cell::RefCell;
use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;

/// A failed call: its status and what to tell the caller.
struct Error(rbsp_status, String);

type Result<T> = std::result::Result<T, Error>;

thread_local! {
    /// The message of the last failed call on this thread.
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

/// Runs the body of the function `name`, turning an error or a panic into a
/// status and the thread's last message.
fn guard(name: &str, body: impl FnOnce() -> Result<()>) -> rbsp_status {
    let Error(status, message) = match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => return rbsp_status::RBSP_OK,
        Ok(Err(e)) => e,
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            Error(rbsp_status::RBSP_ERR_INTERNAL, format!("internal error: {what}"))
        }
    };
    let message = CString::new(format!("{name}: {message}").replace('\0', "\\0"))
        .expect("interior NUL bytes were replaced");
    LAST_ERROR.with_borrow_mut(|last| *last = message);
    status
}

/// An error of status `status`.
fn fail<T>(status: rbsp_status, message: impl Into<String>) -> Result<T> {
    Err(Error(status, message.into()))
}

/// `p` as a reference, or `RBSP_ERR_NULL` naming the argument `what`.
///
/// # Safety
/// A non-NULL `p` must point to a valid `T` that nothing writes to meanwhile.
unsafe fn arg<'a, T>(p: *const T, what: &str) -> Result<&'a T> {
    check_ptr(p, what)?;
    // SAFETY: `p` is non-NULL and aligned, and the caller vouches for the rest.
    Ok(unsafe { &*p })
}

/// `p` as a mutable reference, or `RBSP_ERR_NULL` naming the argument `what`.
///
/// # Safety
/// A non-NULL `p` must point to writable memory for a `T` that nothing else
/// reads or writes meanwhile.
unsafe fn arg_mut<'a, T>(p: *mut T, what: &str) -> Result<&'a mut T> {
    check_ptr(p, what)?;
    // SAFETY: `p` is non-NULL and aligned, and the caller vouches for the rest.
    Ok(unsafe { &mut *p })
}

/// The `n` elements at `p` (none when `n` is 0, whatever `p` is).
///
/// # Safety
/// For `n > 0`, a non-NULL `p` must point to `n` valid elements that nothing
/// writes to meanwhile.
unsafe fn array<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    check_ptr(p, what)?;
    // SAFETY: `p` is non-NULL and aligned, and the caller vouches for the rest.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// The `n` writable elements at `p` (none when `n` is 0, whatever `p` is).
///
/// # Safety
/// For `n > 0`, a non-NULL `p` must point to writable memory for `n` elements
/// that nothing else reads or writes meanwhile.
unsafe fn array_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    check_ptr(p, what)?;
    // SAFETY: `p` is non-NULL and aligned, and the caller vouches for the rest.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

/// `RBSP_ERR_NULL` for a NULL `p`, `RBSP_ERR_ARG` for a misaligned one.
fn check_ptr<T>(p: *const T, what: &str) -> Result<()> {
    if p.is_null() {
        fail(rbsp_status::RBSP_ERR_NULL, format!("{what} is NULL"))
    } else if !p.is_aligned() {
        fail(rbsp_status::RBSP_ERR_ARG, format!("{what} is not aligned to {} bytes", align_of::<T>()))
    } else {
        Ok(())
    }
}

/// The file of a live handle, or `RBSP_ERR_HANDLE`.
fn live(h: rbsp_file) -> Result<Arc<BspFile>> {
    match handles::get(h) {
        Some(f) => Ok(f),
        None if h == RBSP_NO_FILE => fail(rbsp_status::RBSP_ERR_HANDLE, "the handle is RBSP_NO_FILE"),
        None => fail(rbsp_status::RBSP_ERR_HANDLE, format!("handle {h:#x} is not that of an open file")),
    }
}

/// The library's ray for `r`, or `RBSP_ERR_ARG` if it is not a ray.
fn ray(r: &rbsp_ray) -> Result<Ray> {
    let (origin, dir) = (Vec3::from_array(r.origin), Vec3::from_array(r.dir));
    if !origin.is_finite() {
        fail(rbsp_status::RBSP_ERR_ARG, format!("the ray origin {:?} is not finite", r.origin))
    } else if !dir.is_finite() || dir == Vec3::ZERO {
        fail(rbsp_status::RBSP_ERR_ARG, format!("the ray direction {:?} is zero or not finite", r.dir))
    } else if r.tmin.is_nan() || r.tmax.is_nan() {
        fail(rbsp_status::RBSP_ERR_ARG, format!("the ray interval ({}, {}) is NaN", r.tmin, r.tmax))
    } else {
        Ok(Ray::segment(origin, dir, r.tmin, r.tmax))
    }
}

/// The C hit of a traversal's answer.
fn hit(t: &Traced) -> rbsp_hit {
    let leaf = t.leaf.unwrap_or(RBSP_NO_LEAF);
    match t.hit {
        Some(h) => rbsp_hit { t: h.t, prim: h.prim, leaf, hit: 1 },
        None => rbsp_hit { t: f32::INFINITY, prim: RBSP_NO_PRIM, leaf, hit: 0 },
    }
}

/// The closest hit of `r`.
fn closest(accel: &Accel<'_>, r: &rbsp_ray) -> Result<rbsp_hit> {
    match accel.closest(&ray(r)?, None, None) {
        Ok(traced) => Ok(hit(&traced)),
        Err(e) => fail(rbsp_status::RBSP_ERR_TRACE, e.to_string()),
    }
}

/// Is `r` blocked?
fn occluded(accel: &Accel<'_>, r: &rbsp_ray) -> Result<u8> {
    match accel.occluded(&ray(r)?, None, None) {
        Ok(blocked) => Ok(u8::from(blocked)),
        Err(e) => fail(rbsp_status::RBSP_ERR_TRACE, e.to_string()),
    }
}

/// The rays before the first that is not one, and that one's error, naming it.
fn valid_prefix(rays: &[rbsp_ray]) -> (Vec<Ray>, Result<()>) {
    let mut out = Vec::with_capacity(rays.len());
    for (i, r) in rays.iter().enumerate() {
        match ray(r) {
            Ok(r) => out.push(r),
            Err(Error(status, message)) => return (out, Err(Error(status, format!("ray {i}: {message}")))),
        }
    }
    (out, Ok(()))
}

/// An error of the stream query, naming no ray (it traces them together).
fn traced_all(result: std::result::Result<(), engine::TraceError>) -> Result<()> {
    result.or_else(|e| fail(rbsp_status::RBSP_ERR_TRACE, e.to_string()))
}

/// The message of the last call on this thread that failed: a NUL-terminated
/// UTF-8 string, empty if none has. It stays valid until the next call on this
/// thread fails; calls that succeed leave it as it is.
#[unsafe(no_mangle)]
pub extern "C" fn rbsp_last_error() -> *const c_char {
    LAST_ERROR.with_borrow(|last| last.as_ptr())
}

/// Opens the `.bsp` file at `path` (a NUL-terminated file name, passed to the
/// operating system as it is) and checks its structure, in time linear in its
/// size; stores its handle in `*out`, or `RBSP_NO_FILE` on failure.
///
/// The file is mapped, not read: it must not be changed while it is open.
/// Close it with `rbsp_close`.
///
/// # Safety
/// `path` must be NULL or a NUL-terminated string; `out` must be NULL or point
/// to a writable `rbsp_file`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rbsp_open(path: *const c_char, out: *mut rbsp_file) -> rbsp_status {
    guard("rbsp_open", || {
        // SAFETY: `out` is NULL or writable, as the caller guarantees.
        let out = unsafe { arg_mut(out, "out") }?;
        *out = RBSP_NO_FILE;
        if path.is_null() {
            return fail(rbsp_status::RBSP_ERR_NULL, "path is NULL");
        }
        // SAFETY: `path` is a non-NULL, NUL-terminated string, as the caller guarantees.
        let path = unsafe { CStr::from_ptr(path) };
        let path = os_path(path)?;
        match engine::open(path) {
            Ok(f) => {
                *out = handles::insert(f);
                Ok(())
            }
            Err(e @ FileError::Io { .. }) => fail(rbsp_status::RBSP_ERR_IO, e.to_string()),
            Err(e) => fail(rbsp_status::RBSP_ERR_FORMAT, format!("{}: {e}", path.display())),
        }
    })
}

/// The file name of the bytes of `path`: any bytes on Unix, UTF-8 elsewhere.
fn os_path(path: &CStr) -> Result<&std::path::Path> {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        Ok(std::path::Path::new(std::ffi::OsStr::from_bytes(path.to_bytes())))
    }
    #[cfg(not(unix))]
    match path.to_str() {
        Ok(s) => Ok(std::path::Path::new(s)),
        Err(_) => fail(rbsp_status::RBSP_ERR_ARG, format!("the path {path:?} is not UTF-8")),
    }
}

/// Closes a file: its handle is never valid again, and the scene's arrays are
/// unmapped (once calls running on it in other threads have returned).
/// Closing `RBSP_NO_FILE` does nothing; closing a closed handle gives
/// `RBSP_ERR_HANDLE` and does nothing.
#[unsafe(no_mangle)]
pub extern "C" fn rbsp_close(file: rbsp_file) -> rbsp_status {
    guard("rbsp_close", || match file {
        RBSP_NO_FILE => Ok(()),
        h if handles::remove(h) => Ok(()),
        h => fail(rbsp_status::RBSP_ERR_HANDLE, format!("handle {h:#x} is not that of an open file")),
    })
}

/// The scene of an open file, into `*out`: primitive counts and arrays,
/// materials, lights, camera, background. The arrays point into the file's
/// mapping and stay valid until the file is closed.
///
/// # Safety
/// `out` must be NULL or point to a writable `rbsp_scene`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rbsp_get_scene(file: rbsp_file, out: *mut rbsp_scene) -> rbsp_status {
    guard("rbsp_get_scene", || {
        // SAFETY: `out` is NULL or writable, as the caller guarantees.
        let out = unsafe { arg_mut(out, "out") }?;
        let f = live(file)?;
        let s = f.scene();
        let g = s.geometry;
        *out = rbsp_scene {
            primitive_count: s.len(),
            triangles: ptr(g.triangles).cast(),
            triangle_count: g.triangles.len(),
            polygons: ptr(g.polygons).cast(),
            polygon_count: g.polygons.len(),
            polygon_vertices: ptr(g.polygon_vertices),
            polygon_vertex_count: g.polygon_vertices.len(),
            spheres: ptr(g.spheres).cast(),
            sphere_count: g.spheres.len(),
            cones: ptr(g.cones).cast(),
            cone_count: g.cones.len(),
            materials: ptr(s.materials).cast(),
            material_count: s.materials.len(),
            material_of: ptr(s.material_of),
            material_of_count: s.material_of.len(),
            lights: ptr(s.lights).cast(),
            light_count: s.lights.len(),
            camera: s.camera_or_default().into(),
            has_camera: u32::from(s.camera.is_some()),
            background: s.background,
        };
        Ok(())
    })
}

/// The address of a slice's first element, NULL for an empty slice.
fn ptr<T>(s: &[T]) -> *const T {
    if s.is_empty() { std::ptr::null() } else { s.as_ptr() }
}

/// The `(n + 1)^2` eye rays through the pixel corners of an `n` by `n` image of
/// the scene's camera (`rbsp_scene.camera`), row by row from the top left,
/// into `out[0 .. (n + 1)^2]`. `n` must be at least 1, and `out_len` at least
/// `(n + 1)^2`.
///
/// # Safety
/// `out` must be NULL or point to `out_len` writable rays.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rbsp_eye_rays(
    file: rbsp_file,
    n: u32,
    out: *mut rbsp_ray,
    out_len: usize,
) -> rbsp_status {
    guard("rbsp_eye_rays", || {
        let f = live(file)?;
        if n == 0 {
            return fail(rbsp_status::RBSP_ERR_ARG, "n is 0: an image has at least one pixel");
        }
        let side = n as usize + 1;
        let count = side.checked_mul(side).filter(|&c| c <= out_len);
        let Some(count) = count else {
            return fail(
                rbsp_status::RBSP_ERR_ARG,
                format!("out_len {out_len} is less than (n + 1)^2 for n = {n}"),
            );
        };
        // SAFETY: `out` is NULL or holds `out_len >= count` writable rays, as the caller guarantees.
        let out = unsafe { array_mut(out, count, "out") }?;
        let frame = Frame::new(&f.scene().camera_or_default());
        for (k, o) in out.iter_mut().enumerate() {
            let (i, j) = ((k % side) as u32, (k / side) as u32);
            let r = frame.corner_ray(i, j, n);
            *o =
                rbsp_ray { origin: r.origin.to_array(), dir: r.dir.to_array(), tmin: r.t_min, tmax: r.t_max };
        }
        Ok(())
    })
}

/// The closest hit of `*ray`, into `*out` (a miss has `hit` 0). Ties at the
/// same `t` go to the smaller primitive index.
///
/// # Safety
/// `ray` must be NULL or point to a valid `rbsp_ray`; `out` must be NULL or
/// point to a writable `rbsp_hit`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rbsp_closest(
    file: rbsp_file,
    ray: *const rbsp_ray,
    out: *mut rbsp_hit,
) -> rbsp_status {
    guard("rbsp_closest", || {
        let f = live(file)?;
        // SAFETY: `ray` is NULL or valid, as the caller guarantees.
        let ray = unsafe { arg(ray, "ray") }?;
        // SAFETY: `out` is NULL or writable, as the caller guarantees.
        let out = unsafe { arg_mut(out, "out") }?;
        *out = closest(&f.accel(), ray)?;
        Ok(())
    })
}

/// Is the interval of `*ray` blocked by any primitive? Stores 1 or 0 in `*out`.
/// Faster than `rbsp_closest`: it stops at the first hit found.
///
/// # Safety
/// `ray` must be NULL or point to a valid `rbsp_ray`; `out` must be NULL or
/// point to a writable byte.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rbsp_occluded(file: rbsp_file, ray: *const rbsp_ray, out: *mut u8) -> rbsp_status {
    guard("rbsp_occluded", || {
        let f = live(file)?;
        // SAFETY: `ray` is NULL or valid, as the caller guarantees.
        let ray = unsafe { arg(ray, "ray") }?;
        // SAFETY: `out` is NULL or writable, as the caller guarantees.
        let out = unsafe { arg_mut(out, "out") }?;
        *out = occluded(&f.accel(), ray)?;
        Ok(())
    })
}

/// The closest hit of each of the `n` rays at `rays`, into `out[0 .. n]`, as
/// `rbsp_closest` gives it. On failure the message names the first ray that
/// failed; the hits of the rays before it are stored, the rest are not.
/// `rays` and `out` may be NULL when `n` is 0, and must not overlap.
///
/// # Safety
/// For `n > 0`, `rays` must be NULL or point to `n` valid rays, and `out` NULL
/// or to `n` writable hits.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rbsp_closest_many(
    file: rbsp_file,
    rays: *const rbsp_ray,
    n: usize,
    out: *mut rbsp_hit,
) -> rbsp_status {
    guard("rbsp_closest_many", || {
        let f = live(file)?;
        // SAFETY: `rays` is NULL or holds `n` valid rays, as the caller guarantees.
        let rays = unsafe { array(rays, n, "rays") }?;
        // SAFETY: `out` is NULL or holds `n` writable hits apart from `rays`, as the caller guarantees.
        let out = unsafe { array_mut(out, n, "out") }?;
        // The rays by the stream query: grouped by direction, in packets where
        // they run together.
        let (valid, result) = valid_prefix(rays);
        let mut traced = vec![Traced::default(); valid.len()];
        traced_all(f.accel().closest_stream(&valid, &mut traced))?;
        for (o, t) in out.iter_mut().zip(&traced) {
            *o = hit(t);
        }
        result
    })
}

/// Whether each of the `n` rays at `rays` is blocked, into `out[0 .. n]` (1 or
/// 0), as `rbsp_occluded` gives it. On failure the message names the first ray
/// that failed; the answers for the rays before it are stored, the rest are
/// not. `rays` and `out` may be NULL when `n` is 0, and must not overlap.
///
/// # Safety
/// For `n > 0`, `rays` must be NULL or point to `n` valid rays, and `out` NULL
/// or to `n` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn rbsp_occluded_many(
    file: rbsp_file,
    rays: *const rbsp_ray,
    n: usize,
    out: *mut u8,
) -> rbsp_status {
    guard("rbsp_occluded_many", || {
        let f = live(file)?;
        // SAFETY: `rays` is NULL or holds `n` valid rays, as the caller guarantees.
        let rays = unsafe { array(rays, n, "rays") }?;
        // SAFETY: `out` is NULL or holds `n` writable bytes apart from `rays`, as the caller guarantees.
        let out = unsafe { array_mut(out, n, "out") }?;
        let (valid, result) = valid_prefix(rays);
        let mut blocked = vec![false; valid.len()];
        traced_all(f.accel().occluded_many(&valid, &mut blocked))?;
        for (o, b) in out.iter_mut().zip(&blocked) {
            *o = u8::from(*b);
        }
        result
    })
}
