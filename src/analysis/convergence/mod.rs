//! `rtx converge`: error against run time for anti-aliasing and soft shadows.
//!
//! The sweep renders a scene at every anti-aliasing level with both pixel
//! samplers and at every soft-shadow level with the early exit on and off,
//! times each (the fastest of several renders, loading excluded: the minimum
//! is the least disturbed by other work on a shared machine) and measures
//! its error against a high-sample reference. Two references are rendered
//! with seeds of their own, independent of the measured renders' (with the
//! same seed, the measured rays would be the first rays of the reference
//! and its error would be understated); their mean is the reference and half
//! their RMS difference estimates its own remaining noise, which bounds the
//! smallest error the sweep can resolve. Each setting also records its rays
//! per pixel, so error can be read against work as well as against time.
//!
//! The anti-aliasing reference uses `reference_spp` stratified samples (and,
//! for soft-shadow scenes, the scene's shadow rays capped at 64, early exit
//! off). The soft-shadow sweep keeps the scene's own pixel sampling, so its
//! reference does too, with `50 * reference_spp / spp` shadow rays and the
//! early exit off: edges then contribute no error and the sweep isolates the
//! shadow estimator.

mod estimator;
mod report;

pub use estimator::{EstimatorCheck, check_noise_estimate};

use super::metrics::{ErrorMetrics, compare, mean_signed_difference};
use crate::film::Framebuffer;
use crate::render::settings::BudgetRequest;
use crate::render::{
    NoiseEstimate, RenderError, RenderOptions, RenderSettings, RenderStats, SampleBudget, SamplingSettings,
    render,
};
use crate::sampling::SamplerKind;
use crate::world::World;

/// The anti-aliasing levels swept (samples per pixel).
pub const SWEPT_SAMPLES_PER_PIXEL: [u32; 5] = [1, 4, 16, 36, 64];
/// The soft-shadow levels swept (the report's Low, High, Extreme).
pub const SWEPT_SHADOW_RAYS: [u32; 3] = [10, 50, 500];
/// The noise targets of the adaptive sweep (linear units; 0.004 is about
/// one 8-bit step in mid-grey).
pub const SWEPT_TARGET_NOISES: [f64; 5] = [0.016, 0.008, 0.004, 0.002, 0.001];
/// Shadow rays per camera sample of the second adaptive line in a
/// soft-shadow scene: few rays, many samples where they are needed.
pub const ADAPTIVE_SHADOW_RAYS: u32 = 10;
/// Linear difference between the converged soft shadow and the hard one
/// above which a pixel counts as penumbra (far below one 8-bit step, far
/// above rounding).
pub const PENUMBRA_THRESHOLD: f64 = 1e-9;
/// Seed offsets of the two reference renders; the measured renders use 0.
const REFERENCE_SEED_OFFSETS: [u64; 2] = [0x5eed_0001, 0x5eed_0002];
const _: () = assert!(
    REFERENCE_SEED_OFFSETS[0] != 0 && REFERENCE_SEED_OFFSETS[1] != 0,
    "a reference must not share the measured renders' seed"
);
/// Most shadow rays per query in the anti-aliasing reference.
pub const REFERENCE_SHADOW_RAYS_CAP: u32 = 64;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvergenceOptions {
    /// Samples per pixel of the anti-aliasing reference.
    pub reference_spp: u32,
    /// Timed renders per setting; the median is reported (at least 3).
    pub runs: usize,
    pub threads: Option<usize>,
    /// `--min-spp` of the adaptive lines (`None`: the render's default).
    pub adaptive_min_spp: Option<u32>,
}

impl Default for ConvergenceOptions {
    fn default() -> Self {
        ConvergenceOptions {
            reference_spp: 256,
            runs: 3,
            threads: None,
            adaptive_min_spp: None,
        }
    }
}

/// One measured setting.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepResult {
    pub method: String,
    pub sampling: SamplingSettings,
    /// Index of the reference it was measured against (in
    /// [`ConvergenceReport::references`]): errors are comparable only
    /// within one reference.
    pub reference: usize,
    /// Rays cast per pixel: the work, free of timing noise.
    pub rays_per_pixel: f64,
    /// Fastest of the timed renders.
    pub seconds: f64,
    pub metrics: ErrorMetrics,
    /// Mean shadow rays per shading point and light (0 without shadows).
    pub shadow_rays_per_query: f64,
    /// The render's own noise estimate (RMS standard error); `None` for a
    /// deterministic render.
    pub noise_estimate: Option<f64>,
    /// Camera samples per pixel, averaged (differs from the setting's
    /// count only for adaptive rows).
    pub mean_samples_per_pixel: f64,
}

impl SweepResult {
    /// The noise target of an adaptive row.
    pub fn target_noise(&self) -> Option<f64> {
        match self.sampling.budget {
            SampleBudget::TargetNoise { noise, .. } => Some(noise),
            _ => None,
        }
    }
}

/// Where adaptive sampling reaches a uniform setting's error: the uniform
/// row, and the fastest adaptive row with at most its RMSE.
#[derive(Clone, Debug, PartialEq)]
pub struct AdaptiveComparison {
    pub uniform: SweepResult,
    pub adaptive: Option<SweepResult>,
}

/// A reference image and what it cost.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceInfo {
    pub name: String,
    pub sampling: SamplingSettings,
    /// Time of one of the two reference renders.
    pub seconds: f64,
    /// Estimated RMSE of the averaged reference against the true image.
    pub own_rmse: f64,
}

/// The early exit's effect at one soft-shadow level, over penumbra pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct EarlyExitEffect {
    pub shadow_rays: u32,
    pub penumbra_pixels: usize,
    /// Mean of (early exit on - off) over penumbra pixels and channels.
    pub mean_bias: f64,
    /// Largest |on - off| over penumbra pixels and channels.
    pub max_difference: f64,
    /// Mean signed error against the reference, early exit on and off.
    pub mean_error_with: f64,
    pub mean_error_without: f64,
    pub seconds_with: f64,
    pub seconds_without: f64,
    pub rays_per_query_with: f64,
    pub rays_per_query_without: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ConvergenceReport {
    pub scene_name: String,
    pub width: u32,
    pub height: u32,
    pub threads: usize,
    pub runs: usize,
    pub references: Vec<ReferenceInfo>,
    pub results: Vec<SweepResult>,
    pub early_exit: Vec<EarlyExitEffect>,
    /// Adaptive sampling against the most expensive uniform setting(s).
    pub adaptive: Vec<AdaptiveComparison>,
}

/// "hard" or the shadow-ray count, for tables.
fn shadow_rays_label(sampling: &SamplingSettings) -> String {
    sampling
        .soft_shadow_rays
        .map_or("hard".to_string(), |n| n.to_string())
}

struct Sweep<'a> {
    /// The one world every render of the sweep reads.
    world: &'a World,
    options: &'a ConvergenceOptions,
    progress: &'a (dyn Fn(usize, usize) + Sync),
    done: usize,
    total: usize,
    threads: usize,
}

impl Sweep<'_> {
    fn render_once(&mut self, settings: &RenderSettings) -> Result<(Framebuffer, RenderStats), RenderError> {
        let options = RenderOptions {
            threads: self.options.threads,
            ..RenderOptions::default()
        };
        let result = render(self.world, settings, &options, &|| {})?;
        self.threads = result.1.threads;
        self.done += 1;
        (self.progress)(self.done, self.total);
        Ok(result)
    }

    /// Two seeds averaged into one reference.
    fn reference(
        &mut self,
        settings: &RenderSettings,
        name: &str,
        sampling: SamplingSettings,
    ) -> Result<(Framebuffer, ReferenceInfo), RenderError> {
        let (first, stats) =
            self.render_once(&settings.with_sampling(sampling, REFERENCE_SEED_OFFSETS[0]))?;
        let (second, _) = self.render_once(&settings.with_sampling(sampling, REFERENCE_SEED_OFFSETS[1]))?;
        let difference = compare(&first, &second, None).rmse;
        let mean = Framebuffer {
            width: first.width,
            height: first.height,
            pixels: first
                .pixels
                .iter()
                .zip(&second.pixels)
                .map(|(a, b)| (*a + *b) * 0.5)
                .collect(),
        };
        let info = ReferenceInfo {
            name: name.to_string(),
            sampling,
            seconds: stats.seconds,
            own_rmse: difference / 2.0,
        };
        Ok((mean, info))
    }

    /// Timed renders of one setting (the fastest kept), and its error
    /// against reference number `reference_index`.
    fn measure(
        &mut self,
        settings: &RenderSettings,
        method: &str,
        sampling: SamplingSettings,
        reference: &Framebuffer,
        reference_index: usize,
    ) -> Result<(SweepResult, Framebuffer), RenderError> {
        let variant = settings.with_sampling(sampling, 0);
        let (image, stats) = self.render_once(&variant)?;
        let mut times = vec![stats.seconds];
        for _ in 1..self.options.runs.max(3) {
            times.push(self.render_once(&variant)?.1.seconds);
        }
        let counts = stats.counts;
        let pixels = f64::from(image.width) * f64::from(image.height);
        let result = SweepResult {
            method: method.to_string(),
            sampling,
            reference: reference_index,
            rays_per_pixel: counts.total() as f64 / pixels,
            seconds: times.iter().copied().fold(f64::INFINITY, f64::min),
            metrics: compare(&image, reference, None),
            shadow_rays_per_query: if counts.light_queries > 0 {
                counts.shadow as f64 / counts.light_queries as f64
            } else {
                0.0
            },
            noise_estimate: match stats.noise {
                NoiseEstimate::Deterministic => None,
                estimate => Some(estimate.rms()),
            },
            mean_samples_per_pixel: stats.budget.mean_samples_per_pixel,
        };
        Ok((result, image))
    }
}

/// Runs the whole sweep. `progress(done, total)` is called after every
/// render.
pub fn run_convergence(
    world: &World,
    settings: &RenderSettings,
    scene_name: &str,
    options: &ConvergenceOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<ConvergenceReport, RenderError> {
    let runs = options.runs.max(3);
    let own = settings.sampling;
    let soft = settings.mode.shadow && own.soft_shadow_rays.is_some() && !world.lights.is_empty();
    let adaptive_lines = if soft && own.soft_shadow_rays.is_some_and(|n| n > ADAPTIVE_SHADOW_RAYS) {
        2
    } else {
        1
    };
    let aa_renders = 2
        + 2 * SWEPT_SAMPLES_PER_PIXEL.len() * runs
        + adaptive_lines * SWEPT_TARGET_NOISES.len() * runs
        + if soft { runs } else { 0 };
    let soft_renders = if soft {
        2 + 1 + 2 * SWEPT_SHADOW_RAYS.len() * runs
    } else {
        0
    };
    let mut sweep = Sweep {
        world,
        options,
        progress,
        done: 0,
        total: aa_renders + soft_renders,
        threads: 1,
    };
    let mut references = Vec::new();
    let mut results = Vec::new();
    let mut early_exit = Vec::new();

    let aa_reference_sampling = SamplingSettings {
        samples_per_pixel: options.reference_spp,
        sampler: SamplerKind::Stratified,
        soft_shadow_rays: own.soft_shadow_rays.map(|n| n.min(REFERENCE_SHADOW_RAYS_CAP)),
        early_exit: false,
        ..SamplingSettings::default()
    };
    let (aa_reference, info) = sweep.reference(settings, "anti-aliasing", aa_reference_sampling)?;
    references.push(info);
    for sampler in [SamplerKind::Stratified, SamplerKind::Sobol] {
        for spp in SWEPT_SAMPLES_PER_PIXEL {
            let sampling = SamplingSettings {
                samples_per_pixel: spp,
                sampler,
                ..own
            };
            let method = format!("AA {}", sampler.name());
            results.push(sweep.measure(settings, &method, sampling, &aa_reference, 0)?.0);
        }
    }

    // Adaptive lines, against the anti-aliasing reference: with the scene's
    // shadow rays and, in a soft-shadow scene, with few rays per sample.
    let mut adaptive_rays = vec![own.soft_shadow_rays];
    if adaptive_lines == 2 {
        adaptive_rays.push(Some(ADAPTIVE_SHADOW_RAYS));
    }
    let mut adaptive_results = Vec::new();
    for rays in adaptive_rays {
        for noise in SWEPT_TARGET_NOISES {
            let request = BudgetRequest {
                target_noise: Some(noise),
                min_samples_per_pixel: options.adaptive_min_spp,
                ..BudgetRequest::default()
            };
            let sampling = SamplingSettings {
                soft_shadow_rays: rays,
                replicates: 1,
                ..own
            }
            .with_budget(&request)
            .map_err(|error| RenderError::Budget(error.to_string()))?;
            let method = match rays {
                Some(n) if soft => format!("adaptive with {n} shadow rays"),
                _ => "adaptive".to_string(),
            };
            let (result, _) = sweep.measure(settings, &method, sampling, &aa_reference, 0)?;
            adaptive_results.push(result.clone());
            results.push(result);
        }
    }
    // The uniform settings adaptive sampling is set against: 64 stratified
    // spp and, in a soft-shadow scene, the scene's own sampling.
    let mut uniform_targets: Vec<SweepResult> = results
        .iter()
        .filter(|r| r.reference == 0 && r.sampling.sampler == SamplerKind::Stratified)
        .filter(|r| r.sampling.samples_per_pixel == *SWEPT_SAMPLES_PER_PIXEL.last().expect("levels"))
        .cloned()
        .collect();
    if soft {
        let (own_row, _) = sweep.measure(settings, "scene's own sampling", own, &aa_reference, 0)?;
        uniform_targets.push(own_row.clone());
        results.push(own_row);
    }
    let adaptive = uniform_targets
        .into_iter()
        .map(|uniform| AdaptiveComparison {
            adaptive: adaptive_results
                .iter()
                .filter(|a| a.metrics.rmse <= uniform.metrics.rmse)
                .min_by(|a, b| a.seconds.total_cmp(&b.seconds))
                .cloned(),
            uniform,
        })
        .collect();

    if soft {
        let shadow_reference_sampling = SamplingSettings {
            soft_shadow_rays: Some(50 * options.reference_spp / own.samples_per_pixel.max(1)),
            early_exit: false,
            ..own
        };
        let (shadow_reference, info) =
            sweep.reference(settings, "soft shadows", shadow_reference_sampling)?;
        references.push(info);
        let (hard, _) = sweep.render_once(&settings.with_sampling(
            SamplingSettings {
                soft_shadow_rays: None,
                ..own
            },
            0,
        ))?;
        // Penumbra: where the converged soft shadow differs from the hard one.
        let penumbra: Vec<bool> = shadow_reference
            .pixels
            .iter()
            .zip(&hard.pixels)
            .map(|(soft, hard)| (*soft - *hard).abs().max_element() > PENUMBRA_THRESHOLD)
            .collect();
        let mut images = Vec::new();
        for early in [true, false] {
            for rays in SWEPT_SHADOW_RAYS {
                let sampling = SamplingSettings {
                    soft_shadow_rays: Some(rays),
                    early_exit: early,
                    ..own
                };
                let method = format!("soft shadows (early exit {})", if early { "on" } else { "off" });
                let (result, image) = sweep.measure(settings, &method, sampling, &shadow_reference, 1)?;
                images.push((rays, early, image, result.clone()));
                results.push(result);
            }
        }
        for rays in SWEPT_SHADOW_RAYS.into_iter().filter(|&r| r > 15) {
            let find = |early: bool| {
                images
                    .iter()
                    .find(|(r, e, _, _)| *r == rays && *e == early)
                    .expect("rendered above")
            };
            let (with, without) = (find(true), find(false));
            let penumbra_pixels = penumbra.iter().filter(|p| **p).count();
            let max_difference = with
                .2
                .pixels
                .iter()
                .zip(&without.2.pixels)
                .zip(&penumbra)
                .filter(|(_, inside)| **inside)
                .map(|((a, b), _)| (*a - *b).abs().max_element())
                .fold(0.0, f64::max);
            early_exit.push(EarlyExitEffect {
                shadow_rays: rays,
                penumbra_pixels,
                mean_bias: mean_signed_difference(&with.2, &without.2, &penumbra),
                max_difference,
                mean_error_with: mean_signed_difference(&with.2, &shadow_reference, &penumbra),
                mean_error_without: mean_signed_difference(&without.2, &shadow_reference, &penumbra),
                seconds_with: with.3.seconds,
                seconds_without: without.3.seconds,
                rays_per_query_with: with.3.shadow_rays_per_query,
                rays_per_query_without: without.3.shadow_rays_per_query,
            });
        }
    }

    Ok(ConvergenceReport {
        scene_name: scene_name.to_string(),
        width: settings.camera.width,
        height: settings.camera.height,
        threads: sweep.threads,
        runs,
        references,
        results,
        early_exit,
        adaptive,
    })
}
