//! Comparing two 8-bit images: the engine of `rtx diff` and of the snapshot
//! tests, so both judge renders the same way.

use std::path::{Path, PathBuf};

use image::{Rgb, RgbImage};

use crate::provenance::Provenance;

/// How far apart two images are.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiffMetrics {
    pub width: u32,
    pub height: u32,
    /// Root mean square difference over all channels, with 255 = 1.
    pub rmse: f64,
    /// Peak signal-to-noise ratio in dB (infinite when identical).
    pub psnr: f64,
    /// Largest channel difference, in 8-bit steps.
    pub max_abs: u8,
    /// Fraction of pixels with some channel differing by more than
    /// `pixel_threshold` steps.
    pub differing_fraction: f64,
    pub pixel_threshold: u8,
}

/// Limits an image pair must stay within; `None` means unchecked.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiffTolerance {
    pub max_rmse: Option<f64>,
    pub max_abs: Option<u8>,
    pub max_fraction: Option<f64>,
}

impl DiffTolerance {
    /// Identical bytes.
    pub const EXACT: DiffTolerance = DiffTolerance {
        max_rmse: None,
        max_abs: Some(0),
        max_fraction: None,
    };

    /// Each limit the metrics exceed, as a sentence.
    pub fn violations(&self, metrics: &DiffMetrics) -> Vec<String> {
        let mut violations = Vec::new();
        if let Some(limit) = self.max_rmse {
            if metrics.rmse > limit {
                violations.push(format!("RMSE {:.6} exceeds --max-rmse {limit}", metrics.rmse));
            }
        }
        if let Some(limit) = self.max_abs {
            if metrics.max_abs > limit {
                violations.push(format!(
                    "max difference {} exceeds --max-abs {limit}",
                    metrics.max_abs
                ));
            }
        }
        if let Some(limit) = self.max_fraction {
            if metrics.differing_fraction > limit {
                violations.push(format!(
                    "{:.6} of pixels differ by more than {}, exceeding --max-fraction {limit}",
                    metrics.differing_fraction, metrics.pixel_threshold
                ));
            }
        }
        violations
    }
}

#[derive(Debug, thiserror::Error)]
pub enum DiffError {
    #[error("cannot read {}: {message}", path.display())]
    Read { path: PathBuf, message: String },
    #[error("images differ in size: expected is {}x{}, actual is {}x{}", expected.0, expected.1, actual.0, actual.1)]
    SizeMismatch {
        expected: (u32, u32),
        actual: (u32, u32),
    },
}

/// An image and the provenance it carries (PNG only).
pub fn read_image(path: &Path) -> Result<(RgbImage, Option<Provenance>), DiffError> {
    let read_error = |message: String| DiffError::Read {
        path: path.to_path_buf(),
        message,
    };
    let bytes = std::fs::read(path).map_err(|e| read_error(e.to_string()))?;
    let image = image::load_from_memory(&bytes).map_err(|e| read_error(e.to_string()))?;
    Ok((image.to_rgb8(), crate::output::read_provenance(&bytes)))
}

/// Compares `actual` with `expected`; also returns a heat map of the
/// per-pixel largest channel difference (black: equal; blue → red →
/// yellow → white as the difference grows to the largest one found).
pub fn diff_images(
    expected: &RgbImage,
    actual: &RgbImage,
    pixel_threshold: u8,
) -> Result<(DiffMetrics, RgbImage), DiffError> {
    if expected.dimensions() != actual.dimensions() {
        return Err(DiffError::SizeMismatch {
            expected: expected.dimensions(),
            actual: actual.dimensions(),
        });
    }
    let (width, height) = expected.dimensions();
    let mut squared = 0.0;
    let mut max_abs = 0u8;
    let mut differing = 0usize;
    let mut per_pixel = Vec::with_capacity(width as usize * height as usize);
    for (e, a) in expected.pixels().zip(actual.pixels()) {
        let mut largest = 0u8;
        for channel in 0..3 {
            let d = e.0[channel].abs_diff(a.0[channel]);
            squared += f64::from(d) * f64::from(d);
            largest = largest.max(d);
        }
        if largest > pixel_threshold {
            differing += 1;
        }
        max_abs = max_abs.max(largest);
        per_pixel.push(largest);
    }
    let values = (width as usize * height as usize * 3).max(1) as f64;
    let mse = squared / values / (255.0 * 255.0);
    let metrics = DiffMetrics {
        width,
        height,
        rmse: mse.sqrt(),
        psnr: if mse > 0.0 {
            -10.0 * mse.log10()
        } else {
            f64::INFINITY
        },
        max_abs,
        differing_fraction: differing as f64 / (width as usize * height as usize).max(1) as f64,
        pixel_threshold,
    };
    let heat = RgbImage::from_fn(width, height, |x, y| {
        let d = per_pixel[(y * width + x) as usize];
        heat_color(if max_abs == 0 {
            0.0
        } else {
            f64::from(d) / f64::from(max_abs)
        })
    });
    Ok((metrics, heat))
}

/// Black at 0, then blue, red, yellow and white at 1.
fn heat_color(t: f64) -> Rgb<u8> {
    if t <= 0.0 {
        return Rgb([0, 0, 0]);
    }
    let stops = [
        [0.0, 0.0, 0.4],
        [0.0, 0.2, 1.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, 1.0, 1.0],
    ];
    let position = t.clamp(0.0, 1.0) * (stops.len() - 1) as f64;
    let index = (position.floor() as usize).min(stops.len() - 2);
    let f = position - index as f64;
    let mix = |c: usize| ((stops[index][c] * (1.0 - f) + stops[index + 1][c] * f) * 255.0).round() as u8;
    Rgb([mix(0), mix(1), mix(2)])
}

impl DiffMetrics {
    /// One line for a terminal.
    pub fn summary(&self) -> String {
        format!(
            "{}x{}: RMSE {:.6}, PSNR {} dB, max difference {} (8-bit steps), {:.6} of pixels differ by more than {}",
            self.width,
            self.height,
            self.rmse,
            if self.psnr.is_infinite() {
                "inf".to_string()
            } else {
                format!("{:.2}", self.psnr)
            },
            self.max_abs,
            self.differing_fraction,
            self.pixel_threshold
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_images_have_no_difference() {
        let a = RgbImage::from_pixel(4, 3, Rgb([10, 20, 30]));
        let (m, heat) = diff_images(&a, &a, 0).expect("same size");
        assert_eq!((m.rmse, m.max_abs, m.differing_fraction), (0.0, 0, 0.0));
        assert!(m.psnr.is_infinite());
        assert!(heat.pixels().all(|p| p.0 == [0, 0, 0]));
        assert!(DiffTolerance::EXACT.violations(&m).is_empty());
    }

    #[test]
    fn one_changed_pixel_is_measured_exactly() {
        let a = RgbImage::from_pixel(10, 10, Rgb([100, 100, 100]));
        let mut b = a.clone();
        b.put_pixel(3, 4, Rgb([100, 151, 100]));
        let (m, heat) = diff_images(&a, &b, 0).expect("same size");
        assert_eq!(m.max_abs, 51);
        assert!((m.differing_fraction - 0.01).abs() < 1e-12);
        let expected_rmse = (51.0f64 * 51.0 / 300.0).sqrt() / 255.0;
        assert!((m.rmse - expected_rmse).abs() < 1e-12);
        assert_eq!(heat.get_pixel(3, 4).0, [255, 255, 255]);
        assert_eq!(heat.get_pixel(0, 0).0, [0, 0, 0]);
        assert_eq!(DiffTolerance::EXACT.violations(&m).len(), 1);
        let loose = DiffTolerance {
            max_abs: Some(60),
            max_fraction: Some(0.02),
            max_rmse: Some(0.02),
        };
        assert!(loose.violations(&m).is_empty());
        let (m, _) = diff_images(&a, &b, 60).expect("same size");
        assert_eq!(m.differing_fraction, 0.0);
    }

    #[test]
    fn different_sizes_are_an_error_naming_both() {
        let a = RgbImage::new(4, 3);
        let b = RgbImage::new(3, 4);
        let message = diff_images(&a, &b, 0).expect_err("sizes differ").to_string();
        assert!(message.contains("4x3") && message.contains("3x4"), "{message}");
    }
}
