//! Opens a `.bsp` file and traces the rays given as numbers, six per line
//! (origin x y z, direction x y z), from standard input or the arguments after the
//! file; prints each ray's closest hit and whether the segment to a light, given
//! with `--light x,y,z`, is blocked.
//!
//! `echo "0 0 -5  0 0 1" | cargo run --release --example trace_rays -- scene.bsp`

use ropebsp::glam::Vec3;
use ropebsp::{Ray, Tracer};
use std::error::Error;
use std::io::Read;

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: trace_rays SCENE.bsp [--light X,Y,Z] [NUMBERS…]")?;
    let mut light = None;
    let mut numbers = String::new();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--light" => {
                let v: Vec<f32> = args
                    .next()
                    .ok_or("--light X,Y,Z")?
                    .split(',')
                    .map(str::parse)
                    .collect::<Result<_, _>>()?;
                light = Some(Vec3::from_slice(v.get(..3).ok_or("--light takes three numbers")?));
            }
            n => numbers += &format!("{n} "),
        }
    }
    if numbers.is_empty() {
        std::io::stdin().read_to_string(&mut numbers)?;
    }
    let values: Vec<f32> = numbers.split_whitespace().map(str::parse).collect::<Result<_, _>>()?;
    if !values.len().is_multiple_of(6) {
        return Err(format!("{} numbers: rays take six each", values.len()).into());
    }

    let file = ropebsp::open(&path)?;
    let accel = file.accel();
    for (i, r) in values.chunks_exact(6).enumerate() {
        let ray = Ray::new(Vec3::from_slice(&r[..3]), Vec3::from_slice(&r[3..]));
        let traced = accel.closest(&ray, None, None)?;
        match traced.hit {
            None => println!("ray {i}: no hit"),
            Some(h) => {
                let p = ray.at(h.t);
                print!("ray {i}: primitive {} at t = {} ({:.4}, {:.4}, {:.4})", h.prim, h.t, p.x, p.y, p.z);
                if let Some(l) = light {
                    // Spawned at the hit, started in the leaf the ray ended in.
                    let shadow = Ray::segment(p, l - p, 1e-4, 1.0);
                    let blocked = accel.occluded(&shadow, traced.leaf, None)?;
                    print!(", light {}", if blocked { "blocked" } else { "visible" });
                }
                println!();
            }
        }
    }
    Ok(())
}
