//! How far a render's own noise estimate is from its true error.
//!
//! The true error is measured against a reference made of two renders with
//! seeds of their own, each with `reference_factor` times the samples
//! (and, with soft shadows, the early exit off, so the exit's bias counts
//! as error). The mean of the two is the reference; half the mean squared
//! difference between them is the variance it still has, and it is taken
//! off the measured mean squared error, because `E[(image - reference)^2]`
//! is the image's squared error plus the reference's variance. Values are
//! compared unclamped, in linear units, as the estimate is made.

use crate::film::Framebuffer;
use crate::render::{RenderError, RenderOptions, RenderSettings, SampleBudget, SamplingSettings, render};
use crate::world::World;

/// Seed offsets of the two reference renders (the measured render uses 0).
const REFERENCE_SEED_OFFSETS: [u64; 2] = [0x00e5_7001, 0x00e5_7002];

/// One render's estimate set against its measured error.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimatorCheck {
    /// The render's own RMS noise estimate.
    pub estimate: f64,
    /// Its RMSE against the reference, less the reference's own variance.
    pub true_rmse: f64,
    /// The reference's remaining RMSE.
    pub reference_rmse: f64,
    /// Seconds of the measured render.
    pub seconds: f64,
}

impl EstimatorCheck {
    /// `estimate / true_rmse` (1 is a perfect estimate).
    pub fn ratio(&self) -> f64 {
        self.estimate / self.true_rmse
    }
}

/// Mean over pixels and channels of the squared difference.
fn mean_squared_difference(a: &Framebuffer, b: &Framebuffer) -> f64 {
    let sum: f64 = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(a, b)| (*a - *b).length_squared())
        .sum();
    sum / (3.0 * a.pixels.len() as f64)
}

/// The reference sampling for `sampling`: `factor` times the samples (at
/// one sample per pixel, still the pixel centre), one stratified set, the
/// early exit off.
fn reference_sampling(sampling: &SamplingSettings, factor: u32) -> SamplingSettings {
    let centre_only = sampling.samples_per_pixel == 1;
    let (samples_per_pixel, soft_shadow_rays) = if centre_only {
        (1, sampling.soft_shadow_rays.map(|n| n.saturating_mul(factor)))
    } else {
        (
            (sampling.samples_per_pixel * factor).min(crate::scene::validate::MAX_SAMPLES_PER_PIXEL),
            sampling.soft_shadow_rays,
        )
    };
    SamplingSettings {
        samples_per_pixel,
        soft_shadow_rays,
        replicates: 1,
        budget: SampleBudget::Fixed,
        early_exit: false,
        ..*sampling
    }
}

/// Renders `settings` once and its reference twice, and sets the render's
/// noise estimate against its true error.
pub fn check_noise_estimate(
    world: &World,
    settings: &RenderSettings,
    reference_factor: u32,
    threads: Option<usize>,
) -> Result<EstimatorCheck, RenderError> {
    let options = RenderOptions {
        threads,
        ..RenderOptions::default()
    };
    let (image, stats) = render(world, settings, &options, &|| {})?;
    let reference_sampling = reference_sampling(&settings.sampling, reference_factor);
    let mut references = Vec::new();
    for offset in REFERENCE_SEED_OFFSETS {
        let reference_settings = settings.with_sampling(reference_sampling, offset);
        references.push(render(world, &reference_settings, &options, &|| {})?.0);
    }
    let reference_variance = mean_squared_difference(&references[0], &references[1]) / 4.0;
    let reference = Framebuffer {
        width: image.width,
        height: image.height,
        pixels: references[0]
            .pixels
            .iter()
            .zip(&references[1].pixels)
            .map(|(a, b)| (*a + *b) * 0.5)
            .collect(),
    };
    let measured = mean_squared_difference(&image, &reference);
    Ok(EstimatorCheck {
        estimate: stats.noise.rms(),
        true_rmse: (measured - reference_variance).max(0.0).sqrt(),
        reference_rmse: reference_variance.sqrt(),
        seconds: stats.seconds,
    })
}
