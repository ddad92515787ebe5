//! How close each render's own noise estimate is to its true error, on
//! every gallery scene that samples at random (supersampling or soft
//! shadows): the one-set estimate (samples taken as independent, an upper
//! bound) and the replicate estimate (`--replicates 4`), each against the
//! RMSE of its own render measured on a reference (see
//! `rtx::analysis::convergence::check_noise_estimate`).
//!
//! `cargo run --release --example noise_estimate_accuracy OUT_DIR [WIDTH HEIGHT REFERENCE_FACTOR]`
//! (default 160 x 120, references with 16 times the samples). Writes
//! `OUT_DIR/noise_estimate.csv` and `OUT_DIR/noise_estimate.md`, a table
//! made from the CSV's numbers; `docs/convergence.md` includes that table.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rtx::analysis::convergence::check_noise_estimate;
use rtx::scene::{LoadedScene, SceneOverrides, load_scene_file};

fn load(path: &Path, overrides: &SceneOverrides) -> LoadedScene {
    load_scene_file(path, overrides).unwrap_or_else(|error| {
        eprintln!("{}: {error}", path.display());
        std::process::exit(2);
    })
}

/// The gallery's scene names, in order (`scenes/gallery.txt`).
fn gallery_scenes() -> Vec<String> {
    let text = std::fs::read_to_string("scenes/gallery.txt").unwrap_or_else(|error| {
        eprintln!("scenes/gallery.txt: {error} (run from the repository root)");
        std::process::exit(2);
    });
    text.lines()
        .map(|line| line.split('#').next().unwrap_or("").trim())
        .filter(|line| !line.is_empty())
        .map(|line| line.split_whitespace().next().unwrap_or("").to_string())
        .collect()
}

fn main() {
    let arguments: Vec<String> = std::env::args().skip(1).collect();
    let Some(out) = arguments.first().map(PathBuf::from) else {
        eprintln!("usage: noise_estimate_accuracy OUT_DIR [WIDTH HEIGHT REFERENCE_FACTOR]");
        std::process::exit(2);
    };
    let number = |index: usize, default: u32| {
        arguments
            .get(index)
            .map_or(default, |text| text.parse().expect("a whole number"))
    };
    let (width, height, factor) = (number(1, 160), number(2, 120), number(3, 16));
    std::fs::create_dir_all(&out).expect("create the output folder");
    let mut csv = String::from(
        "scene,spp,shadow_rays,early_exit,estimator,estimate,true_rmse,ratio,reference_rmse,seconds\n",
    );
    let mut table = format!(
        "Renders at {width}x{height}; references: two renders with {factor}x the samples (early exit off), seeds of their own.\n\n\
         | scene | spp | shadow rays | one-set estimate / true RMSE | 4 replicates: estimate / true RMSE |\n|---|---|---|---|---|\n"
    );
    for name in gallery_scenes() {
        let path = PathBuf::from(format!("scenes/{name}.ron"));
        let base = SceneOverrides {
            width: Some(width),
            height: Some(height),
            ..SceneOverrides::default()
        };
        let plain = load(&path, &base);
        let sampling = plain.settings.sampling;
        let soft = plain.settings.mode.shadow && sampling.soft_shadow_rays.is_some();
        if sampling.samples_per_pixel == 1 && !soft {
            continue;
        }
        let replicated = load(
            &path,
            &SceneOverrides {
                replicates: Some(4),
                ..base.clone()
            },
        );
        let shadow_rays = sampling
            .soft_shadow_rays
            .filter(|_| soft)
            .map_or("hard".to_string(), |n| n.to_string());
        let mut cells = Vec::new();
        for (estimator, loaded) in [("one set", &plain), ("4 replicates", &replicated)] {
            let check =
                check_noise_estimate(&loaded.world, &loaded.settings, factor, None).unwrap_or_else(|error| {
                    eprintln!("{name}: {error}");
                    std::process::exit(1);
                });
            writeln!(
                csv,
                "{name},{},{shadow_rays},{},{estimator},{:.6e},{:.6e},{:.4},{:.6e},{:.4}",
                sampling.samples_per_pixel,
                sampling.early_exit,
                check.estimate,
                check.true_rmse,
                check.ratio(),
                check.reference_rmse,
                check.seconds
            )
            .expect("write to a string");
            cells.push(format!(
                "{:.3e} / {:.3e} = **{:.2}**",
                check.estimate,
                check.true_rmse,
                check.ratio()
            ));
            eprintln!("{name} {estimator}: ratio {:.3}", check.ratio());
        }
        writeln!(
            table,
            "| {name} | {} | {shadow_rays} | {} | {} |",
            sampling.samples_per_pixel, cells[0], cells[1]
        )
        .expect("write to a string");
    }
    std::fs::write(out.join("noise_estimate.csv"), csv).expect("write the CSV");
    std::fs::write(out.join("noise_estimate.md"), table).expect("write the table");
}
