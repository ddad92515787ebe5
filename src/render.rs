//! The render loop: every pixel of the image, in parallel rows.
//!
//! Pixels are independent and each is computed by one thread in a fixed
//! order, so the image is the same bytes for any thread count. Each rayon task
//! owns its [`TraceScratch`] and [`RayCounts`]; nothing is shared or locked
//! while tracing, and the counts are summed once per row.

use std::time::Instant;

use rayon::prelude::*;

use crate::color::{Color, encode_srgb8};
use crate::scene::Scene;
use crate::tracer::{RayCounts, TraceScratch, trace_camera_ray};

/// Linear RGB pixels, row-major from the top-left.
#[derive(Clone, Debug, PartialEq)]
pub struct Framebuffer {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Color>,
}

impl Framebuffer {
    pub fn pixel(&self, x: u32, y: u32) -> Color {
        self.pixels[(y as usize) * (self.width as usize) + x as usize]
    }

    /// Interleaved 8-bit sRGB, three bytes per pixel.
    pub fn to_srgb8(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|c| [encode_srgb8(c.x), encode_srgb8(c.y), encode_srgb8(c.z)])
            .collect()
    }
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderOptions {
    /// Worker threads; `None` uses every core with `Multithread` on and one
    /// thread without.
    pub threads: Option<usize>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderStats {
    pub counts: RayCounts,
    pub seconds: f64,
    pub threads: usize,
}

impl RenderStats {
    pub fn rays_per_second(&self) -> f64 {
        if self.seconds > 0.0 {
            self.counts.total() as f64 / self.seconds
        } else {
            0.0
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("cannot start {threads} render threads: {message}")]
    ThreadPool { threads: usize, message: String },
}

/// Renders the scene; `on_row_done` is called once per finished row, from
/// worker threads.
pub fn render(
    scene: &Scene,
    options: &RenderOptions,
    on_row_done: &(dyn Fn() + Sync),
) -> Result<(Framebuffer, RenderStats), RenderError> {
    let threads = options.threads.unwrap_or_else(|| {
        if scene.mode.multithread {
            std::thread::available_parallelism().map_or(1, usize::from)
        } else {
            1
        }
    });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|error| RenderError::ThreadPool {
            threads,
            message: error.to_string(),
        })?;
    let (width, height) = (scene.camera.width, scene.camera.height);
    let mut pixels = vec![Color::ZERO; width as usize * height as usize];
    let started = Instant::now();
    let counts = pool.install(|| {
        pixels
            .par_chunks_mut(width as usize)
            .enumerate()
            .map_init(TraceScratch::default, |scratch, (y, row)| {
                let mut counts = RayCounts::default();
                for (x, pixel) in row.iter_mut().enumerate() {
                    *pixel = render_pixel(scene, x as u32, y as u32, scratch, &mut counts);
                }
                on_row_done();
                counts
            })
            .reduce(RayCounts::default, |mut a, b| {
                a += b;
                a
            })
    });
    let stats = RenderStats {
        counts,
        seconds: started.elapsed().as_secs_f64(),
        threads,
    };
    Ok((
        Framebuffer {
            width,
            height,
            pixels,
        },
        stats,
    ))
}

/// One pixel: a camera ray through its centre; a non-finite result is
/// counted and replaced by black.
pub fn render_pixel(
    scene: &Scene,
    x: u32,
    y: u32,
    scratch: &mut TraceScratch,
    counts: &mut RayCounts,
) -> Color {
    let ray = scene.camera.primary_ray(x as f64 + 0.5, y as f64 + 0.5);
    let color = trace_camera_ray(scene, ray, scratch, counts);
    if color.is_finite() {
        color
    } else {
        counts.non_finite_samples += 1;
        Color::ZERO
    }
}
