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

mod adaptive;
#[cfg(target_arch = "x86_64")]
mod cpu;
pub mod settings;
pub mod stats;

pub use settings::{
    MAX_REPLICATES, MIN_ADAPTIVE_REPLICATES, RenderMode, RenderSettings, SampleBudget, SamplingSettings,
};
pub use stats::{BudgetOutcome, MeshMemory, NoiseEstimate, RenderStats, TextureMemory};

use crate::accel::PACKET_RAYS;
use crate::color::Color;
use crate::film::Framebuffer;
use crate::geometry::ray::Ray;
use crate::integrator::{
    NoObserver, RayCounts, TraceObserver, TraceScratch, trace_camera_ray_with_first_hit,
};
use crate::sampling::{PixelSamplePattern, ReplicateSample, SampleKey, replicate_pixel_sample};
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
    /// Keep each pixel's sample count and error estimate ([`PixelMaps`]).
    pub pixel_maps: bool,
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
    /// A sample budget that cannot be used (the message says why).
    #[error("{0}")]
    Budget(String),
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
    let rendered = render_image(world, settings, options, on_row_done, &never)?;
    let rendered = rendered.expect("a render that nobody cancels finishes");
    Ok((rendered.film, rendered.stats))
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
    let rendered = render_image(world, settings, options, on_row_done, cancel)?;
    Ok(rendered.map(|rendered| (rendered.film, rendered.stats)))
}

/// A finished render: the image, what it cost and, when asked for, its
/// per-pixel sample counts and error estimates.
#[derive(Clone, Debug)]
pub struct Rendered {
    pub film: Framebuffer,
    pub stats: RenderStats,
    pub maps: Option<PixelMaps>,
}

/// Per-pixel samples taken and estimated standard error (RMS over the
/// channels, linear units), row by row over the rendered area.
#[derive(Clone, Debug, PartialEq)]
pub struct PixelMaps {
    pub width: u32,
    pub height: u32,
    pub samples: Vec<u32>,
    pub standard_error: Vec<f32>,
}

/// The render behind [`render`] and [`render_unless_cancelled`], with the
/// pixel maps when `options.pixel_maps` asks for them.
pub fn render_image(
    world: &World,
    settings: &RenderSettings,
    options: &RenderOptions,
    on_row_done: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Result<Option<Rendered>, RenderError> {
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
    let started = Instant::now();
    let pass = match settings.sampling.budget {
        SampleBudget::TimeBudget { seconds } => pool.install(|| {
            adaptive::render_passes_within(
                world,
                settings,
                area,
                seconds,
                options.pixel_maps,
                on_row_done,
                cancel,
            )
        }),
        SampleBudget::TargetNoise {
            noise,
            min_samples_per_pixel,
        } => pool.install(|| {
            adaptive::render_to_target_noise(
                world,
                settings,
                area,
                noise,
                min_samples_per_pixel,
                options.pixel_maps,
                on_row_done,
                cancel,
            )
        }),
        SampleBudget::Fixed => pool.install(|| {
            render_every_pixel(
                area,
                options.pixel_maps,
                on_row_done,
                cancel,
                &|first, estimates, scratch, stats| {
                    fixed_row_estimates(world, settings, first, estimates, scratch, stats)
                },
            )
        }),
    };
    let Some(pass) = pass else {
        return Ok(None);
    };
    let seconds = started.elapsed().as_secs_f64();
    let mut counts = RayCounts::default();
    let (mut squared_error_sum, mut samples, mut unmet_pixels) = (0.0, 0u64, 0u64);
    for row in &pass.rows {
        counts += row.counts;
        squared_error_sum += row.squared_standard_error;
        samples += row.samples;
        unmet_pixels += row.unmet_pixels;
    }
    let pixel_count = pass.pixels.len() as f64;
    let rms = (squared_error_sum / (3.0 * pixel_count)).sqrt();
    let sampling = &settings.sampling;
    let samples_per_pixel = pass.samples_per_pixel.unwrap_or(sampling.samples_per_pixel);
    let noise = if sampling.replicates > 1 {
        NoiseEstimate::Replicates {
            rms,
            replicates: sampling.replicates,
        }
    } else if samples_per_pixel > 1 {
        NoiseEstimate::SampleVariance(rms)
    } else if settings.mode.shadow && sampling.soft_shadow_rays.is_some() {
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
        budget: BudgetOutcome {
            budget: sampling.budget,
            mean_samples_per_pixel: samples as f64 / pixel_count,
            unmet_pixels,
            passes: pass.passes,
        },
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
    let maps = if options.pixel_maps {
        Some(pass.maps.unwrap_or_else(|| PixelMaps {
            width: area.width,
            height: area.height,
            samples: vec![samples_per_pixel; pass.pixels.len()],
            standard_error: vec![0.0; pass.pixels.len()],
        }))
    } else {
        None
    };
    Ok(Some(Rendered {
        film: Framebuffer {
            width: area.width,
            height: area.height,
            pixels: pass.pixels,
        },
        stats,
        maps,
    }))
}

/// What the pixel loop hands back: the pixels, per-row statistics in row
/// order, the maps when asked for, and for progressive passes the passes
/// done and the samples per pixel they reached.
pub(crate) struct PassResult {
    pub pixels: Vec<Color>,
    pub rows: Vec<RowStats>,
    pub maps: Option<PixelMaps>,
    pub passes: Option<u32>,
    pub samples_per_pixel: Option<u32>,
}

/// How a run of pixels in one row is computed: given the first pixel
/// `(x, y)`, the estimates of `(x, y)`, `(x + 1, y)` and on, one per
/// entry of the slice, with their rays counted in the row's stats. (A
/// row at a time rather than a pixel: the pixel loop compiled for the CPU
/// then loads what it reads of the world and settings once per row, not
/// once per pixel, see [`fixed_row_estimates`].)
pub(crate) type RowFunction<'a> =
    dyn Fn((u32, u32), &mut [PixelEstimate], &mut TraceScratch, &mut RowStats) + Sync + 'a;

/// Every pixel of `area` computed by `estimate_row` a row at a time, in
/// parallel rows; each estimate is folded into its row's stats here.
pub(crate) fn render_every_pixel(
    area: PixelRect,
    keep_maps: bool,
    on_row_done: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
    estimate_row: &RowFunction,
) -> Option<PassResult> {
    let width = area.width as usize;
    let mut pixels = vec![Color::ZERO; width * area.height as usize];
    let rows: Vec<(RowStats, Vec<(u32, f32)>)> = pixels
        .par_chunks_mut(width)
        .enumerate()
        // One row per job. Rayon otherwise stops halving the rows once
        // its split count (the number of threads) runs out, and runs each
        // part left (a quarter of the rows with two threads) as one job
        // that cannot be split once it starts, so a thread can be left
        // with a long run of costly rows while the others wait. Each
        // row's pixels are the same whichever thread takes it.
        .with_max_len(1)
        .map_init(
            || (TraceScratch::default(), Vec::new()),
            |(scratch, estimates), (row, row_pixels)| {
                let y = area.y + row as u32;
                let mut stats = RowStats::default();
                let mut row_maps = Vec::new();
                if cancel.load(Ordering::Relaxed) {
                    return (stats, row_maps);
                }
                if keep_maps {
                    row_maps.reserve_exact(width);
                }
                estimates.resize(width, PixelEstimate::default());
                estimate_row((area.x, y), estimates, scratch, &mut stats);
                for (pixel, estimate) in row_pixels.iter_mut().zip(estimates.iter()) {
                    stats.squared_standard_error += estimate.variance.element_sum();
                    stats.samples += u64::from(estimate.samples);
                    *pixel = estimate.color;
                    if keep_maps {
                        row_maps.push((estimate.samples, estimate.standard_error() as f32));
                    }
                }
                on_row_done();
                (stats, row_maps)
            },
        )
        .collect();
    if cancel.load(Ordering::Relaxed) {
        return None;
    }
    let maps = keep_maps.then(|| PixelMaps {
        width: area.width,
        height: area.height,
        samples: rows.iter().flat_map(|(_, m)| m.iter().map(|p| p.0)).collect(),
        standard_error: rows.iter().flat_map(|(_, m)| m.iter().map(|p| p.1)).collect(),
    });
    Some(PassResult {
        pixels,
        rows: rows.into_iter().map(|(stats, _)| stats).collect(),
        maps,
        passes: None,
        samples_per_pixel: None,
    })
}

/// What one row contributes to the render statistics.
#[derive(Clone, Copy, Debug, Default)]
pub struct RowStats {
    pub counts: RayCounts,
    /// Sum over the row's pixels and channels of the squared standard error.
    pub squared_standard_error: f64,
    /// Camera samples taken, over the row's pixels.
    pub samples: u64,
    /// Pixels that reached the most samples allowed without meeting a
    /// noise target.
    pub unmet_pixels: u64,
}

/// One finished pixel: its colour, the estimated variance of that colour
/// (per channel) and the samples it took.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelEstimate {
    pub color: Color,
    pub variance: Color,
    pub samples: u32,
}

impl PixelEstimate {
    /// The estimated standard error, RMS over the channels (the unit of
    /// `--target-noise`).
    pub fn standard_error(&self) -> f64 {
        (self.variance.element_sum() / 3.0).max(0.0).sqrt()
    }
}

/// One pixel: the box-filtered mean of its samples, with its estimated
/// variance folded into `stats` (from its replicates, from its samples
/// taken as independent, or at one sample from its soft shadows). A
/// non-finite sample is counted and taken as black.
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
    estimate_pixel(world, settings, x, y, scratch, stats, observer).color
}

/// The pixel at `(x, y)` as the settings' budget asks for it, with its
/// estimate folded into `stats`.
pub fn estimate_pixel<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    x: u32,
    y: u32,
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
    observer: &mut O,
) -> PixelEstimate {
    let estimate = unfolded_pixel_estimate(world, settings, x, y, scratch, stats, observer);
    stats.squared_standard_error += estimate.variance.element_sum();
    stats.samples += u64::from(estimate.samples);
    estimate
}

/// [`estimate_pixel`] without folding the estimate into `stats` (its rays
/// are counted there).
#[inline(always)]
fn unfolded_pixel_estimate<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    x: u32,
    y: u32,
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
    observer: &mut O,
) -> PixelEstimate {
    match settings.sampling.budget {
        SampleBudget::TargetNoise {
            noise,
            min_samples_per_pixel,
        } => adaptive::lone_pixel_to_target_noise(
            world,
            settings,
            (x, y),
            noise,
            min_samples_per_pixel,
            scratch,
            stats,
            observer,
        ),
        // A time budget renders whole passes; a single pixel of it is the
        // pixel of the uniform render the passes reached.
        SampleBudget::Fixed | SampleBudget::TimeBudget { .. } if settings.sampling.replicates > 1 => {
            let mut storage = [Color::ZERO; MAX_REPLICATES as usize];
            let mut replicates = ReplicateSums::new(&mut storage[..settings.sampling.replicates as usize], 0);
            let size = (settings.sampling.samples_per_pixel / settings.sampling.replicates).max(1);
            let spacing = REPLICATE_DIFFERENTIAL_SPACING;
            replicates.extend(world, settings, (x, y), size, spacing, scratch, stats, observer);
            replicates.estimate()
        }
        SampleBudget::Fixed | SampleBudget::TimeBudget { .. } => {
            single_set_pixel(world, settings, x, y, scratch, stats, observer)
        }
    }
}

/// [`unfolded_row_estimates`] for a render without an observer, by the
/// build of the pixel loop for this CPU ([`cpu`]). The loop over the
/// row's pixels is inside that build: the optimiser loads what the pixel
/// loop reads of the world and settings (a few dozen numbers, lengths and
/// pointers, kept in stack slots) before the loop, once per row. With a
/// call per pixel it did so for every pixel: about 330 of the 960
/// instructions a pixel cost beyond its samples (docs/performance.md,
/// nineteenth round).
#[inline(always)]
fn fixed_row_estimates(
    world: &World,
    settings: &RenderSettings,
    first: (u32, u32),
    estimates: &mut [PixelEstimate],
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
) {
    #[cfg(target_arch = "x86_64")]
    if crate::cpu_features::has_avx2_and_fma() {
        // SAFETY: the CPU has the features the function is compiled for.
        return unsafe { cpu::row_estimates_avx2_fma(world, settings, first, estimates, scratch, stats) };
    }
    unfolded_row_estimates(world, settings, first, estimates, scratch, stats, &mut NoObserver)
}

/// [`unfolded_pixel_estimate`] of the pixels `first`, one to its right and
/// on, one per entry of `estimates`, in that order.
#[inline(always)]
fn unfolded_row_estimates<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    (x, y): (u32, u32),
    estimates: &mut [PixelEstimate],
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
    observer: &mut O,
) {
    for (column, estimate) in (x..).zip(estimates.iter_mut()) {
        *estimate = unfolded_pixel_estimate(world, settings, column, y, scratch, stats, observer);
    }
}

/// Each of n samples covers about 1/sqrt(n) of the pixel's width (pbrt's
/// scaling, with the same floor of 1/8): the spacing of the ray
/// differentials that size texture footprints.
fn differential_spacing(samples_per_pixel: u32) -> f64 {
    (1.0 / f64::from(samples_per_pixel.max(1)).sqrt()).max(REPLICATE_DIFFERENTIAL_SPACING)
}

/// The differential spacing of every replicated render: the finest, so
/// that the footprint is the same at every sample count. A pixel's
/// texture filter is then the same after any pass, the replicate spread
/// sees texture aliasing as the noise it is, and an adaptive or
/// time-budget pixel converges to the same value as a uniform one.
pub(crate) const REPLICATE_DIFFERENTIAL_SPACING: f64 = 0.125;

/// A camera sample: its film position and ray.
#[derive(Clone, Copy, Debug, Default)]
struct CameraSample {
    film: (f64, f64),
    ray: Ray,
}

/// The film position of the sample of pixel `(x, y)` (from `key`) at
/// `offset` inside it.
#[inline(always)]
fn film_position(key: &SampleKey, offset: glam::DVec2) -> (f64, f64) {
    (f64::from(key.x()) + offset.x, f64::from(key.y()) + offset.y)
}

/// The camera sample of pixel `(x, y)` (from `key`) at `offset` inside it.
#[inline(always)]
fn camera_sample(settings: &RenderSettings, key: &SampleKey, offset: glam::DVec2) -> CameraSample {
    let film = film_position(key, offset);
    CameraSample {
        film,
        ray: settings.camera.primary_ray(film.0, film.1),
    }
}

/// [`PACKET_RAYS`] camera samples made together: their film positions,
/// and their rays side by side in one array (the form
/// [`World::nearest_from_one_origin`] reads, so they are written once and
/// never copied whole: a copy reads the numbers just written as 32-byte
/// loads, which wait until the narrower stores reach the cache).
#[derive(Clone, Copy, Debug, Default)]
struct CameraPacket {
    film: [(f64, f64); PACKET_RAYS],
    rays: [Ray; PACKET_RAYS],
}

/// [`camera_sample`] of [`PACKET_RAYS`] samples, their directions
/// computed side by side, written to `packet` (in place, not returned, for
/// the reason [`CameraPacket`] gives): the same samples, bit for bit.
#[inline(always)]
fn camera_samples_side_by_side(
    settings: &RenderSettings,
    keys: &[SampleKey; PACKET_RAYS],
    offsets: &[glam::DVec2; PACKET_RAYS],
    packet: &mut CameraPacket,
) {
    let camera = &settings.camera;
    for lane in 0..PACKET_RAYS {
        packet.film[lane] = film_position(&keys[lane], offsets[lane]);
    }
    let directions = camera.directions_through(&packet.film);
    for (ray, direction) in packet.rays.iter_mut().zip(directions) {
        *ray = Ray::new(camera.eye, direction);
    }
}

/// The colour a camera sample's ray brings back (its first hit already
/// found when `known_first_hit` is `Some`), with a non-finite colour
/// counted and taken as black. The ray's differential, which sizes texture
/// footprints, is made here when the world filters textures by footprint.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn trace_camera_sample<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    key: &SampleKey,
    film: (f64, f64),
    ray: &Ray,
    known_first_hit: Option<Option<(f64, u32, u32)>>,
    spacing: f64,
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
    observer: &mut O,
) -> Color {
    if O::ACTIVE {
        observer.sample_started(key.sample(), film);
    }
    let differential = if world.needs_footprints {
        Some(settings.camera.differential_at(film.0, film.1, spacing))
    } else {
        None
    };
    let mut color = trace_camera_ray_with_first_hit(
        world,
        settings,
        *ray,
        known_first_hit,
        differential,
        key,
        scratch,
        &mut stats.counts,
        observer,
    );
    if !crate::color::all_channels_finite(color) {
        stats.counts.non_finite_samples += 1;
        color = Color::ZERO;
    }
    if O::ACTIVE {
        observer.sample_finished(color);
    }
    color
}

/// A pixel's samples in the order they are taken: sample `number`'s key
/// and offset inside the pixel, and what to do with its colour. (A trait
/// rather than closures, whose calls the optimiser may leave out of line,
/// and so out of the CPU-specific build of the pixel loop.)
trait PixelSamples {
    fn key_and_offset(&self, number: u32) -> (SampleKey, glam::DVec2);
    fn take_color(&mut self, number: u32, color: Color);
}

/// Samples `0 .. count` of `samples`, in that order. The camera rays of
/// [`PACKET_RAYS`] consecutive samples are made together (their
/// directions side by side, [`crate::camera::Camera::directions_through`]),
/// and where the world intersects rays side by side (the linear scan),
/// intersected together too. The colours are the same bits either way:
/// the rays are, and the tracer then starts from the hit the lone test
/// would have found. The last samples (fewer than four) go one by one.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn trace_pixel_samples<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    count: u32,
    samples: &mut impl PixelSamples,
    spacing: f64,
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
    observer: &mut O,
) {
    let mut next = 0;
    let mut packet = CameraPacket::default();
    #[cfg(target_arch = "x86_64")]
    let shades_packets = !O::ACTIVE
        && crate::cpu_features::has_avx2_and_fma()
        && crate::integrator::packet_shading::packet_shading_applies(world, settings);
    while count - next >= PACKET_RAYS as u32 {
        let mut keys = [SampleKey::default(); PACKET_RAYS];
        let mut offsets = [glam::DVec2::ZERO; PACKET_RAYS];
        for lane in 0..PACKET_RAYS {
            (keys[lane], offsets[lane]) = samples.key_and_offset(next + lane as u32);
        }
        camera_samples_side_by_side(settings, &keys, &offsets, &mut packet);
        // Each lane's nearest hit, written in place by the side-by-side
        // test where the world has one.
        let mut first_hits = [None; PACKET_RAYS];
        let hits_found =
            world.intersects_side_by_side() && world.nearest_from_one_origin(&packet.rays, &mut first_hits);
        // The four samples shaded side by side where the packet allows it
        // (`integrator::packet_shading`): the same colours and counts.
        #[cfg(target_arch = "x86_64")]
        if hits_found && shades_packets {
            // SAFETY: `shades_packets` checked that the CPU has AVX2 and FMA.
            let colors = unsafe {
                crate::integrator::packet_shading::shade_camera_packet_avx2(
                    world,
                    settings,
                    &packet.rays,
                    &first_hits,
                    &mut stats.counts,
                )
            };
            if let Some(colors) = colors {
                for mut color in colors {
                    if !crate::color::all_channels_finite(color) {
                        stats.counts.non_finite_samples += 1;
                        color = Color::ZERO;
                    }
                    samples.take_color(next, color);
                    next += 1;
                }
                // As the tracer leaves it after a camera ray with hard
                // shadows (or none): no soft-shadow variance.
                scratch.shadow_variance = Color::ZERO;
                continue;
            }
        }
        for lane in 0..PACKET_RAYS {
            let known_first_hit = if hits_found { Some(first_hits[lane]) } else { None };
            let color = trace_camera_sample(
                world,
                settings,
                &keys[lane],
                packet.film[lane],
                &packet.rays[lane],
                known_first_hit,
                spacing,
                scratch,
                stats,
                observer,
            );
            samples.take_color(next, color);
            next += 1;
        }
    }
    for number in next..count {
        let (key, offset) = samples.key_and_offset(number);
        let sample = camera_sample(settings, &key, offset);
        let color = trace_camera_sample(
            world,
            settings,
            &key,
            sample.film,
            &sample.ray,
            None,
            spacing,
            scratch,
            stats,
            observer,
        );
        samples.take_color(number, color);
    }
}

/// The samples of [`single_set_pixel`], with Welford's running mean and
/// sum of squared deviations of their colours.
struct SingleSet {
    pixel_key: SampleKey,
    /// Where the pixel's samples lie.
    pattern: PixelSamplePattern,
    mean: Color,
    squared_deviations: Color,
}

impl PixelSamples for SingleSet {
    #[inline(always)]
    fn key_and_offset(&self, number: u32) -> (SampleKey, glam::DVec2) {
        let key = self.pixel_key.with_sample(number);
        (key, self.pattern.position(&key))
    }

    #[inline(always)]
    fn take_color(&mut self, number: u32, color: Color) {
        let n = f64::from(number + 1);
        let delta = color - self.mean;
        self.mean += delta / n;
        self.squared_deviations += delta * (color - self.mean);
    }
}

/// A pixel from one stratified (or Sobol) set of samples, the report's
/// way. Its variance treats the samples as independent, an upper bound for
/// a stratified set; at one sample it is the soft shadows' variance.
#[inline(always)]
fn single_set_pixel<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    x: u32,
    y: u32,
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
    observer: &mut O,
) -> PixelEstimate {
    let count = settings.sampling.samples_per_pixel.max(1);
    let spacing = differential_spacing(count);
    let pixel_key = SampleKey::new(settings.seed, x, y, 0);
    let mut set = SingleSet {
        pixel_key,
        pattern: PixelSamplePattern::new(settings.sampling.sampler, &pixel_key, count),
        mean: Color::ZERO,
        squared_deviations: Color::ZERO,
    };
    trace_pixel_samples(
        world, settings, count, &mut set, spacing, scratch, stats, observer,
    );
    let variance = if count > 1 {
        let n = f64::from(count);
        set.squared_deviations / ((n - 1.0) * n)
    } else {
        scratch.shadow_variance
    };
    PixelEstimate {
        color: set.mean,
        variance,
        samples: count,
    }
}

/// The running sums of a pixel's replicates: each replicate's sum of
/// sample colours (one slot per replicate, borrowed, so a progressive
/// render can keep every pixel's sums in one flat buffer), all replicates
/// holding `size` points.
#[derive(Debug)]
pub(crate) struct ReplicateSums<'a> {
    pub(crate) sums: &'a mut [Color],
    pub(crate) size: u32,
    /// The smallest and largest sample seen, per channel (since `new`).
    lowest: Color,
    highest: Color,
}

impl<'a> ReplicateSums<'a> {
    /// Sums that already hold `size` points per replicate.
    pub(crate) fn new(sums: &'a mut [Color], size: u32) -> ReplicateSums<'a> {
        ReplicateSums {
            sums,
            size,
            lowest: Color::INFINITY,
            highest: Color::NEG_INFINITY,
        }
    }

    /// A floor under the standard error for deciding to stop: the
    /// replicate means are averages of `size` samples, so where samples
    /// take a few distinct values (an edge: this colour or that) the means
    /// move in steps of range / size, and all replicates can land on the
    /// same step by chance, estimating zero. Taking the step as uniform
    /// quantisation noise, `(range / size)^2 / 12` per replicate, keeps
    /// such a pixel sampling until its steps are below the target. Zero
    /// where every sample was the same.
    pub(crate) fn quantisation_floor(&self) -> f64 {
        if self.size == 0 || self.lowest.x > self.highest.x {
            return 0.0;
        }
        let step = (self.highest - self.lowest) / f64::from(self.size);
        let variance = step * step / (12.0 * self.sums.len() as f64);
        (variance.element_sum() / 3.0).sqrt()
    }

    /// Adds points `self.size .. new_size` to every replicate, in sample
    /// order (so any way of reaching a size gives the same sums, bit for
    /// bit).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn extend<O: TraceObserver>(
        &mut self,
        world: &World,
        settings: &RenderSettings,
        (x, y): (u32, u32),
        new_size: u32,
        spacing: f64,
        scratch: &mut TraceScratch,
        stats: &mut RowStats,
        observer: &mut O,
    ) {
        let mut points = ReplicatePoints {
            pixel_key: SampleKey::new(settings.seed, x, y, 0),
            settings,
            replicates: self.sums.len() as u32,
            first_index: self.size,
            new_size,
            sums: self,
        };
        let count = new_size.saturating_sub(points.first_index) * points.replicates;
        trace_pixel_samples(
            world,
            settings,
            count,
            &mut points,
            spacing,
            scratch,
            stats,
            observer,
        );
        self.size = self.size.max(new_size);
    }

    /// The pixel (the mean of all points) and the variance of that mean
    /// estimated from the spread of the replicate means, which are
    /// independent and identically distributed.
    pub(crate) fn estimate(&self) -> PixelEstimate {
        let replicates = self.sums.len() as u32;
        let samples = self.size * replicates;
        if samples == 0 || replicates < 2 {
            return PixelEstimate {
                color: Color::ZERO,
                variance: Color::ZERO,
                samples: 0,
            };
        }
        let total = self.sums.iter().fold(Color::ZERO, |sum, &s| sum + s);
        let mean = total / f64::from(samples);
        let size = f64::from(self.size);
        let squared_spread = self.sums.iter().fold(Color::ZERO, |sum, &s| {
            let deviation = s / size - mean;
            sum + deviation * deviation
        });
        let r = f64::from(replicates);
        PixelEstimate {
            color: mean,
            variance: squared_spread / (r * (r - 1.0)),
            samples,
        }
    }
}

/// The points [`ReplicateSums::extend`] adds: point `first_index` of
/// every replicate, then point `first_index + 1`, and so on.
struct ReplicatePoints<'a, 'b> {
    pixel_key: SampleKey,
    settings: &'a RenderSettings,
    replicates: u32,
    first_index: u32,
    new_size: u32,
    sums: &'a mut ReplicateSums<'b>,
}

impl ReplicatePoints<'_, '_> {
    #[inline(always)]
    fn position(&self, number: u32) -> ReplicateSample {
        ReplicateSample {
            replicate: number % self.replicates,
            index: self.first_index + number / self.replicates,
        }
    }
}

impl PixelSamples for ReplicatePoints<'_, '_> {
    #[inline(always)]
    fn key_and_offset(&self, number: u32) -> (SampleKey, glam::DVec2) {
        let key = self
            .pixel_key
            .with_sample(self.position(number).sample(self.replicates));
        // At one sample per pixel every replicate is the centre sample
        // with soft-shadow rays of its own.
        let offset = if self.settings.sampling.samples_per_pixel == 1 {
            glam::DVec2::splat(0.5)
        } else {
            replicate_pixel_sample(
                self.settings.sampling.sampler,
                &key,
                self.replicates,
                self.new_size.max(1),
            )
        };
        (key, offset)
    }

    #[inline(always)]
    fn take_color(&mut self, number: u32, color: Color) {
        let replicate = self.position(number).replicate as usize;
        let sums = &mut *self.sums;
        sums.sums[replicate] += color;
        sums.lowest = sums.lowest.min(color);
        sums.highest = sums.highest.max(color);
    }
}
