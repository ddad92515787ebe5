//! Benchmark: encoding a 640x480 film as 8-bit sRGB, by the table
//! (`Framebuffer::to_srgb8`, what PNG and BMP output use) and by the
//! formula it reproduces (`encode_srgb8_by_formula`, a power per channel).
//! Reports the median of 15 runs of each, nanoseconds per channel and
//! their ratio, and the first encode (which makes the table); checks that
//! the two give the same bytes.
//!
//! Run with `cargo bench --bench film_encoding`.

use std::hint::black_box;
use std::time::Instant;

use rtx::color::{Color, encode_srgb8_by_formula};
use rtx::film::Framebuffer;

fn median_seconds(runs: usize, mut work: impl FnMut() -> Vec<u8>) -> (f64, Vec<u8>) {
    let mut seconds = Vec::with_capacity(runs);
    let mut bytes = Vec::new();
    for _ in 0..runs {
        let started = Instant::now();
        bytes = black_box(work());
        seconds.push(started.elapsed().as_secs_f64());
    }
    seconds.sort_by(f64::total_cmp);
    (seconds[runs / 2], bytes)
}

fn main() {
    let (width, height) = (640u32, 480u32);
    // Red runs over [0, 1.2], its top sixth out of range for the clamp;
    // green repeats [0, 1) seven times; blue stays in the curve's foot.
    // Every code is met.
    let pixels = (0..width * height)
        .map(|index| {
            let t = f64::from(index) / f64::from(width * height);
            Color::new(t * 1.2, (t * 7.3).fract(), (t * 131.7).fract() * 0.05)
        })
        .collect();
    let film = Framebuffer {
        width,
        height,
        pixels,
    };
    let channels = 3.0 * f64::from(width * height);
    let by_formula = || {
        film.pixels
            .iter()
            .flat_map(|c| [c.x, c.y, c.z])
            .map(encode_srgb8_by_formula)
            .collect::<Vec<u8>>()
    };
    // The first call makes the table; the runs after it reuse it.
    let started = Instant::now();
    black_box(film.to_srgb8());
    let first_s = started.elapsed().as_secs_f64();
    let (table_s, table_bytes) = median_seconds(15, || film.to_srgb8());
    let (formula_s, formula_bytes) = median_seconds(15, by_formula);
    assert_eq!(
        table_bytes, formula_bytes,
        "the table must give the formula's bytes"
    );
    println!(
        "640x480 film to 8-bit sRGB, median of 15: table {:.2} ms ({:.2} ns/channel), formula {:.2} ms ({:.2} ns/channel), formula / table {:.1}",
        table_s * 1e3,
        table_s * 1e9 / channels,
        formula_s * 1e3,
        formula_s * 1e9 / channels,
        formula_s / table_s
    );
    println!("the first encode, which makes the table: {:.2} ms", first_s * 1e3);
}
