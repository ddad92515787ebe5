//! Replays `tests/corpus/`: inputs found by fuzzing and by hostile-input
//! reviews. `err_*.ron` must be rejected with a located message (exit 2
//! from `rtx check`); `ok_*.ron` must load and render a tiny image with a
//! bounded number of rays (the bound is on work, not on time).

use std::path::PathBuf;
use std::process::Command;

use rtx::render::{RenderOptions, render};
use rtx::scene::{SceneOverrides, load_scene_file};

fn corpus() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("tests/corpus")
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|path| path.extension().is_some_and(|e| e == "ron"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_corpus_input_is_rejected_with_a_location_or_renders_boundedly() {
    let files = corpus();
    assert!(files.len() >= 10, "the corpus is there");
    for path in files {
        let name = path.file_name().expect("name").to_string_lossy().into_owned();
        let output = Command::new(env!("CARGO_BIN_EXE_rtx"))
            .arg("check")
            .arg(&path)
            .output()
            .expect("run rtx");
        let stderr = String::from_utf8_lossy(&output.stderr);
        if name.starts_with("err_") {
            assert_eq!(output.status.code(), Some(2), "{name}: {stderr}");
            // `file:line:col: error:` or `cannot read scene file` with a cause.
            let located = stderr.contains(&format!("{}:", path.display())) && stderr.contains("error");
            assert!(
                located || stderr.contains("cannot read"),
                "{name}: not located: {stderr}"
            );
            assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        } else {
            assert_eq!(output.status.code(), Some(0), "{name}: {stderr}");
            let overrides = SceneOverrides {
                width: Some(4),
                height: Some(3),
                samples_per_pixel: Some(1),
                reflection_depth: Some(8),
                ..SceneOverrides::default()
            };
            let loaded = load_scene_file(&path, &overrides).expect("loads");
            let options = RenderOptions {
                threads: Some(1),
                ..RenderOptions::default()
            };
            let (image, stats) = render(&loaded.world, &loaded.settings, &options, &|| {}).expect("renders");
            assert!(image.pixels.iter().all(|p| p.is_finite()), "{name}");
            // Per pixel: at most 2^(depth + 1) camera/secondary rays, each
            // with at most 500 shadow rays per light.
            let lights = loaded.world.lights.len().max(1) as u64;
            let bound = 12 * (1u64 << 9) * (1 + 500 * lights);
            assert!(
                stats.counts.total() <= bound,
                "{name}: {} rays",
                stats.counts.total()
            );
        }
    }
}
