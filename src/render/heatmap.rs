//! False-colour pictures of per-pixel counts (traversal steps or intersection
//! tests), with a legend: a colour bar under the image, labelled with the values at
//! its two ends in a small pixel font.
//!
//! The scale is linear from the smallest value to the 99.5th percentile, so that a
//! few extreme pixels do not darken the rest; values above it take the top colour,
//! and the top label then ends in `+`.

use glam::Vec3;

/// A false-colour picture: 8-bit RGB, row by row.
#[derive(Clone, Debug, PartialEq)]
pub struct Heatmap {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels: the image and the legend under it.
    pub height: u32,
    /// `width × height × 3` bytes.
    pub rgb: Vec<u8>,
    /// The value of the colour bar's left end.
    pub low: f64,
    /// The value of the colour bar's right end.
    pub high: f64,
    /// The largest value (above `high` when the top was clipped).
    pub max: f64,
}

/// The colour map's stops ("magma": black through purple and orange to pale yellow).
const STOPS: [[f32; 3]; 6] = [
    [0.001, 0.000, 0.014],
    [0.232, 0.059, 0.437],
    [0.550, 0.161, 0.506],
    [0.869, 0.288, 0.409],
    [0.994, 0.624, 0.427],
    [0.987, 0.991, 0.750],
];

/// The colour of `x` in `[0, 1]`.
pub fn color(x: f64) -> [u8; 3] {
    let x = if x.is_finite() { x.clamp(0.0, 1.0) as f32 } else { 0.0 };
    let s = x * (STOPS.len() - 1) as f32;
    let k = (s.floor() as usize).min(STOPS.len() - 2);
    let c = Vec3::from_array(STOPS[k]).lerp(Vec3::from_array(STOPS[k + 1]), s - k as f32);
    c.to_array().map(|v| (v * 255.0).round() as u8)
}

/// The heatmap of `values`, an `n × n` image row by row (`values.len()` must be
/// `n²`; a shorter slice leaves the rest black).
pub fn heatmap(values: &[f64], n: u32) -> Heatmap {
    let (w, n_us) = (n.max(1), n as usize);
    let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    sorted.sort_by(f64::total_cmp);
    let low = sorted.first().copied().unwrap_or(0.0);
    let max = sorted.last().copied().unwrap_or(0.0);
    let high = sorted.get(((sorted.len() as f64 * 0.995) as usize).min(sorted.len().saturating_sub(1)));
    let high = high.copied().unwrap_or(0.0).max(low);
    let span = if high > low { high - low } else { 1.0 };
    let scale = (w / 128).max(1);
    let glyph_h = 5 * scale;
    let (bar_h, pad) = (4 * scale + 4, 2 * scale + 2);
    let legend_h = pad + bar_h + pad + glyph_h + pad;
    let height = w + legend_h;
    let mut rgb = vec![0u8; (w * height * 3) as usize];
    for (k, px) in rgb.chunks_exact_mut(3).take(n_us * n_us).enumerate() {
        let v = values.get(k).copied().unwrap_or(low);
        px.copy_from_slice(&color((v - low) / span));
    }
    let mut set = |x: u32, y: u32, c: [u8; 3]| {
        if x < w && y < height {
            let i = ((y * w + x) * 3) as usize;
            rgb[i..i + 3].copy_from_slice(&c);
        }
    };
    for y in w..height {
        for x in 0..w {
            set(x, y, [255; 3]);
        }
    }
    let margin = 2 * scale;
    let bar_w = w.saturating_sub(2 * margin).max(1);
    for x in 0..bar_w {
        let c = color(x as f64 / (bar_w.max(2) - 1) as f64);
        for y in 0..bar_h {
            set(margin + x, w + pad + y, c);
        }
    }
    let text_y = w + pad + bar_h + pad;
    let low_text = label(low, false);
    let high_text = label(high, max > high);
    draw_text(&mut set, &low_text, margin, text_y, scale);
    let high_x = (margin + bar_w).saturating_sub(text_width(&high_text, scale));
    draw_text(&mut set, &high_text, high_x, text_y, scale);
    Heatmap { width: w, height, rgb, low, high, max }
}

/// A value as the legend writes it: whole numbers, one decimal below 10.
fn label(v: f64, clipped: bool) -> String {
    let mut s = if v.abs() < 10.0 { format!("{v:.1}") } else { format!("{v:.0}") };
    if clipped {
        s.push('+');
    }
    s
}

/// 3 × 5 glyphs, one row per `u8` (the low three bits, left to right).
fn glyph(c: char) -> [u8; 5] {
    match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        '.' => [0, 0, 0, 0, 2],
        '+' => [0, 2, 7, 2, 0],
        '-' => [0, 0, 7, 0, 0],
        _ => [0; 5],
    }
}

/// The width of `text` drawn at `scale`: 3 pixels a glyph and 1 between.
fn text_width(text: &str, scale: u32) -> u32 {
    (text.chars().count() as u32 * 4).saturating_sub(1) * scale
}

/// Draws `text` in black with its top-left corner at `(x, y)`.
fn draw_text(set: &mut impl FnMut(u32, u32, [u8; 3]), text: &str, x: u32, y: u32, scale: u32) {
    for (k, c) in text.chars().enumerate() {
        let gx = x + k as u32 * 4 * scale;
        for (row, bits) in glyph(c).iter().enumerate() {
            for col in 0..3u32 {
                if bits >> (2 - col) & 1 == 1 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            set(gx + col * scale + dx, y + row as u32 * scale + dy, [0; 3]);
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn legend_under_the_image_with_the_range() {
        let n = 64;
        let values: Vec<f64> = (0..n * n).map(|k| (k % n) as f64).collect();
        let h = heatmap(&values, n as u32);
        assert_eq!(h.width, 64);
        assert!(h.height > 64);
        assert_eq!(h.rgb.len(), (h.width * h.height * 3) as usize);
        assert_eq!((h.low, h.max), (0.0, 63.0));
        assert_eq!(&h.rgb[0..3], &color(0.0));
        assert_eq!(&h.rgb[(63 * 3)..(63 * 3 + 3)], &color(1.0));
    }

    #[test]
    fn constant_values_take_the_lowest_colour_and_no_values_make_one_pixel() {
        let h = heatmap(&[5.0; 16], 4);
        assert_eq!((h.low, h.high, h.max), (5.0, 5.0, 5.0));
        assert!(h.rgb[..16 * 3].chunks(3).all(|px| px == color(0.0)));
        let e = heatmap(&[], 0);
        assert_eq!((e.width, e.low, e.high), (1, 0.0, 0.0));
        assert_eq!(e.rgb.len(), (e.width * e.height * 3) as usize);
    }

    #[test]
    fn labels() {
        assert_eq!(label(3.24, false), "3.2");
        assert_eq!(label(1234.4, true), "1234+");
    }
}
