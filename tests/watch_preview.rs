//! `rtx watch`: re-renders on every save of the scene or of a file it
//! uses, cancels a render a newer save makes stale, keeps the last good
//! image through a broken save, and serves a preview page that a real
//! headless browser shows.

mod common;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::scratch_dir;

/// A running `rtx watch`, killed when dropped (also when a test fails).
struct Watching {
    child: Child,
    lines: mpsc::Receiver<String>,
    seen: Vec<String>,
    address: String,
}

impl Drop for Watching {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Watching {
    fn start(scene: &Path, output: &Path, extra: &[&str]) -> Watching {
        let mut child = Command::new(env!("CARGO_BIN_EXE_rtx"))
            .arg("watch")
            .arg(scene)
            .arg("-o")
            .arg(output)
            .args(["--serve", "127.0.0.1:0", "--debounce-ms", "100"])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start rtx watch");
        let (sender, lines) = mpsc::channel();
        for stream in [
            Box::new(child.stdout.take().expect("stdout")) as Box<dyn Read + Send>,
            Box::new(child.stderr.take().expect("stderr")),
        ] {
            let sender = sender.clone();
            std::thread::spawn(move || {
                for line in BufReader::new(stream).lines().map_while(Result::ok) {
                    let _ = sender.send(line);
                }
            });
        }
        let mut watching = Watching {
            child,
            lines,
            seen: Vec::new(),
            address: String::new(),
        };
        let line = watching.wait_for_line("preview: http://");
        watching.address = line
            .trim_start_matches("preview: http://")
            .trim_end_matches('/')
            .to_string();
        watching
    }

    /// Waits (at most 60 s) for an output line containing `needle`.
    fn wait_for_line(&mut self, needle: &str) -> String {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            if let Some(line) = self.seen.iter().position(|l| l.contains(needle)) {
                return self.seen.drain(..=line).next_back().expect("line");
            }
            let left = deadline.saturating_duration_since(Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => self.seen.push(line),
                Err(_) => panic!("no line with {needle:?}; seen: {:#?}", self.seen),
            }
        }
    }

    fn get(&self, path: &str) -> (u16, Vec<u8>) {
        let mut stream = TcpStream::connect(&self.address).expect("connect");
        write!(stream, "GET {path} HTTP/1.0\r\nHost: {}\r\n\r\n", self.address).expect("request");
        let mut response = Vec::new();
        stream.read_to_end(&mut response).expect("response");
        let split = response
            .windows(4)
            .position(|w| w == b"\r\n\r\n")
            .expect("headers");
        let head = String::from_utf8_lossy(&response[..split]).to_string();
        let code = head
            .split_whitespace()
            .nth(1)
            .and_then(|c| c.parse().ok())
            .expect("status");
        (code, response[split + 4..].to_vec())
    }

    fn state(&self) -> serde_json::Value {
        serde_json::from_slice(&self.get("/state").1).expect("state is JSON")
    }

    /// Polls `/state` (at most 60 s) until `ready` holds.
    fn wait_for_state(&self, what: &str, ready: impl Fn(&serde_json::Value) -> bool) -> serde_json::Value {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let state = self.state();
            if ready(&state) {
                return state;
            }
            assert!(Instant::now() < deadline, "waiting for {what}; state: {state}");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

/// Writes a file the way an editor saves: a new file renamed over the old.
fn save(path: &Path, text: &str) {
    let temporary = path.with_extension("saving");
    std::fs::write(&temporary, text).expect("write");
    std::fs::rename(&temporary, path).expect("rename");
}

/// A copy of the textured gallery scene with its textures, in `dir`.
fn textured_scene(dir: &Path) -> PathBuf {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    std::fs::create_dir_all(dir.join("scenes")).expect("dir");
    std::fs::create_dir_all(dir.join("textures")).expect("dir");
    for texture in ["galaxy.png", "planet.png", "marble.png"] {
        std::fs::copy(
            root.join("textures").join(texture),
            dir.join("textures").join(texture),
        )
        .expect("copy");
    }
    let scene = dir.join("scenes/galaxy.ron");
    std::fs::copy(root.join("scenes/texture_galaxy.ron"), &scene).expect("copy");
    scene
}

#[test]
fn watch_rerenders_on_saves_of_the_scene_and_its_textures_and_survives_a_broken_save() {
    let dir = scratch_dir("watch_saves");
    let scene = textured_scene(&dir);
    let output = dir.join("out.png");
    let mut watching = Watching::start(&scene, &output, &["--width", "80", "--height", "60"]);
    watching.wait_for_line("(pass 1 of 1");
    let first = watching.wait_for_state("the first image", |s| {
        s["status"] == "done" && s["image_version"] == 1
    });
    assert!(
        first["summary"].as_str().is_some_and(|s| s.contains("rays")),
        "{first}"
    );
    let first_image = std::fs::read(&output).expect("the output is written");
    let (code, served) = watching.get("/image.png");
    assert_eq!(code, 200);
    assert!(served.starts_with(b"\x89PNG"));

    // A save that changes the picture.
    let original = std::fs::read_to_string(&scene).expect("read");
    let edited = original.replacen("fov: 45", "fov: 25", 1);
    assert_ne!(edited, original);
    save(&scene, &edited);
    watching.wait_for_state("the edited image", |s| {
        s["status"] == "done" && s["image_version"] == 2
    });
    let second_image = std::fs::read(&output).expect("read");
    assert_ne!(first_image, second_image, "the edit changed the image");

    // A texture changes: the scene is rendered again.
    let marble = dir.join("textures/marble.png");
    image::RgbImage::from_pixel(8, 8, image::Rgb([255, 0, 0]))
        .save(dir.join("textures/red.png"))
        .expect("write texture");
    std::fs::rename(dir.join("textures/red.png"), &marble).expect("replace texture");
    watching.wait_for_state("the re-textured image", |s| {
        s["status"] == "done" && s["image_version"] == 3
    });
    assert_ne!(std::fs::read(&output).expect("read"), second_image);
    let third_image = std::fs::read(&output).expect("read");

    // A broken save: diagnostics, and the last good image stays.
    save(
        &scene,
        &edited.replacen("material: \"", "material: \"no_such_", 1),
    );
    watching.wait_for_line("keeping the last good image");
    let broken = watching.wait_for_state("the error", |s| s["status"] == "error");
    let diagnostics = broken["diagnostics"].to_string();
    assert!(
        diagnostics.contains("unknown material") && diagnostics.contains("galaxy.ron:"),
        "{broken}"
    );
    assert_eq!(broken["image_version"], 3);
    assert_eq!(
        std::fs::read(&output).expect("read"),
        third_image,
        "the last good image is kept"
    );

    // The next good save recovers.
    save(&scene, &original);
    watching.wait_for_state("the recovered image", |s| {
        s["status"] == "done" && s["image_version"] == 4
    });
}

#[test]
fn a_save_during_a_render_cancels_it() {
    let dir = scratch_dir("watch_cancel");
    let scene = dir.join("slow.ron");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("scenes/soft_shadow.ron")).expect("read");
    save(&scene, &text);
    // The 1-spp preview is quick; the 256-spp pass takes seconds.
    let mut watching = Watching::start(
        &scene,
        &dir.join("out.png"),
        &[
            "--width",
            "160",
            "--height",
            "120",
            "--spp",
            "256",
            "--threads",
            "1",
        ],
    );
    watching.wait_for_line("(pass 1 of 2: 1 spp preview)");
    save(&scene, &format!("{text}\n// edited\n"));
    watching.wait_for_line("the render in progress is cancelled");
    watching.wait_for_line("(pass 1 of 2: 1 spp preview)");
}

/// Chromium's flags for a headless run on a machine without a network.
fn chromium(profile: &Path) -> Command {
    let mut command = Command::new("chromium");
    command.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--virtual-time-budget=3000",
    ]);
    command.arg(format!("--user-data-dir={}", profile.display()));
    command
}

/// The preview page as a headless Chromium shows it, after its script ran.
fn page_in_browser(profile: &Path, url: &str) -> String {
    let output = chromium(profile)
        .arg("--dump-dom")
        .arg(url)
        .stderr(Stdio::null())
        .output()
        .expect("run chromium");
    assert!(output.status.success(), "chromium failed");
    String::from_utf8_lossy(&output.stdout).to_string()
}

/// Needs Debian's chromium, which `.ci/run` installs; skipped elsewhere,
/// with the reason printed, unless RTX_REQUIRE_CHROMIUM=1.
#[test]
fn the_preview_page_shows_the_new_image_and_then_the_error_in_a_browser() {
    let have_chromium = Command::new("chromium")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !have_chromium {
        assert!(
            std::env::var_os("RTX_REQUIRE_CHROMIUM").is_none(),
            "RTX_REQUIRE_CHROMIUM is set but chromium is not installed"
        );
        eprintln!("skipped: chromium is not installed (apt-get install chromium)");
        return;
    }
    let dir = scratch_dir("watch_browser");
    let scene = textured_scene(&dir);
    let watching = Watching::start(&scene, &dir.join("out.png"), &["--width", "80", "--height", "60"]);
    watching.wait_for_state("the first image", |s| {
        s["status"] == "done" && s["image_version"] == 1
    });
    let url = format!("http://{}/", watching.address);
    let profile = dir.join("chromium-profile");
    let page = page_in_browser(&profile, &url);
    assert!(page.contains("src=\"/image.png?v=1\""), "{page}");
    assert!(page.contains("class=\"done\""), "{page}");
    assert!(page.contains("Mrays/s"), "the summary line is shown: {page}");

    let original = std::fs::read_to_string(&scene).expect("read");
    save(&scene, &original.replacen("fov: 45", "fov: 25", 1));
    watching.wait_for_state("the edited image", |s| {
        s["status"] == "done" && s["image_version"] == 2
    });
    let page = page_in_browser(&profile, &url);
    assert!(
        page.contains("src=\"/image.png?v=2\""),
        "the page shows the new image: {page}"
    );

    save(
        &scene,
        &original.replacen("material: \"", "material: \"no_such_", 1),
    );
    watching.wait_for_state("the error", |s| s["status"] == "error");
    let page = page_in_browser(&profile, &url);
    assert!(page.contains("class=\"error\""), "{page}");
    assert!(
        page.contains("unknown material"),
        "the page shows the diagnostics: {page}"
    );
    assert!(
        page.contains("src=\"/image.png?v=2\""),
        "and keeps the last good image: {page}"
    );
    // A screenshot, for people looking at a failure.
    let _ = chromium(&profile)
        .arg(format!("--screenshot={}", dir.join("preview.png").display()))
        .arg("--window-size=640,480")
        .arg(&url)
        .stderr(Stdio::null())
        .output();
}
