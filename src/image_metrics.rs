//! Error metrics between two images of the same size.
//!
//! Values are linear RGB clamped to the displayable range [0, 1] first, so
//! the metrics describe what a viewer could see; PSNR uses peak 1.

use crate::render::Framebuffer;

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
        psnr: if mse > 0.0 {
            -10.0 * mse.log10()
        } else {
            f64::INFINITY
        },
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
