//! The pixel loop built twice: for baseline x86-64 and for CPUs with AVX2
//! and FMA, picked at run time.
//!
//! The default build must run on any x86-64 machine (the nodes a tile job
//! lands on included), so nothing in the committed configuration asks for
//! CPU features. Instead the whole computation of a row's pixels (camera
//! rays, the tracer's work list, shading, soft-shadow estimates, the
//! accelerators and shape tests) is inlined into one function compiled
//! with `#[target_feature(enable = "avx2,fma")]`, and renders call it when
//! the CPU has both features. Only code inlined into that function is
//! compiled for them, which is why the tracer's hot functions are
//! `#[inline(always)]` along the whole chain from
//! [`super::unfolded_row_estimates`] down to the shape tests.
//!
//! The images are the same bits either way: Rust never contracts a
//! multiply and an add into a fused one on its own, so the features change
//! the instructions (three-operand VEX forms, `fma` for the explicit
//! `mul_add`s, which round once on either path) but not one result.
//! `avx2_build_gives_the_same_pixels_as_the_baseline_build` checks it on
//! every kind of shading.
//!
//! `RTX_BASELINE_CPU=1` in the environment makes a render take the
//! baseline build on any CPU (to compare the two; docs/performance.md);
//! the decision is [`crate::cpu_features::has_avx2_and_fma`].

use super::{PixelEstimate, RowStats, unfolded_row_estimates};
use crate::integrator::{NoObserver, TraceScratch};
use crate::render::RenderSettings;
use crate::world::World;

/// [`unfolded_row_estimates`] compiled for AVX2 and FMA: the estimates of
/// the pixels `first`, one to its right and on, one per entry of
/// `estimates`. Callers must have checked that the CPU has both
/// ([`crate::cpu_features::has_avx2_and_fma`]).
#[target_feature(enable = "avx2,fma")]
pub fn row_estimates_avx2_fma(
    world: &World,
    settings: &RenderSettings,
    first: (u32, u32),
    estimates: &mut [PixelEstimate],
    scratch: &mut TraceScratch,
    stats: &mut RowStats,
) {
    unfolded_row_estimates(world, settings, first, estimates, scratch, stats, &mut NoObserver)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{SceneOverrides, load_scene_file};

    /// Every pixel of scenes that use each part of the tracer (glass and
    /// water with footprint-filtered textures, soft shadows, the capped
    /// hyperboloid under a transform, a mesh, a BVH of many spheres) is
    /// the same bits from both builds.
    #[test]
    fn avx2_build_gives_the_same_pixels_as_the_baseline_build() {
        if !(std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")) {
            eprintln!("this CPU has no AVX2 and FMA: only the baseline build runs here");
            return;
        }
        let scenes = env!("CARGO_MANIFEST_DIR").to_string() + "/scenes/";
        let overrides = SceneOverrides {
            width: Some(48),
            height: Some(36),
            ..SceneOverrides::default()
        };
        let mut compared = 0;
        for name in [
            "refract_02_glass",
            "refract_01_water",
            "hyperboloid_02",
            "shadow_soft_01_low",
            "mesh_glass",
            "texture_galaxy",
            "reflect_02",
        ] {
            let path = std::path::PathBuf::from(format!("{scenes}{name}.ron"));
            let loaded = load_scene_file(&path, &overrides).unwrap_or_else(|e| panic!("{name}: {e}"));
            let (world, settings) = (&loaded.world, &loaded.settings);
            let mut scratch = TraceScratch::default();
            let (mut baseline_stats, mut avx2_stats) = (RowStats::default(), RowStats::default());
            let width = settings.camera.width as usize;
            let mut avx2 = vec![PixelEstimate::default(); width];
            for y in 0..settings.camera.height {
                // SAFETY: the features were detected above.
                unsafe {
                    row_estimates_avx2_fma(world, settings, (0, y), &mut avx2, &mut scratch, &mut avx2_stats)
                };
                for (x, avx2) in (0..).zip(&avx2) {
                    let baseline = super::super::unfolded_pixel_estimate(
                        world,
                        settings,
                        x,
                        y,
                        &mut scratch,
                        &mut baseline_stats,
                        &mut NoObserver,
                    );
                    assert_eq!(baseline, *avx2, "{name} pixel ({x}, {y})");
                    compared += 1;
                }
            }
            assert_eq!(baseline_stats.counts, avx2_stats.counts, "{name}: rays cast");
        }
        assert_eq!(compared, 7 * 48 * 36);
    }
}
