//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use rtx::film::Framebuffer;
use rtx::render::{RenderOptions, RenderStats, render};
use rtx::scene::{LoadedScene, SceneOverrides, load_scene_text};

/// Loads scene text that must be valid.
pub fn load(text: &str) -> LoadedScene {
    match load_scene_text(text, "test.ron", &SceneOverrides::default()) {
        Ok(loaded) => loaded,
        Err(error) => panic!("scene should load:\n{error}"),
    }
}

pub fn render_with_threads(scene: &LoadedScene, threads: usize) -> (Framebuffer, RenderStats) {
    render(
        &scene.world,
        &scene.settings,
        &RenderOptions {
            threads: Some(threads),
            ..RenderOptions::default()
        },
        &|| {},
    )
    .expect("render")
}

/// A fresh, empty directory for one test's files.
pub fn scratch_dir(test: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

/// The repository's `scenes/` folder.
pub fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes")
}

/// Runs the `rtx` binary with `args` and waits for it.
pub fn run_rtx(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rtx"))
        .args(args)
        .output()
        .expect("run rtx")
}

/// A finished command's stdout then stderr, for assertions and messages.
pub fn output_text(output: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

/// A path as a command-line argument.
pub fn path_str(path: &Path) -> &str {
    path.to_str().expect("utf-8 path")
}
