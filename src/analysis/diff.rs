//! `rtx diff`: tolerances, the heat map and the report, over the 8-bit
//! metrics of [`super::metrics`]. The snapshot tests use the same code, so
//! both judge renders the same way.

use std::path::{Path, PathBuf};

use image::{Rgb, RgbImage};

use super::metrics::{DiffMetrics, compare_8bit};
use crate::provenance::Provenance;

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
        if let Some(limit) = self.max_rmse
            && metrics.rmse > limit
        {
            violations.push(format!("RMSE {:.6} exceeds --max-rmse {limit}", metrics.rmse));
        }
        if let Some(limit) = self.max_abs
            && metrics.max_abs > limit
        {
            violations.push(format!(
                "max difference {} exceeds --max-abs {limit}",
                metrics.max_abs
            ));
        }
        if let Some(limit) = self.max_fraction
            && metrics.differing_fraction > limit
        {
            violations.push(format!(
                "{:.6} of pixels differ by more than {}, exceeding --max-fraction {limit}",
                metrics.differing_fraction, metrics.pixel_threshold
            ));
        }
        violations
    }
}

impl DiffTolerance {
    /// The limits given, or [`DiffTolerance::EXACT`] when none is given.
    pub fn or_exact(self) -> DiffTolerance {
        if self == DiffTolerance::default() {
            DiffTolerance::EXACT
        } else {
            self
        }
    }
}

/// The verdict of comparing two images, with what is needed to explain it.
#[derive(Clone, Debug, PartialEq)]
pub struct DiffReport {
    pub metrics: DiffMetrics,
    pub tolerance: DiffTolerance,
    pub expected_provenance: Option<Provenance>,
    pub actual_provenance: Option<Provenance>,
    /// Each limit exceeded, as a sentence; empty within tolerance.
    pub violations: Vec<String>,
}

impl DiffReport {
    pub fn new(
        metrics: DiffMetrics,
        tolerance: DiffTolerance,
        expected_provenance: Option<Provenance>,
        actual_provenance: Option<Provenance>,
    ) -> DiffReport {
        let violations = tolerance.violations(&metrics);
        DiffReport {
            metrics,
            tolerance,
            expected_provenance,
            actual_provenance,
            violations,
        }
    }

    pub fn within_tolerance(&self) -> bool {
        self.violations.is_empty()
    }

    /// When the provenance differs: both records and the fields that changed.
    pub fn provenance_lines(&self) -> Vec<String> {
        if self.expected_provenance == self.actual_provenance {
            return Vec::new();
        }
        let describe = |p: &Option<Provenance>| {
            p.as_ref()
                .map_or("none recorded".to_string(), ToString::to_string)
        };
        let mut lines = vec![
            "provenance differs:".to_string(),
            format!("  expected: {}", describe(&self.expected_provenance)),
            format!("  actual:   {}", describe(&self.actual_provenance)),
        ];
        if let (Some(e), Some(a)) = (&self.expected_provenance, &self.actual_provenance) {
            lines.push(format!("  changed:  {}", e.differences(a).join(", ")));
        }
        lines
    }

    /// "within tolerance", or one "beyond tolerance" line per violation.
    pub fn verdict_lines(&self) -> Vec<String> {
        if self.within_tolerance() {
            vec!["within tolerance".to_string()]
        } else {
            self.violations
                .iter()
                .map(|v| format!("beyond tolerance: {v}"))
                .collect()
        }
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

/// Largest image file `rtx diff` reads.
pub const MAX_DIFF_FILE_BYTES: u64 = 1024 * 1024 * 1024;
/// Most bytes one image may take while `rtx diff` decodes it.
pub const MAX_DIFF_DECODE_BYTES: u64 = 1024 * 1024 * 1024;

/// An image and the provenance it carries (PNG only).
pub fn read_image(path: &Path) -> Result<(RgbImage, Option<Provenance>), DiffError> {
    let read_error = |message: String| DiffError::Read {
        path: path.to_path_buf(),
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| read_error(e.to_string()))?;
    let bytes = crate::bounded_read::read_at_most(file, MAX_DIFF_FILE_BYTES)
        .map_err(|e| read_error(e.to_string()))?
        .ok_or_else(|| read_error(format!("the file is larger than {MAX_DIFF_FILE_BYTES} bytes")))?;
    // The same limits as a render's: at most the largest image rtx writes,
    // checked from the header before decoding.
    let mut reader = image::ImageReader::new(std::io::Cursor::new(&bytes))
        .with_guessed_format()
        .map_err(|e| read_error(e.to_string()))?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(crate::scene::validate::MAX_IMAGE_SIDE);
    limits.max_image_height = Some(crate::scene::validate::MAX_IMAGE_SIDE);
    limits.max_alloc = Some(MAX_DIFF_DECODE_BYTES);
    reader.limits(limits);
    let image = reader.decode().map_err(|e| read_error(e.to_string()))?;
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
    let (metrics, per_pixel) = compare_8bit(expected, actual, pixel_threshold);
    let max_abs = metrics.max_abs;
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
