//! `rtx explain`: the explained pixel is the rendered pixel, bit for bit,
//! and its terms sum to it.

mod common;

use std::process::Command;

use common::scenes_dir;
use rtx::analysis::explain::{RayOutcome, explain_pixel};
use rtx::render::{PixelRect, RenderOptions, render};
use rtx::scene::{SceneOverrides, load_scene_file};

/// The rendered pixel, its explanation and the samples per pixel.
fn rendered_pixel(
    scene: &str,
    x: u32,
    y: u32,
    overrides: &SceneOverrides,
) -> ([f64; 3], rtx::analysis::explain::PixelExplanation, usize) {
    let loaded = load_scene_file(&scenes_dir().join(scene), overrides).expect("scene loads");
    let options = RenderOptions {
        threads: Some(1),
        crop: Some(PixelRect {
            x,
            y,
            width: 1,
            height: 1,
        }),
        ..RenderOptions::default()
    };
    let (film, _) = render(&loaded.world, &loaded.settings, &options, &|| {}).expect("render");
    let pixel = film.pixels[0];
    (
        [pixel.x, pixel.y, pixel.z],
        explain_pixel(&loaded.world, &loaded.settings, x, y),
        loaded.settings.sampling.samples_per_pixel as usize,
    )
}

#[test]
fn the_explained_colour_is_the_rendered_pixel_and_the_sum_of_its_terms() {
    let small = SceneOverrides {
        width: Some(64),
        height: Some(48),
        ..SceneOverrides::default()
    };
    let soft = SceneOverrides {
        samples_per_pixel: Some(4),
        ..small.clone()
    };
    let cases = [
        ("refraction.ron", &small),
        ("hyperboloid.ron", &small),
        ("texture_galaxy.ron", &small),
        ("soft_shadow.ron", &soft),
        ("refract_03_diamond.ron", &soft),
        ("mesh_glass.ron", &small),
    ];
    let mut rays_seen = 0;
    for (scene, overrides) in cases {
        for (x, y) in [(0, 0), (20, 30), (32, 24), (50, 40), (63, 47)] {
            let (rendered, explained, samples) = rendered_pixel(scene, x, y, overrides);
            assert_eq!(
                explained.color, rendered,
                "{scene} ({x}, {y}): not the rendered pixel"
            );
            for channel in 0..3 {
                let (sum, color) = (explained.sum_of_terms[channel], explained.color[channel]);
                assert!(
                    (sum - color).abs() <= 1e-12 * color.abs().max(1.0),
                    "{scene} ({x}, {y}) channel {channel}: terms sum to {sum}, pixel is {color}"
                );
            }
            assert_eq!(explained.samples.len(), samples);
            for sample in &explained.samples {
                assert_eq!(sample.rays[0].kind, "camera");
                assert!(
                    sample.rays[1..]
                        .iter()
                        .all(|r| r.parent.is_some_and(|p| p < r.id))
                );
                rays_seen += sample.rays.len();
            }
        }
    }
    assert!(
        rays_seen > 60,
        "the cases exercise secondary rays ({rays_seen} rays)"
    );
}

#[test]
fn a_shadowed_pixel_says_which_light_is_blocked() {
    // The floor under the hyperboloid's shadow: the camera ray hits the
    // floor and the shadow ray to the key light is blocked.
    let overrides = SceneOverrides::default();
    let loaded = load_scene_file(&scenes_dir().join("shadow_hard.ron"), &overrides).expect("loads");
    let (width, height) = (loaded.settings.camera.width, loaded.settings.camera.height);
    let mut found = false;
    'search: for y in (height / 2..height).step_by(7) {
        for x in (0..width).step_by(7) {
            let explained = explain_pixel(&loaded.world, &loaded.settings, x, y);
            if let RayOutcome::Hit(hit) = &explained.samples[0].rays[0].outcome
                && hit
                    .terms
                    .iter()
                    .any(|t| t.light == "shadowed" && t.shadow_rays == 1 && t.value == [0.0; 3])
            {
                found = true;
                break 'search;
            }
        }
    }
    assert!(found, "some floor pixel of shadow_hard.ron is shadowed");
}

#[test]
fn explain_prints_text_or_json_and_refuses_pixels_outside_the_image() {
    let scene = scenes_dir().join("refraction.ron");
    let rtx = || Command::new(env!("CARGO_BIN_EXE_rtx"));
    let text = rtx()
        .args(["explain", scene.to_str().expect("path"), "--pixel", "190,200"])
        .output()
        .expect("run");
    assert!(text.status.success());
    let text = String::from_utf8_lossy(&text.stdout);
    for needle in [
        "#0 camera ray",
        "hit objects[",
        "(line ",
        "material \"",
        "lights[0]:",
        "sum of",
        "rendered pixel",
    ] {
        assert!(text.contains(needle), "missing {needle:?}:\n{text}");
    }
    let json = rtx()
        .args([
            "explain",
            scene.to_str().expect("path"),
            "--pixel",
            "190,200",
            "--json",
        ])
        .output()
        .expect("run");
    assert!(json.status.success());
    let value: serde_json::Value = serde_json::from_slice(&json.stdout).expect("valid JSON");
    assert_eq!(value["x"], 190);
    assert!(value["samples"][0]["rays"][0]["outcome"]["element"].is_string());
    let outside = rtx()
        .args(["explain", scene.to_str().expect("path"), "--pixel", "640,0"])
        .output()
        .expect("run");
    assert_eq!(outside.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&outside.stderr).contains("does not fit"));
}
