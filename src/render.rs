//! The render loop: every pixel of the image (or of a crop of it), in
//! parallel rows.
//!
//! Pixels are independent, each is computed by one thread in a fixed order,
//! and every random number is keyed by the pixel's position in the full
//! image, so the result is the same bytes for any thread count and any crop.
//! Each rayon task owns its [`TraceScratch`]; nothing is shared or locked
//! while tracing. Per-row statistics are collected in row order and summed
//! sequentially, so even the floating-point noise estimate is reproducible.

use std::time::Instant;

use rayon::prelude::*;

use crate::color::{Color, encode_srgb8};
use crate::sampling::{SampleKey, pixel_sample};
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

/// A rectangle of pixels of the full image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderOptions {
    /// Worker threads; `None` uses every core with `Multithread` on and one
    /// thread without.
    pub threads: Option<usize>,
    /// Render only this part of the image; its pixels equal the same pixels
    /// of the full render.
    pub crop: Option<PixelRect>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderStats {
    pub counts: RayCounts,
    pub seconds: f64,
    pub threads: usize,
    pub samples_per_pixel: u32,
    /// The render's estimate of its own noise.
    pub noise: NoiseEstimate,
}

/// An image's noise, estimated from the render itself (no reference): the
/// root mean square over pixels and channels of each pixel's standard
/// error, in linear units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoiseEstimate {
    /// From the spread of each pixel's samples (two or more per pixel):
    /// sample standard deviation / sqrt(spp).
    SampleVariance(f64),
    /// One sample per pixel with soft shadows: from the binomial variance
    /// of each soft-shadow estimate, propagated to the pixel.
    ShadowRayVariance(f64),
    /// One sample per pixel and no soft shadows: nothing is random, the
    /// image has no noise (aliasing is error, not noise).
    Deterministic,
}

impl NoiseEstimate {
    /// The RMS standard error (0 when deterministic).
    pub fn rms(&self) -> f64 {
        match self {
            NoiseEstimate::SampleVariance(rms) | NoiseEstimate::ShadowRayVariance(rms) => *rms,
            NoiseEstimate::Deterministic => 0.0,
        }
    }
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
    #[error(
        "crop {}x{} at ({}, {}) does not fit in the {image_width}x{image_height} image; give X,Y,WIDTH,HEIGHT inside it",
        crop.width, crop.height, crop.x, crop.y
    )]
    CropOutsideImage {
        crop: PixelRect,
        image_width: u32,
        image_height: u32,
    },
}

/// Renders the scene; `on_row_done` is called once per finished row, from
/// worker threads.
pub fn render(
    scene: &Scene,
    options: &RenderOptions,
    on_row_done: &(dyn Fn() + Sync),
) -> Result<(Framebuffer, RenderStats), RenderError> {
    let (image_width, image_height) = (scene.camera.width, scene.camera.height);
    let area = options.crop.unwrap_or(PixelRect {
        x: 0,
        y: 0,
        width: image_width,
        height: image_height,
    });
    let fits = area.width > 0
        && area.height > 0
        && u64::from(area.x) + u64::from(area.width) <= u64::from(image_width)
        && u64::from(area.y) + u64::from(area.height) <= u64::from(image_height);
    if !fits {
        return Err(RenderError::CropOutsideImage {
            crop: area,
            image_width,
            image_height,
        });
    }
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
    let mut pixels = vec![Color::ZERO; area.width as usize * area.height as usize];
    let started = Instant::now();
    let rows: Vec<RowStats> = pool.install(|| {
        pixels
            .par_chunks_mut(area.width as usize)
            .enumerate()
            .map_init(TraceScratch::default, |scratch, (row, row_pixels)| {
                let y = area.y + row as u32;
                let mut stats = RowStats::default();
                for (column, pixel) in row_pixels.iter_mut().enumerate() {
                    let x = area.x + column as u32;
                    *pixel = render_pixel(scene, x, y, scratch, &mut stats);
                }
                on_row_done();
                stats
            })
            .collect()
    });
    let seconds = started.elapsed().as_secs_f64();
    let mut counts = RayCounts::default();
    let mut squared_error_sum = 0.0;
    for row in &rows {
        counts += row.counts;
        squared_error_sum += row.squared_standard_error;
    }
    let samples_per_pixel = scene.sampling.samples_per_pixel;
    let rms = (squared_error_sum / (3.0 * pixels.len() as f64)).sqrt();
    let noise = if samples_per_pixel > 1 {
        NoiseEstimate::SampleVariance(rms)
    } else if scene.mode.shadow && scene.sampling.soft_shadow_rays.is_some() {
        NoiseEstimate::ShadowRayVariance(rms)
    } else {
        NoiseEstimate::Deterministic
    };
    let stats = RenderStats {
        counts,
        seconds,
        threads,
        samples_per_pixel,
        noise,
    };
    Ok((
        Framebuffer {
            width: area.width,
            height: area.height,
            pixels,
        },
        stats,
    ))
}

/// What one row contributes to the render statistics.
#[derive(Clone, Copy, Debug, Default)]
pub struct RowStats {
    pub counts: RayCounts,
    /// Sum over the row's pixels and channels of the squared standard error.
    pub squared_standard_error: f64,
}

/// One pixel: the box-filtered mean of its samples, with its sample
/// variance (or, for a single sample, its soft-shadow variance) folded into
/// `stats`. A non-finite sample is counted and taken as
/// black.
pub fn render_pixel(
    scene: &Scene,
    x: u32,
    y: u32,
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
) -> Color {
    let count = scene.sampling.samples_per_pixel.max(1);
    let mut mean = Color::ZERO;
    let mut squared_deviations = Color::ZERO;
    for sample in 0..count {
        let key = SampleKey {
            seed: scene.seed,
            x,
            y,
            sample,
        };
        let offset = pixel_sample(scene.sampling.sampler, &key, count);
        let ray = scene
            .camera
            .primary_ray(f64::from(x) + offset.x, f64::from(y) + offset.y);
        let mut color = trace_camera_ray(scene, ray, &key, scratch, &mut stats.counts);
        if !color.is_finite() {
            stats.counts.non_finite_samples += 1;
            color = Color::ZERO;
        }
        // Welford's running mean and sum of squared deviations.
        let n = f64::from(sample + 1);
        let delta = color - mean;
        mean += delta / n;
        squared_deviations += delta * (color - mean);
    }
    if count > 1 {
        let n = f64::from(count);
        let variance_of_mean = squared_deviations / ((n - 1.0) * n);
        stats.squared_standard_error += variance_of_mean.element_sum();
    } else {
        stats.squared_standard_error += scratch.shadow_variance.element_sum();
    }
    mean
}
