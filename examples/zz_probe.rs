use ropebsp::build::{Termination, ropes::set_ropes, sah};
use ropebsp::lab::check::RaySet;
use ropebsp::trace::{Traced, Tracer};
use ropebsp::view::RopeMode;
use ropebsp::{Accel, Ray};
use std::time::Instant;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = ropebsp::scene::load(&args[1]).unwrap();
    let mode = args[2].as_str();
    let g = scene.geometry.view();
    let mut t = sah::build(&g, &sah::SahOptions { termination: Termination::Auto, ..Default::default() });
    set_ropes(&mut t, RopeMode::Trees);
    let a = if mode.starts_with('s') { Accel::stack(t.view(g)) } else { Accel::tree(t.view(g)) };
    let size = 512;
    let rays = RaySet::new(&scene.view(), &a, size, 1000);
    let n = size as usize + 1;
    let mut tiles: Vec<Ray> = Vec::new();
    for ty in (0..n).step_by(2) { for tx in (0..n).step_by(4) { for j in ty..(ty+2).min(n) { for i in tx..(tx+4).min(n) { tiles.push(rays.eye[j*n+i]); } } } }
    let t0 = Instant::now();
    let mut hits = 0;
    for _ in 0..5 {
        if mode.ends_with('1') {
            hits += tiles.iter().filter(|r| a.closest(r, None, None).unwrap().hit.is_some()).count();
        } else {
            let mut out = [Traced::default(); 8];
            for r in tiles.chunks(8) {
                a.closest_packet::<8>(r, &[], &mut out[..r.len()]).unwrap();
                hits += out[..r.len()].iter().filter(|b| b.hit.is_some()).count();
            }
        }
    }
    println!("{mode} {hits} {:.3}s", t0.elapsed().as_secs_f64());
}
