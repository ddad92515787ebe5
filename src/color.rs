//! Linear RGB colour and its conversion to 8-bit sRGB.
//!
//! All shading happens in linear RGB with `f64` channels; values above 1 are
//! allowed until the very end, where [`encode_srgb8`] clamps and applies the
//! sRGB transfer curve (IEC 61966-2-1) with round-to-nearest. It reads the
//! 8-bit code from a table built from the formula, which gives the
//! formula's code without a power per channel.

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

/// A linear value as 16-bit sRGB (clamped to [0, 1]; non-finite is 0).
pub fn encode_srgb16(linear: f64) -> u16 {
    if !linear.is_finite() {
        return 0;
    }
    (linear_to_srgb(linear.clamp(0.0, 1.0)) * 65535.0 + 0.5).floor() as u16
}

/// Clamps to [0, 1] and encodes one channel as an 8-bit sRGB value.
/// Non-finite input encodes as 0; the renderer counts such values first.
///
/// The value [`encode_srgb8_by_formula`] gives, looked up in a table
/// instead of worked out with a power per channel: a PNG or BMP of
/// 640x480 is 921,600 channels, whose powers took about 20 ms of a
/// 0.34 s run of the `hyperboloid` bench (docs/performance.md, twentieth
/// round).
#[inline]
pub fn encode_srgb8(linear: f64) -> u8 {
    srgb8_table().encode(linear)
}

/// The table behind [`encode_srgb8`], made on first use (a few thousand
/// evaluations of the formula), for loops that encode many channels.
pub(crate) fn srgb8_table() -> &'static Srgb8Table {
    static TABLE: std::sync::OnceLock<Srgb8Table> = std::sync::OnceLock::new();
    TABLE.get_or_init(Srgb8Table::new)
}

/// [`encode_srgb8`] by its definition: the transfer curve at the clamped
/// value, times 255, rounded to nearest.
pub fn encode_srgb8_by_formula(linear: f64) -> u8 {
    if !linear.is_finite() {
        return 0;
    }
    (linear_to_srgb(linear.clamp(0.0, 1.0)) * 255.0 + 0.5).floor() as u8
}

/// Equal slices of [0, 1] the table divides the linear values into. The
/// curve is steepest at its foot, 12.92 x 255 = 3,294 codes per unit, so a
/// slice of 1/4096 spans at most 0.81 of a code: each slice holds at most
/// one step from a code to the next.
const SRGB8_SLICES: usize = 4096;

/// [`encode_srgb8_by_formula`] as steps. The formula's code rises with
/// the linear value in 255 steps of one: code `c` starts at the
/// least value the formula encodes as `c` or more, found by bisecting
/// bit patterns (an ordered set for non-negative numbers). For
/// each slice the table keeps the code at its low end and where in the
/// slice the code steps up by one (infinity where it does not), so a
/// channel takes a multiply, two loads and a comparison. The lookup gives
/// the formula's code wherever the formula's code does not decrease as
/// the value grows, which the power being monotone ensures;
/// `srgb8_table_gives_the_formulas_code` checks it around every step.
pub(crate) struct Srgb8Table {
    code_at_slice_start: [u8; SRGB8_SLICES],
    step_in_slice: [f64; SRGB8_SLICES],
}

impl Srgb8Table {
    fn new() -> Srgb8Table {
        let step_starts: Vec<f64> = (1..=255u8).map(least_value_encoded_as_at_least).collect();
        let mut table = Srgb8Table {
            code_at_slice_start: [0; SRGB8_SLICES],
            step_in_slice: [f64::INFINITY; SRGB8_SLICES],
        };
        let mut steps_passed = 0;
        for slice in 0..SRGB8_SLICES {
            let start = slice as f64 / SRGB8_SLICES as f64;
            let end = (slice + 1) as f64 / SRGB8_SLICES as f64;
            while steps_passed < step_starts.len() && step_starts[steps_passed] <= start {
                steps_passed += 1;
            }
            table.code_at_slice_start[slice] = steps_passed as u8;
            if steps_passed < step_starts.len() && step_starts[steps_passed] < end {
                table.step_in_slice[slice] = step_starts[steps_passed];
            }
        }
        table
    }

    /// [`encode_srgb8`] of `linear`.
    #[inline]
    pub(crate) fn encode(&self, linear: f64) -> u8 {
        if !linear.is_finite() {
            return 0;
        }
        let value = linear.clamp(0.0, 1.0);
        // The product is exact (a power of two), so slice `i` is exactly
        // [i / SLICES, (i + 1) / SLICES); 1.0 joins the last one.
        let slice = ((value * SRGB8_SLICES as f64) as usize).min(SRGB8_SLICES - 1);
        self.code_at_slice_start[slice] + u8::from(value >= self.step_in_slice[slice])
    }
}

/// The least value in [0, 1] that [`encode_srgb8_by_formula`] encodes as
/// `code` or more (`code` at least 1): bisection over the bit patterns,
/// keeping the formula's code below `code` at `below` and at least `code`
/// at `at_least`. The search starts from the inverse curve at the code's
/// lower rounding edge, a few bit patterns from the answer, and widens
/// until the formula's codes bracket `code` (0.0 and 1.0 always do), so
/// it takes a handful of evaluations instead of 62.
fn least_value_encoded_as_at_least(code: u8) -> f64 {
    let one = 1.0f64.to_bits();
    let encodes_as_at_least = |bits: u64| encode_srgb8_by_formula(f64::from_bits(bits)) >= code;
    let guess = srgb_to_linear((f64::from(code) - 0.5) / 255.0)
        .clamp(0.0, 1.0)
        .to_bits();
    let mut reach = 16u64;
    let (mut below, mut at_least) = loop {
        let (below, at_least) = (guess.saturating_sub(reach), guess.saturating_add(reach).min(one));
        if !encodes_as_at_least(below) && encodes_as_at_least(at_least) {
            break (below, at_least);
        }
        reach = reach.saturating_mul(16);
    };
    while at_least - below > 1 {
        let middle = below + (at_least - below) / 2;
        if encodes_as_at_least(middle) {
            at_least = middle;
        } else {
            below = middle;
        }
    }
    f64::from_bits(at_least)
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
    fn srgb8_table_gives_the_formulas_code() {
        let table = Srgb8Table::new();
        let check = |value: f64| {
            assert_eq!(
                table.encode(value),
                encode_srgb8_by_formula(value),
                "{value:e} ({:#x})",
                value.to_bits()
            );
        };
        for special in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            2.0,
            5e-324,
            f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            check(special);
        }
        // Every value within 2,048 bit patterns of each step's start and
        // within 16 of each slice's ends, and an even grid over [0, 1].
        let around_steps = (1..=255u8).map(|code| (least_value_encoded_as_at_least(code), 2048));
        let around_slice_ends = (0..=SRGB8_SLICES).map(|slice| (slice as f64 / SRGB8_SLICES as f64, 16));
        for (centre, reach) in around_steps.chain(around_slice_ends) {
            let bits = centre.to_bits();
            for offset in 0..=2 * reach {
                check(f64::from_bits((bits + offset).saturating_sub(reach)));
            }
        }
        for step in 0..=1_000_000u32 {
            check(f64::from(step) / 1_000_000.0);
        }
        // And bit patterns spread over every exponent of (0, 1).
        let mut bits = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200_000 {
            bits = crate::sampling::mix64(bits);
            check(f64::from_bits(bits % 1.0f64.to_bits()));
        }
    }

    #[test]
    fn srgb8_steps_are_one_code_apart_and_rising() {
        let starts: Vec<f64> = (1..=255u8).map(least_value_encoded_as_at_least).collect();
        assert!(starts.windows(2).all(|pair| pair[0] < pair[1]));
        // Each slice holds at most one step (the table keeps one).
        let slices: Vec<usize> = starts
            .iter()
            .map(|&start| (start * SRGB8_SLICES as f64) as usize)
            .collect();
        assert!(slices.windows(2).all(|pair| pair[0] < pair[1]), "{slices:?}");
        for (code, &start) in (1..=255u8).zip(&starts) {
            assert_eq!(encode_srgb8_by_formula(start), code);
            assert_eq!(
                encode_srgb8_by_formula(f64::from_bits(start.to_bits() - 1)),
                code - 1
            );
        }
    }

    #[test]
    fn transfer_functions_are_inverse() {
        for i in 0..=100 {
            let x = i as f64 / 100.0;
            assert!((srgb_to_linear(linear_to_srgb(x)) - x).abs() < 1e-12);
        }
    }
}
