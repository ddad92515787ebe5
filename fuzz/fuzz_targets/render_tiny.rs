//! Load and render at 3x2 pixels, depth 3: the tracer must finish with
//! finite pixels for every scene the loader accepts.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rtx::render::{RenderOptions, render};
use rtx::scene::{SceneOverrides, load_scene_text};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let overrides = SceneOverrides {
        width: Some(3),
        height: Some(2),
        samples_per_pixel: Some(1),
        reflection_depth: Some(3),
        ..SceneOverrides::default()
    };
    if let Ok(loaded) = load_scene_text(text, "fuzz.ron", &overrides) {
        let options = RenderOptions {
            threads: Some(1),
            ..RenderOptions::default()
        };
        if let Ok((image, _)) = render(&loaded.world, &loaded.settings, &options, &|| {}) {
            assert!(image.pixels.iter().all(|p| p.is_finite()));
        }
    }
});
