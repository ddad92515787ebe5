//! Sampling to a noise target and to a time budget.
//!
//! Both rest on replicates (see [`super::SamplingSettings::replicates`]): a
//! pixel's samples are `R` independently scrambled Sobol sequences, and
//! the spread of their means estimates the pixel's error without bias. A
//! pass doubles every replicate (`R x 1, 2, 4, ...` samples), so every
//! stopping point is a union of complete (0,m,2)-nets, and the pixel after
//! `k` passes is bit for bit the pixel of a uniform render at that count.
//!
//! - A **noise target** is decided pixel by pixel, from that pixel's own
//!   samples: it is as deterministic as a uniform render, for any thread
//!   count or crop.
//! - A **time budget** makes passes over the whole image, keeping every
//!   pixel's replicate sums, while the next pass is predicted to end in
//!   time (a pass costs about as much as all the points it adds, which
//!   the last pass measured). The image is the last complete pass: the
//!   same bytes as a uniform render at the samples per pixel it reached.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use super::{
    MAX_REPLICATES, PassResult, PixelEstimate, PixelMaps, PixelRect, REPLICATE_DIFFERENTIAL_SPACING,
    RenderSettings, ReplicateSums, RowStats, render_every_pixel,
};
use crate::color::Color;
use crate::integrator::{NoObserver, TraceObserver, TraceScratch};
use crate::world::World;

/// One pixel sampled until its estimated standard error is at most `noise`:
/// `min_samples_per_pixel` first, then doubling every replicate, up to
/// `settings.sampling.samples_per_pixel`. With `refine` (a neighbour's
/// first pass is above the target) it doubles at least once, whatever its
/// own first pass says. A pixel that reaches the cap above the target is
/// counted in `stats.unmet_pixels`. Returns the pixel and the error its
/// last decision used (the estimate, or the quantisation floor when that
/// is larger).
#[allow(clippy::too_many_arguments)]
pub(super) fn pixel_to_target_noise<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    pixel: (u32, u32),
    noise: f64,
    min_samples_per_pixel: u32,
    refine: bool,
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
    observer: &mut O,
) -> (PixelEstimate, f64) {
    let replicates = settings.sampling.replicates;
    let most = settings.sampling.samples_per_pixel / replicates;
    let spacing = REPLICATE_DIFFERENTIAL_SPACING;
    let mut storage = [Color::ZERO; MAX_REPLICATES as usize];
    let mut sums = ReplicateSums::new(&mut storage[..replicates as usize], 0);
    let first = (min_samples_per_pixel / replicates).max(1);
    let mut size = first;
    loop {
        sums.extend(world, settings, pixel, size, spacing, scratch, stats, observer);
        let estimate = sums.estimate();
        let must_refine = refine && size == first && size < most;
        let decided_on = estimate.standard_error().max(sums.quantisation_floor());
        if decided_on <= noise && !must_refine {
            return (estimate, decided_on);
        }
        if size >= most {
            stats.unmet_pixels += 1;
            return (estimate, decided_on);
        }
        size = (size * 2).min(most);
    }
}

/// The pixels around `(x, y)` (itself included) inside the image.
fn neighbourhood(settings: &RenderSettings, (x, y): (u32, u32)) -> impl Iterator<Item = (u32, u32)> {
    let (width, height) = (settings.camera.width, settings.camera.height);
    (y.saturating_sub(1)..=(y + 1).min(height - 1))
        .flat_map(move |ny| (x.saturating_sub(1)..=(x + 1).min(width - 1)).map(move |nx| (nx, ny)))
}

/// [`pixel_to_target_noise`] for one pixel on its own (for `rtx
/// explain`): its neighbours' first passes are computed here, the same
/// decision [`render_to_target_noise`] makes.
#[allow(clippy::too_many_arguments)]
pub(super) fn lone_pixel_to_target_noise<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    pixel: (u32, u32),
    noise: f64,
    min_samples_per_pixel: u32,
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
    observer: &mut O,
) -> PixelEstimate {
    let mut ignored = RowStats::default();
    let refine = neighbourhood(settings, pixel)
        .filter(|&n| n != pixel)
        .any(|neighbour| {
            let first = pixel_to_target_noise(
                world,
                settings,
                neighbour,
                f64::INFINITY,
                min_samples_per_pixel,
                false,
                scratch,
                &mut ignored,
                &mut NoObserver,
            );
            first.1 > noise
        });
    pixel_to_target_noise(
        world,
        settings,
        pixel,
        noise,
        min_samples_per_pixel,
        refine,
        scratch,
        stats,
        observer,
    )
    .0
}

/// Every pixel of `area` to the noise target, in two steps: a first pass
/// of `min_samples_per_pixel` over the area and a one-pixel border, then
/// every pixel whose own first pass or any neighbour's is above the
/// target goes on doubling. The neighbours catch a pixel whose first
/// samples all missed a thin edge and so look noise-free: its neighbours
/// along the edge rarely all miss it too. The decision depends only on
/// samples of fixed pixels, so the image is the same for any thread count
/// and any crop.
#[allow(clippy::too_many_arguments)]
pub(super) fn render_to_target_noise(
    world: &World,
    settings: &RenderSettings,
    area: PixelRect,
    noise: f64,
    min_samples_per_pixel: u32,
    keep_maps: bool,
    on_row_done: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Option<PassResult> {
    let (image_width, image_height) = (settings.camera.width, settings.camera.height);
    let border = PixelRect {
        x: area.x.saturating_sub(1),
        y: area.y.saturating_sub(1),
        width: (area.x + area.width + 1).min(image_width) - area.x.saturating_sub(1),
        height: (area.y + area.height + 1).min(image_height) - area.y.saturating_sub(1),
    };
    // First pass over the area and its border.
    let first: Vec<(RowStats, Vec<(PixelEstimate, f64)>)> = (0..border.height)
        .into_par_iter()
        // One row per job, as in `render_every_pixel`.
        .with_max_len(1)
        .map_init(TraceScratch::default, |scratch, row| {
            let mut stats = RowStats::default();
            if cancel.load(Ordering::Relaxed) {
                return (stats, Vec::new());
            }
            let y = border.y + row;
            let estimates = (0..border.width)
                .map(|column| {
                    pixel_to_target_noise(
                        world,
                        settings,
                        (border.x + column, y),
                        f64::INFINITY,
                        min_samples_per_pixel,
                        false,
                        scratch,
                        &mut stats,
                        &mut NoObserver,
                    )
                })
                .collect();
            (stats, estimates)
        })
        .collect();
    if cancel.load(Ordering::Relaxed) {
        return None;
    }
    let first_error = |(x, y): (u32, u32)| first[(y - border.y) as usize].1[(x - border.x) as usize].1;
    let mut pass = render_every_pixel(
        area,
        keep_maps,
        on_row_done,
        cancel,
        &|(x, y), estimates, scratch, stats| {
            for (column, estimate) in (x..).zip(estimates.iter_mut()) {
                let position = (column, y);
                let (first_pass, first_error_of_pixel) =
                    first[(position.1 - border.y) as usize].1[(position.0 - border.x) as usize];
                let own_above = first_error_of_pixel > noise;
                let neighbour_above = neighbourhood(settings, position)
                    .filter(|&n| n != position)
                    .any(|n| first_error(n) > noise);
                *estimate = if own_above || neighbour_above {
                    pixel_to_target_noise(
                        world,
                        settings,
                        position,
                        noise,
                        min_samples_per_pixel,
                        neighbour_above,
                        scratch,
                        stats,
                        &mut NoObserver,
                    )
                    .0
                } else {
                    first_pass
                };
            }
        },
    )?;
    // The first pass's rays were cast too (its samples are counted where a
    // pixel kept them): its counts go with the first row.
    for (first_stats, _) in &first {
        pass.rows[0].counts += first_stats.counts;
    }
    Some(pass)
}

/// Progressive passes over `area` while the next one is predicted to end
/// within `budget_seconds` of the start (the first pass always runs: an
/// image needs one). `None` when `cancel` is set.
pub(super) fn render_passes_within(
    world: &World,
    settings: &RenderSettings,
    area: PixelRect,
    budget_seconds: f64,
    keep_maps: bool,
    on_row_done: &(dyn Fn() + Sync),
    cancel: &AtomicBool,
) -> Option<PassResult> {
    let replicates = settings.sampling.replicates as usize;
    let most = settings.sampling.samples_per_pixel / settings.sampling.replicates;
    let width = area.width as usize;
    let height = area.height as usize;
    let spacing = REPLICATE_DIFFERENTIAL_SPACING;
    let mut state = vec![Color::ZERO; width * height * replicates];
    let mut rows = vec![RowStats::default(); height];
    let started = Instant::now();
    let (mut size, mut passes) = (0u32, 0u32);
    let mut last_pass: Option<(f64, u32)> = None;
    while size < most {
        let next = if size == 0 { 1 } else { (size * 2).min(most) };
        if let Some((seconds, added)) = last_pass {
            let predicted = seconds * f64::from(next - size) / f64::from(added);
            if started.elapsed().as_secs_f64() + predicted > budget_seconds {
                break;
            }
        }
        let pass_started = Instant::now();
        let first_pass = passes == 0;
        let pass_rows: Vec<RowStats> = state
            .par_chunks_mut(width * replicates)
            .enumerate()
            .with_max_len(1)
            .map_init(TraceScratch::default, |scratch, (row, row_sums)| {
                let mut stats = RowStats::default();
                if cancel.load(Ordering::Relaxed) {
                    return stats;
                }
                let y = area.y + row as u32;
                for (column, sums) in row_sums.chunks_mut(replicates).enumerate() {
                    let mut sums = ReplicateSums::new(sums, size);
                    let pixel = (area.x + column as u32, y);
                    sums.extend(
                        world,
                        settings,
                        pixel,
                        next,
                        spacing,
                        scratch,
                        &mut stats,
                        &mut NoObserver,
                    );
                }
                if first_pass {
                    on_row_done();
                }
                stats
            })
            .collect();
        if cancel.load(Ordering::Relaxed) {
            return None;
        }
        for (total, pass) in rows.iter_mut().zip(&pass_rows) {
            total.counts += pass.counts;
        }
        last_pass = Some((pass_started.elapsed().as_secs_f64(), next - size));
        size = next;
        passes += 1;
    }
    let mut pixels = Vec::with_capacity(width * height);
    let mut maps = keep_maps.then(|| PixelMaps {
        width: area.width,
        height: area.height,
        samples: Vec::with_capacity(width * height),
        standard_error: Vec::with_capacity(width * height),
    });
    for (row, row_sums) in state.chunks_mut(width * replicates).enumerate() {
        for sums in row_sums.chunks_mut(replicates) {
            let estimate = ReplicateSums::new(sums, size).estimate();
            pixels.push(estimate.color);
            rows[row].squared_standard_error += estimate.variance.element_sum();
            rows[row].samples += u64::from(estimate.samples);
            if let Some(maps) = maps.as_mut() {
                maps.samples.push(estimate.samples);
                maps.standard_error.push(estimate.standard_error() as f32);
            }
        }
    }
    Some(PassResult {
        pixels,
        rows,
        maps,
        passes: Some(passes),
        samples_per_pixel: Some(size * settings.sampling.replicates),
    })
}
