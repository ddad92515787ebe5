//! `render`: the report's mode flags (after `--enable`/`--disable`), the
//! sample counts they imply, and the bounce limit.

use super::{MAX_REFLECTION_DEPTH, MAX_SAMPLES_PER_PIXEL, SceneOverrides, Validator};
use crate::render::{MAX_REPLICATES, RenderMode, SamplingSettings};
use crate::sampling::SamplerKind;
use crate::scene::description::{DEFAULT_MODE, ModeFlag, RenderDescription, SamplerName};

/// The runtime sampler for the one the file names.
fn sampler_kind(name: SamplerName) -> SamplerKind {
    match name {
        SamplerName::Stratified => SamplerKind::Stratified,
        SamplerName::Sobol => SamplerKind::Sobol,
    }
}

impl Validator<'_> {
    pub(super) fn mode(
        &mut self,
        render: &RenderDescription,
        overrides: &SceneOverrides,
    ) -> (RenderMode, SamplingSettings, u32) {
        let mut flags: Vec<(ModeFlag, Option<usize>)> = match &render.mode {
            Some(mode) => mode.iter().enumerate().map(|(i, f)| (*f, Some(i))).collect(),
            None => DEFAULT_MODE.iter().map(|f| (*f, None)).collect(),
        };
        for flag in &overrides.enable {
            flags.push((*flag, None));
        }
        flags.retain(|(flag, _)| !overrides.disable.contains(flag));
        let mut mode = RenderMode::default();
        let mut sampling = SamplingSettings {
            sampler: overrides.sampler.unwrap_or(sampler_kind(render.sampler)),
            early_exit: overrides.early_exit.unwrap_or(render.early_exit),
            ..SamplingSettings::default()
        };
        let mut antialiasing: Option<ModeFlag> = None;
        let mut soft_shadow: Option<ModeFlag> = None;
        // A flag's element path, made only when a finding needs it.
        let path_of = |index: &Option<usize>| match index {
            Some(i) => format!("render.mode[{i}]"),
            None => "render.mode".to_string(),
        };
        for (flag, index) in &flags {
            match flag {
                ModeFlag::FullPhong => mode.full_phong = true,
                ModeFlag::Shadow => mode.shadow = true,
                ModeFlag::Reflection => mode.reflection = true,
                ModeFlag::Refraction => mode.refraction = true,
                ModeFlag::Multithread => mode.multithread = true,
                ModeFlag::SSAA4 | ModeFlag::SSAA16 | ModeFlag::SSAA36 | ModeFlag::SSAA64 => {
                    match antialiasing {
                        Some(previous) if previous != *flag => self.error(
                            &path_of(index),
                            format!("{flag} conflicts with {previous}; keep one anti-aliasing flag"),
                        ),
                        _ => {
                            antialiasing = Some(*flag);
                            sampling.samples_per_pixel = flag.samples_per_pixel().unwrap_or(1);
                        }
                    }
                }
                ModeFlag::SoftShadowLow | ModeFlag::SoftShadowHigh | ModeFlag::SoftShadowExtreme => {
                    match soft_shadow {
                        Some(previous) if previous != *flag => self.error(
                            &path_of(index),
                            format!("{flag} conflicts with {previous}; keep one soft-shadow flag"),
                        ),
                        _ => {
                            soft_shadow = Some(*flag);
                            sampling.soft_shadow_rays = flag.soft_shadow_rays();
                        }
                    }
                }
            }
        }
        if sampling.soft_shadow_rays.is_some() && !mode.shadow {
            let path = flags
                .iter()
                .find(|(flag, _)| flag.soft_shadow_rays().is_some())
                .map_or("render.mode".to_string(), |(_, index)| path_of(index));
            self.error(
                &path,
                "soft shadows need the Shadow flag; add Shadow to render.mode",
            );
        }
        if let Some(spp) = overrides.samples_per_pixel {
            if spp == 0 || spp > MAX_SAMPLES_PER_PIXEL {
                self.error(
                    "render.mode",
                    format!("samples per pixel must be between 1 and {MAX_SAMPLES_PER_PIXEL}, got {spp} (from --spp)"),
                );
            }
            sampling.samples_per_pixel = spp;
        }
        let replicates = overrides.replicates.unwrap_or(render.replicates);
        let from = if overrides.replicates.is_some() {
            " (from --replicates)"
        } else {
            ""
        };
        let spp = sampling.samples_per_pixel;
        if replicates == 0 || replicates > MAX_REPLICATES {
            self.error(
                "render.replicates",
                format!("must be between 1 and {MAX_REPLICATES}, got {replicates}{from}"),
            );
        } else if !spp.is_multiple_of(replicates) && spp != 1 {
            self.error(
                "render.replicates",
                format!(
                    "{replicates} replicates{from} need a sample count divisible by {replicates} (or 1: each replicate is then the pixel centre with its own shadow rays), got {spp} spp; give --spp {}",
                    spp.div_ceil(replicates) * replicates
                ),
            );
        } else {
            sampling.replicates = replicates;
        }
        let depth = overrides.reflection_depth.unwrap_or(render.reflection_depth);
        if depth > MAX_REFLECTION_DEPTH {
            self.error(
                "render.reflection_depth",
                format!("must be at most {MAX_REFLECTION_DEPTH}, got {depth}"),
            );
        }
        (mode, sampling, depth)
    }
}
