//! Error metrics between two images of the same size: the one place RMSE
//! and PSNR are computed.
//!
//! [`compare`] works on linear films (the convergence sweep): values are
//! clamped to the displayable range [0, 1] first, so the metrics describe
//! what a viewer could see. [`compare_8bit`] works on encoded 8-bit images
//! (`rtx diff`, snapshots), with 255 = 1. Both use peak 1 for PSNR.

use image::RgbImage;

use crate::film::Framebuffer;

/// PSNR in dB for peak 1 (infinite for identical images).
pub fn psnr_from_mse(mse: f64) -> f64 {
    if mse > 0.0 {
        -10.0 * mse.log10()
    } else {
        f64::INFINITY
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorMetrics {
    pub rmse: f64,
    /// Peak signal-to-noise ratio in dB (infinite for identical images).
    pub psnr: f64,
    /// Relative MSE: mean of `(a - r)^2 / (r^2 + 0.01)`.
    pub relative_mse: f64,
    pub mean_absolute: f64,
    pub max_absolute: f64,
}

/// Compares `image` with `reference`, channel by channel, over the pixels
/// for which `include` is true (all when `include` is `None`).
pub fn compare(image: &Framebuffer, reference: &Framebuffer, include: Option<&[bool]>) -> ErrorMetrics {
    assert_eq!(
        (image.width, image.height),
        (reference.width, reference.height),
        "compared images must have the same size"
    );
    let mut squared = 0.0;
    let mut relative = 0.0;
    let mut absolute = 0.0;
    let mut max_absolute: f64 = 0.0;
    let mut values = 0usize;
    for (index, (a, r)) in image.pixels.iter().zip(&reference.pixels).enumerate() {
        if include.is_some_and(|mask| !mask[index]) {
            continue;
        }
        for (a, r) in [(a.x, r.x), (a.y, r.y), (a.z, r.z)] {
            let (a, r) = (a.clamp(0.0, 1.0), r.clamp(0.0, 1.0));
            let difference = a - r;
            squared += difference * difference;
            relative += difference * difference / (r * r + 0.01);
            absolute += difference.abs();
            max_absolute = max_absolute.max(difference.abs());
            values += 1;
        }
    }
    let count = values.max(1) as f64;
    let mse = squared / count;
    ErrorMetrics {
        rmse: mse.sqrt(),
        psnr: psnr_from_mse(mse),
        relative_mse: relative / count,
        mean_absolute: absolute / count,
        max_absolute,
    }
}

/// Mean signed difference `image - reference` over the included pixels.
pub fn mean_signed_difference(image: &Framebuffer, reference: &Framebuffer, include: &[bool]) -> f64 {
    let mut sum = 0.0;
    let mut values = 0usize;
    for (index, (a, r)) in image.pixels.iter().zip(&reference.pixels).enumerate() {
        if include[index] {
            sum += (*a - *r).element_sum();
            values += 3;
        }
    }
    sum / values.max(1) as f64
}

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

/// Compares two 8-bit images of the same size; also returns each pixel's
/// largest channel difference, row-major.
pub fn compare_8bit(expected: &RgbImage, actual: &RgbImage, pixel_threshold: u8) -> (DiffMetrics, Vec<u8>) {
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
        psnr: psnr_from_mse(mse),
        max_abs,
        differing_fraction: differing as f64 / (width as usize * height as usize).max(1) as f64,
        pixel_threshold,
    };
    (metrics, per_pixel)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::Color;

    fn image(values: &[f64]) -> Framebuffer {
        Framebuffer {
            width: values.len() as u32,
            height: 1,
            pixels: values.iter().map(|v| Color::splat(*v)).collect(),
        }
    }

    #[test]
    fn identical_images_have_zero_error_and_infinite_psnr() {
        let a = image(&[0.1, 0.5, 0.9]);
        let m = compare(&a, &a, None);
        assert_eq!(m.rmse, 0.0);
        assert!(m.psnr.is_infinite());
    }

    #[test]
    fn known_differences() {
        let m = compare(&image(&[0.0, 0.5]), &image(&[0.1, 0.5]), None);
        assert!((m.rmse - (0.01f64 / 2.0).sqrt()).abs() < 1e-12);
        assert!((m.max_absolute - 0.1).abs() < 1e-12);
        assert!((m.mean_absolute - 0.05).abs() < 1e-12);
        assert!((m.psnr - 23.0103).abs() < 1e-3);
    }

    #[test]
    fn values_are_clamped_to_the_display_range() {
        let m = compare(&image(&[3.0]), &image(&[1.0]), None);
        assert_eq!(m.rmse, 0.0);
    }

    #[test]
    fn mask_limits_the_comparison() {
        let m = compare(&image(&[0.0, 0.5]), &image(&[1.0, 0.5]), Some(&[false, true]));
        assert_eq!(m.rmse, 0.0);
    }
}
