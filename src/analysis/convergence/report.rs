//! The sweep's outputs: CSV, a Markdown report and a log-log chart.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{ConvergenceReport, SweepResult, shadow_rays_label};
use crate::analysis::plot::{Series, log_log_chart, log_log_slope};

/// The samples per pixel of a row: the count, or for an adaptive row its
/// mean and cap.
fn samples_label(r: &SweepResult) -> String {
    match r.target_noise() {
        Some(_) => format!(
            "{:.1} (mean; up to {})",
            r.mean_samples_per_pixel, r.sampling.samples_per_pixel
        ),
        None => r.sampling.samples_per_pixel.to_string(),
    }
}

impl ConvergenceReport {
    /// Methods in first-appearance order, with their (seconds, RMSE) points.
    pub fn series(&self) -> Vec<(String, Vec<(f64, f64)>)> {
        self.series_against(|r| r.seconds)
    }

    /// Methods in first-appearance order, with their (x, RMSE) points.
    fn series_against(&self, x: impl Fn(&SweepResult) -> f64) -> Vec<(String, Vec<(f64, f64)>)> {
        let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for result in &self.results {
            let point = (x(result), result.metrics.rmse);
            match series.iter_mut().find(|(method, _)| *method == result.method) {
                Some((_, points)) => points.push(point),
                None => series.push((result.method.clone(), vec![point])),
            }
        }
        series
    }

    /// Fitted log-log slope of RMSE against seconds, per method.
    pub fn slopes(&self) -> Vec<(String, Option<f64>)> {
        self.series()
            .into_iter()
            .map(|(method, points)| {
                let slope = log_log_slope(&points);
                (method, slope)
            })
            .collect()
    }

    /// Fitted log-log slope of RMSE against rays per pixel, per method:
    /// the timing-free rate (-0.5 for independent samples, steeper for
    /// stratified ones on smooth integrands).
    pub fn slopes_against_rays(&self) -> Vec<(String, Option<f64>)> {
        self.series_against(|r| r.rays_per_pixel)
            .into_iter()
            .map(|(method, points)| (method, log_log_slope(&points)))
            .collect()
    }

    pub fn to_csv(&self) -> String {
        let mut csv = String::from(
            "method,reference,sampler,spp,shadow_rays,early_exit,rays_per_pixel,seconds,rmse,psnr_db,rel_mse,mean_abs,max_abs,shadow_rays_per_point,noise_estimate,target_noise,mean_spp\n",
        );
        for r in &self.results {
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{},{:.3},{:.6},{:.6e},{:.3},{:.6e},{:.6e},{:.6e},{:.3},{},{},{:.3}",
                r.method,
                self.references
                    .get(r.reference)
                    .map_or("?", |reference| reference.name.as_str()),
                r.sampling.sampler.name(),
                r.sampling.samples_per_pixel,
                shadow_rays_label(&r.sampling),
                r.sampling.early_exit,
                r.rays_per_pixel,
                r.seconds,
                r.metrics.rmse,
                r.metrics.psnr,
                r.metrics.relative_mse,
                r.metrics.mean_absolute,
                r.metrics.max_absolute,
                r.shadow_rays_per_query,
                r.noise_estimate.map_or(String::new(), |n| format!("{n:.6e}")),
                r.target_noise().map_or(String::new(), |n| n.to_string()),
                r.mean_samples_per_pixel,
            );
        }
        csv
    }

    /// The fastest setting measured against reference `reference` whose
    /// RMSE is at most `target` (errors against different references are
    /// not comparable).
    pub fn fastest_to(&self, target: f64, reference: usize) -> Option<&SweepResult> {
        self.results
            .iter()
            .filter(|r| r.reference == reference && r.metrics.rmse <= target)
            .min_by(|a, b| a.seconds.total_cmp(&b.seconds))
    }

    pub fn to_markdown(&self) -> String {
        let mut md = String::new();
        let _ = writeln!(md, "# Convergence: {}\n", self.scene_name);
        let _ = writeln!(
            md,
            "{}x{} pixels, {} thread(s), each time the fastest of {} renders (scene loading excluded).\n",
            self.width, self.height, self.threads, self.runs
        );
        let _ = writeln!(md, "## References\n");
        let _ = writeln!(
            md,
            "| reference | spp | sampler | shadow rays | seconds (one render) | own RMSE |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|");
        for r in &self.references {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {:.3} | {:.2e} |",
                r.name,
                r.sampling.samples_per_pixel,
                r.sampling.sampler.name(),
                r.sampling
                    .soft_shadow_rays
                    .map_or("hard".to_string(), |n| format!("{n}, early exit off")),
                r.seconds,
                r.own_rmse
            );
        }
        let _ = writeln!(
            md,
            "\nOwn RMSE: half the RMS difference of two references rendered with different seeds, i.e. the estimated error of their mean. Errors near it are not resolved.\n"
        );
        let _ = writeln!(md, "## Results\n");
        let _ = writeln!(
            md,
            "| method | spp | shadow rays | seconds | RMSE | PSNR dB | relMSE | mean abs | max abs | shadow rays / point | noise estimate |"
        );
        let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|---|");
        for r in &self.results {
            let _ = writeln!(
                md,
                "| {} | {} | {} | {:.4} | {:.3e} | {:.2} | {:.3e} | {:.3e} | {:.3} | {:.1} | {} |",
                match r.target_noise() {
                    Some(noise) => format!("{}, target {noise}", r.method),
                    None => r.method.clone(),
                },
                samples_label(r),
                shadow_rays_label(&r.sampling),
                r.seconds,
                r.metrics.rmse,
                r.metrics.psnr,
                r.metrics.relative_mse,
                r.metrics.mean_absolute,
                r.metrics.max_absolute,
                r.shadow_rays_per_query,
                r.noise_estimate.map_or("n/a".to_string(), |n| format!("{n:.2e}")),
            );
        }
        let _ = writeln!(md, "\n## Fitted slopes of log RMSE\n");
        let _ = writeln!(
            md,
            "Against log seconds (the fastest of the timed renders) and against log rays per pixel (free of timing noise).\n"
        );
        let _ = writeln!(md, "| method | slope against seconds | slope against rays |");
        let _ = writeln!(md, "|---|---|---|");
        for ((method, slope), (_, ray_slope)) in self.slopes().into_iter().zip(self.slopes_against_rays()) {
            let _ = writeln!(
                md,
                "| {method} | {} | {} |",
                slope.map_or("n/a".to_string(), |s| format!("{s:.2}")),
                ray_slope.map_or("n/a".to_string(), |s| format!("{s:.2}"))
            );
        }
        if !self.early_exit.is_empty() {
            let _ = writeln!(md, "\n## Early exit over penumbra pixels\n");
            let _ = writeln!(
                md,
                "| shadow rays | penumbra pixels | mean bias (on - off) | max abs (on - off) | mean error on | mean error off | seconds on | seconds off | rays/point on | rays/point off |"
            );
            let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
            for e in &self.early_exit {
                let _ = writeln!(
                    md,
                    "| {} | {} | {:+.2e} | {:.3} | {:+.2e} | {:+.2e} | {:.4} | {:.4} | {:.1} | {:.1} |",
                    e.shadow_rays,
                    e.penumbra_pixels,
                    e.mean_bias,
                    e.max_difference,
                    e.mean_error_with,
                    e.mean_error_without,
                    e.seconds_with,
                    e.seconds_without,
                    e.rays_per_query_with,
                    e.rays_per_query_without
                );
            }
        }
        if !self.adaptive.is_empty() {
            let _ = writeln!(md, "\n## Adaptive sampling against uniform\n");
            let _ = writeln!(
                md,
                "The fastest adaptive setting (`--target-noise`) whose RMSE is at most the uniform setting's, both against the anti-aliasing reference.\n"
            );
            let _ = writeln!(
                md,
                "| uniform setting | seconds | RMSE | adaptive setting | mean spp | seconds | RMSE | time, adaptive / uniform |"
            );
            let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
            for comparison in &self.adaptive {
                let u = &comparison.uniform;
                let uniform = format!(
                    "{}, {} spp, shadow rays {}",
                    u.method,
                    u.sampling.samples_per_pixel,
                    shadow_rays_label(&u.sampling)
                );
                match &comparison.adaptive {
                    Some(a) => {
                        let _ = writeln!(
                            md,
                            "| {uniform} | {:.4} | {:.3e} | {}, target {} | {:.1} | {:.4} | {:.3e} | **{:.2}** |",
                            u.seconds,
                            u.metrics.rmse,
                            a.method,
                            a.target_noise().unwrap_or(0.0),
                            a.mean_samples_per_pixel,
                            a.seconds,
                            a.metrics.rmse,
                            a.seconds / u.seconds
                        );
                    }
                    None => {
                        let _ = writeln!(
                            md,
                            "| {uniform} | {:.4} | {:.3e} | no swept target reached it | | | | |",
                            u.seconds, u.metrics.rmse
                        );
                    }
                }
            }
        }
        let _ = writeln!(md, "\n## Fastest setting for a target error\n");
        let _ = writeln!(
            md,
            "Ranked within each reference: errors against different references are not comparable.\n"
        );
        for (index, reference) in self.references.iter().enumerate() {
            let _ = writeln!(md, "Against the {} reference:\n", reference.name);
            let _ = writeln!(md, "| target RMSE | fastest setting | seconds | RMSE |");
            let _ = writeln!(md, "|---|---|---|---|");
            for target in [0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001] {
                if target < 2.0 * reference.own_rmse {
                    continue;
                }
                match self.fastest_to(target, index) {
                    Some(r) => {
                        let _ = writeln!(
                            md,
                            "| {target} | {}, {} spp, shadow rays {} | {:.4} | {:.3e} |",
                            r.method,
                            samples_label(r),
                            shadow_rays_label(&r.sampling),
                            r.seconds,
                            r.metrics.rmse
                        );
                    }
                    None => {
                        let _ = writeln!(md, "| {target} | not reached by any swept setting | | |");
                    }
                }
            }
            let _ = writeln!(md);
        }
        md
    }

    pub fn chart(&self) -> image::RgbImage {
        let slopes = self.slopes();
        let series: Vec<Series> = self
            .series()
            .into_iter()
            .zip(slopes)
            .map(|((method, points), (_, slope))| Series {
                label: match slope {
                    Some(s) => format!("{method} slope {s:.2}"),
                    None => method,
                },
                points,
            })
            .collect();
        log_log_chart(
            &format!("RMSE AGAINST TIME: {}", self.scene_name),
            "SECONDS",
            "RMSE",
            &series,
        )
    }

    /// Writes `convergence.csv`, `convergence.md` and `convergence.png`
    /// into `directory` (created if missing); returns their paths.
    pub fn write(&self, directory: &Path) -> Result<Vec<PathBuf>, crate::output::OutputError> {
        let io_error = |path: &Path| {
            let path = path.to_path_buf();
            move |cause| crate::output::OutputError::Io { path, cause }
        };
        std::fs::create_dir_all(directory).map_err(io_error(directory))?;
        let csv = directory.join("convergence.csv");
        std::fs::write(&csv, self.to_csv()).map_err(io_error(&csv))?;
        let md = directory.join("convergence.md");
        let text = self.to_markdown() + "\n![RMSE against seconds](convergence.png)\n";
        std::fs::write(&md, text).map_err(io_error(&md))?;
        let png = directory.join("convergence.png");
        let chart = self.chart();
        crate::output::write_image_atomically(&png, chart.width(), chart.height(), chart.as_raw(), None)?;
        Ok(vec![csv, md, png])
    }
}
