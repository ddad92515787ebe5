//! Plots the CSV of `benches/scaling.sh`: render time against the number of
//! spheres, log-log, for rtx and (where measured) POV-Ray.
//!
//! `cargo run --release --example plot_scaling -- scaling.csv scaling.png`

use rtx::analysis::plot::{Series, log_log_chart};

fn main() {
    let arguments: Vec<String> = std::env::args().skip(1).collect();
    let [csv, png] = arguments.as_slice() else {
        eprintln!("usage: plot_scaling CSV PNG");
        std::process::exit(2);
    };
    let text = match std::fs::read_to_string(csv) {
        Ok(text) => text,
        Err(error) => {
            eprintln!("cannot read {csv}: {error}");
            std::process::exit(2);
        }
    };
    let mut rtx_points = Vec::new();
    let mut povray_points = Vec::new();
    for line in text.lines().skip(1) {
        let fields: Vec<&str> = line.split(',').collect();
        let number = |i: usize| fields.get(i).and_then(|f| f.parse::<f64>().ok());
        if let (Some(n), Some(render)) = (number(0), number(2)) {
            rtx_points.push((n, render));
        }
        if let (Some(n), Some(render)) = (number(0), number(6)) {
            povray_points.push((n, render));
        }
    }
    let mut series = vec![Series {
        label: "rtx render s".to_string(),
        points: rtx_points,
    }];
    if !povray_points.is_empty() {
        series.push(Series {
            label: "POV-Ray 3.7 render s".to_string(),
            points: povray_points,
        });
    }
    let chart = log_log_chart("many_spheres, 640x480, 1 spp", "spheres", "seconds", &series);
    if let Err(error) = rtx::output::write_image_atomically(
        std::path::Path::new(png),
        chart.width(),
        chart.height(),
        chart.as_raw(),
        None,
    ) {
        eprintln!("{error}");
        std::process::exit(1);
    }
}
