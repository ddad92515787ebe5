//! Generates the project's own textures into `textures/`:
//! `cargo run --release --example generate_textures`.
//!
//! Everything is procedural and seeded, so the PNGs are reproducible byte for
//! byte; nothing is copied from elsewhere.

use std::f64::consts::TAU;
use std::path::Path;

use image::{Rgb, RgbImage};

/// A hash of two integers and a seed to [0, 1).
fn hash(x: i64, y: i64, seed: u64) -> f64 {
    let mut z = (x as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
        ^ (y as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f)
        ^ seed.wrapping_mul(0x1656_67b1_9e37_79f9);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// Smooth value noise, periodic with `period` cells in x.
fn value_noise(x: f64, y: f64, period: i64, seed: u64) -> f64 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let smooth = |t: f64| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (smooth(fx), smooth(fy));
    let corner = |dx: i64, dy: i64| hash((x0 as i64 + dx).rem_euclid(period), y0 as i64 + dy, seed);
    let top = corner(0, 0) * (1.0 - sx) + corner(1, 0) * sx;
    let bottom = corner(0, 1) * (1.0 - sx) + corner(1, 1) * sx;
    top * (1.0 - sy) + bottom * sy
}

/// Fractal sum of octaves, in [0, 1).
fn fractal_noise(x: f64, y: f64, period: i64, seed: u64) -> f64 {
    let (mut sum, mut amplitude, mut frequency, mut total) = (0.0, 1.0, 1.0, 0.0);
    for octave in 0..5 {
        sum += amplitude
            * value_noise(
                x * frequency,
                y * frequency,
                period * frequency as i64,
                seed + octave,
            );
        total += amplitude;
        amplitude *= 0.5;
        frequency *= 2.0;
    }
    sum / total
}

fn to_byte(v: f64) -> u8 {
    (v.clamp(0.0, 1.0) * 255.0).round() as u8
}

fn galaxy(width: u32, height: u32) -> RgbImage {
    let mut image = RgbImage::new(width, height);
    for (x, y, pixel) in image.enumerate_pixels_mut() {
        let (u, v) = (x as f64 / width as f64, y as f64 / height as f64);
        // A two-armed log spiral centred in the image, over a dark sky.
        let (dx, dy) = (u - 0.5, (v - 0.5) * height as f64 / width as f64 * 2.0);
        let radius = (dx * dx + dy * dy).sqrt();
        let angle = dy.atan2(dx);
        let arm = ((angle * 2.0 - radius.max(1e-3).ln() * 4.0).cos() * 0.5 + 0.5).powf(3.0);
        let glow = (-radius * 9.0).exp();
        let dust = fractal_noise(u * 16.0, v * 8.0, 16, 7);
        let disc = arm * (-radius * 4.0).exp() * (0.5 + dust);
        let star = if hash(x as i64, y as i64, 1) > 0.996 {
            hash(x as i64, y as i64, 2)
        } else {
            0.0
        };
        let r = 0.02 + 1.2 * glow + 0.9 * disc + star;
        let g = 0.02 + 1.0 * glow + 0.6 * disc + star;
        let b = 0.06 + 0.8 * glow + 1.0 * disc + star;
        *pixel = Rgb([to_byte(r), to_byte(g), to_byte(b)]);
    }
    image
}

fn planet(width: u32, height: u32) -> RgbImage {
    let mut image = RgbImage::new(width, height);
    for (x, y, pixel) in image.enumerate_pixels_mut() {
        let (u, v) = (x as f64 / width as f64, y as f64 / height as f64);
        // Latitude bands, turbulent and periodic in longitude.
        let turbulence = fractal_noise(u * 8.0, v * 4.0, 8, 11);
        let band = ((v * 14.0 + turbulence * 3.0) * TAU / 2.0).sin() * 0.5 + 0.5;
        let ice = ((v - 0.5).abs() * 2.0 - 0.85).max(0.0) * 6.0;
        let r = 0.55 + 0.35 * band + ice;
        let g = 0.40 + 0.25 * band + ice;
        let b = 0.25 + 0.15 * band + ice;
        *pixel = Rgb([to_byte(r), to_byte(g), to_byte(b)]);
    }
    image
}

fn marble(size: u32) -> RgbImage {
    let mut image = RgbImage::new(size, size);
    for (x, y, pixel) in image.enumerate_pixels_mut() {
        let (u, v) = (x as f64 / size as f64, y as f64 / size as f64);
        let turbulence = fractal_noise(u * 6.0, v * 6.0, 6, 23);
        let vein = ((u * 4.0 + v * 2.0 + turbulence * 5.0) * TAU / 2.0)
            .sin()
            .abs()
            .powf(0.35);
        let shade = 0.35 + 0.6 * vein;
        *pixel = Rgb([to_byte(shade * 0.95), to_byte(shade * 0.93), to_byte(shade * 0.9)]);
    }
    image
}

fn checker(size: u32, squares: u32) -> RgbImage {
    let cell = size / squares;
    RgbImage::from_fn(size, size, |x, y| {
        if ((x / cell) + (y / cell)).is_multiple_of(2) {
            Rgb([235, 235, 225])
        } else {
            Rgb([40, 40, 50])
        }
    })
}

fn main() {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("textures");
    let textures = [
        ("galaxy.png", galaxy(512, 256)),
        ("planet.png", planet(256, 128)),
        ("marble.png", marble(256)),
        ("checker.png", checker(64, 8)),
    ];
    for (name, image) in textures {
        let path = folder.join(name);
        image
            .save(&path)
            .unwrap_or_else(|error| panic!("cannot write {}: {error}", path.display()));
        println!("wrote {}", path.display());
    }
}
