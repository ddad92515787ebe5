//! Snapshot tests: every gallery scene, rendered small, must match its
//! committed reference in `tests/snapshots/`, judged by the same code as
//! `rtx diff`.
//!
//! Update the references (never automatic) with
//! `RTX_UPDATE_SNAPSHOTS=1 cargo test --test snapshots`.
//! On a mismatch the actual image and a heat map of the difference are
//! written to `target/snapshot-failures/`, and their paths and the metrics
//! are printed.

mod common;

use std::path::{Path, PathBuf};

use image::RgbImage;
use rtx::image_diff::{DiffTolerance, diff_images, read_image};
use rtx::output::write_image_atomically;
use rtx::provenance::Provenance;
use rtx::render::{RenderOptions, render};
use rtx::scene::{LoadedScene, SceneOverrides, load_scene_file};

/// One gallery scene as the snapshot suite renders it.
struct Snapshot {
    scene: &'static str,
    /// Samples per pixel when the committed count would be slow here.
    spp: Option<u32>,
}

/// Every snapshot must match its reference exactly. Why exact: rendering is
/// deterministic (every random number is a hash of the pixel and sample,
/// pixels are independent of scheduling, `f64` arithmetic without
/// fast-math contracts nothing), so the same code on the same platform
/// gives the same bytes. What could vary is only the platform's `libm`
/// (sin, cos, pow, exp, atan2, acos): a snapshot produced on another libc
/// may differ in the last bit of a few pixels, and would then need
/// `RTX_UPDATE_SNAPSHOTS=1` once on that platform.
const TOLERANCE: DiffTolerance = DiffTolerance::EXACT;

/// Size every snapshot is rendered at.
const SNAPSHOT_WIDTH: u32 = 96;
const SNAPSHOT_HEIGHT: u32 = 72;

const SNAPSHOTS: &[Snapshot] = &[
    Snapshot {
        scene: "aa_00",
        spp: None,
    },
    Snapshot {
        scene: "aa_04",
        spp: None,
    },
    Snapshot {
        scene: "aa_16",
        spp: None,
    },
    Snapshot {
        scene: "aa_36",
        spp: None,
    },
    Snapshot {
        scene: "hyperboloid_01",
        spp: None,
    },
    Snapshot {
        scene: "hyperboloid_02",
        spp: None,
    },
    Snapshot {
        scene: "reflect_00",
        spp: None,
    },
    Snapshot {
        scene: "reflect_01",
        spp: None,
    },
    Snapshot {
        scene: "reflect_02",
        spp: None,
    },
    Snapshot {
        scene: "refract_01_water",
        spp: None,
    },
    Snapshot {
        scene: "refract_02_glass",
        spp: None,
    },
    Snapshot {
        scene: "refract_03_diamond",
        spp: None,
    },
    Snapshot {
        scene: "shadow_hard",
        spp: None,
    },
    Snapshot {
        scene: "shadow_soft_01_low",
        spp: None,
    },
    // 16 spp x 500 shadow rays is the slowest scene; 4 spp keeps it quick.
    Snapshot {
        scene: "shadow_soft_02_extreme_ssaa16",
        spp: Some(4),
    },
    Snapshot {
        scene: "texture_galaxy",
        spp: None,
    },
    Snapshot {
        scene: "hyperboloid",
        spp: None,
    },
];

fn manifest_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn load_snapshot_scene(snapshot: &Snapshot) -> LoadedScene {
    let overrides = SceneOverrides {
        width: Some(SNAPSHOT_WIDTH),
        height: Some(SNAPSHOT_HEIGHT),
        samples_per_pixel: snapshot.spp,
        ..SceneOverrides::default()
    };
    let path = manifest_dir()
        .join("scenes")
        .join(format!("{}.ron", snapshot.scene));
    load_scene_file(&path, &overrides).unwrap_or_else(|error| panic!("{}: {error}", snapshot.scene))
}

fn render_image(loaded: &LoadedScene) -> RgbImage {
    let options = RenderOptions {
        threads: Some(2),
        ..RenderOptions::default()
    };
    let (framebuffer, _) = render(&loaded.scene, &options, &|| {}).expect("render");
    RgbImage::from_raw(framebuffer.width, framebuffer.height, framebuffer.to_srgb8()).expect("size")
}

fn provenance(loaded: &LoadedScene, snapshot: &Snapshot) -> Provenance {
    Provenance::new(
        loaded.source_hash,
        loaded.scene.seed,
        loaded.scene.sampling.samples_per_pixel,
        SNAPSHOT_WIDTH,
        SNAPSHOT_HEIGHT,
        &format!("snapshot test {}", snapshot.scene),
    )
}

fn write_png(path: &Path, image: &RgbImage, provenance: Option<&Provenance>) {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).expect("create folder");
    }
    write_image_atomically(path, image.width(), image.height(), image.as_raw(), provenance)
        .unwrap_or_else(|error| panic!("{error}"));
}

/// Compares one snapshot; returns a failure report, if any.
fn check(snapshot: &Snapshot, update: bool) -> Option<String> {
    let loaded = load_snapshot_scene(snapshot);
    let actual = render_image(&loaded);
    let reference_path = manifest_dir()
        .join("tests/snapshots")
        .join(format!("{}.png", snapshot.scene));
    let current = provenance(&loaded, snapshot);
    if update {
        write_png(&reference_path, &actual, Some(&current));
        return None;
    }
    let Ok((expected, recorded)) = read_image(&reference_path) else {
        return Some(format!(
            "{}: no reference at {}; create it with RTX_UPDATE_SNAPSHOTS=1 cargo test --test snapshots",
            snapshot.scene,
            reference_path.display()
        ));
    };
    let (metrics, heat) = match diff_images(&expected, &actual, 0) {
        Ok(result) => result,
        Err(error) => return Some(format!("{}: {error}", snapshot.scene)),
    };
    let violations = TOLERANCE.violations(&metrics);
    if violations.is_empty() {
        return None;
    }
    let failures = manifest_dir().join("target/snapshot-failures");
    let actual_path = failures.join(format!("{}.actual.png", snapshot.scene));
    let diff_path = failures.join(format!("{}.diff.png", snapshot.scene));
    write_png(&actual_path, &actual, Some(&current));
    write_png(&diff_path, &heat, None);
    let changed = match &recorded {
        Some(recorded) => format!(
            "changed since the reference: {}",
            recorded.differences(&current).join(", ")
        ),
        None => "the reference carries no provenance".to_string(),
    };
    Some(format!(
        "{}: {}\n  {}\n  {changed}\n  actual: {}\n  difference: {}",
        snapshot.scene,
        metrics.summary(),
        violations.join("; "),
        actual_path.display(),
        diff_path.display()
    ))
}

#[test]
fn every_gallery_scene_matches_its_reference() {
    let update = std::env::var_os("RTX_UPDATE_SNAPSHOTS").is_some_and(|v| v == "1");
    let failures: Vec<String> = SNAPSHOTS.iter().filter_map(|s| check(s, update)).collect();
    assert!(
        failures.is_empty(),
        "snapshot mismatches:\n{}",
        failures.join("\n")
    );
}

#[test]
fn every_gallery_scene_has_a_snapshot() {
    let listed: Vec<&str> = SNAPSHOTS.iter().map(|s| s.scene).collect();
    let gallery =
        std::fs::read_to_string(manifest_dir().join("docs/render-gallery.sh")).expect("gallery script");
    for name in gallery
        .split(|c: char| !(c.is_alphanumeric() || c == '_'))
        .filter(|w| w.starts_with("aa_") || w.contains("_0") || *w == "texture_galaxy")
    {
        assert!(
            listed.contains(&name),
            "{name} is in the gallery but has no snapshot"
        );
    }
}

#[test]
fn a_moved_light_fails_its_snapshot() {
    // The check must bite: shift the light of the hard-shadow scene by half
    // a unit and the comparison with the committed reference must fail.
    let snapshot = &SNAPSHOTS[12];
    assert_eq!(snapshot.scene, "shadow_hard");
    let mut loaded = load_snapshot_scene(snapshot);
    loaded.scene.lights[0].position.x += 0.5;
    let moved = render_image(&loaded);
    let reference_path = manifest_dir().join("tests/snapshots/shadow_hard.png");
    let (expected, _) = read_image(&reference_path).expect("committed reference");
    let (metrics, _) = diff_images(&expected, &moved, 0).expect("same size");
    let violations = TOLERANCE.violations(&metrics);
    assert!(
        !violations.is_empty(),
        "a moved light went unnoticed: {}",
        metrics.summary()
    );
    assert!(metrics.differing_fraction > 0.01, "{}", metrics.summary());
}
