//! What a render did and what it cost: ray counts, time, threads and the
//! render's estimate of its own noise. Its `Display` is the summary line
//! `rtx render` prints, so every front end reports a render the same way.

use std::fmt;

use crate::accel::AcceleratorSummary;
use crate::integrator::RayCounts;
use crate::render::SampleBudget;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderStats {
    pub counts: RayCounts,
    pub seconds: f64,
    pub threads: usize,
    pub samples_per_pixel: u32,
    /// Size of the rendered area in pixels.
    pub width: u32,
    pub height: u32,
    /// The render's estimate of its own noise.
    pub noise: NoiseEstimate,
    /// How the samples were budgeted, and what that came to.
    pub budget: BudgetOutcome,
    /// Decoded textures the world holds: how many, and their bytes.
    pub textures: TextureMemory,
    /// The accelerator the world's ray queries use, built at load.
    pub accelerator: AcceleratorSummary,
    /// Triangle meshes the world holds (each once, however many instances).
    pub meshes: MeshMemory,
}

/// Triangle meshes of a world: distinct meshes, instances, triangles and
/// bytes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshMemory {
    pub meshes: usize,
    pub instances: usize,
    pub triangles: usize,
    pub bytes: usize,
    /// Seconds their BVHs took to build, in all.
    pub build_seconds: f64,
}

/// What a sample budget came to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BudgetOutcome {
    pub budget: SampleBudget,
    /// Camera samples per pixel, averaged over the rendered area.
    pub mean_samples_per_pixel: f64,
    /// Pixels that reached the most samples allowed above the noise target.
    pub unmet_pixels: u64,
    /// Passes a time budget completed.
    pub passes: Option<u32>,
}

/// Decoded texture memory of a world.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TextureMemory {
    pub count: usize,
    pub bytes: usize,
}

/// An image's noise, estimated from the render itself (no reference): the
/// root mean square over pixels and channels of each pixel's standard
/// error, in linear units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NoiseEstimate {
    /// From the spread of each pixel's independent replicate means:
    /// unbiased for the variance of the pixel (`docs/convergence.md`
    /// measures it against the true error).
    Replicates { rms: f64, replicates: u32 },
    /// From the spread of each pixel's samples (two or more per pixel):
    /// sample standard deviation / sqrt(spp). Stratified samples are not
    /// independent, so this is an upper bound.
    SampleVariance(f64),
    /// One sample per pixel with soft shadows: from the binomial variance
    /// of each soft-shadow estimate, propagated to the pixel: an upper
    /// bound (the disc points are stratified), and 0 after an early exit.
    ShadowRayVariance(f64),
    /// One sample per pixel and no soft shadows: nothing is random, the
    /// image has no noise (aliasing is error, not noise).
    Deterministic,
}

impl NoiseEstimate {
    /// The RMS standard error (0 when deterministic).
    pub fn rms(&self) -> f64 {
        match self {
            NoiseEstimate::Replicates { rms, .. }
            | NoiseEstimate::SampleVariance(rms)
            | NoiseEstimate::ShadowRayVariance(rms) => *rms,
            NoiseEstimate::Deterministic => 0.0,
        }
    }
}

impl RenderStats {
    pub fn rays_per_second(&self) -> f64 {
        if self.seconds > 0.0 {
            self.counts.total() as f64 / self.seconds
        } else {
            0.0
        }
    }
}

/// The summary line, without the output file's name: size, rays by kind,
/// time, throughput, threads, samples and noise, the non-finite guard's
/// count and, when the world has any, texture memory.
impl fmt::Display for RenderStats {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let c = &self.counts;
        write!(
            f,
            "{}x{}, rays: {} camera, {} shadow, {} reflection, {} refraction; {:.3} s, {:.2} Mrays/s, {} thread{}",
            self.width,
            self.height,
            c.camera,
            c.shadow,
            c.reflection,
            c.refraction,
            self.seconds,
            self.rays_per_second() / 1e6,
            self.threads,
            if self.threads == 1 { "" } else { "s" },
        )?;
        match self.budget.budget {
            SampleBudget::Fixed => write!(f, "; {} spp", self.samples_per_pixel)?,
            SampleBudget::TargetNoise {
                noise,
                min_samples_per_pixel,
            } => {
                write!(
                    f,
                    "; adaptive to noise {noise}: {min_samples_per_pixel}-{} spp, mean {:.1}",
                    self.samples_per_pixel, self.budget.mean_samples_per_pixel
                )?;
                if self.budget.unmet_pixels > 0 {
                    write!(
                        f,
                        ", {} pixels above the target at the {} spp cap",
                        self.budget.unmet_pixels, self.samples_per_pixel
                    )?;
                }
            }
            SampleBudget::TimeBudget { seconds } => write!(
                f,
                "; time budget {seconds} s: {} passes, {} spp",
                self.budget.passes.unwrap_or(0),
                self.samples_per_pixel
            )?,
        }
        match self.noise {
            NoiseEstimate::Replicates { rms, replicates } => write!(
                f,
                ", noise (RMS standard error, from {replicates} replicates) {rms:.5}"
            )?,
            NoiseEstimate::SampleVariance(noise) => write!(
                f,
                ", noise (RMS standard error, from sample variance: an upper bound) {noise:.5}"
            )?,
            NoiseEstimate::ShadowRayVariance(noise) => write!(
                f,
                ", noise (RMS standard error, from shadow-ray variance: an upper bound) {noise:.5}"
            )?,
            NoiseEstimate::Deterministic => f.write_str(", noise 0 (nothing sampled at random)")?,
        }
        if self.meshes.meshes > 0 {
            write!(
                f,
                "; meshes: {} ({} triangles, {:.1} KiB, BVH built in {:.3} s) for {} instances",
                self.meshes.meshes,
                self.meshes.triangles,
                self.meshes.bytes as f64 / 1024.0,
                self.meshes.build_seconds,
                self.meshes.instances
            )?;
        }
        if self.accelerator.name == "bvh" || self.accelerator.name == "wide" {
            write!(
                f,
                "; {}: {} nodes, {:.1} KiB, built in {:.3} s",
                self.accelerator.name,
                self.accelerator.nodes,
                self.accelerator.memory_bytes as f64 / 1024.0,
                self.accelerator.build_seconds
            )?;
        }
        // Always shown, so a guard that fires cannot go unnoticed.
        write!(
            f,
            "; {} non-finite samples replaced by black",
            c.non_finite_samples
        )?;
        if self.textures.count > 0 {
            write!(
                f,
                "; textures: {} loaded, {:.1} KiB",
                self.textures.count,
                self.textures.bytes as f64 / 1024.0
            )?;
        }
        Ok(())
    }
}
