//! Traces the `(n + 1)²` eye rays of a `.bsp` file's camera through the Rust API
//! and prints the checksum line of `examples/c/trace_camera.c`, which does the
//! same through the C API:
//!
//! ```text
//! cargo run --release -p ropebsp-capi --example trace_camera -- FILE.bsp [N]
//! ```

use engine::Tracer;

/// FNV-1a (64 bits) of `h` followed by the 4 little-endian bytes of `x`.
fn fnv1a_u32(h: u64, x: u32) -> u64 {
    x.to_le_bytes().iter().fold(h, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (path, n) = match args.as_slice() {
        [path] => (path, 64),
        [path, n] => (path, n.parse::<u32>()?),
        _ => return Err("usage: trace_camera FILE.bsp [N]".into()),
    };
    let file = engine::open(path)?;
    let accel = file.accel();
    let rays = engine::rays::eye_rays(&file.scene().camera_or_default(), n);
    let (mut h, mut hits) = (0xcbf2_9ce4_8422_2325, 0);
    for ray in &rays {
        let (prim, t_bits) = match accel.closest(ray, None, None)?.hit {
            Some(hit) => {
                hits += 1;
                (hit.prim, hit.t.to_bits())
            }
            None => (u32::MAX, u32::MAX),
        };
        h = fnv1a_u32(fnv1a_u32(h, prim), t_bits);
    }
    println!("rays {} hits {hits} checksum {h:016x}", rays.len());
    Ok(())
}
