//! Linear RGB colour and its conversion to 8-bit sRGB.
//!
//! All shading happens in linear RGB with `f64` channels; values above 1 are
//! allowed until the very end, where [`encode_srgb8`] clamps and applies the
//! sRGB transfer curve (IEC 61966-2-1) with round-to-nearest.

use glam::DVec3;

/// Linear RGB; `x`, `y`, `z` are red, green, blue.
pub type Color = DVec3;

/// Whether every channel is finite. A finite channel minus itself is
/// exactly zero and a non-finite one gives NaN, so one sum answers for all
/// three: fewer instructions than three classifications, on a test every
/// camera sample takes.
#[inline(always)]
#[allow(clippy::eq_op)] // The difference of a value with itself is the test.
pub fn all_channels_finite(color: Color) -> bool {
    let differences = color - color;
    differences.x + differences.y + differences.z == 0.0
}

/// The sRGB transfer function of one linear channel in [0, 1].
pub fn linear_to_srgb(linear: f64) -> f64 {
    if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

/// The inverse transfer function, for reading sRGB values back.
pub fn srgb_to_linear(encoded: f64) -> f64 {
    if encoded <= 0.040_45 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

/// Clamps to [0, 1] and encodes one channel as an 8-bit sRGB value.
/// Non-finite input encodes as 0; the renderer counts such values first.
/// A linear value as 16-bit sRGB (clamped to [0, 1]; non-finite is 0).
pub fn encode_srgb16(linear: f64) -> u16 {
    if !linear.is_finite() {
        return 0;
    }
    (linear_to_srgb(linear.clamp(0.0, 1.0)) * 65535.0 + 0.5).floor() as u16
}

pub fn encode_srgb8(linear: f64) -> u8 {
    if !linear.is_finite() {
        return 0;
    }
    (linear_to_srgb(linear.clamp(0.0, 1.0)) * 255.0 + 0.5).floor() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_channels_finite_agrees_with_classifying_each_channel() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -3.5,
            f64::MAX,
            -f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for &x in &specials {
            for &y in &specials {
                for &z in &specials {
                    let color = Color::new(x, y, z);
                    assert_eq!(all_channels_finite(color), color.is_finite(), "{color:?}");
                }
            }
        }
    }

    #[test]
    fn endpoints_and_midpoint() {
        assert_eq!(encode_srgb8(0.0), 0);
        assert_eq!(encode_srgb8(1.0), 255);
        assert_eq!(encode_srgb8(2.0), 255);
        assert_eq!(encode_srgb8(-1.0), 0);
        // Linear 0.214 is about sRGB 0.5.
        assert_eq!(encode_srgb8(0.214), 127);
        assert_eq!(encode_srgb8(f64::NAN), 0);
    }

    #[test]
    fn transfer_functions_are_inverse() {
        for i in 0..=100 {
            let x = i as f64 / 100.0;
            assert!((srgb_to_linear(linear_to_srgb(x)) - x).abs() < 1e-12);
        }
    }
}
