//! The render loop: every pixel of the image (or of a crop of it), in
//! parallel rows.
//!
//! Pixels are independent, each is computed by one thread in a fixed order,
//! and every random number is keyed by the pixel's position in the full
//! image, so the result is the same bytes for any thread count and any crop.
//! Each rayon task owns its [`TraceScratch`]; nothing is shared or locked
//! while tracing. Per-row statistics are collected in row order and summed
//! sequentially, so even the floating-point noise estimate is reproducible.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;

pub mod settings;
pub mod stats;

pub use settings::{RenderMode, RenderSettings, SamplingSettings};
pub use stats::{MeshMemory, NoiseEstimate, RenderStats, TextureMemory};

use crate::color::Color;
use crate::film::Framebuffer;
use crate::integrator::{NoObserver, RayCounts, TraceObserver, TraceScratch, trace_camera_ray_observed};
use crate::sampling::{SampleKey, pixel_sample};
use crate::world::World;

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
    #[error(
        "pixel ({x}, {y}) does not fit in the {image_width}x{image_height} image; give X,Y with X below {image_width} and Y below {image_height}"
    )]
    PixelOutsideImage {
        x: u32,
        y: u32,
        image_width: u32,
        image_height: u32,
    },
}

/// An upper bound on the rays a render may cast: camera rays, times the
/// bounce depth (each bounce at most doubling at a dielectric is cut by
/// the weight limit, so depth + 1 is taken), times the shadow rays per
/// light per shading point. For warning about enormous renders before
/// they start.
pub fn estimated_rays(world: &World, settings: &RenderSettings) -> f64 {
    let camera = f64::from(settings.camera.width)
        * f64::from(settings.camera.height)
        * f64::from(settings.sampling.samples_per_pixel.max(1));
    let bounces = f64::from(settings.reflection_depth) + 1.0;
    let shadow = if settings.mode.shadow {
        world.lights.len() as f64 * f64::from(settings.sampling.soft_shadow_rays.unwrap_or(1))
    } else {
        0.0
    };
    camera * bounces * (1.0 + shadow)
}

/// Renders `world` as `settings` ask; `on_row_done` is called once per
/// finished row, from worker threads.
pub fn render(
    world: &World,
    settings: &RenderSettings,
    options: &RenderOptions,
    on_row_done: &(dyn Fn() + Sync),
) -> Result<(Framebuffer, RenderStats), RenderError> {
    let never = AtomicBool::new(false);
    let rendered = render_unless_cancelled(world, settings, options, on_row_done, &never)?;
    Ok(rendered.expect("a render that nobody cancels finishes"))
}

/// [`render`], stopping early once `cancel` is set (checked once per row,
/// never per ray): `None` then. For `rtx watch`, where a newer save makes
/// a render in progress stale.
pub fn render_unless_cancelled(
    world: &World,
    settings: &RenderSettings,
    options: &RenderOptions,
    on_row_done: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Result<Option<(Framebuffer, RenderStats)>, RenderError> {
    let (image_width, image_height) = (settings.camera.width, settings.camera.height);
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
        if settings.mode.multithread {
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
                if cancel.load(Ordering::Relaxed) {
                    return stats;
                }
                for (column, pixel) in row_pixels.iter_mut().enumerate() {
                    let x = area.x + column as u32;
                    *pixel = render_pixel(world, settings, x, y, scratch, &mut stats);
                }
                on_row_done();
                stats
            })
            .collect()
    });
    if cancel.load(Ordering::Relaxed) {
        return Ok(None);
    }
    let seconds = started.elapsed().as_secs_f64();
    let mut counts = RayCounts::default();
    let mut squared_error_sum = 0.0;
    for row in &rows {
        counts += row.counts;
        squared_error_sum += row.squared_standard_error;
    }
    let samples_per_pixel = settings.sampling.samples_per_pixel;
    let rms = (squared_error_sum / (3.0 * pixels.len() as f64)).sqrt();
    let noise = if samples_per_pixel > 1 {
        NoiseEstimate::SampleVariance(rms)
    } else if settings.mode.shadow && settings.sampling.soft_shadow_rays.is_some() {
        NoiseEstimate::ShadowRayVariance(rms)
    } else {
        NoiseEstimate::Deterministic
    };
    let stats = RenderStats {
        counts,
        seconds,
        threads,
        samples_per_pixel,
        width: area.width,
        height: area.height,
        noise,
        textures: TextureMemory {
            count: world.images.len(),
            bytes: world.texture_memory_bytes(),
        },
        accelerator: world.accelerator_summary,
        meshes: MeshMemory {
            meshes: world.shared.meshes.len(),
            instances: world
                .primitives
                .iter()
                .filter(|p| matches!(p.shape, crate::accel::PrimitiveShape::Mesh(_)))
                .count(),
            triangles: world.shared.meshes.iter().map(|m| m.triangles.len()).sum(),
            bytes: world.shared.mesh_memory_bytes(),
            build_seconds: world.shared.meshes.iter().map(|m| m.build_seconds).sum(),
        },
    };
    Ok(Some((
        Framebuffer {
            width: area.width,
            height: area.height,
            pixels,
        },
        stats,
    )))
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
    world: &World,
    settings: &RenderSettings,
    x: u32,
    y: u32,
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
) -> Color {
    render_pixel_observed(world, settings, x, y, scratch, stats, &mut NoObserver)
}

/// [`render_pixel`], telling `observer` every sample and every step of
/// its tracing: the same code, so `rtx explain` sees exactly the pixel a
/// render computes.
pub fn render_pixel_observed<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    x: u32,
    y: u32,
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
    observer: &mut O,
) -> Color {
    let count = settings.sampling.samples_per_pixel.max(1);
    // Each of n samples covers about 1/sqrt(n) of the pixel's width (pbrt's
    // scaling, with the same floor of 1/8).
    let differential_spacing = (1.0 / f64::from(count).sqrt()).max(0.125);
    let mut mean = Color::ZERO;
    let mut squared_deviations = Color::ZERO;
    for sample in 0..count {
        let key = SampleKey {
            seed: settings.seed,
            x,
            y,
            sample,
        };
        let offset = pixel_sample(settings.sampling.sampler, &key, count);
        let (film_x, film_y) = (f64::from(x) + offset.x, f64::from(y) + offset.y);
        if O::ACTIVE {
            observer.sample_started(sample, (film_x, film_y));
        }
        let (ray, differential) = if world.needs_footprints {
            let (ray, differential) =
                settings
                    .camera
                    .primary_ray_with_differential(film_x, film_y, differential_spacing);
            (ray, Some(differential))
        } else {
            (settings.camera.primary_ray(film_x, film_y), None)
        };
        let mut color = trace_camera_ray_observed(
            world,
            settings,
            ray,
            differential,
            &key,
            scratch,
            &mut stats.counts,
            observer,
        );
        if !color.is_finite() {
            stats.counts.non_finite_samples += 1;
            color = Color::ZERO;
        }
        if O::ACTIVE {
            observer.sample_finished(color);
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
