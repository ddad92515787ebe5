//! The checker pattern, at a point or box-filtered in closed form.
//!
//! With `s(t) = (-1)^floor(t)`, the checker is `colors[0]` where
//! `s(u) s(v) = +1` and `colors[1]` where it is -1, that is
//! `colors[0] (1 + S) / 2 + colors[1] (1 - S) / 2` with `S = s(u) s(v)`.
//! A box filter of widths `(w_u, w_v)` is separable, so it filters `S` as
//! the product of the two filtered square waves, and the integral of a
//! square wave is a triangle wave: `∫₀ˣ s = 1 - |x mod 2 - 1|`. The
//! filtered checker is therefore exact for any footprint size: sharp up
//! close, and the mean of its two colours where squares are far smaller
//! than a pixel.

use glam::DVec2;

use super::UvFootprint;
use crate::color::Color;
use crate::geometry::math::{floor, rem_euclid_by_power_of_two};

/// The checker at one point.
pub fn point(colors: [Color; 2], scale: f64, uv: DVec2) -> Color {
    let cell = floor(uv.x * scale) + floor(uv.y * scale);
    if !cell.is_finite() {
        return colors[0];
    }
    colors[rem_euclid_by_power_of_two(cell, 2.0) as usize & 1]
}

/// The checker averaged over the box that bounds `footprint` around `uv`.
#[inline(always)]
pub fn box_filtered(colors: [Color; 2], scale: f64, uv: DVec2, footprint: &UvFootprint) -> Color {
    let extent = (footprint.along_x.abs().max(footprint.along_y.abs())) * scale;
    let center = uv * scale;
    let s = filtered_square_wave(center.x, extent.x) * filtered_square_wave(center.y, extent.y);
    if !s.is_finite() {
        return point(colors, scale, uv);
    }
    colors[0] * (0.5 + 0.5 * s) + colors[1] * (0.5 - 0.5 * s)
}

/// `∫₀ˣ (-1)^floor(t) dt`, a triangle wave between 0 and 1 of period 2.
fn square_wave_integral(x: f64) -> f64 {
    1.0 - (rem_euclid_by_power_of_two(x, 2.0) - 1.0).abs()
}

/// The mean of `(-1)^floor(t)` over `[x - width/2, x + width/2]`.
#[inline(always)]
fn filtered_square_wave(x: f64, width: f64) -> f64 {
    // The triangle wave is computed to a few ulps of |x|; below a width of
    // many such ulps the difference quotient would be rounding noise, and
    // the box lies inside one square anyway except within rounding of an
    // edge, where a point sample is as good.
    let resolvable = 4096.0 * f64::EPSILON * (x.abs() + 1.0);
    if width.is_nan() || width <= resolvable {
        return if rem_euclid_by_power_of_two(floor(x), 2.0) == 0.0 {
            1.0
        } else {
            -1.0
        };
    }
    // Rounding can push the quotient a hair outside [-1, 1].
    let mean = (square_wave_integral(x + 0.5 * width) - square_wave_integral(x - 0.5 * width)) / width;
    mean.clamp(-1.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn footprint(width: f64) -> UvFootprint {
        UvFootprint {
            along_x: DVec2::new(width, 0.0),
            along_y: DVec2::new(0.0, width),
        }
    }

    #[test]
    fn tiny_footprint_is_the_point_sample() {
        let colors = [Color::ZERO, Color::ONE];
        for uv in [
            DVec2::new(0.25, 0.25),
            DVec2::new(1.5, 0.25),
            DVec2::new(-0.5, 0.7),
        ] {
            let filtered = box_filtered(colors, 1.0, uv, &footprint(1e-6));
            assert!((filtered - point(colors, 1.0, uv)).length() < 1e-9, "{uv}");
        }
    }

    #[test]
    fn footprint_of_whole_periods_gives_the_mean() {
        let colors = [Color::ZERO, Color::ONE];
        let filtered = box_filtered(colors, 1.0, DVec2::new(0.3, 0.7), &footprint(4.0));
        assert!((filtered - Color::splat(0.5)).length() < 1e-12, "{filtered}");
    }

    #[test]
    fn box_straddling_an_edge_mixes_by_area() {
        // u in [0.75, 1.25] at v = 0.5: half in cell 0, half in cell 1.
        let colors = [Color::ZERO, Color::ONE];
        let filtered = box_filtered(
            colors,
            1.0,
            DVec2::new(1.0, 0.5),
            &UvFootprint {
                along_x: DVec2::new(0.5, 0.0),
                along_y: DVec2::new(0.0, 0.1),
            },
        );
        assert!((filtered - Color::splat(0.5)).length() < 1e-12, "{filtered}");
        // Three quarters inside cell 0.
        let filtered = box_filtered(
            colors,
            1.0,
            DVec2::new(0.875, 0.5),
            &UvFootprint {
                along_x: DVec2::new(0.5, 0.0),
                along_y: DVec2::new(0.0, 0.1),
            },
        );
        assert!((filtered - Color::splat(0.25)).length() < 1e-12, "{filtered}");
    }

    #[test]
    fn filtered_value_matches_brute_force_integration() {
        let colors = [Color::new(1.0, 0.0, 0.0), Color::new(0.0, 0.0, 1.0)];
        let (uv, f) = (
            DVec2::new(0.37, -1.21),
            UvFootprint {
                along_x: DVec2::new(0.9, 0.2),
                along_y: DVec2::new(-0.3, 1.3),
            },
        );
        let extent = f.along_x.abs().max(f.along_y.abs());
        let n = 400;
        let mut sum = Color::ZERO;
        for i in 0..n {
            for j in 0..n {
                let p = uv
                    + DVec2::new(
                        ((i as f64 + 0.5) / n as f64 - 0.5) * extent.x,
                        ((j as f64 + 0.5) / n as f64 - 0.5) * extent.y,
                    );
                sum += point(colors, 1.0, p);
            }
        }
        let brute = sum / (n * n) as f64;
        let exact = box_filtered(colors, 1.0, uv, &f);
        assert!((brute - exact).length() < 5e-3, "{brute} vs {exact}");
    }
}
