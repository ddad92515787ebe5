//! Replicates, noise targets and time budgets: the error estimate is
//! honest, a noise target is met where the estimate says so, and adaptive
//! images are as deterministic as uniform ones.

mod common;

use common::{output_text, path_str, run_rtx, scenes_dir, scratch_dir};
use rtx::analysis::convergence::check_noise_estimate;
use rtx::film::Framebuffer;
use rtx::render::settings::{BudgetError, BudgetRequest};
use rtx::render::{PixelRect, RenderOptions, Rendered, render, render_image};
use rtx::scene::{LoadedScene, SceneOverrides, load_scene_file};

fn scene(name: &str, width: u32, height: u32, overrides: SceneOverrides) -> LoadedScene {
    let overrides = SceneOverrides {
        width: Some(width),
        height: Some(height),
        ..overrides
    };
    load_scene_file(&scenes_dir().join(name), &overrides).expect("scene loads")
}

fn with_budget(mut loaded: LoadedScene, request: BudgetRequest) -> LoadedScene {
    loaded.settings.sampling = loaded
        .settings
        .sampling
        .with_budget(&request)
        .expect("a valid budget");
    loaded
}

fn render_full(loaded: &LoadedScene, threads: usize, crop: Option<PixelRect>) -> Rendered {
    let options = RenderOptions {
        threads: Some(threads),
        crop,
        pixel_maps: true,
    };
    let never = std::sync::atomic::AtomicBool::new(false);
    render_image(&loaded.world, &loaded.settings, &options, &|| {}, &never)
        .expect("renders")
        .expect("not cancelled")
}

/// The bound `docs/convergence.md` states for the replicate estimate.
const ESTIMATE_BOUND: f64 = 1.5;

#[test]
fn replicate_estimate_stays_within_its_bound_of_the_true_error() {
    // Edges (16 spp), and soft shadows at one sample with the early exit
    // on, whose exits the one-set estimate reports as noise-free.
    let cases = [
        ("antialiasing.ron", Some(16)),
        ("soft_shadow.ron", None),
        ("shadow_soft_01_low.ron", None),
        ("soft_shadow.ron", Some(8)),
    ];
    for (name, spp) in cases {
        let loaded = scene(
            name,
            64,
            48,
            SceneOverrides {
                samples_per_pixel: spp,
                replicates: Some(4),
                ..SceneOverrides::default()
            },
        );
        let check = check_noise_estimate(&loaded.world, &loaded.settings, 16, Some(2)).expect("renders");
        let ratio = check.ratio();
        eprintln!("{name} at {spp:?} spp: ratio {ratio:.3}");
        assert!(
            (1.0 / ESTIMATE_BOUND..=ESTIMATE_BOUND).contains(&ratio),
            "{name} at {spp:?} spp: estimate {:.3e}, true RMSE {:.3e}, ratio {ratio:.3}",
            check.estimate,
            check.true_rmse
        );
    }
}

#[test]
fn one_set_estimate_is_an_upper_bound_as_the_summary_line_says() {
    let loaded = scene("antialiasing.ron", 64, 48, SceneOverrides::default());
    let check = check_noise_estimate(&loaded.world, &loaded.settings, 16, Some(2)).expect("renders");
    assert!(check.ratio() > 1.2, "ratio {:.3}", check.ratio());
}

/// How far above the target the true RMS error of the pixels that met it
/// may be: a pixel stops on its own estimate, which has 7 degrees of
/// freedom, so some stop on a low draw (docs/convergence.md measures this).
const TARGET_TOLERANCE: f64 = 1.25;

#[test]
fn pixels_that_meet_the_noise_target_have_that_error_against_a_reference() {
    for (name, target) in [("antialiasing.ron", 0.01), ("soft_shadow.ron", 0.004)] {
        let adaptive = with_budget(
            scene(name, 64, 48, SceneOverrides::default()),
            BudgetRequest {
                target_noise: Some(target),
                ..BudgetRequest::default()
            },
        );
        let rendered = render_full(&adaptive, 2, None);
        let maps = rendered.maps.as_ref().expect("maps were asked for");
        // Reference: 2048 stratified samples, early exit off.
        let mut reference = scene(
            name,
            64,
            48,
            SceneOverrides {
                samples_per_pixel: Some(2048),
                seed: Some(99),
                ..SceneOverrides::default()
            },
        );
        reference.settings.sampling.early_exit = false;
        let (reference, _) = render(
            &reference.world,
            &reference.settings,
            &RenderOptions::default(),
            &|| {},
        )
        .expect("renders");
        // All pixels that met the target, and the ones that met it only
        // just (estimate above half the target), where stopping on a low
        // estimate would show.
        let (mut squared, mut count) = ([0.0; 2], [0usize; 2]);
        for ((pixel, truth), estimate) in rendered
            .film
            .pixels
            .iter()
            .zip(&reference.pixels)
            .zip(&maps.standard_error)
        {
            let estimate = f64::from(*estimate);
            let error = (*pixel - *truth).length_squared() / 3.0;
            if estimate <= target {
                squared[0] += error;
                count[0] += 1;
                if estimate > 0.5 * target {
                    squared[1] += error;
                    count[1] += 1;
                }
            }
        }
        assert!(
            count[0] > 1000 && count[1] > 50,
            "{name}: too few pixels met the target: {count:?}"
        );
        for (group, (squared, count)) in ["all", "just"].iter().zip(squared.iter().zip(count)) {
            let rms = (squared / count as f64).sqrt();
            eprintln!("{name}: {count} pixels met {target} ({group}), RMS error {rms:.4e}");
            assert!(
                rms <= target * TARGET_TOLERANCE,
                "{name}: the {count} pixels that met {target} ({group}) have RMS error {rms:.4e}"
            );
        }
        // And the adaptive render spent fewer samples than the cap.
        assert!(
            rendered.stats.budget.mean_samples_per_pixel
                < 0.5 * f64::from(adaptive.settings.sampling.samples_per_pixel)
        );
    }
}

#[test]
fn adaptive_images_are_identical_for_any_thread_count_and_crop() {
    let adaptive = with_budget(
        scene("soft_shadow.ron", 48, 32, SceneOverrides::default()),
        BudgetRequest {
            target_noise: Some(0.003),
            ..BudgetRequest::default()
        },
    );
    let one = render_full(&adaptive, 1, None);
    let three = render_full(&adaptive, 3, None);
    assert_eq!(one.film.pixels, three.film.pixels);
    assert_eq!(one.maps, three.maps);
    let crop = PixelRect {
        x: 11,
        y: 5,
        width: 17,
        height: 19,
    };
    let part = render_full(&adaptive, 2, Some(crop));
    for y in 0..crop.height {
        for x in 0..crop.width {
            assert_eq!(
                part.film.pixel(x, y),
                one.film.pixel(crop.x + x, crop.y + y),
                "({x}, {y})"
            );
        }
    }
}

/// A uniform render with 8 Sobol replicates at `spp`.
fn uniform_replicates(name: &str, spp: u32) -> Framebuffer {
    let mut uniform = scene(
        name,
        40,
        30,
        SceneOverrides {
            samples_per_pixel: Some(spp),
            replicates: Some(8),
            ..SceneOverrides::default()
        },
    );
    uniform.settings.sampling.sampler = rtx::sampling::SamplerKind::Sobol;
    render(
        &uniform.world,
        &uniform.settings,
        &RenderOptions::default(),
        &|| {},
    )
    .expect("renders")
    .0
}

#[test]
fn time_budget_image_is_the_uniform_render_at_the_samples_it_reached() {
    // soft_shadow.ron has no textures, so footprints play no part.
    let budgeted = with_budget(
        scene("soft_shadow.ron", 40, 30, SceneOverrides::default()),
        BudgetRequest {
            time_budget_seconds: Some(0.3),
            max_samples_per_pixel: Some(64),
            ..BudgetRequest::default()
        },
    );
    let rendered = render_full(&budgeted, 2, None);
    let reached = rendered.stats.samples_per_pixel;
    assert!(rendered.stats.budget.passes.is_some_and(|p| p >= 1));
    assert!([8, 16, 32, 64].contains(&reached), "{reached}");
    assert_eq!(
        rendered.film.pixels,
        uniform_replicates("soft_shadow.ron", reached).pixels
    );
    assert!(rendered.maps.expect("maps").samples.iter().all(|&n| n == reached));
}

#[test]
fn noise_target_with_equal_minimum_and_maximum_is_the_uniform_render() {
    // Hard shadows: under a noise target soft-shadow rays adapt too, so
    // only a scene without them has a uniform twin.
    let adaptive = with_budget(
        scene("antialiasing.ron", 40, 30, SceneOverrides::default()),
        BudgetRequest {
            target_noise: Some(1e-9),
            min_samples_per_pixel: Some(16),
            max_samples_per_pixel: Some(16),
            ..BudgetRequest::default()
        },
    );
    let rendered = render_full(&adaptive, 2, None);
    assert_eq!(
        rendered.film.pixels,
        uniform_replicates("antialiasing.ron", 16).pixels
    );
}

#[test]
fn soft_shadow_rays_adapt_under_a_noise_target() {
    // The same pixel target with the scene's 50 rays per shading point:
    // fully lit and fully dark points stop at 16 rays, penumbrae go on.
    let loaded = scene("soft_shadow.ron", 48, 32, SceneOverrides::default());
    let uniform = render_full(
        &with_budget(
            loaded,
            BudgetRequest {
                target_noise: Some(1e9),
                min_samples_per_pixel: Some(16),
                max_samples_per_pixel: Some(16),
                ..BudgetRequest::default()
            },
        ),
        2,
        None,
    );
    let counts = uniform.stats.counts;
    let per_query = counts.shadow as f64 / counts.light_queries as f64;
    // An unreachable-by-nothing target: every query stops at the minimum.
    assert!((per_query - 16.0).abs() < 1e-9, "{per_query}");
    let tight = render_full(
        &with_budget(
            scene("soft_shadow.ron", 48, 32, SceneOverrides::default()),
            BudgetRequest {
                target_noise: Some(1e-4),
                min_samples_per_pixel: Some(16),
                max_samples_per_pixel: Some(16),
                ..BudgetRequest::default()
            },
        ),
        2,
        None,
    );
    let counts = tight.stats.counts;
    let per_query = counts.shadow as f64 / counts.light_queries as f64;
    assert!(per_query > 16.0 && per_query <= 50.0, "{per_query}");
}

#[test]
fn budgets_that_cannot_work_are_refused_with_what_to_give() {
    let sampling = scene("soft_shadow.ron", 8, 8, SceneOverrides::default())
        .settings
        .sampling;
    let refused = |request: BudgetRequest| sampling.with_budget(&request).expect_err("refused");
    for seconds in [0.0, -1.0, f64::NAN] {
        let error = refused(BudgetRequest {
            time_budget_seconds: Some(seconds),
            ..BudgetRequest::default()
        });
        assert!(matches!(error, BudgetError::TimeBudget(_)), "{error}");
        assert!(error.to_string().contains("positive number of seconds"));
    }
    for noise in [0.0, -0.01, f64::INFINITY] {
        assert!(matches!(
            refused(BudgetRequest {
                target_noise: Some(noise),
                ..BudgetRequest::default()
            }),
            BudgetError::TargetNoise(_)
        ));
    }
    let error = refused(BudgetRequest {
        target_noise: Some(0.01),
        max_samples_per_pixel: Some(100),
        ..BudgetRequest::default()
    });
    assert!(error.to_string().contains("8 times a power of two"), "{error}");
    let error = refused(BudgetRequest {
        max_samples_per_pixel: Some(64),
        ..BudgetRequest::default()
    });
    assert_eq!(error, BudgetError::CountsWithoutBudget);
}

#[test]
fn cli_refuses_a_zero_budget_and_reports_an_unreachable_target_without_hanging() {
    let dir = scratch_dir("cli_budgets");
    let scene = scenes_dir().join("soft_shadow.ron");
    let out = dir.join("out.png");
    let refused = run_rtx(&[
        "render",
        path_str(&scene),
        "-o",
        path_str(&out),
        "--time-budget",
        "0",
    ]);
    assert_eq!(refused.status.code(), Some(1), "{}", output_text(&refused));
    assert!(output_text(&refused).contains("--time-budget must be a positive number of seconds, got 0"));
    assert!(!out.exists(), "no image for a refused budget");

    let spp_map = dir.join("spp.png");
    let unmet = run_rtx(&[
        "render",
        path_str(&scene),
        "-o",
        path_str(&out),
        "--width",
        "32",
        "--height",
        "24",
        "--target-noise",
        "1e-7",
        "--max-spp",
        "32",
        "--spp-map",
        path_str(&spp_map),
    ]);
    let text = output_text(&unmet);
    assert!(unmet.status.success(), "{text}");
    assert!(
        text.contains("are still above the noise target at the 32 spp cap"),
        "{text}"
    );
    assert!(text.contains("adaptive to noise 0.0000001: 16-32 spp"), "{text}");
    assert!(out.exists() && spp_map.exists());
    let map = image::open(&spp_map).expect("a PNG").to_luma8();
    assert_eq!(map.dimensions(), (32, 24));
}

#[test]
fn one_adaptive_pixel_alone_is_the_pixel_of_the_whole_render() {
    // `rtx explain` and the tile probe compute single pixels; with a noise
    // target a pixel's decision depends on its neighbours' first passes,
    // which the lone pixel computes itself.
    let adaptive = with_budget(
        scene("antialiasing.ron", 40, 30, SceneOverrides::default()),
        BudgetRequest {
            target_noise: Some(0.004),
            ..BudgetRequest::default()
        },
    );
    let whole = render_full(&adaptive, 2, None);
    let mut scratch = rtx::integrator::TraceScratch::default();
    for (x, y) in [(0, 0), (39, 29), (20, 15), (7, 22), (31, 3)] {
        let mut stats = rtx::render::RowStats::default();
        let alone = rtx::render::render_pixel(
            &adaptive.world,
            &adaptive.settings,
            x,
            y,
            &mut scratch,
            &mut stats,
        );
        assert_eq!(alone, whole.film.pixel(x, y), "({x}, {y})");
    }
}
