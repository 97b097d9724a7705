//! The C API through its extern functions: handles, errors for bad input, the
//! scene, and answers equal to the Rust API's and to brute force.

use engine::file::Contents;
use engine::method::{self, Settings};
use engine::trace::BruteTracer;
use engine::{Ray, Tracer};
use ropebsp_c::*;
use std::ffi::{CStr, CString};
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};

/// A `.bsp` file of `spec` built by `method`, removed when dropped.
struct TempBsp(PathBuf);

/// A path of its own in the temporary folder for each file a test writes: the
/// tests run in parallel threads of one process, and two that wrote the same
/// scene by the same name would remove each other's file.
fn temp_path(name: &str) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    std::env::temp_dir().join(format!("ropebsp-capi-{}-{k}-{name}.bsp", std::process::id()))
}

impl TempBsp {
    fn new(spec: &str, method: &str) -> TempBsp {
        let path = temp_path(&format!("{}-{method}", spec.replace(':', "-")));
        let scene = engine::scene::load(spec).unwrap();
        let settings = Settings::default();
        let built = method::find(method).unwrap().build(&scene.view(), &settings).unwrap();
        let record = built.record(&settings, scene.len(), "capi-test");
        let contents = Contents::of_structure(scene.view(), &built.structure, &record);
        engine::file::write(&path, &contents).unwrap();
        TempBsp(path)
    }

    fn with_bytes(name: &str, bytes: &[u8]) -> TempBsp {
        let path = temp_path(name);
        std::fs::write(&path, bytes).unwrap();
        TempBsp(path)
    }

    fn c_path(&self) -> CString {
        c_path(&self.0)
    }
}

impl Drop for TempBsp {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

fn c_path(p: &Path) -> CString {
    CString::new(p.to_str().unwrap()).unwrap()
}

fn last_error() -> String {
    // SAFETY: rbsp_last_error returns a NUL-terminated string that lives until
    // the next failing call on this thread; it is copied at once.
    unsafe { CStr::from_ptr(rbsp_last_error()) }.to_str().unwrap().to_string()
}

/// Opens `path` through the C API.
fn open(path: &CStr) -> (rbsp_status, rbsp_file) {
    let mut h = 12345;
    // SAFETY: `path` is NUL-terminated and `h` is writable.
    let status = unsafe { rbsp_open(path.as_ptr(), &mut h) };
    (status, h)
}

fn open_ok(bsp: &TempBsp) -> rbsp_file {
    let (status, h) = open(&bsp.c_path());
    assert_eq!(status, rbsp_status::RBSP_OK, "{}", last_error());
    assert_ne!(h, RBSP_NO_FILE);
    h
}

fn c_ray(r: &Ray) -> rbsp_ray {
    rbsp_ray { origin: r.origin.to_array(), dir: r.dir.to_array(), tmin: r.t_min, tmax: r.t_max }
}

fn closest_many(h: rbsp_file, rays: &[rbsp_ray]) -> Vec<rbsp_hit> {
    let mut out = vec![rbsp_hit { t: -1.0, prim: 7, leaf: 7, hit: 7 }; rays.len()];
    // SAFETY: `rays` and `out` hold `rays.len()` elements each.
    let status = unsafe { rbsp_closest_many(h, rays.as_ptr(), rays.len(), out.as_mut_ptr()) };
    assert_eq!(status, rbsp_status::RBSP_OK, "{}", last_error());
    out
}

fn occluded_many(h: rbsp_file, rays: &[rbsp_ray]) -> Vec<u8> {
    let mut out = vec![7; rays.len()];
    // SAFETY: `rays` and `out` hold `rays.len()` elements each.
    let status = unsafe { rbsp_occluded_many(h, rays.as_ptr(), rays.len(), out.as_mut_ptr()) };
    assert_eq!(status, rbsp_status::RBSP_OK, "{}", last_error());
    out
}

fn eye_rays(h: rbsp_file, n: u32) -> Vec<rbsp_ray> {
    let len = (n as usize + 1).pow(2);
    let mut out = vec![rbsp_ray::default(); len];
    // SAFETY: `out` holds `len` rays.
    let status = unsafe { rbsp_eye_rays(h, n, out.as_mut_ptr(), len) };
    assert_eq!(status, rbsp_status::RBSP_OK, "{}", last_error());
    out
}

#[test]
fn open_close_and_closed_handles() {
    let bsp = TempBsp::new("spd:tetra:2", "C");
    let (a, b) = (open_ok(&bsp), open_ok(&bsp));
    assert_ne!(a, b, "two opens give two handles");
    assert_eq!(rbsp_close(a), rbsp_status::RBSP_OK);
    assert_eq!(rbsp_close(a), rbsp_status::RBSP_ERR_HANDLE, "a double close is an error");
    assert!(last_error().contains("not that of an open file"), "{}", last_error());
    assert_eq!(rbsp_close(RBSP_NO_FILE), rbsp_status::RBSP_OK);
    assert_eq!(rbsp_close(RBSP_NO_FILE), rbsp_status::RBSP_OK);

    // The closed handle's slot is reused by the next open, with a new handle.
    let c = open_ok(&bsp);
    assert_ne!(c, a);
    let ray = rbsp_ray { origin: [0.0, 0.0, -5.0], dir: [0.0, 0.0, 1.0], tmin: 0.0, tmax: f32::INFINITY };
    let mut hit = rbsp_hit { t: 0.0, prim: 0, leaf: 0, hit: 0 };
    let mut scene = std::mem::MaybeUninit::<rbsp_scene>::uninit();
    let mut blocked = 0u8;
    for h in [a, RBSP_NO_FILE, 0xdead_beef_0000_0000] {
        // SAFETY: every pointer is valid.
        let statuses = unsafe {
            [
                rbsp_closest(h, &ray, &mut hit),
                rbsp_occluded(h, &ray, &mut blocked),
                rbsp_closest_many(h, &ray, 1, &mut hit),
                rbsp_occluded_many(h, &ray, 1, &mut blocked),
                rbsp_get_scene(h, scene.as_mut_ptr()),
                rbsp_eye_rays(h, 1, [rbsp_ray::default(); 4].as_mut_ptr(), 4),
            ]
        };
        assert_eq!(statuses, [rbsp_status::RBSP_ERR_HANDLE; 6], "handle {h:#x}");
    }
    // The live handles still answer.
    // SAFETY: every pointer is valid.
    assert_eq!(unsafe { rbsp_closest(c, &ray, &mut hit) }, rbsp_status::RBSP_OK);
    assert_eq!(unsafe { rbsp_closest(b, &ray, &mut hit) }, rbsp_status::RBSP_OK);
    assert_eq!(hit.hit, 1, "the ray down the z axis meets the tetrahedron");
    assert_eq!(rbsp_close(b), rbsp_status::RBSP_OK);
    assert_eq!(rbsp_close(c), rbsp_status::RBSP_OK);
}

#[test]
fn null_pointers_are_errors() {
    let bsp = TempBsp::new("spd:tetra:2", "C");
    let mut h = 12345;
    // SAFETY: NULL is allowed for every pointer; `h` is writable.
    assert_eq!(unsafe { rbsp_open(null(), &mut h) }, rbsp_status::RBSP_ERR_NULL);
    assert_eq!(h, RBSP_NO_FILE);
    assert_eq!(last_error(), "rbsp_open: path is NULL");
    // SAFETY: as above.
    assert_eq!(unsafe { rbsp_open(bsp.c_path().as_ptr(), null_mut()) }, rbsp_status::RBSP_ERR_NULL);
    assert_eq!(last_error(), "rbsp_open: out is NULL");

    let h = open_ok(&bsp);
    let ray = rbsp_ray { origin: [0.0; 3], dir: [1.0, 0.0, 0.0], tmin: 0.0, tmax: 1.0 };
    let mut hit = rbsp_hit { t: 0.0, prim: 0, leaf: 0, hit: 0 };
    let mut blocked = 0u8;
    // SAFETY: NULL is allowed for every pointer; the others are valid.
    unsafe {
        assert_eq!(rbsp_closest(h, null(), &mut hit), rbsp_status::RBSP_ERR_NULL);
        assert_eq!(last_error(), "rbsp_closest: ray is NULL");
        assert_eq!(rbsp_closest(h, &ray, null_mut()), rbsp_status::RBSP_ERR_NULL);
        assert_eq!(last_error(), "rbsp_closest: out is NULL");
        assert_eq!(rbsp_occluded(h, null(), &mut blocked), rbsp_status::RBSP_ERR_NULL);
        assert_eq!(rbsp_occluded(h, &ray, null_mut()), rbsp_status::RBSP_ERR_NULL);
        assert_eq!(rbsp_closest_many(h, null(), 3, &mut hit), rbsp_status::RBSP_ERR_NULL);
        assert_eq!(last_error(), "rbsp_closest_many: rays is NULL");
        assert_eq!(rbsp_closest_many(h, &ray, 1, null_mut()), rbsp_status::RBSP_ERR_NULL);
        assert_eq!(rbsp_occluded_many(h, null(), 3, &mut blocked), rbsp_status::RBSP_ERR_NULL);
        assert_eq!(rbsp_occluded_many(h, &ray, 1, null_mut()), rbsp_status::RBSP_ERR_NULL);
        assert_eq!(rbsp_get_scene(h, null_mut()), rbsp_status::RBSP_ERR_NULL);
        assert_eq!(rbsp_eye_rays(h, 4, null_mut(), 25), rbsp_status::RBSP_ERR_NULL);
        // No rays: NULL arrays are fine.
        assert_eq!(rbsp_closest_many(h, null(), 0, null_mut()), rbsp_status::RBSP_OK);
        assert_eq!(rbsp_occluded_many(h, null(), 0, null_mut()), rbsp_status::RBSP_OK);
        // A misaligned array is refused, not read.
        let bytes = [0u8; 64];
        let odd = bytes.as_ptr().add(1).cast::<rbsp_ray>();
        assert_eq!(rbsp_closest_many(h, odd, 1, &mut hit), rbsp_status::RBSP_ERR_ARG);
        assert!(last_error().contains("not aligned"), "{}", last_error());
    }
    assert_eq!(rbsp_close(h), rbsp_status::RBSP_OK);
}

#[test]
fn bad_paths_are_io_errors() {
    let dir = std::env::temp_dir();
    let missing = dir.join(format!("ropebsp-capi-{}-missing.bsp", std::process::id()));
    for path in [c_path(&missing), c_path(&dir), CString::new("").unwrap()] {
        let (status, h) = open(&path);
        assert_eq!((status, h), (rbsp_status::RBSP_ERR_IO, RBSP_NO_FILE), "{path:?}");
        assert!(last_error().starts_with("rbsp_open: "), "{}", last_error());
    }
    let (_, _) = open(&c_path(&missing));
    assert!(last_error().contains("missing.bsp"), "the message names the file: {}", last_error());

    // A file name that is not UTF-8 is a name like any other on Unix.
    let mut name = c_path(&missing).into_bytes();
    name.extend_from_slice(b"-\xff\xfe");
    let (status, h) = open(&CString::new(name).unwrap());
    assert_eq!((status, h), (rbsp_status::RBSP_ERR_IO, RBSP_NO_FILE));
    assert!(last_error().contains("missing.bsp-"), "{}", last_error());
}

#[test]
fn corrupt_files_are_format_errors() {
    let good = TempBsp::new("spd:tetra:3", "C");
    let bytes = std::fs::read(&good.0).unwrap();

    for (name, bytes) in [
        ("empty", Vec::new()),
        ("header", bytes[..40].to_vec()),
        ("half", bytes[..bytes.len() / 2].to_vec()),
        ("short", bytes[..bytes.len() - 1].to_vec()),
        ("magic", [b"NOTABSP\0".as_slice(), &bytes[8..]].concat()),
    ] {
        let bad = TempBsp::with_bytes(name, &bytes);
        let (status, h) = open(&bad.c_path());
        assert_eq!((status, h), (rbsp_status::RBSP_ERR_FORMAT, RBSP_NO_FILE), "{name}: {}", last_error());
        assert!(last_error().starts_with("rbsp_open: "), "{}", last_error());
        assert!(last_error().contains(bad.0.to_str().unwrap()), "{}", last_error());
    }

    // Flipped bytes all over the file: each either opens and traces (a status
    // for every ray, never a crash) or is refused as a format error.
    let h = open_ok(&good);
    let rays = eye_rays(h, 8);
    assert_eq!(rbsp_close(h), rbsp_status::RBSP_OK);
    let (mut opened, mut refused) = (0, 0);
    for k in 0..300 {
        let mut flipped = bytes.clone();
        let at = (k * 7919 + k * k * 31) % flipped.len();
        flipped[at] ^= 1 << (k % 8);
        let bad = TempBsp::with_bytes("flipped", &flipped);
        match open(&bad.c_path()) {
            (rbsp_status::RBSP_OK, h) => {
                opened += 1;
                let mut out = vec![rbsp_hit { t: 0.0, prim: 0, leaf: 0, hit: 0 }; rays.len()];
                // SAFETY: `rays` and `out` hold `rays.len()` elements each.
                let status = unsafe { rbsp_closest_many(h, rays.as_ptr(), rays.len(), out.as_mut_ptr()) };
                assert!(
                    matches!(status, rbsp_status::RBSP_OK | rbsp_status::RBSP_ERR_TRACE),
                    "byte {at}: {status:?} {}",
                    last_error()
                );
                assert_eq!(rbsp_close(h), rbsp_status::RBSP_OK);
            }
            (status, h) => {
                refused += 1;
                assert_eq!((status, h), (rbsp_status::RBSP_ERR_FORMAT, RBSP_NO_FILE), "byte {at}");
            }
        }
    }
    assert!(opened > 0 && refused > 0, "{opened} opened, {refused} refused");
}

#[test]
fn bad_rays_and_sizes_are_argument_errors() {
    let bsp = TempBsp::new("spd:tetra:2", "C");
    let h = open_ok(&bsp);
    let good = rbsp_ray { origin: [0.0, 0.0, -5.0], dir: [0.0, 0.0, 1.0], tmin: 0.0, tmax: f32::INFINITY };
    let bad = [
        rbsp_ray { origin: [f32::NAN, 0.0, 0.0], ..good },
        rbsp_ray { origin: [0.0, f32::INFINITY, 0.0], ..good },
        rbsp_ray { dir: [0.0; 3], ..good },
        rbsp_ray { dir: [0.0, f32::NAN, 1.0], ..good },
        rbsp_ray { tmin: f32::NAN, ..good },
        rbsp_ray { tmax: f32::NAN, ..good },
    ];
    for b in bad {
        let rays = [good, good, b, good];
        let mut hits = [rbsp_hit { t: 0.0, prim: 0, leaf: 0, hit: 0 }; 4];
        let mut blocked = [9u8; 4];
        // SAFETY: every array holds 4 elements; the single pointers are valid.
        unsafe {
            assert_eq!(rbsp_closest(h, &b, &mut hits[0]), rbsp_status::RBSP_ERR_ARG);
            assert!(last_error().starts_with("rbsp_closest: the ray"), "{}", last_error());
            assert_eq!(rbsp_occluded(h, &b, &mut blocked[0]), rbsp_status::RBSP_ERR_ARG);
            assert_eq!(rbsp_closest_many(h, rays.as_ptr(), 4, hits.as_mut_ptr()), rbsp_status::RBSP_ERR_ARG);
            assert!(last_error().starts_with("rbsp_closest_many: ray 2: "), "{}", last_error());
            assert_eq!(hits[1].hit, 1, "the rays before the bad one are answered");
            assert_eq!(
                rbsp_occluded_many(h, rays.as_ptr(), 4, blocked.as_mut_ptr()),
                rbsp_status::RBSP_ERR_ARG
            );
            assert!(last_error().starts_with("rbsp_occluded_many: ray 2: "), "{}", last_error());
            assert_eq!(blocked[..2], [1, 1]);
        }
    }
    let mut out = vec![rbsp_ray::default(); 25];
    // SAFETY: `out` holds 25 rays.
    unsafe {
        assert_eq!(rbsp_eye_rays(h, 0, out.as_mut_ptr(), 25), rbsp_status::RBSP_ERR_ARG);
        assert_eq!(rbsp_eye_rays(h, 4, out.as_mut_ptr(), 24), rbsp_status::RBSP_ERR_ARG);
        assert!(last_error().contains("out_len 24"), "{}", last_error());
        assert_eq!(rbsp_eye_rays(h, u32::MAX, out.as_mut_ptr(), 25), rbsp_status::RBSP_ERR_ARG);
        assert_eq!(rbsp_eye_rays(h, 4, out.as_mut_ptr(), 25), rbsp_status::RBSP_OK);
    }
    assert_eq!(rbsp_close(h), rbsp_status::RBSP_OK);
}

#[test]
fn last_error_is_per_thread_and_kept_by_successes() {
    assert_eq!(last_error(), "", "no call has failed on a new thread");
    assert_eq!(rbsp_close(0xffff_0000_0000_0001), rbsp_status::RBSP_ERR_HANDLE);
    let message = last_error();
    assert!(message.starts_with("rbsp_close: handle 0xffff000000000001"), "{message}");
    std::thread::spawn(|| assert_eq!(last_error(), "")).join().unwrap();
    assert_eq!(rbsp_close(RBSP_NO_FILE), rbsp_status::RBSP_OK);
    assert_eq!(last_error(), message);
}

/// The scene's arrays are the file's own, in place.
#[test]
fn scene_points_into_the_file() {
    for (spec, method) in [("spd:balls:2", "C"), ("spd:tetra:3", "G")] {
        let bsp = TempBsp::new(spec, method);
        let file = engine::open(&bsp.0).unwrap();
        let view = file.scene();
        let g = view.geometry;
        let h = open_ok(&bsp);
        let mut s = std::mem::MaybeUninit::<rbsp_scene>::uninit();
        // SAFETY: `s` is writable.
        assert_eq!(unsafe { rbsp_get_scene(h, s.as_mut_ptr()) }, rbsp_status::RBSP_OK);
        // SAFETY: rbsp_get_scene filled it.
        let s = unsafe { s.assume_init() };
        assert_eq!(s.primitive_count, view.len());
        assert_eq!(s.triangle_count + s.polygon_count + s.sphere_count + s.cone_count, view.len());
        /// The C array `(p, n)` holds the same elements as `v`.
        fn same<C, R: PartialEq + std::fmt::Debug>(p: *const C, n: usize, v: &[R]) {
            assert_eq!(n, v.len());
            assert_eq!(p.is_null(), v.is_empty());
            if n > 0 {
                // SAFETY: `p` points to `n` elements of the layout of `R`, in a file still open.
                assert_eq!(unsafe { std::slice::from_raw_parts(p.cast::<R>(), n) }, v);
            }
        }
        same(s.triangles, s.triangle_count, g.triangles);
        same(s.polygons, s.polygon_count, g.polygons);
        same(s.polygon_vertices, s.polygon_vertex_count, g.polygon_vertices);
        same(s.spheres, s.sphere_count, g.spheres);
        same(s.cones, s.cone_count, g.cones);
        same(s.materials, s.material_count, view.materials);
        same(s.material_of, s.material_of_count, view.material_of);
        same(s.lights, s.light_count, view.lights);
        assert_eq!(s.has_camera, u32::from(view.camera.is_some()));
        let cam = view.camera_or_default();
        assert_eq!((s.camera.from, s.camera.at, s.camera.up), (cam.from, cam.at, cam.up));
        assert_eq!((s.camera.angle, s.camera.resolution), (cam.angle, cam.resolution));
        assert_eq!(s.background, view.background);
        if spec == "spd:balls:2" {
            assert!(s.sphere_count > 0 && s.light_count > 0 && s.has_camera == 1, "{spec}");
        }
        assert_eq!(rbsp_close(h), rbsp_status::RBSP_OK);
    }
}

/// Eye rays, random rays through the scene and shadow rays towards its lights.
fn rays_of(file: &engine::BspFile, eye: Vec<rbsp_ray>) -> Vec<rbsp_ray> {
    let view = file.scene();
    let random = engine::rays::random_rays(&view.ray_bounds(), 3000, 7);
    let mut rays: Vec<rbsp_ray> = eye.into_iter().chain(random.iter().map(c_ray)).collect();
    let accel = file.accel();
    let eps = engine::rays::surface_offset(&view.ray_bounds());
    let lights = view.light_positions();
    for r in random.iter().take(1000) {
        if let Some(hit) = accel.closest(r, None, None).unwrap().hit {
            let p = r.at(hit.t) - eps * r.dir.normalize();
            rays.extend(engine::rays::shadow_rays(p, &lights, eps).map(|s| c_ray(&s)));
        }
    }
    rays
}

#[test]
fn answers_equal_the_rust_api_and_brute_force() {
    for (spec, method) in
        [("spd:tetra:4", "C"), ("spd:balls:2", "C"), ("spd:balls:1", "B"), ("spd:tetra:3", "G")]
    {
        let bsp = TempBsp::new(spec, method);
        let file = engine::open(&bsp.0).unwrap();
        let (accel, brute) = (file.accel(), BruteTracer(file.scene().geometry));
        let h = open_ok(&bsp);
        let eye = eye_rays(h, 32);
        let expected_eye = engine::rays::eye_rays(&file.scene().camera_or_default(), 32);
        assert_eq!(eye, expected_eye.iter().map(c_ray).collect::<Vec<_>>(), "{spec}: eye rays");
        let rays = rays_of(&file, eye);
        let hits = closest_many(h, &rays);
        let blocked = occluded_many(h, &rays);
        let (mut n_hits, mut n_blocked) = (0, 0);
        for (i, r) in rays.iter().enumerate() {
            let ray = Ray::segment(r.origin.into(), r.dir.into(), r.tmin, r.tmax);
            let rust = accel.closest(&ray, None, None).unwrap();
            let oracle = brute.closest(&ray, None, None).unwrap().hit;
            let h1 = hits[i];
            match rust.hit {
                Some(x) => assert_eq!((h1.hit, h1.t, h1.prim), (1, x.t, x.prim), "{spec} ray {i}"),
                None => {
                    assert_eq!((h1.hit, h1.t, h1.prim), (0, f32::INFINITY, RBSP_NO_PRIM), "{spec} ray {i}")
                }
            }
            assert_eq!(h1.leaf, rust.leaf.unwrap_or(RBSP_NO_LEAF), "{spec} ray {i}");
            assert_eq!(rust.hit, oracle, "{spec} ray {i}: the Rust API and brute force");
            let occ = accel.occluded(&ray, None, None).unwrap();
            assert_eq!(occ, brute.occluded(&ray, None, None).unwrap(), "{spec} ray {i}");
            assert_eq!(blocked[i], u8::from(occ), "{spec} ray {i}");
            n_hits += usize::from(h1.hit == 1);
            n_blocked += usize::from(occ);

            // The one-ray calls give the same.
            let mut one = rbsp_hit { t: 0.0, prim: 0, leaf: 0, hit: 0 };
            let mut occ1 = 9u8;
            // SAFETY: every pointer is valid.
            unsafe {
                assert_eq!(rbsp_closest(h, r, &mut one), rbsp_status::RBSP_OK);
                assert_eq!(rbsp_occluded(h, r, &mut occ1), rbsp_status::RBSP_OK);
            }
            assert_eq!(
                (one.t.to_bits(), one.prim, one.leaf, one.hit),
                (h1.t.to_bits(), h1.prim, h1.leaf, h1.hit)
            );
            assert_eq!(occ1, blocked[i]);
        }
        assert!(
            n_hits > rays.len() / 10 && n_hits < rays.len(),
            "{spec}: {n_hits} of {} rays hit",
            rays.len()
        );
        assert!(n_blocked > 0, "{spec}");
        if method == "C" {
            assert!(
                hits.iter().any(|h| h.hit == 1 && h.leaf != RBSP_NO_LEAF),
                "{spec}: rope trees know leaves"
            );
        }
        assert_eq!(rbsp_close(h), rbsp_status::RBSP_OK);
    }
}

/// Threads trace one handle at once, and one of them closes another handle.
#[test]
fn threads_share_a_handle() {
    let bsp = TempBsp::new("spd:tetra:4", "C");
    let h = open_ok(&bsp);
    let rays = eye_rays(h, 40);
    let expected = closest_many(h, &rays);
    std::thread::scope(|s| {
        for _ in 0..4 {
            s.spawn(|| {
                for _ in 0..5 {
                    let hits = closest_many(h, &rays);
                    assert!(hits.iter().zip(&expected).all(|(a, b)| a.t.to_bits() == b.t.to_bits()
                        && (a.prim, a.leaf, a.hit) == (b.prim, b.leaf, b.hit)));
                }
            });
        }
        s.spawn(|| {
            let other = open_ok(&bsp);
            assert_eq!(rbsp_close(other), rbsp_status::RBSP_OK);
        });
    });
    assert_eq!(rbsp_close(h), rbsp_status::RBSP_OK);
}
