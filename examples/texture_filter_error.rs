//! What footprint filtering of textures buys: RMSE against a 1024-spp
//! reference, with and without filtering, at a few sample counts.
//!
//! `cargo run --release --example texture_filter_error [SCENE] [REFERENCE_SPP]`
//! (default `scenes/aa_00.ron`, 1024). Every texture of the scene is
//! rendered twice per setting: as the file says (filtered by default) and
//! with `filter: Nearest` (point samples, the report's way). The reference
//! uses point samples too, at many samples per pixel, so it is the pixel's
//! box-filtered truth for either. Prints a Markdown table; times are the
//! fastest of three renders, loading excluded.

use std::path::PathBuf;

use rtx::analysis::metrics::compare;
use rtx::film::Framebuffer;
use rtx::render::{RenderOptions, render};
use rtx::scene::{LoadedScene, SceneOverrides, load_scene_text};

fn load(text: &str, file: &str, spp: u32) -> LoadedScene {
    let overrides = SceneOverrides {
        samples_per_pixel: Some(spp),
        ..SceneOverrides::default()
    };
    match load_scene_text(text, file, &overrides) {
        Ok(loaded) => loaded,
        Err(error) => {
            eprintln!("{error}");
            std::process::exit(2);
        }
    }
}

/// The fastest of `runs` renders, and its image.
fn timed(loaded: &LoadedScene, runs: usize) -> (Framebuffer, f64) {
    let options = RenderOptions::default();
    let mut best: Option<(Framebuffer, f64)> = None;
    for _ in 0..runs {
        let (image, stats) = match render(&loaded.world, &loaded.settings, &options, &|| {}) {
            Ok(result) => result,
            Err(error) => {
                eprintln!("{error}");
                std::process::exit(1);
            }
        };
        if best.as_ref().is_none_or(|(_, seconds)| stats.seconds < *seconds) {
            best = Some((image, stats.seconds));
        }
    }
    best.expect("at least one run")
}

/// The scene text with every texture point-sampled.
fn point_sampled(text: &str) -> String {
    text.replace("Checker(", "Checker(filter: Nearest, ")
        .replace("Image(", "Image(filter: Nearest, ")
}

fn main() {
    let mut arguments = std::env::args().skip(1);
    let scene = PathBuf::from(arguments.next().unwrap_or_else(|| "scenes/aa_00.ron".to_string()));
    let reference_spp: u32 = arguments.next().and_then(|a| a.parse().ok()).unwrap_or(1024);
    let text = match std::fs::read_to_string(&scene) {
        Ok(text) => text,
        Err(error) => {
            eprintln!("cannot read {}: {error}", scene.display());
            std::process::exit(2);
        }
    };
    let file = scene.display().to_string();
    let nearest = point_sampled(&text);
    eprintln!("rendering the {reference_spp}-spp reference...");
    let (reference, reference_seconds) = timed(&load(&nearest, &file, reference_spp), 1);
    println!(
        "Scene `{file}`, reference {reference_spp} spp point-sampled ({reference_seconds:.1} s); RMSE of linear RGB clamped to [0, 1]; seconds: fastest of 3 renders."
    );
    println!();
    println!(
        "| spp | RMSE point-sampled | RMSE filtered | ratio | seconds point-sampled | seconds filtered |"
    );
    println!("|---|---|---|---|---|---|");
    for spp in [1, 4, 16] {
        let (plain, plain_seconds) = timed(&load(&nearest, &file, spp), 3);
        let (filtered, filtered_seconds) = timed(&load(&text, &file, spp), 3);
        let plain_rmse = compare(&plain, &reference, None).rmse;
        let filtered_rmse = compare(&filtered, &reference, None).rmse;
        println!(
            "| {spp} | {plain_rmse:.5} | {filtered_rmse:.5} | {:.2} | {plain_seconds:.3} | {filtered_seconds:.3} |",
            filtered_rmse / plain_rmse
        );
    }
}
