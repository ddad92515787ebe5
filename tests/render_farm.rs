//! Farm renders: tiles from `rtx render --tile K/N` merge into the same
//! bytes as one `rtx render`, and `rtx merge` refuses tiles that do not
//! belong together (exit 2, no output written). The last test runs the
//! whole workflow on a real single-node Slurm (tests/slurm/farm_test.sh).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{output_text as text, path_str as path, run_rtx as rtx, scenes_dir, scratch_dir};

/// Renders tile `k` of `n` of `scene` into `dir`, returning its path.
fn render_tile(dir: &Path, scene: &Path, k: u32, n: u32, extra: &[&str]) -> PathBuf {
    let out = dir.join(format!("tile_{k}.png"));
    let tile = format!("{k}/{n}");
    let mut args = vec![
        "render",
        path(scene),
        "--tile",
        &tile,
        "-o",
        path(&out),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    let output = rtx(&args);
    assert!(output.status.success(), "{}", text(&output));
    out
}

fn render_full(dir: &Path, scene: &Path, name: &str, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let mut args = vec!["render", path(scene), "-o", path(&out), "--quiet"];
    args.extend_from_slice(extra);
    let output = rtx(&args);
    assert!(output.status.success(), "{}", text(&output));
    out
}

fn merge(tiles: &[PathBuf], out: &Path) -> Output {
    let mut args = vec!["merge"];
    args.extend(tiles.iter().map(|t| path(t)));
    args.extend(["-o", path(out)]);
    rtx(&args)
}

const SMALL: [&str; 4] = ["--width", "64", "--height", "48"];

#[test]
fn merged_tiles_are_byte_identical_to_the_one_machine_render() {
    let dir = scratch_dir("farm_identical");
    for (scene, extra) in [
        ("refraction.ron", vec!["--spp", "4"]),
        ("texture_galaxy.ron", vec![]),
        ("soft_shadow.ron", vec!["--format", "png16"]),
    ] {
        let scene = scenes_dir().join(scene);
        let mut options: Vec<&str> = SMALL.to_vec();
        options.extend(&extra);
        let full = render_full(&dir, &scene, "full.png", &options);
        for split in ["cost", "rows"] {
            let mut tile_options = options.clone();
            tile_options.extend(["--split", split]);
            // Different thread counts per tile: the bytes must not care.
            let tiles: Vec<PathBuf> = (0..5)
                .map(|k| {
                    let threads = (1 + k % 2).to_string();
                    let mut with_threads = tile_options.clone();
                    with_threads.extend(["--threads", &threads]);
                    render_tile(&dir, &scene, k, 5, &with_threads)
                })
                .collect();
            let merged = dir.join("merged.png");
            let output = merge(&tiles, &merged);
            assert!(output.status.success(), "{}", text(&output));
            assert_eq!(
                std::fs::read(&full).expect("full"),
                std::fs::read(&merged).expect("merged"),
                "{} ({split}): merged bytes differ from the one-machine render",
                scene.display()
            );
        }
    }
}

#[test]
fn crops_that_cover_the_image_merge_too() {
    let dir = scratch_dir("farm_crops");
    let scene = scenes_dir().join("hyperboloid.ron");
    let full = render_full(&dir, &scene, "full.png", &SMALL);
    let mut tiles = Vec::new();
    for (i, crop) in ["0,0,40,30", "40,0,24,30", "0,30,64,18"].iter().enumerate() {
        let out = dir.join(format!("crop_{i}.png"));
        let mut args = vec!["render", path(&scene), "--crop", crop, "-o", path(&out), "-q"];
        args.extend(SMALL);
        assert!(rtx(&args).status.success());
        tiles.push(out);
    }
    let merged = dir.join("merged.png");
    let output = merge(&tiles, &merged);
    assert!(output.status.success(), "{}", text(&output));
    assert_eq!(
        std::fs::read(&full).expect("full"),
        std::fs::read(&merged).expect("merged")
    );
    // Without the last crop, the uncovered pixels are named.
    let output = merge(&tiles[..2], &dir.join("partial.png"));
    assert_eq!(output.status.code(), Some(2), "{}", text(&output));
    assert!(
        text(&output).contains("1152 pixels") && text(&output).contains("(0, 30)"),
        "{}",
        text(&output)
    );
}

/// Asserts that merging `tiles` fails with exit 2, a message containing
/// each of `needles`, and no output file.
fn assert_refused(dir: &Path, tiles: &[PathBuf], needles: &[&str]) {
    let out = dir.join("refused.png");
    let output = merge(tiles, &out);
    assert_eq!(output.status.code(), Some(2), "{}", text(&output));
    for needle in needles {
        assert!(
            text(&output).contains(needle),
            "missing {needle:?}: {}",
            text(&output)
        );
    }
    assert!(!out.exists(), "a refused merge writes nothing");
}

#[test]
fn merge_refuses_tiles_that_do_not_belong_together() {
    let dir = scratch_dir("farm_refusals");
    let scene = scenes_dir().join("hyperboloid.ron");
    let tiles: Vec<PathBuf> = (0..4).map(|k| render_tile(&dir, &scene, k, 4, &SMALL)).collect();

    // Missing tiles are named, with the resubmission.
    assert_refused(
        &dir,
        &[tiles[0].clone(), tiles[2].clone()],
        &["missing tiles 1,3 of 4", "sbatch --array=1,3"],
    );
    // A tile given twice.
    let mut twice = tiles.clone();
    twice.push(tiles[1].clone());
    assert_refused(&dir, &twice, &["overlap", "tile 1/4"]);
    // A tile of another scene.
    let other_dir = dir.join("other");
    std::fs::create_dir_all(&other_dir).expect("dir");
    let other_scene = render_tile(&other_dir, &scenes_dir().join("minimal.ron"), 2, 4, &SMALL);
    assert_refused(
        &dir,
        &[tiles[0].clone(), tiles[1].clone(), other_scene, tiles[3].clone()],
        &["not from the same render", "rtx-scene-hash"],
    );
    // A tile with other settings.
    let mut more_samples: Vec<&str> = SMALL.to_vec();
    more_samples.extend(["--spp", "4"]);
    let other_settings = render_tile(&other_dir, &scene, 2, 4, &more_samples);
    assert_refused(
        &dir,
        &[
            tiles[0].clone(),
            tiles[1].clone(),
            other_settings,
            tiles[3].clone(),
        ],
        &["rtx-settings-hash", "rtx-spp"],
    );
    // A tile of another plan.
    let other_plan = render_tile(&other_dir, &scene, 2, 5, &SMALL);
    assert_refused(
        &dir,
        &[tiles[0].clone(), tiles[1].clone(), other_plan, tiles[3].clone()],
        &["tile 2/5", "of 4 tiles"],
    );
    // A 16-bit tile among 8-bit ones.
    let mut sixteen: Vec<&str> = SMALL.to_vec();
    sixteen.extend(["--format", "png16"]);
    let deep = render_tile(&other_dir, &scene, 2, 4, &sixteen);
    assert_refused(
        &dir,
        &[tiles[0].clone(), tiles[1].clone(), deep, tiles[3].clone()],
        &["16-bit", "--format"],
    );
    // Overlapping crops.
    let crop = |name: &str, rect: &str| {
        let out = dir.join(name);
        let mut args = vec!["render", path(&scene), "--crop", rect, "-o", path(&out), "-q"];
        args.extend(SMALL);
        assert!(rtx(&args).status.success());
        out
    };
    assert_refused(
        &dir,
        &[crop("a.png", "0,0,64,30"), crop("b.png", "0,20,64,28")],
        &["overlap", "0,0,64,30", "0,20,64,28"],
    );
    // Files rtx did not write as tiles.
    let bmp = dir.join("plain.bmp");
    let mut args = vec!["render", path(&scene), "-o", path(&bmp), "-q"];
    args.extend(SMALL);
    assert!(rtx(&args).status.success());
    assert_refused(&dir, &[bmp], &["carries no rtx provenance"]);
    assert_refused(&dir, &[dir.join("absent.png")], &["cannot read tile"]);
}

#[test]
fn plan_lists_every_tile_and_the_array_range() {
    let scene = scenes_dir().join("refraction.ron");
    let output = rtx(&[
        "plan",
        path(&scene),
        "--tiles",
        "4",
        "--width",
        "64",
        "--height",
        "40",
    ]);
    assert!(output.status.success(), "{}", text(&output));
    let listing = text(&output);
    let rows: u32 = listing
        .lines()
        .filter(|l| l.starts_with("tile "))
        .map(|l| {
            let rect = l
                .split("--crop ")
                .nth(1)
                .and_then(|r| r.split_whitespace().next())
                .expect("crop");
            rect.split(',')
                .nth(3)
                .and_then(|h| h.parse::<u32>().ok())
                .expect("height")
        })
        .sum();
    assert_eq!(rows, 40, "the bands cover every row once: {listing}");
    assert!(listing.contains("#SBATCH --array=0-3"), "{listing}");
    let array = rtx(&["plan", path(&scene), "--tiles", "4", "--array", "--height", "40"]);
    assert_eq!(String::from_utf8_lossy(&array.stdout).trim(), "0-3");
    let too_many = rtx(&["plan", path(&scene), "--tiles", "41", "--height", "40"]);
    assert_eq!(too_many.status.code(), Some(2), "{}", text(&too_many));
    assert!(
        text(&too_many).contains("between 1 and 40 tiles"),
        "{}",
        text(&too_many)
    );
    let bad_index = rtx(&["render", path(&scene), "--tile", "4/4", "-o", "x.png"]);
    assert_eq!(bad_index.status.code(), Some(2));
    assert!(
        text(&bad_index).contains("K must be below N"),
        "{}",
        text(&bad_index)
    );
}

/// The whole workflow on a real Slurm. It needs Debian's slurmctld,
/// slurmd, slurm-client and munge, which `.ci/run` installs; elsewhere it
/// is skipped with the reason printed, unless RTX_REQUIRE_SLURM=1 says
/// that Slurm must be there.
#[test]
fn a_slurm_job_array_renders_tiles_that_merge_into_the_one_machine_image() {
    let missing: Vec<&str> = ["slurmctld", "slurmd", "sbatch", "munged"]
        .into_iter()
        .filter(|tool| {
            !Command::new("sh")
                .args(["-c", &format!("command -v {tool}")])
                .output()
                .is_ok_and(|o| o.status.success())
        })
        .collect();
    if !missing.is_empty() {
        assert!(
            std::env::var_os("RTX_REQUIRE_SLURM").is_none(),
            "RTX_REQUIRE_SLURM is set but {missing:?} are not installed"
        );
        eprintln!(
            "skipped: {missing:?} not installed (apt-get install --no-install-recommends slurmctld slurmd slurm-client munge)"
        );
        return;
    }
    let work = scratch_dir("slurm_farm");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let output = Command::new("bash")
        .arg(root.join("tests/slurm/farm_test.sh"))
        .arg(&work)
        .env("RTX", env!("CARGO_BIN_EXE_rtx"))
        .output()
        .expect("run farm_test.sh");
    assert!(output.status.success(), "{}", text(&output));
    assert!(text(&output).contains("farm_test: ok"), "{}", text(&output));
}
