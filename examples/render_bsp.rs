//! Opens a `.bsp` file and renders its scene to a PNG by the SPD rules, tracing
//! the mapped tree in place: `cargo run --release --example render_bsp -- scene.bsp out.png [size]`.

use ropebsp::render::{RenderOptions, render};
use std::error::Error;
use std::fs::File;
use std::io::BufWriter;

fn main() -> Result<(), Box<dyn Error>> {
    let args: Vec<String> = std::env::args().collect();
    let [_, input, output, rest @ ..] = &args[..] else {
        return Err("usage: render_bsp SCENE.bsp OUT.png [SIZE]".into());
    };
    let size = rest.first().map_or(Ok(512), |s| s.parse())?;

    let file = ropebsp::open(input)?;
    let (scene, accel) = (file.scene(), file.accel());
    let opts = RenderOptions { size, ..RenderOptions::default() };
    let image = render(&scene, &accel, &opts, &|| {})?;

    let mut png = png::Encoder::new(BufWriter::new(File::create(output)?), size, size);
    png.set_color(png::ColorType::Rgb);
    png.set_depth(png::BitDepth::Eight);
    png.write_header()?.write_image_data(&image.rgb8())?;
    println!("{output}: {size} x {size}, {} rays", image.counts.total());
    Ok(())
}
