//! `rtx converge`: error against run time for anti-aliasing and soft shadows.
//!
//! The sweep renders a scene at every anti-aliasing level with both pixel
//! samplers and at every soft-shadow level with the early exit on and off,
//! times each (median of several renders, loading excluded) and measures its
//! error against a high-sample reference. Two references are rendered with
//! different seeds; their mean is the reference and half their RMS
//! difference estimates its own remaining noise, which bounds the smallest
//! error the sweep can resolve.
//!
//! The anti-aliasing reference uses `reference_spp` stratified samples (and,
//! for soft-shadow scenes, the scene's shadow rays capped at 64, early exit
//! off). The soft-shadow sweep keeps the scene's own pixel sampling, so its
//! reference does too, with `50 * reference_spp / spp` shadow rays and the
//! early exit off: edges then contribute no error and the sweep isolates the
//! shadow estimator.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::image_metrics::{ErrorMetrics, compare, mean_signed_difference};
use crate::plot::{Series, log_log_chart, log_log_slope};
use crate::render::{Framebuffer, RenderError, RenderOptions, render};
use crate::sampling::SamplerKind;
use crate::scene::{SamplingSettings, Scene};

/// The anti-aliasing levels swept (samples per pixel).
pub const SWEPT_SAMPLES_PER_PIXEL: [u32; 5] = [1, 4, 16, 36, 64];
/// The soft-shadow levels swept (the report's Low, High, Extreme).
pub const SWEPT_SHADOW_RAYS: [u32; 3] = [10, 50, 500];
/// Linear difference between the converged soft shadow and the hard one
/// above which a pixel counts as penumbra (far below one 8-bit step, far
/// above rounding).
pub const PENUMBRA_THRESHOLD: f64 = 1e-9;
/// Most shadow rays per query in the anti-aliasing reference.
pub const REFERENCE_SHADOW_RAYS_CAP: u32 = 64;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvergenceOptions {
    /// Samples per pixel of the anti-aliasing reference.
    pub reference_spp: u32,
    /// Timed renders per setting; the median is reported (at least 3).
    pub runs: usize,
    pub threads: Option<usize>,
}

impl Default for ConvergenceOptions {
    fn default() -> Self {
        ConvergenceOptions {
            reference_spp: 256,
            runs: 3,
            threads: None,
        }
    }
}

/// One measured setting.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepResult {
    pub method: String,
    pub sampling: SamplingSettings,
    /// Median render time.
    pub seconds: f64,
    pub metrics: ErrorMetrics,
    /// Mean shadow rays per shading point and light (0 without shadows).
    pub shadow_rays_per_query: f64,
    /// The render's own noise estimate (RMS standard error); `None` for a
    /// deterministic render.
    pub noise_estimate: Option<f64>,
}

/// A reference image and what it cost.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceInfo {
    pub name: String,
    pub sampling: SamplingSettings,
    /// Time of one of the two reference renders.
    pub seconds: f64,
    /// Estimated RMSE of the averaged reference against the true image.
    pub own_rmse: f64,
}

/// The early exit's effect at one soft-shadow level, over penumbra pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct EarlyExitEffect {
    pub shadow_rays: u32,
    pub penumbra_pixels: usize,
    /// Mean of (early exit on - off) over penumbra pixels and channels.
    pub mean_bias: f64,
    /// Largest |on - off| over penumbra pixels and channels.
    pub max_difference: f64,
    /// Mean signed error against the reference, early exit on and off.
    pub mean_error_with: f64,
    pub mean_error_without: f64,
    pub seconds_with: f64,
    pub seconds_without: f64,
    pub rays_per_query_with: f64,
    pub rays_per_query_without: f64,
}

#[derive(Clone, Debug, PartialEq)]
pub struct ConvergenceReport {
    pub scene_name: String,
    pub width: u32,
    pub height: u32,
    pub threads: usize,
    pub runs: usize,
    pub references: Vec<ReferenceInfo>,
    pub results: Vec<SweepResult>,
    pub early_exit: Vec<EarlyExitEffect>,
}

/// "hard" or the shadow-ray count, for tables.
fn shadow_rays_label(sampling: &SamplingSettings) -> String {
    sampling
        .soft_shadow_rays
        .map_or("hard".to_string(), |n| n.to_string())
}

fn with_sampling(scene: &Scene, sampling: SamplingSettings, seed_offset: u64) -> Scene {
    let mut variant = scene.clone();
    variant.sampling = sampling;
    variant.seed = scene.seed.wrapping_add(seed_offset);
    variant
}

struct Sweep<'a> {
    options: &'a ConvergenceOptions,
    progress: &'a (dyn Fn(usize, usize) + Sync),
    done: usize,
    total: usize,
    threads: usize,
}

impl Sweep<'_> {
    fn render_once(
        &mut self,
        scene: &Scene,
    ) -> Result<(Framebuffer, crate::render::RenderStats), RenderError> {
        let options = RenderOptions {
            threads: self.options.threads,
            crop: None,
        };
        let result = render(scene, &options, &|| {})?;
        self.threads = result.1.threads;
        self.done += 1;
        (self.progress)(self.done, self.total);
        Ok(result)
    }

    /// Two seeds averaged into one reference.
    fn reference(
        &mut self,
        scene: &Scene,
        name: &str,
        sampling: SamplingSettings,
    ) -> Result<(Framebuffer, ReferenceInfo), RenderError> {
        let (first, stats) = self.render_once(&with_sampling(scene, sampling, 0))?;
        let (second, _) = self.render_once(&with_sampling(scene, sampling, 0x5eed))?;
        let difference = compare(&first, &second, None).rmse;
        let mean = Framebuffer {
            width: first.width,
            height: first.height,
            pixels: first
                .pixels
                .iter()
                .zip(&second.pixels)
                .map(|(a, b)| (*a + *b) * 0.5)
                .collect(),
        };
        let info = ReferenceInfo {
            name: name.to_string(),
            sampling,
            seconds: stats.seconds,
            own_rmse: difference / 2.0,
        };
        Ok((mean, info))
    }

    /// Median-timed renders of one setting, and its error.
    fn measure(
        &mut self,
        scene: &Scene,
        method: &str,
        sampling: SamplingSettings,
        reference: &Framebuffer,
    ) -> Result<(SweepResult, Framebuffer), RenderError> {
        let variant = with_sampling(scene, sampling, 0);
        let (image, stats) = self.render_once(&variant)?;
        let mut times = vec![stats.seconds];
        for _ in 1..self.options.runs.max(3) {
            times.push(self.render_once(&variant)?.1.seconds);
        }
        times.sort_by(f64::total_cmp);
        let counts = stats.counts;
        let result = SweepResult {
            method: method.to_string(),
            sampling,
            seconds: times[times.len() / 2],
            metrics: compare(&image, reference, None),
            shadow_rays_per_query: if counts.light_queries > 0 {
                counts.shadow as f64 / counts.light_queries as f64
            } else {
                0.0
            },
            noise_estimate: match stats.noise {
                crate::render::NoiseEstimate::Deterministic => None,
                estimate => Some(estimate.rms()),
            },
        };
        Ok((result, image))
    }
}

/// Runs the whole sweep. `progress(done, total)` is called after every
/// render.
pub fn run_convergence(
    scene: &Scene,
    scene_name: &str,
    options: &ConvergenceOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<ConvergenceReport, RenderError> {
    let runs = options.runs.max(3);
    let own = scene.sampling;
    let soft = scene.mode.shadow && own.soft_shadow_rays.is_some() && !scene.lights.is_empty();
    let aa_renders = 2 + 2 * SWEPT_SAMPLES_PER_PIXEL.len() * runs;
    let soft_renders = if soft {
        2 + 1 + 2 * SWEPT_SHADOW_RAYS.len() * runs
    } else {
        0
    };
    let mut sweep = Sweep {
        options,
        progress,
        done: 0,
        total: aa_renders + soft_renders,
        threads: 1,
    };
    let mut references = Vec::new();
    let mut results = Vec::new();
    let mut early_exit = Vec::new();

    let aa_reference_sampling = SamplingSettings {
        samples_per_pixel: options.reference_spp,
        sampler: SamplerKind::Stratified,
        soft_shadow_rays: own.soft_shadow_rays.map(|n| n.min(REFERENCE_SHADOW_RAYS_CAP)),
        early_exit: false,
    };
    let (aa_reference, info) = sweep.reference(scene, "anti-aliasing", aa_reference_sampling)?;
    references.push(info);
    for sampler in [SamplerKind::Stratified, SamplerKind::Sobol] {
        for spp in SWEPT_SAMPLES_PER_PIXEL {
            let sampling = SamplingSettings {
                samples_per_pixel: spp,
                sampler,
                ..own
            };
            let method = format!("AA {}", sampler.name());
            results.push(sweep.measure(scene, &method, sampling, &aa_reference)?.0);
        }
    }

    if soft {
        let shadow_reference_sampling = SamplingSettings {
            soft_shadow_rays: Some(50 * options.reference_spp / own.samples_per_pixel.max(1)),
            early_exit: false,
            ..own
        };
        let (shadow_reference, info) = sweep.reference(scene, "soft shadows", shadow_reference_sampling)?;
        references.push(info);
        let (hard, _) = sweep.render_once(&with_sampling(
            scene,
            SamplingSettings {
                soft_shadow_rays: None,
                ..own
            },
            0,
        ))?;
        // Penumbra: where the converged soft shadow differs from the hard one.
        let penumbra: Vec<bool> = shadow_reference
            .pixels
            .iter()
            .zip(&hard.pixels)
            .map(|(soft, hard)| (*soft - *hard).abs().max_element() > PENUMBRA_THRESHOLD)
            .collect();
        let mut images = Vec::new();
        for early in [true, false] {
            for rays in SWEPT_SHADOW_RAYS {
                let sampling = SamplingSettings {
                    soft_shadow_rays: Some(rays),
                    early_exit: early,
                    ..own
                };
                let method = format!("soft shadows (early exit {})", if early { "on" } else { "off" });
                let (result, image) = sweep.measure(scene, &method, sampling, &shadow_reference)?;
                images.push((rays, early, image, result.clone()));
                results.push(result);
            }
        }
        for rays in SWEPT_SHADOW_RAYS.into_iter().filter(|&r| r > 15) {
            let find = |early: bool| {
                images
                    .iter()
                    .find(|(r, e, _, _)| *r == rays && *e == early)
                    .expect("rendered above")
            };
            let (with, without) = (find(true), find(false));
            let penumbra_pixels = penumbra.iter().filter(|p| **p).count();
            let max_difference = with
                .2
                .pixels
                .iter()
                .zip(&without.2.pixels)
                .zip(&penumbra)
                .filter(|(_, inside)| **inside)
                .map(|((a, b), _)| (*a - *b).abs().max_element())
                .fold(0.0, f64::max);
            early_exit.push(EarlyExitEffect {
                shadow_rays: rays,
                penumbra_pixels,
                mean_bias: mean_signed_difference(&with.2, &without.2, &penumbra),
                max_difference,
                mean_error_with: mean_signed_difference(&with.2, &shadow_reference, &penumbra),
                mean_error_without: mean_signed_difference(&without.2, &shadow_reference, &penumbra),
                seconds_with: with.3.seconds,
                seconds_without: without.3.seconds,
                rays_per_query_with: with.3.shadow_rays_per_query,
                rays_per_query_without: without.3.shadow_rays_per_query,
            });
        }
    }

    Ok(ConvergenceReport {
        scene_name: scene_name.to_string(),
        width: scene.camera.width,
        height: scene.camera.height,
        threads: sweep.threads,
        runs,
        references,
        results,
        early_exit,
    })
}

impl ConvergenceReport {
    /// Methods in first-appearance order, with their (seconds, RMSE) points.
    pub fn series(&self) -> Vec<(String, Vec<(f64, f64)>)> {
        let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
        for result in &self.results {
            let point = (result.seconds, result.metrics.rmse);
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

    pub fn to_csv(&self) -> String {
        let mut csv = String::from(
            "method,sampler,spp,shadow_rays,early_exit,seconds,rmse,psnr_db,rel_mse,mean_abs,max_abs,shadow_rays_per_point,noise_estimate\n",
        );
        for r in &self.results {
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{:.6},{:.6e},{:.3},{:.6e},{:.6e},{:.6e},{:.3},{}",
                r.method,
                r.sampling.sampler.name(),
                r.sampling.samples_per_pixel,
                shadow_rays_label(&r.sampling),
                r.sampling.early_exit,
                r.seconds,
                r.metrics.rmse,
                r.metrics.psnr,
                r.metrics.relative_mse,
                r.metrics.mean_absolute,
                r.metrics.max_absolute,
                r.shadow_rays_per_query,
                r.noise_estimate.map_or(String::new(), |n| format!("{n:.6e}")),
            );
        }
        csv
    }

    /// The fastest measured setting whose RMSE is at most `target`.
    pub fn fastest_to(&self, target: f64) -> Option<&SweepResult> {
        self.results
            .iter()
            .filter(|r| r.metrics.rmse <= target)
            .min_by(|a, b| a.seconds.total_cmp(&b.seconds))
    }

    pub fn to_markdown(&self) -> String {
        let mut md = String::new();
        let _ = writeln!(md, "# Convergence: {}\n", self.scene_name);
        let _ = writeln!(
            md,
            "{}x{} pixels, {} thread(s), each time the median of {} renders (scene loading excluded).\n",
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
                r.method,
                r.sampling.samples_per_pixel,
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
        let _ = writeln!(md, "\n## Fitted slopes of log RMSE against log seconds\n");
        let _ = writeln!(md, "| method | slope |");
        let _ = writeln!(md, "|---|---|");
        for (method, slope) in self.slopes() {
            let _ = writeln!(
                md,
                "| {method} | {} |",
                slope.map_or("n/a".to_string(), |s| format!("{s:.2}"))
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
        let _ = writeln!(md, "\n## Fastest setting for a target error\n");
        let _ = writeln!(md, "| target RMSE | fastest setting | seconds | RMSE |");
        let _ = writeln!(md, "|---|---|---|---|");
        let floor = self.references.iter().map(|r| r.own_rmse).fold(0.0, f64::max);
        for target in [0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001] {
            if target < 2.0 * floor {
                continue;
            }
            match self.fastest_to(target) {
                Some(r) => {
                    let _ = writeln!(
                        md,
                        "| {target} | {}, {} spp, shadow rays {} | {:.4} | {:.3e} |",
                        r.method,
                        r.sampling.samples_per_pixel,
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
            move |source| crate::output::OutputError::Io { path, source }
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
