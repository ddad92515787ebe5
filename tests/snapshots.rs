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

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use image::RgbImage;
use rtx::analysis::diff::{DiffTolerance, diff_images, read_image};
use rtx::output::write_image_atomically;
use rtx::provenance::Provenance;
use rtx::render::{RenderOptions, render};
use rtx::scene::{LoadedScene, SceneOverrides, load_scene_file};

/// One gallery scene as the snapshot suite renders it.
struct Snapshot {
    scene: String,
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

/// The gallery, from `scenes/gallery.txt`: the one list that
/// `docs/render-gallery.sh` renders and this suite checks. Each line is a
/// scene name, optionally followed by `snapshot-spp=N`; `#` starts a comment.
fn gallery() -> Vec<Snapshot> {
    let list =
        std::fs::read_to_string(manifest_dir().join("scenes/gallery.txt")).expect("scenes/gallery.txt");
    list.lines()
        .map(|line| line.split('#').next().unwrap_or("").trim())
        .filter(|line| !line.is_empty())
        .map(|line| {
            let mut fields = line.split_whitespace();
            let scene = fields.next().expect("a name").to_string();
            let spp = fields.next().map(|field| {
                field
                    .strip_prefix("snapshot-spp=")
                    .and_then(|n| n.parse().ok())
                    .unwrap_or_else(|| panic!("scenes/gallery.txt: bad field {field:?} for {scene}"))
            });
            Snapshot { scene, spp }
        })
        .collect()
}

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
    let (framebuffer, _) = render(&loaded.world, &loaded.settings, &options, &|| {}).expect("render");
    RgbImage::from_raw(framebuffer.width, framebuffer.height, framebuffer.to_srgb8()).expect("size")
}

fn provenance(loaded: &LoadedScene) -> Provenance {
    Provenance::new(loaded.source_hash, &loaded.settings).with_assets_hash(loaded.assets_hash)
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
    let current = provenance(&loaded);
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
    let failures: Vec<String> = gallery().iter().filter_map(|s| check(s, update)).collect();
    assert!(
        failures.is_empty(),
        "snapshot mismatches:\n{}",
        failures.join("\n")
    );
}

#[test]
fn every_scene_file_is_in_the_gallery_list() {
    // A scene outside the list would go unchecked; a listed name without a
    // file would check nothing.
    let listed: BTreeSet<String> = gallery().into_iter().map(|s| s.scene).collect();
    let files: BTreeSet<String> = std::fs::read_dir(manifest_dir().join("scenes"))
        .expect("scenes folder")
        .filter_map(|entry| {
            let path = entry.ok()?.path();
            let stem = path.file_stem()?.to_string_lossy().into_owned();
            (path.extension()? == "ron").then_some(stem)
        })
        .collect();
    assert_eq!(
        listed, files,
        "scenes/gallery.txt must list exactly the scenes in scenes/"
    );
}

#[test]
fn a_moved_light_fails_its_snapshot() {
    // The check must bite: shift the light of the hard-shadow scene by half
    // a unit and the comparison with the committed reference must fail.
    let snapshot = gallery()
        .into_iter()
        .find(|s| s.scene == "shadow_hard")
        .expect("shadow_hard is in the gallery");
    let mut loaded = load_snapshot_scene(&snapshot);
    loaded.world.lights[0].position.x += 0.5;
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
