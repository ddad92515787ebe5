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

fn errors_of(text: &str) -> Vec<rtx::scene::Diagnostic> {
    match load_scene_text(text, "t.ron", &SceneOverrides::default()) {
        Err(SceneError::Invalid { diagnostics }) => diagnostics,
        Err(other) => panic!("expected semantic errors, got {other}"),
        Ok(_) => panic!("expected the scene to be rejected:\n{text}"),
    }
}

#[test]
fn a_material_defined_twice_is_an_error_naming_both_places() {
    // Regression: the second definition silently replaced the first.
    let errors = errors_of(
        "(materials: {\n  \"a\": (),\n  \"a\": (diffuse: (1, 0, 0)),\n}, objects: [Sphere(material: \"a\")])",
    );
    let e = &errors[0];
    assert_eq!(e.path, "materials.a");
    assert_eq!(e.location.map(|l| l.line), Some(3), "points at the repeat");
    assert!(e.message.contains("line 2"), "names the first: {}", e.message);
}

#[test]
fn huge_coordinates_are_refused_with_the_real_reason() {
    // Regression: eye at 1e200 was "up is parallel to the viewing
    // direction", a scale of 1e308 "singular".
    for (text, path) in [
        (
            "(camera: (eye: (0, 0, 1e200)), objects: [Sphere()])",
            "camera.eye",
        ),
        (
            "(camera: (look_at: (1e308, 0, 0)), objects: [Sphere()])",
            "camera.look_at",
        ),
        (
            "(objects: [Sphere(transform: (scale: 1e308))])",
            "objects[0].transform",
        ),
    ] {
        let errors = errors_of(text);
        assert_eq!(errors[0].path, path, "{text}");
        assert!(errors[0].message.contains("overflow"), "{}", errors[0].message);
    }
}

fn nested_groups(depth: usize) -> String {
    let mut object = "Sphere()".to_string();
    for _ in 0..depth {
        object = format!("Group(objects: [{object}])");
    }
    format!("(objects: [{object}])")
}

#[test]
fn groups_nest_to_the_documented_limit_and_no_further() {
    let limit = rtx::scene::validate::MAX_GROUP_DEPTH;
    assert!(load_scene_text(&nested_groups(limit), "t.ron", &SceneOverrides::default()).is_ok());
    let errors = errors_of(&nested_groups(limit + 1));
    assert!(
        errors[0].message.contains("nest at most 64"),
        "{}",
        errors[0].message
    );
    // Far deeper input is refused by the parser's own limit, in rtx's
    // words, and never overflows the stack.
    match load_scene_text(&nested_groups(10 * limit), "t.ron", &SceneOverrides::default()) {
        Err(SceneError::Syntax { message, .. }) => {
            assert!(
                message.contains("nests deeper") && !message.contains("serde_stacker"),
                "{message}"
            );
        }
        _ => panic!("deep nesting must be a syntax error"),
    }
}

#[test]
fn a_temporary_file_left_by_a_killed_render_is_removed_by_the_next_write() {
    // Regression: SIGKILL during the encode left `.out.png.rtx-tmp-<pid>`.
    let dir = scratch_dir("stale_temporary");
    let stale = dir.join(".out.png.rtx-tmp-4000000-0");
    std::fs::write(&stale, b"").expect("write");
    let out = dir.join("out.png");
    let status = rtx()
        .arg("render")
        .arg(common::scenes_dir().join("minimal.ron"))
        .arg("-o")
        .arg(&out)
        .args(["--width", "8", "--height", "6", "--quiet"])
        .status()
        .expect("run rtx");
    assert!(status.success());
    assert!(out.is_file());
    assert!(!stale.exists(), "the stale temporary file is gone");
    let leftovers = std::fs::read_dir(&dir)
        .expect("dir")
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.file_name().to_string_lossy().contains("rtx-tmp"))
        })
        .count();
    assert_eq!(leftovers, 0);
}

#[test]
fn an_enormous_render_is_announced_before_it_starts() {
    let dir = scratch_dir("enormous_render");
    let scene = dir.join("huge.ron");
    std::fs::write(
        &scene,
        "(camera: (width: 8192, height: 8192), render: (mode: [Shadow, SoftShadowExtreme, Reflection], reflection_depth: 10000), lights: [Point(position: (0, 5, 5))], objects: [Sphere(material: \"mirror\")])",
    )
    .expect("write");
    // A crop outside the image stops it right after the announcement.
    let output = rtx()
        .arg("render")
        .arg(&scene)
        .arg("-o")
        .arg(dir.join("x.png"))
        .args(["--crop", "99999,0,1,1", "--spp", "4096"])
        .output()
        .expect("run rtx");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("this render may cast up to"), "{stderr}");
    assert_eq!(output.status.code(), Some(2), "{stderr}");
}

#[test]
fn diff_refuses_an_image_bomb_from_its_header() {
    let dir = scratch_dir("diff_bomb");
    let path = dir.join("bomb.png");
    {
        let file = std::fs::File::create(&path).expect("create");
        let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), 60_000, 60_000);
        encoder.set_color(png::ColorType::Rgb);
        let writer = encoder.write_header().expect("header");
        drop(writer);
    }
    let output = rtx().arg("diff").arg(&path).arg(&path).output().expect("run rtx");
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("cannot read"));
}

#[test]
fn provenance_names_the_build_and_the_assets() {
    let dir = scratch_dir("provenance_build");
    let out = dir.join("galaxy.png");
    let status = rtx()
        .arg("render")
        .arg(common::scenes_dir().join("texture_galaxy.ron"))
        .arg("-o")
        .arg(&out)
        .args(["--width", "16", "--height", "10", "--quiet"])
        .status()
        .expect("run rtx");
    assert!(status.success());
    let bytes = std::fs::read(&out).expect("read");
    let provenance = rtx::output::read_provenance(&bytes).expect("provenance");
    assert_eq!(provenance.build, rtx::provenance::BUILD_ID);
    assert!(!provenance.build.is_empty());
    assert_eq!(provenance.assets_hash.len(), 16, "{provenance}");
}

#[test]
fn diff_exits_2_when_the_heat_map_cannot_be_written() {
    let a = common::scenes_dir().join("../tests/snapshots/minimal.png");
    let output = rtx()
        .arg("diff")
        .arg(&a)
        .arg(&a)
        .args(["-o", "/nonexistent-folder/heat.png"])
        .output()
        .expect("run rtx");
    assert_eq!(
        output.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

#[test]
fn a_fractional_integer_says_an_integer_is_expected() {
    // Regression: `width: 64.5` only said "Expected comma".
    match load_scene_text(
        "(camera: (width: 64.5), objects: [Sphere()])",
        "t.ron",
        &SceneOverrides::default(),
    ) {
        Err(SceneError::Syntax {
            message, location, ..
        }) => {
            assert!(message.contains("whole number is expected"), "{message}");
            assert_eq!((location.line, location.column), (1, 20));
        }
        _ => panic!("a fraction for an integer is a syntax error"),
    }
}

#[test]
fn diagnostics_come_in_file_order_as_human_short_or_json() {
    let dir = scratch_dir("message_formats");
    let path = dir.join("d.ron");
    std::fs::write(
        &path,
        "(\n  materials: {\"floor\": ()},\n  objects: [\n    Sphere(radius: -1),\n    Sphere(material: \"flor\"),\n  ],\n)\n",
    )
    .expect("write");
    let run = |format: &str| {
        let output = rtx()
            .args(["--message-format", format, "check"])
            .arg(&path)
            .output()
            .expect("run rtx");
        assert_eq!(output.status.code(), Some(2));
        String::from_utf8_lossy(&output.stderr).into_owned()
    };
    let human = run("human");
    assert!(human.contains("5 |     Sphere(material: \"flor\"),"), "{human}");
    assert!(human.contains("d.ron:5:12"), "the location is given: {human}");
    assert!(
        human.contains("^^^^^^^^^^^^^^^^"),
        "the whole field is underlined: {human}"
    );
    assert!(human.contains("= help: did you mean \"floor\"?"), "{human}");
    let short = run("short");
    let lines: Vec<&str> = short.lines().collect();
    assert!(
        lines[0].contains(":2:15: warning")
            && lines[1].contains(":4:12: error")
            && lines[2].contains(":5:12: error"),
        "{short}"
    );
    let json = run("json");
    let objects: Vec<&str> = json.lines().collect();
    assert_eq!(objects.len(), 3, "{json}");
    assert!(
        objects[2].contains("\"line\":5,\"column\":12,\"end_line\":5,\"end_column\":28"),
        "{json}"
    );
    assert!(objects[2].contains("\"path\":\"objects[1].material\""), "{json}");
}

/// A scene of `count` capped hyperboloids under four lights, some lights
/// inside some solids: the case whose light-inside-solid check was
/// quadratic. `unknown_names` gives every object a long material name that
/// is not defined, the case whose "did you mean" was quadratic.
fn many_object_scene(count: usize, unknown_names: bool) -> String {
    let mut text = String::from("(\n  lights: [\n");
    for i in 0..4 {
        text.push_str(&format!("    Point(position: ({}, 0.5, 0)),\n", i * 3));
    }
    text.push_str("  ],\n  materials: {\n");
    for i in 0..50 {
        text.push_str(&format!("    \"material_number_{i:04}_with_a_long_name\": (),\n"));
    }
    text.push_str("  },\n  objects: [\n");
    for i in 0..count {
        let material = if unknown_names {
            format!("missing_material_{i:08}_with_an_even_longer_name")
        } else {
            format!("material_number_{:04}_with_a_long_name", i % 50)
        };
        text.push_str(&format!(
            "    Hyperboloid(material: \"{material}\", transform: (translate: ({}, 0, {}))),\n",
            i % 1000,
            i / 1000
        ));
    }
    text.push_str("  ],\n)\n");
    text
}

/// The least of three timings of `load_scene_text`, in seconds.
fn fastest_load_seconds(text: &str) -> f64 {
    (0..3)
        .map(|_| {
            let start = std::time::Instant::now();
            let result = load_scene_text(text, "many.ron", &SceneOverrides::default());
            let seconds = start.elapsed().as_secs_f64();
            drop(result);
            seconds
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn validation_time_grows_linearly_with_the_object_count() {
    // Regression: the light-inside-solid warning rescanned every primitive
    // for each hyperboloid and light, and "did you mean" ran an unbounded
    // edit distance against every candidate: 20,000 objects took 30 s.
    // Ten times the objects must cost about ten times the time, not a
    // hundred. A ratio of two sizes in one run, not an absolute time; the
    // bound of 25 leaves room for a loaded machine and for cache effects.
    for unknown_names in [false, true] {
        let small = many_object_scene(10_000, unknown_names);
        let large = many_object_scene(100_000, unknown_names);
        let result = load_scene_text(&large, "many.ron", &SceneOverrides::default());
        assert_eq!(
            result.is_err(),
            unknown_names,
            "valid scene loads; unknown names fail"
        );
        let ratio = fastest_load_seconds(&large) / fastest_load_seconds(&small);
        assert!(
            ratio < 25.0,
            "100,000 objects took {ratio:.1}x the time of 10,000 (unknown names: {unknown_names})"
        );
    }
}

/// Starts a render whose output write blocks on a FIFO placed where the
/// temporary file will be, sends `signal` once rtx is inside the write,
/// and checks that rtx removes the temporary file, leaves the old output
/// alone and exits 130.
fn interrupt_during_the_write(signal: &str) {
    let dir = scratch_dir(&format!("interrupted_write_{signal}"));
    let out = dir.join("out.png");
    std::fs::write(&out, b"the previous output").expect("write");
    let mut child = rtx()
        .arg("render")
        .arg(common::scenes_dir().join("texture_galaxy.ron"))
        .arg("-o")
        .arg(&out)
        .args(["--width", "640", "--height", "480", "--spp", "1", "--quiet"])
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("run rtx");
    // The first write of the process is numbered 0: put a FIFO there
    // while rtx is still loading and rendering.
    let temporary = dir.join(format!(".out.png.rtx-tmp-{}-0", child.id()));
    let made = Command::new("mkfifo").arg(&temporary).status().expect("mkfifo");
    assert!(made.success(), "the FIFO is made before rtx reaches its write");
    // Opening the FIFO for reading lets rtx's open return; reading its
    // first bytes proves that rtx is inside the write, which then blocks
    // once the pipe is full (the PNG is far larger than a pipe).
    let mut fifo = std::fs::File::open(&temporary).expect("open FIFO");
    let mut first = [0u8; 8];
    std::io::Read::read_exact(&mut fifo, &mut first).expect("read the start of the PNG");
    assert_eq!(&first[1..4], b"PNG");
    let sent = Command::new("kill")
        .args([format!("-{signal}"), child.id().to_string()])
        .status()
        .expect("kill");
    assert!(sent.success());
    let status = child.wait().expect("wait");
    drop(fifo);
    assert_eq!(status.code(), Some(130), "an interrupted render exits 130");
    assert!(!temporary.exists(), "the temporary file is removed on {signal}");
    assert_eq!(std::fs::read(&out).expect("read"), b"the previous output");
}

#[test]
fn an_interrupt_during_the_write_removes_the_temporary_file() {
    interrupt_during_the_write("INT");
}

#[test]
fn a_termination_during_the_write_removes_the_temporary_file() {
    interrupt_during_the_write("TERM");
}
