//! Hostile and odd input: each case gets a clear, located error (or is
//! accepted) without exhausting memory or time.

mod common;

use std::process::Command;

use common::scratch_dir;
use rtx::scene::{SceneError, SceneOverrides, load_scene_file, load_scene_text};

fn rtx() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rtx"))
}

#[test]
fn a_byte_order_mark_is_accepted() {
    let dir = scratch_dir("byte_order_mark");
    let path = dir.join("bom.ron");
    std::fs::write(&path, "\u{feff}(objects: [Sphere()])").expect("write");
    assert!(load_scene_file(&path, &SceneOverrides::default()).is_ok());
}

#[test]
fn non_utf8_text_is_located_by_offset_and_line() {
    let dir = scratch_dir("non_utf8");
    let path = dir.join("latin1.ron");
    std::fs::write(&path, b"(\n  objects: [Sphere(material: \"caf\xe9\")],\n)").expect("write");
    let message = load_scene_file(&path, &SceneOverrides::default())
        .expect_err("rejected")
        .to_string();
    assert!(
        message.contains("not UTF-8") && message.contains("line 2"),
        "{message}"
    );
}

#[test]
fn an_endless_scene_file_is_refused_not_read_to_exhaustion() {
    let message = load_scene_file(std::path::Path::new("/dev/zero"), &SceneOverrides::default())
        .expect_err("rejected")
        .to_string();
    assert!(message.contains("larger than the limit"), "{message}");
}

#[test]
fn a_missing_file_states_its_cause_once() {
    let output = rtx()
        .args(["check", "/nonexistent/scene.ron"])
        .output()
        .expect("run rtx");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.matches("No such file or directory").count(), 1, "{stderr}");
}

#[test]
fn a_decompression_bomb_texture_is_refused_from_its_header() {
    // A 20000 x 20000 grey PNG compresses to a few hundred KB but would
    // decode to 400 MB (4.8 GB as f32 texels); the size limits refuse it
    // before decoding.
    let dir = scratch_dir("decompression_bomb");
    let path = dir.join("bomb.png");
    {
        // Only the header: the limits must refuse the image from it alone,
        // before reading any pixel data.
        let file = std::fs::File::create(&path).expect("create");
        let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), 20_000, 20_000);
        encoder.set_color(png::ColorType::Grayscale);
        let writer = encoder.write_header().expect("header");
        drop(writer);
    }
    let text = format!(
        "(materials: {{\"m\": (texture: Image(path: \"{}\"))}}, objects: [Sphere(material: \"m\")])",
        path.display()
    );
    match load_scene_text(&text, "bomb.ron", &SceneOverrides::default()) {
        Err(SceneError::Invalid { diagnostics }) => {
            let d = &diagnostics[0];
            assert_eq!(d.path, "materials.m.texture.path");
            assert!(d.message.contains("too large"), "{}", d.message);
        }
        other => panic!("expected a located error, got {:?}", other.map(|_| ())),
    }
}

#[test]
fn repeated_diagnostics_are_collapsed() {
    // 10,000 Shadow flags in a scene without lights: a handful of lines.
    let flags = vec!["Shadow"; 10_000].join(", ");
    let dir = scratch_dir("repeated_diagnostics");
    let path = dir.join("flags.ron");
    std::fs::write(&path, format!("(render: (mode: [{flags}]), objects: [Sphere()])")).expect("write");
    let output = rtx().arg("check").arg(&path).output().expect("run rtx");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(stderr.lines().count() <= 5, "{stderr}");
    assert!(stderr.contains("9997 more like the last"), "{stderr}");
}

#[test]
fn converge_checks_its_output_folder_before_the_sweep() {
    let dir = scratch_dir("converge_out");
    let blocker = dir.join("file");
    std::fs::write(&blocker, "").expect("write");
    let scene = common::scenes_dir().join("minimal.ron");
    let output = rtx()
        .arg("converge")
        .arg(&scene)
        .arg("--out")
        .arg(blocker.join("sub"))
        .args(["--width", "320", "--height", "240"])
        .output()
        .expect("run rtx");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success());
    assert!(stderr.contains("cannot write to --out"), "{stderr}");
    // No sweep ran: nothing was rendered (the sweep renders dozens of
    // images; refusing takes no render at all).
    assert!(!stderr.contains("slope"), "{stderr}");
}

#[test]
fn long_unknown_names_are_errors_without_far_fetched_suggestions() {
    // "did you mean" compares a name only with candidates of similar
    // length (others cannot be within the edit-distance limit), so many
    // long unknown names against many defined ones skip the quadratic
    // distance, and suggest nothing far from them.
    let materials: String = (0..200)
        .map(|i| format!("\"defined_material_number_{i:04}\": (),"))
        .collect();
    let objects: String = (0..2000)
        .map(|i| format!("Sphere(material: \"{}\"),", "x".repeat(100 + i % 50)))
        .collect();
    let text = format!("(materials: {{{materials}}}, objects: [{objects}])");
    match load_scene_text(&text, "long.ron", &SceneOverrides::default()) {
        Err(SceneError::Invalid { diagnostics }) => {
            assert!(diagnostics.iter().all(|d| !d.message.contains("did you mean")));
            assert!(diagnostics.len() >= 50);
        }
        _ => panic!("unknown materials must be errors"),
    }
}
