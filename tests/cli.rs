//! The `rtx` binary as a user runs it.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::{output_text as text, path_str, run_rtx as rtx, scenes_dir, scratch_dir};

/// `rtx render SCENE -o OUT` followed by `extra` arguments.
fn render(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["render", path_str(scene), "-o", path_str(out)];
    args.extend_from_slice(extra);
    rtx(&args)
}

#[test]
fn render_writes_bmp_and_png_of_the_requested_size() {
    let dir = scratch_dir("cli-render");
    let scene = scenes_dir().join("hyperboloid.ron");
    for name in ["out.bmp", "out.png"] {
        let out = dir.join(name);
        let output = render(
            &scene,
            &out,
            &["--width", "64", "--height", "48", "--threads", "2"],
        );
        assert!(output.status.success(), "{}", text(&output));
        let image = image::open(&out).expect("a valid image").to_rgb8();
        assert_eq!(image.dimensions(), (64, 48));
        let summary = text(&output);
        for field in ["64x48", "camera", "shadow", "reflection", "refraction", "Mrays/s"] {
            assert!(summary.contains(field), "summary lacks {field}: {summary}");
        }
    }
}

#[test]
fn broken_scene_exits_2_with_line_and_column_and_writes_nothing() {
    let dir = scratch_dir("cli-broken");
    let scene = dir.join("broken.ron");
    std::fs::write(&scene, "(\n  objects: [\n    Sphere(radius: 1,, ),\n  ],\n)").expect("write");
    let out = dir.join("out.png");
    let output = render(&scene, &out, &[]);
    assert_eq!(output.status.code(), Some(2), "{}", text(&output));
    assert!(text(&output).contains("broken.ron:3:"), "{}", text(&output));
    assert!(!out.exists());
}

#[test]
fn invalid_scene_keeps_an_existing_output_file_intact() {
    let dir = scratch_dir("cli-keep");
    let scene = dir.join("invalid.ron");
    std::fs::write(&scene, "(objects: [Sphere(radius: -1)])").expect("write");
    let out = dir.join("previous.png");
    std::fs::write(&out, b"previous contents").expect("write");
    let output = render(&scene, &out, &[]);
    assert_eq!(output.status.code(), Some(2));
    assert!(text(&output).contains("objects[0].radius"), "{}", text(&output));
    assert_eq!(std::fs::read(&out).expect("still there"), b"previous contents");
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .expect("list")
        .filter_map(Result::ok)
        .filter(|e| e.file_name().to_string_lossy().contains("rtx-tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn unknown_output_extension_is_refused_before_rendering() {
    let dir = scratch_dir("cli-ext");
    let out = dir.join("out.jpg");
    let scene = scenes_dir().join("minimal.ron");
    let output = render(&scene, &out, &[]);
    assert_eq!(output.status.code(), Some(2));
    assert!(text(&output).contains(".png, .bmp or .exr"), "{}", text(&output));
    assert!(!out.exists());
}

#[test]
fn unwritable_output_exits_1_without_leftovers() {
    let dir = scratch_dir("cli-unwritable");
    let out = dir.join("missing-folder").join("out.png");
    let scene = scenes_dir().join("minimal.ron");
    let output = render(&scene, &out, &["--width", "8", "--height", "8"]);
    assert_eq!(output.status.code(), Some(1), "{}", text(&output));
    assert!(!out.exists());
}

#[test]
fn missing_scene_file_exits_2() {
    let output = rtx(&["check", "no/such/scene.ron"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(text(&output).contains("no/such/scene.ron"));
}

#[test]
fn check_accepts_every_committed_scene() {
    let mut checked = 0;
    for entry in std::fs::read_dir(scenes_dir()).expect("scenes/") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "ron") {
            let output = rtx(&["check", path_str(&path)]);
            assert!(output.status.success(), "{}: {}", path.display(), text(&output));
            assert!(
                !String::from_utf8_lossy(&output.stderr).contains("warning"),
                "{}",
                text(&output)
            );
            checked += 1;
        }
    }
    assert!(checked >= 4);
}

#[test]
fn mode_switches_change_what_is_traced() {
    let dir = scratch_dir("cli-modes");
    let out = dir.join("out.png");
    let scene = scenes_dir().join("hyperboloid.ron");
    let output = render(
        &scene,
        &out,
        &[
            "--width",
            "32",
            "--height",
            "24",
            "--disable",
            "shadow",
            "--disable",
            "reflection",
        ],
    );
    assert!(output.status.success(), "{}", text(&output));
    let summary = text(&output);
    assert!(
        summary.contains(" 0 shadow") && summary.contains(" 0 reflection"),
        "{summary}"
    );
    let bad = render(&scene, &out, &["--enable", "bogus"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(text(&bad).contains("unknown mode flag"));
}

#[test]
fn quiet_prints_nothing_on_success() {
    let dir = scratch_dir("cli-quiet");
    let out = dir.join("out.bmp");
    let scene = scenes_dir().join("minimal.ron");
    let output = render(&scene, &out, &["--width", "8", "--height", "8", "--quiet"]);
    assert!(output.status.success());
    assert!(
        output.stdout.is_empty() && output.stderr.is_empty(),
        "{}",
        text(&output)
    );
}

#[test]
fn converge_writes_csv_markdown_and_plot_for_a_tiny_scene() {
    let dir = scratch_dir("cli-converge");
    let scene = scenes_dir().join("soft_shadow.ron");
    let output = rtx(&[
        "converge",
        path_str(&scene),
        "--out",
        path_str(&dir),
        "--width",
        "24",
        "--height",
        "16",
        "--reference-spp",
        "8",
        "--runs",
        "3",
    ]);
    assert!(output.status.success(), "{}", text(&output));
    let csv = std::fs::read_to_string(dir.join("convergence.csv")).expect("csv");
    // Header, 2 samplers x 5 AA levels, 2 adaptive lines x 5 targets, the
    // scene's own sampling, 2 early-exit settings x 3 shadow levels.
    assert_eq!(csv.lines().count(), 1 + 10 + 10 + 1 + 6, "{csv}");
    assert!(csv.lines().skip(1).all(|l| l.split(',').count() == 17));
    // Each row names the reference it was measured against, and its work.
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert!(rows[..21].iter().all(|r| r[1] == "anti-aliasing"), "{csv}");
    assert!(
        rows[10..20]
            .iter()
            .all(|r| r[0].starts_with("adaptive") && !r[15].is_empty()),
        "{csv}"
    );
    assert!(rows[21..].iter().all(|r| r[1] == "soft shadows"), "{csv}");
    assert!(
        rows.iter()
            .all(|r| r[6].parse::<f64>().is_ok_and(|rays| rays >= 1.0)),
        "{csv}"
    );
    let md = std::fs::read_to_string(dir.join("convergence.md")).expect("md");
    for section in [
        "## References",
        "## Fitted slopes",
        "## Early exit",
        "## Adaptive sampling against uniform",
        "## Fastest setting",
        "Against the anti-aliasing reference",
        "Against the soft shadows reference",
        "slope against rays",
    ] {
        assert!(md.contains(section), "missing {section}");
    }
    let plot = image::open(dir.join("convergence.png")).expect("png").to_rgb8();
    assert!(plot.width() >= 640 && plot.height() >= 400);
}

#[test]
fn spp_sampler_and_crop_flags_reach_the_render() {
    let dir = scratch_dir("cli-sampling");
    let out = dir.join("crop.png");
    let scene = scenes_dir().join("soft_shadow.ron");
    let output = render(
        &scene,
        &out,
        &[
            "--width",
            "40",
            "--height",
            "30",
            "--spp",
            "4",
            "--sampler",
            "sobol",
            "--crop",
            "5,6,20,10",
            "--no-early-exit",
        ],
    );
    assert!(output.status.success(), "{}", text(&output));
    assert!(
        text(&output).contains("4 spp, noise (RMS standard error, from sample variance: an upper bound)"),
        "{}",
        text(&output)
    );
    let image = image::open(&out).expect("png").to_rgb8();
    assert_eq!(image.dimensions(), (20, 10));
    let outside = render(
        &scene,
        &out,
        &["--width", "40", "--height", "30", "--crop", "30,0,20,10"],
    );
    assert_eq!(outside.status.code(), Some(2), "{}", text(&outside));
    assert!(text(&outside).contains("does not fit"));
}

#[test]
fn missing_texture_exits_2_and_writes_no_image() {
    let dir = scratch_dir("cli-texture");
    let scene = dir.join("textured.ron");
    std::fs::write(
        &scene,
        "(materials: {\"m\": (texture: Image(path: \"nowhere.png\"))}, objects: [Sphere(material: \"m\")])",
    )
    .expect("write");
    let out = dir.join("out.png");
    let output = render(&scene, &out, &[]);
    assert_eq!(output.status.code(), Some(2), "{}", text(&output));
    assert!(
        text(&output).contains("materials.m.texture.path"),
        "{}",
        text(&output)
    );
    assert!(text(&output).contains("nowhere.png"));
    assert!(!out.exists());
}

#[test]
fn diff_reports_metrics_writes_a_heat_map_and_exits_by_tolerance() {
    let dir = scratch_dir("cli-diff");
    let scene = scenes_dir().join("shadow_hard.ron");
    let render_to = |name: &str, width: &str, extra: &[&str]| {
        let out = dir.join(name);
        let mut args = vec![
            "render",
            path_str(&scene),
            "-o",
            path_str(&out),
            "--width",
            width,
            "--height",
            "30",
            "-q",
        ];
        args.extend_from_slice(extra);
        let output = rtx(&args);
        assert!(output.status.success(), "{}", text(&output));
        out
    };
    let a = render_to("a.png", "40", &[]);
    let same = render_to("same.png", "40", &[]);
    let other = render_to("other.png", "40", &["--disable", "shadow"]);
    let small = render_to("small.png", "20", &[]);

    let identical = rtx(&["diff", path_str(&a), path_str(&same)]);
    assert_eq!(identical.status.code(), Some(0), "{}", text(&identical));
    assert!(text(&identical).contains("RMSE 0.000000") && text(&identical).contains("within tolerance"));

    let heat = dir.join("heat.png");
    let differs = rtx(&["diff", path_str(&a), path_str(&other), "-o", path_str(&heat)]);
    assert_eq!(differs.status.code(), Some(1), "{}", text(&differs));
    let report = text(&differs);
    for needle in [
        "PSNR",
        "max difference",
        "of pixels differ",
        "beyond tolerance",
        "provenance differs",
        "rtx-settings-hash",
    ] {
        assert!(report.contains(needle), "missing {needle}: {report}");
    }
    assert_eq!(
        image::open(&heat).expect("heat map").to_rgb8().dimensions(),
        (40, 30)
    );

    let loose = rtx(&[
        "diff",
        path_str(&a),
        path_str(&other),
        "--max-rmse",
        "1",
        "--max-fraction",
        "1",
    ]);
    assert_eq!(loose.status.code(), Some(0), "{}", text(&loose));

    let sizes = rtx(&["diff", path_str(&a), path_str(&small)]);
    assert_eq!(sizes.status.code(), Some(2));
    assert!(
        text(&sizes).contains("40x30") && text(&sizes).contains("20x30"),
        "{}",
        text(&sizes)
    );

    let missing = rtx(&["diff", path_str(&a), path_str(&dir.join("nope.png"))]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(text(&missing).contains("nope.png"));
}

#[test]
fn closed_stdout_does_not_make_rtx_panic() {
    // `rtx diff a b | head -0`: the reader is gone before rtx prints.
    let dir = scratch_dir("cli-pipe");
    let out = dir.join("a.png");
    let scene = scenes_dir().join("minimal.ron");
    let rendered = render(&scene, &out, &["--width", "8", "--height", "8", "-q"]);
    assert!(rendered.status.success());
    let mut child = Command::new(env!("CARGO_BIN_EXE_rtx"))
        .args(["diff", path_str(&out), path_str(&out)])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    drop(child.stdout.take());
    let output = child.wait_with_output().expect("wait");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(output.status.code(), Some(0));
}
