//! Supersampling and soft shadows: deterministic, unbiased where they should
//! be, and biased by the early exit exactly as the closed form says.

mod common;

use common::{load, render_with_threads, scenes_dir};
use rtx::analysis::metrics::compare;
use rtx::integrator::visibility::{early_exit_bias, estimate_visibility};
use rtx::render::{NoiseEstimate, PixelRect, RenderOptions, render};
use rtx::sampling::{SampleKey, SamplerKind};
use rtx::scene::{LoadedScene, SceneOverrides, load_scene_file};

fn soft_scene(width: u32, height: u32) -> LoadedScene {
    let overrides = SceneOverrides {
        width: Some(width),
        height: Some(height),
        ..SceneOverrides::default()
    };
    load_scene_file(&scenes_dir().join("soft_shadow.ron"), &overrides).expect("loads")
}

#[test]
fn supersampled_soft_shadows_are_identical_for_any_thread_count_and_crop() {
    let mut scene = soft_scene(64, 48);
    scene.settings.sampling.samples_per_pixel = 4;
    for sampler in [SamplerKind::Stratified, SamplerKind::Sobol] {
        scene.settings.sampling.sampler = sampler;
        let (one, _) = render_with_threads(&scene, 1);
        let (two, _) = render_with_threads(&scene, 2);
        assert_eq!(one.pixels, two.pixels, "{sampler:?}: 1 vs 2 threads");
        let crop = PixelRect {
            x: 17,
            y: 9,
            width: 23,
            height: 31,
        };
        let options = RenderOptions {
            threads: Some(2),
            crop: Some(crop),
            ..RenderOptions::default()
        };
        let (part, _) = render(&scene.world, &scene.settings, &options, &|| {}).expect("render crop");
        for y in 0..crop.height {
            for x in 0..crop.width {
                assert_eq!(
                    part.pixel(x, y),
                    one.pixel(crop.x + x, crop.y + y),
                    "{sampler:?} ({x}, {y})"
                );
            }
        }
    }
}

#[test]
fn crop_outside_the_image_is_an_error() {
    let scene = soft_scene(16, 16);
    let options = RenderOptions {
        threads: Some(1),
        crop: Some(PixelRect {
            x: 10,
            y: 0,
            width: 10,
            height: 4,
        }),
        ..RenderOptions::default()
    };
    assert!(render(&scene.world, &scene.settings, &options, &|| {}).is_err());
}

#[test]
fn light_of_radius_zero_gives_exactly_the_hard_shadow() {
    let mut scene = soft_scene(48, 32);
    for light in &mut scene.world.lights {
        light.radius = 0.0;
    }
    scene.settings.sampling.soft_shadow_rays = None;
    let (hard, _) = render_with_threads(&scene, 2);
    for rays in [10, 50, 500] {
        for early_exit in [true, false] {
            scene.settings.sampling.soft_shadow_rays = Some(rays);
            scene.settings.sampling.early_exit = early_exit;
            let (soft, _) = render_with_threads(&scene, 2);
            assert_eq!(soft.pixels, hard.pixels, "{rays} rays, early exit {early_exit}");
        }
    }
}

#[test]
fn early_exit_changes_only_penumbra_pixels() {
    let mut scene = soft_scene(64, 48);
    scene.settings.sampling.soft_shadow_rays = None;
    let (hard, _) = render_with_threads(&scene, 2);
    scene.settings.sampling.soft_shadow_rays = Some(50);
    scene.settings.sampling.early_exit = false;
    let (without, stats_without) = render_with_threads(&scene, 2);
    scene.settings.sampling.early_exit = true;
    let (with, stats_with) = render_with_threads(&scene, 2);
    let mut outside = 0;
    for ((h, off), on) in hard.pixels.iter().zip(&without.pixels).zip(&with.pixels) {
        if h == off {
            // Fully lit or fully dark: bit-identical with the early exit.
            assert_eq!(on, off);
            outside += 1;
        }
    }
    assert!(
        outside > hard.pixels.len() / 2,
        "most pixels lie outside the penumbra"
    );
    assert!(
        with.pixels != without.pixels,
        "the early exit does change the penumbra"
    );
    assert!(
        stats_with.counts.shadow * 2 < stats_without.counts.shadow,
        "and saves rays"
    );
}

/// The early exit on independent rays that see the light with probability
/// `v`: the mean of many estimates minus `v` must match the closed form.
/// Tolerance: 5 standard errors of the mean, from the sample variance, so
/// the check fails by chance with probability below 1e-6 per case.
#[test]
fn early_exit_bias_matches_the_closed_form_for_independent_rays() {
    for (rays, trials) in [(50u32, 200_000u32), (500, 40_000)] {
        for v in [0.1, 0.5, 0.8, 15.0 / 16.0, 0.99] {
            let (mut sum, mut sum_squares) = (0.0, 0.0);
            for trial in 0..trials {
                let key = SampleKey::new(2026, rays, (v * 1e6) as u32, trial);
                let estimate = estimate_visibility(rays, true, |i| key.uniform(i) >= v);
                sum += estimate.fraction;
                sum_squares += estimate.fraction * estimate.fraction;
            }
            let n = f64::from(trials);
            let mean = sum / n;
            let variance = (sum_squares / n - mean * mean).max(0.0);
            let standard_error = (variance / n).sqrt();
            let measured_bias = mean - v;
            let expected = early_exit_bias(v, rays);
            assert!(
                (measured_bias - expected).abs() <= 5.0 * standard_error + 1e-12,
                "N={rays} V={v}: measured {measured_bias:.5}, closed form {expected:.5}, SE {standard_error:.5}"
            );
        }
    }
}

#[test]
fn error_falls_as_samples_per_pixel_grow() {
    let overrides = SceneOverrides {
        width: Some(80),
        height: Some(60),
        ..SceneOverrides::default()
    };
    let mut scene = load_scene_file(&scenes_dir().join("antialiasing.ron"), &overrides).expect("loads");
    scene.settings.sampling.samples_per_pixel = 256;
    let (reference, _) = render_with_threads(&scene, 2);
    let mut previous = f64::INFINITY;
    for spp in [1, 4, 16, 64] {
        scene.settings.sampling.samples_per_pixel = spp;
        let (image, _) = render_with_threads(&scene, 2);
        let rmse = compare(&image, &reference, None).rmse;
        // Each 4x step should cut the error by well over the noise; edge
        // error falls about as spp^-0.75 for strata, so demand 25%.
        assert!(rmse < 0.75 * previous, "{spp} spp: RMSE {rmse} vs {previous}");
        previous = rmse;
    }
}

#[test]
fn noise_estimate_is_reported_with_two_or_more_samples_and_falls_with_more() {
    let mut scene = soft_scene(48, 32);
    scene.settings.sampling.early_exit = false;
    let (_, single) = render_with_threads(&scene, 1);
    let NoiseEstimate::ShadowRayVariance(single) = single.noise else {
        panic!(
            "one sample with soft shadows estimates from the shadow rays: {:?}",
            single.noise
        );
    };
    assert!(single > 0.0);
    scene.settings.sampling.samples_per_pixel = 4;
    let (_, four) = render_with_threads(&scene, 1);
    scene.settings.sampling.samples_per_pixel = 16;
    let (_, sixteen) = render_with_threads(&scene, 1);
    let (NoiseEstimate::SampleVariance(four), NoiseEstimate::SampleVariance(sixteen)) =
        (four.noise, sixteen.noise)
    else {
        panic!("two or more samples estimate from their variance");
    };
    assert!(four > 0.0 && sixteen > 0.0);
    // Standard error scales as 1/sqrt(spp): about half, allow 0.35..0.65.
    let ratio = sixteen / four;
    assert!(ratio > 0.35 && ratio < 0.65, "ratio {ratio}");
}

#[test]
fn soft_shadow_rays_per_point_follow_the_level() {
    let mut scene = load(
        "(camera: (eye: (0, 3, 5), width: 16, height: 16),
          render: (mode: [Shadow, SoftShadowExtreme], early_exit: false),
          lights: [Point(position: (0, 5, 0))], objects: [Plane()])",
    );
    let (_, stats) = render_with_threads(&scene, 1);
    assert_eq!(stats.counts.shadow, 500 * stats.counts.light_queries);
    scene.settings.sampling.early_exit = true;
    let (_, stats) = render_with_threads(&scene, 1);
    // A bare floor under one light: every query is fully lit, 15 rays each.
    assert_eq!(stats.counts.shadow, 15 * stats.counts.light_queries);
}

/// At one sample per pixel the soft-shadow noise comes from the binomial
/// variance of each visibility estimate. Treating stratified rays as
/// independent overestimates their variance, so the estimate must bound the
/// measured error from above, and not by more than a small factor.
#[test]
fn single_sample_shadow_noise_estimate_bounds_the_measured_error() {
    let mut scene = soft_scene(96, 64);
    scene.settings.sampling.early_exit = false;
    scene.settings.sampling.soft_shadow_rays = Some(4000);
    let (reference, _) = render_with_threads(&scene, 2);
    for rays in [10, 50] {
        scene.settings.sampling.soft_shadow_rays = Some(rays);
        let (image, stats) = render_with_threads(&scene, 2);
        let NoiseEstimate::ShadowRayVariance(estimate) = stats.noise else {
            panic!("{:?}", stats.noise);
        };
        let measured = compare(&image, &reference, None).rmse;
        assert!(
            estimate >= measured,
            "{rays} rays: estimate {estimate} < measured {measured}"
        );
        assert!(
            estimate <= 4.0 * measured,
            "{rays} rays: estimate {estimate} > 4x measured {measured}"
        );
    }
}
