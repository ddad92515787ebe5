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
    MAX_REPLICATES, PassResult, PixelEstimate, PixelMaps, PixelRect, RenderSettings, ReplicateSums, RowStats,
    differential_spacing,
};
use crate::color::Color;
use crate::integrator::{NoObserver, TraceObserver, TraceScratch};
use crate::world::World;

/// One pixel sampled until its estimated standard error is at most `noise`:
/// `min_samples_per_pixel` first, then doubling every replicate, up to
/// `settings.sampling.samples_per_pixel`. A pixel that reaches the cap
/// above the target is counted in `stats.unmet_pixels`.
#[allow(clippy::too_many_arguments)]
pub(super) fn pixel_to_target_noise<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    pixel: (u32, u32),
    noise: f64,
    min_samples_per_pixel: u32,
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
    observer: &mut O,
) -> PixelEstimate {
    let replicates = settings.sampling.replicates;
    let most = settings.sampling.samples_per_pixel / replicates;
    // Footprints sized for the fewest samples a pixel may end with, so no
    // pixel's textures are under-filtered.
    let spacing = differential_spacing(min_samples_per_pixel);
    let mut storage = [Color::ZERO; MAX_REPLICATES as usize];
    let mut sums = ReplicateSums {
        sums: &mut storage[..replicates as usize],
        size: 0,
    };
    let mut size = (min_samples_per_pixel / replicates).max(1);
    loop {
        sums.extend(world, settings, pixel, size, spacing, scratch, stats, observer);
        let estimate = sums.estimate();
        if estimate.standard_error() <= noise {
            return estimate;
        }
        if size >= most {
            stats.unmet_pixels += 1;
            return estimate;
        }
        size = (size * 2).min(most);
    }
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
    let spacing = differential_spacing(settings.sampling.replicates);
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
            .map_init(TraceScratch::default, |scratch, (row, row_sums)| {
                let mut stats = RowStats::default();
                if cancel.load(Ordering::Relaxed) {
                    return stats;
                }
                let y = area.y + row as u32;
                for (column, sums) in row_sums.chunks_mut(replicates).enumerate() {
                    let mut sums = ReplicateSums { sums, size };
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
            let estimate = ReplicateSums { sums, size }.estimate();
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
