//! Output formats: 8-bit sRGB PNG and BMP, 16-bit sRGB PNG, linear EXR.

mod common;

use std::process::Command;

use common::{scenes_dir, scratch_dir};
use rtx::render::{RenderOptions, render};
use rtx::scene::{SceneOverrides, load_scene_file};

fn render_to(out: &std::path::Path, extra: &[&str]) {
    let status = Command::new(env!("CARGO_BIN_EXE_rtx"))
        .arg("render")
        .arg(scenes_dir().join("refraction.ron"))
        .arg("-o")
        .arg(out)
        .args(["--width", "16", "--height", "10", "--quiet"])
        .args(extra)
        .status()
        .expect("run rtx");
    assert!(status.success());
}

fn film() -> rtx::film::Framebuffer {
    let overrides = SceneOverrides {
        width: Some(16),
        height: Some(10),
        ..SceneOverrides::default()
    };
    let loaded = load_scene_file(&scenes_dir().join("refraction.ron"), &overrides).expect("loads");
    render(&loaded.world, &loaded.settings, &RenderOptions::default(), &|| {})
        .expect("render")
        .0
}

#[test]
fn exr_holds_the_linear_film_unclamped() {
    let dir = scratch_dir("exr_output");
    let out = dir.join("film.exr");
    render_to(&out, &[]);
    let read = image::open(&out)
        .expect("an EXR the image crate reads")
        .to_rgb32f();
    let film = film();
    assert_eq!((read.width(), read.height()), (film.width, film.height));
    for (pixel, expected) in read.pixels().zip(&film.pixels) {
        for (got, want) in pixel.0.iter().zip([expected.x, expected.y, expected.z]) {
            assert_eq!(*got, want as f32);
        }
    }
}

#[test]
fn png16_is_16_bit_srgb_agreeing_with_the_8_bit_png() {
    let dir = scratch_dir("png16_output");
    let (deep, shallow) = (dir.join("deep.png"), dir.join("shallow.png"));
    render_to(&deep, &["--format", "png16"]);
    render_to(&shallow, &[]);
    let deep = image::open(&deep).expect("read").to_rgb16();
    let shallow = image::open(&shallow).expect("read").to_rgb8();
    for (d, s) in deep.pixels().zip(shallow.pixels()) {
        for (d, s) in d.0.iter().zip(s.0) {
            // Both round the same encoded value: within one 8-bit step.
            assert!((f64::from(*d) / 257.0 - f64::from(s)).abs() <= 1.0, "{d} vs {s}");
        }
    }
    // And the 16-bit file keeps the provenance.
    let bytes = std::fs::read(dir.join("deep.png")).expect("read");
    assert!(rtx::output::read_provenance(&bytes).is_some());
}
