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
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplingSettings {
    /// Camera rays per pixel (1: through the centre, no anti-aliasing).
    pub samples_per_pixel: u32,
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
            sampler: SamplerKind::Stratified,
            soft_shadow_rays: None,
            early_exit: true,
        }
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
