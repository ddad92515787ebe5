//! Throughput benchmark: Mrays/s rendering a scene, reported as the median
//! of several runs, for one thread and for every core.
//!
//! Run with `cargo bench --bench render_throughput` (optionally followed by
//! `-- SCENE WIDTH HEIGHT RUNS`). Defaults: `scenes/hyperboloid.ron` at
//! 640x480, 7 runs. Loading is excluded from the timings.

use std::path::PathBuf;

use rtx::render::{RenderOptions, render};
use rtx::scene::{SceneOverrides, load_scene_file};

fn main() {
    let arguments: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let scene_path = arguments
        .first()
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/hyperboloid.ron"));
    let width = arguments.get(1).and_then(|a| a.parse().ok()).unwrap_or(640);
    let height = arguments.get(2).and_then(|a| a.parse().ok()).unwrap_or(480);
    let runs: usize = arguments.get(3).and_then(|a| a.parse().ok()).unwrap_or(7);
    let overrides = SceneOverrides {
        width: Some(width),
        height: Some(height),
        ..SceneOverrides::default()
    };
    let scene = match load_scene_file(&scene_path, &overrides) {
        Ok(loaded) => loaded,
        Err(error) => {
            eprintln!("{error}");
            std::process::exit(2);
        }
    };
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    println!(
        "scene {} at {width}x{height}, median of {runs} runs",
        scene_path.display()
    );
    let mut thread_counts = vec![1];
    if cores > 1 {
        thread_counts.push(cores);
    }
    for threads in thread_counts {
        let options = RenderOptions {
            threads: Some(threads),
            ..RenderOptions::default()
        };
        let _warm_up = render(&scene.world, &scene.settings, &options, &|| {});
        let mut samples: Vec<(f64, u64)> = (0..runs)
            .map(|_| {
                let (_, stats) = render(&scene.world, &scene.settings, &options, &|| {}).expect("render");
                (stats.seconds, stats.counts.total())
            })
            .collect();
        samples.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (seconds, rays) = samples[samples.len() / 2];
        println!(
            "threads {threads:>2}: {:.4} s, {rays} rays, {:.2} Mrays/s",
            seconds,
            rays as f64 / seconds / 1e6
        );
    }
}
