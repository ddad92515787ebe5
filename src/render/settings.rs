//! What one render of a world asks for: the view, the features, the sample
//! counts and the seed. Cheap to copy, so a sweep or a tile plan makes a
//! variant per render while the [`crate::world::World`] stays shared.

use crate::camera::Camera;
use crate::sampling::SamplerKind;

/// The features a render uses: the report's mode flags after overrides.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderMode {
    /// Specular highlights (without it: ambient and diffuse only).
    pub full_phong: bool,
    pub shadow: bool,
    pub reflection: bool,
    pub refraction: bool,
    pub multithread: bool,
}

/// How many rays sample each pixel and each light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplingSettings {
    /// Camera rays per pixel (1: through the centre, no anti-aliasing);
    /// with an adaptive [`SampleBudget`], the most any pixel may take.
    pub samples_per_pixel: u32,
    /// Independent sample sets per pixel (1: one stratified set). With two
    /// or more, each pixel's samples are this many independently
    /// randomised sets of `samples_per_pixel / replicates` points, and the
    /// noise estimate is the spread of their means: unbiased, where one
    /// stratified set only gives an upper bound. At one sample per pixel
    /// each replicate is the pixel-centre sample with its own soft-shadow
    /// rays (so the pixel takes `replicates` camera rays).
    pub replicates: u32,
    /// When a pixel stops taking samples.
    pub budget: SampleBudget,
    pub sampler: SamplerKind,
    /// Shadow rays per shading point and light; `None` for hard shadows.
    pub soft_shadow_rays: Option<u32>,
    /// The report's early exit for soft shadows.
    pub early_exit: bool,
}

impl Default for SamplingSettings {
    fn default() -> Self {
        SamplingSettings {
            samples_per_pixel: 1,
            replicates: 1,
            budget: SampleBudget::Fixed,
            sampler: SamplerKind::Stratified,
            soft_shadow_rays: None,
            early_exit: true,
        }
    }
}

/// When a pixel stops sampling. The adaptive budgets need
/// [`SamplingSettings::replicates`] of at least
/// [`MIN_ADAPTIVE_REPLICATES`] and take samples in passes that double every
/// replicate (`replicates x 1, 2, 4, ...` samples), so every stopping
/// point is a union of complete Sobol nets.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum SampleBudget {
    /// Every pixel takes `samples_per_pixel` samples.
    #[default]
    Fixed,
    /// Each pixel stops once its estimated standard error (linear units,
    /// RMS over the three channels) is at most `noise`, after at least
    /// `min_samples_per_pixel` samples and at most `samples_per_pixel`.
    TargetNoise { noise: f64, min_samples_per_pixel: u32 },
    /// Passes over the whole image while the next pass is predicted to
    /// end within `seconds`; the image is the last complete pass.
    TimeBudget { seconds: f64 },
}

/// Fewest replicates the adaptive budgets accept: a pixel's error estimate
/// then has at least 7 degrees of freedom, so a pixel rarely stops on a
/// lucky estimate.
pub const MIN_ADAPTIVE_REPLICATES: u32 = 8;
/// Most replicates per pixel.
pub const MAX_REPLICATES: u32 = 64;

/// What a user asks of an adaptive render (`--target-noise`,
/// `--time-budget`, `--min-spp`, `--max-spp`), before it is checked.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BudgetRequest {
    pub target_noise: Option<f64>,
    pub time_budget_seconds: Option<f64>,
    pub min_samples_per_pixel: Option<u32>,
    pub max_samples_per_pixel: Option<u32>,
}

/// Why an adaptive budget cannot be used; each message says what to give.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum BudgetError {
    #[error(
        "--target-noise must be a positive number (linear units: 0.004 is about one 8-bit step in mid-grey), got {0}"
    )]
    TargetNoise(f64),
    #[error("--time-budget must be a positive number of seconds, got {0}")]
    TimeBudget(f64),
    #[error("give --target-noise or --time-budget, not both")]
    Both,
    #[error("--min-spp and --max-spp apply to --target-noise or --time-budget; give one of those")]
    CountsWithoutBudget,
    #[error("--time-budget starts at {replicates} spp and doubles; --min-spp applies to --target-noise only")]
    MinimumWithTimeBudget { replicates: u32 },
    #[error(
        "adaptive sampling needs at least {MIN_ADAPTIVE_REPLICATES} replicates per pixel (its error estimate per pixel), got {0}; leave --replicates out or give {MIN_ADAPTIVE_REPLICATES} or more"
    )]
    TooFewReplicates(u32),
    #[error(
        "{option} must be {replicates} times a power of two ({replicates}, {}, {}, ... up to {MAX_ADAPTIVE_SAMPLES_PER_PIXEL}): passes double every replicate; got {value}",
        2 * replicates, 4 * replicates
    )]
    NotAPassCount {
        option: &'static str,
        replicates: u32,
        value: u32,
    },
    #[error("--min-spp {min} is above --max-spp {max}")]
    MinimumAboveMaximum { min: u32, max: u32 },
}

/// Most samples per pixel an adaptive render may take.
pub const MAX_ADAPTIVE_SAMPLES_PER_PIXEL: u32 = 4096;

impl SamplingSettings {
    /// These settings with the budget `request` asks for, checked. With
    /// neither a noise target nor a time budget they are returned as they
    /// are. An adaptive budget switches to [`MIN_ADAPTIVE_REPLICATES`]
    /// Sobol replicates (unless more replicates were asked for): Sobol
    /// prefixes are the one pattern that extends pass by pass.
    pub fn with_budget(self, request: &BudgetRequest) -> Result<SamplingSettings, BudgetError> {
        let budget = match (request.target_noise, request.time_budget_seconds) {
            (Some(_), Some(_)) => return Err(BudgetError::Both),
            (None, None) => {
                if request.min_samples_per_pixel.is_some() || request.max_samples_per_pixel.is_some() {
                    return Err(BudgetError::CountsWithoutBudget);
                }
                return Ok(self);
            }
            (Some(noise), None) => {
                if !(noise.is_finite() && noise > 0.0) {
                    return Err(BudgetError::TargetNoise(noise));
                }
                SampleBudget::TargetNoise {
                    noise,
                    min_samples_per_pixel: 0,
                }
            }
            (None, Some(seconds)) => {
                if !(seconds.is_finite() && seconds > 0.0) {
                    return Err(BudgetError::TimeBudget(seconds));
                }
                SampleBudget::TimeBudget { seconds }
            }
        };
        let replicates = match self.replicates {
            1 => MIN_ADAPTIVE_REPLICATES,
            r if r < MIN_ADAPTIVE_REPLICATES => return Err(BudgetError::TooFewReplicates(r)),
            r => r,
        };
        let check = |option: &'static str, value: u32| {
            let per_replicate = value / replicates;
            if value.is_multiple_of(replicates)
                && per_replicate.is_power_of_two()
                && value <= MAX_ADAPTIVE_SAMPLES_PER_PIXEL
            {
                Ok(value)
            } else {
                Err(BudgetError::NotAPassCount {
                    option,
                    replicates,
                    value,
                })
            }
        };
        let max = check(
            "--max-spp",
            request
                .max_samples_per_pixel
                .unwrap_or((128 * replicates).min(MAX_ADAPTIVE_SAMPLES_PER_PIXEL)),
        )?;
        let budget = match budget {
            SampleBudget::TargetNoise { noise, .. } => {
                let min = check(
                    "--min-spp",
                    request.min_samples_per_pixel.unwrap_or((2 * replicates).min(max)),
                )?;
                if min > max {
                    return Err(BudgetError::MinimumAboveMaximum { min, max });
                }
                SampleBudget::TargetNoise {
                    noise,
                    min_samples_per_pixel: min,
                }
            }
            other => {
                if request.min_samples_per_pixel.is_some() {
                    return Err(BudgetError::MinimumWithTimeBudget { replicates });
                }
                other
            }
        };
        Ok(SamplingSettings {
            samples_per_pixel: max,
            replicates,
            budget,
            sampler: SamplerKind::Sobol,
            ..self
        })
    }
}

/// Everything about a render that is not the world itself.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// The view, including the image size.
    pub camera: Camera,
    pub mode: RenderMode,
    pub sampling: SamplingSettings,
    /// Most reflection/refraction bounces after the camera ray.
    pub reflection_depth: u32,
    /// Root of every random decision.
    pub seed: u64,
}

impl RenderSettings {
    /// A copy with other sampling settings and the seed moved by `seed_offset`.
    pub fn with_sampling(&self, sampling: SamplingSettings, seed_offset: u64) -> RenderSettings {
        RenderSettings {
            sampling,
            seed: self.seed.wrapping_add(seed_offset),
            ..self.clone()
        }
    }
}
