//! The soft-shadow early exit's bias for the disc points rtx uses, against
//! the closed form for independent rays.
//!
//! `cargo run --release --example early_exit_bias OUT_DIR [SCRAMBLES]`
//! (default 20000). For each visibility V and ray count N, a straight
//! occluder edge blocks 1 - V of the light's disc; the mean early-exit
//! estimate over SCRAMBLES Owen scrambles (and as many edge directions)
//! minus V is the measured bias. Writes `OUT_DIR/early_exit_bias.csv` and
//! `OUT_DIR/early_exit_bias.md` (a table made from the CSV's numbers).

use std::fmt::Write as _;
use std::path::PathBuf;

use rtx::integrator::visibility::{early_exit_bias, early_exit_bias_of_disc_points};

fn main() {
    let arguments: Vec<String> = std::env::args().skip(1).collect();
    let Some(out) = arguments.first().map(PathBuf::from) else {
        eprintln!("usage: early_exit_bias OUT_DIR [SCRAMBLES]");
        std::process::exit(2);
    };
    let scrambles: u32 = arguments
        .get(1)
        .map_or(20_000, |n| n.parse().expect("a whole number"));
    std::fs::create_dir_all(&out).expect("create the output folder");
    let mut csv = String::from("visibility,shadow_rays,bias_disc_points,bias_independent_rays\n");
    let mut table = format!(
        "Straight occluder edge, {scrambles} scrambles and edge directions per cell; bias = mean estimate - V.\n\n\
         | V | N = 50: rtx's disc points | N = 50: independent rays | N = 500: rtx's disc points | N = 500: independent rays |\n|---|---|---|---|---|\n"
    );
    for v in [0.02, 0.05, 0.5, 0.8, 0.9, 0.94, 0.97, 0.99] {
        let mut cells = Vec::new();
        for rays in [50, 500] {
            let measured = early_exit_bias_of_disc_points(v, rays, scrambles);
            let independent = early_exit_bias(v, rays);
            writeln!(csv, "{v},{rays},{measured:.6e},{independent:.6e}").expect("write to a string");
            cells.push(format!("{measured:+.4} | {independent:+.4}"));
        }
        writeln!(table, "| {v} | {} | {} |", cells[0], cells[1]).expect("write to a string");
    }
    std::fs::write(out.join("early_exit_bias.csv"), csv).expect("write the CSV");
    std::fs::write(out.join("early_exit_bias.md"), table).expect("write the table");
}
