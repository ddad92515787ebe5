//! Scene text to validated world: any input must give a world or a
//! located error, never a panic (overflow checks are on in fuzz builds).
#![no_main]

use libfuzzer_sys::fuzz_target;
use rtx::scene::{SceneOverrides, load_scene_text};

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = load_scene_text(text, "fuzz.ron", &SceneOverrides::default());
    }
});
