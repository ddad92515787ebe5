//! Numerically careful scalar and vector helpers shared by every stage.
//!
//! Each guards a spot where rounding would otherwise turn into a NaN or lose
//! all digits: `sqrt` and `acos` of values pushed just past their domain, the
//! difference of two nearly equal products, and building a tangent frame
//! without a branch that is singular for some normals.

use glam::DVec3;

/// `sqrt` of a value that rounding may have pushed a little below zero.
pub fn safe_sqrt(x: f64) -> f64 {
    x.max(0.0).sqrt()
}

/// `acos` of a cosine that rounding may have pushed a little outside [-1, 1].
pub fn safe_acos(x: f64) -> f64 {
    x.clamp(-1.0, 1.0).acos()
}

/// `a * b - c * d` without catastrophic cancellation (Kahan's algorithm).
pub fn difference_of_products(a: f64, b: f64, c: f64, d: f64) -> f64 {
    let cd = c * d;
    let error = (-c).mul_add(d, cd);
    let difference = a.mul_add(b, -cd);
    difference + error
}

/// The largest absolute coordinate of `v`.
pub fn max_abs_component(v: DVec3) -> f64 {
    v.abs().max_element()
}

/// Two unit vectors completing `normal` to an orthonormal basis (Duff et
/// al., "Building an Orthonormal Basis, Revisited", 2017).
pub fn orthonormal_basis(normal: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(normal.z);
    let a = -1.0 / (sign + normal.z);
    let b = normal.x * normal.y * a;
    (
        DVec3::new(1.0 + sign * normal.x * normal.x * a, sign * b, -sign * normal.x),
        DVec3::new(b, sign + normal.y * normal.y * a, -normal.y),
    )
}

/// `(sin x, cos x)` for `|x| <= pi/4`, within about one ulp: the fdlibm
/// kernel polynomials (degree 13 for sine, 14 for cosine), which need no
/// range reduction on this interval. The soft-shadow disc pattern asks only
/// for angles in it (`integrator::disc_pattern`), and the polynomials give
/// the same bits on every platform, where libm's `sin_cos` may not.
// The coefficients are written as fdlibm prints them, past f64 precision.
#[allow(clippy::excessive_precision)]
pub fn sin_cos_within_quarter_pi(x: f64) -> (f64, f64) {
    debug_assert!(x.abs() <= std::f64::consts::FRAC_PI_4 * (1.0 + 1e-15));
    const S: [f64; 6] = [
        -1.666_666_666_666_663_243_48e-1,
        8.333_333_333_322_489_461_24e-3,
        -1.984_126_982_985_794_931_34e-4,
        2.755_731_370_707_006_767_89e-6,
        -2.505_076_025_340_686_341_95e-8,
        1.589_690_995_211_550_102_21e-10,
    ];
    const C: [f64; 6] = [
        4.166_666_666_666_660_190_37e-2,
        -1.388_888_888_887_410_957_49e-3,
        2.480_158_728_947_672_941_78e-5,
        -2.755_731_435_139_066_330_35e-7,
        2.087_572_321_298_174_827_90e-9,
        -1.135_964_755_778_819_482_65e-11,
    ];
    let z = x * x;
    let sine_tail = S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * S[5])));
    let sine = x + x * z * (S[0] + z * sine_tail);
    let cosine_tail = z * (C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * C[5])))));
    // 1 - z/2 + z^2 r, with the rounding of 1 - z/2 carried separately.
    let half = 0.5 * z;
    let w = 1.0 - half;
    let cosine = w + (((1.0 - w) - half) + z * cosine_tail);
    (sine, cosine)
}

/// `x.floor()`, bit for bit (signed zeros, infinities and NaN included),
/// without the library call that baseline x86-64 makes for it: SSE2 has no
/// rounding instruction, and textures floor in every lookup.
#[inline]
pub fn floor(x: f64) -> f64 {
    // From 2^52 up every double is an integer; those, infinities and NaN
    // come back unchanged.
    const INTEGERS_FROM: f64 = 4_503_599_627_370_496.0;
    if x.is_nan() || x.abs() >= INTEGERS_FROM {
        return x;
    }
    let truncated = x as i64 as f64;
    let floored = if truncated > x { truncated - 1.0 } else { truncated };
    // Zero keeps the sign of x (floor(-0.0) is -0.0; x in (-1, 0) gives -1).
    if floored == 0.0 {
        floored.copysign(x)
    } else {
        floored
    }
}

/// `x.rem_euclid(modulus)` for a power-of-two `modulus`, bit for bit,
/// without the exact-division loop of `fmod`: dividing and multiplying by a
/// power of two are exact, and `x - modulus * floor(x / modulus)` is the
/// same real number `fmod` and its correction add up to, rounded once.
#[inline]
pub fn rem_euclid_by_power_of_two(x: f64, modulus: f64) -> f64 {
    debug_assert!(modulus > 0.0 && modulus.to_bits() & ((1u64 << 52) - 1) == 0);
    // From 2^52 moduli up every double is a multiple of the modulus (and
    // x / modulus may overflow there).
    let remainder = if x.abs() < 4_503_599_627_370_496.0 * modulus {
        x - modulus * floor(x / modulus)
    } else if x.is_finite() {
        0.0
    } else {
        f64::NAN
    };
    if remainder < 0.0 {
        // x / modulus underflowed to zero: the correction `rem_euclid`
        // applies to a negative `%`.
        remainder + modulus
    } else if remainder == 0.0 && x.is_sign_negative() {
        // `rem_euclid` leaves a negative zero from `%` as it is.
        -0.0
    } else {
        remainder
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn difference_of_products_keeps_digits_lost_by_naive_form() {
        let a = 1.0 + 2f64.powi(-30);
        let exact = 2f64.powi(-60);
        // a*a - (1 + 2^-29) = 2^-60 exactly; the naive form rounds it away.
        let naive = a * a - (1.0 + 2f64.powi(-29));
        let careful = difference_of_products(a, a, 1.0 + 2f64.powi(-29), 1.0);
        assert_eq!(careful, exact);
        assert_ne!(naive, exact);
    }

    #[test]
    fn basis_is_orthonormal_for_awkward_normals() {
        for n in [
            DVec3::Z,
            -DVec3::Z,
            DVec3::X,
            DVec3::new(1.0, 2.0, -3.0).normalize(),
            DVec3::new(0.0, 0.0, -1.0 + 1e-12).normalize(),
        ] {
            let (a, b) = orthonormal_basis(n);
            for (u, v) in [(a, b), (a, n), (b, n)] {
                assert!(u.dot(v).abs() < 1e-9);
            }
            assert!((a.length() - 1.0).abs() < 1e-9 && (b.length() - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn quarter_pi_sin_cos_is_within_one_ulp_of_libm() {
        // The difference in units of the last place of the libm value.
        let ulps = |a: f64, b: f64| {
            if a == b {
                return 0.0;
            }
            (a - b).abs() / (b.abs().next_up() - b.abs())
        };
        let steps = 200_000;
        for step in 0..=steps {
            let x = std::f64::consts::FRAC_PI_4 * (2.0 * f64::from(step) / f64::from(steps) - 1.0);
            let (sine, cosine) = sin_cos_within_quarter_pi(x);
            assert!(ulps(sine, x.sin()) <= 1.0, "sin({x}) = {sine}, libm {}", x.sin());
            assert!(
                ulps(cosine, x.cos()) <= 1.0,
                "cos({x}) = {cosine}, libm {}",
                x.cos()
            );
        }
        for x in [0.0, -0.0, 1e-300, 1e-9, std::f64::consts::FRAC_PI_4] {
            let (sine, cosine) = sin_cos_within_quarter_pi(x);
            assert!(ulps(sine, x.sin()) <= 1.0 && ulps(cosine, x.cos()) <= 1.0, "{x}");
        }
    }

    /// Values where floor and remainders have edges: signed zeros, tiny
    /// and huge magnitudes, integers and halves, infinities and NaN, and
    /// random bit patterns.
    fn awkward_values() -> Vec<f64> {
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.0,
            -2.0,
            3.0,
            -3.0,
            1.5,
            -1.5,
            1e-300,
            -1e-300,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            4503599627370495.5,
            -4503599627370495.5,
            4503599627370496.0,
            -4503599627370497.0,
            1e300,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            0.999_999_999_999_999_9,
            -0.999_999_999_999_999_9,
            1.0 - f64::EPSILON,
            -(1.0 - f64::EPSILON / 2.0),
        ];
        let mut bits = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..20_000 {
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            values.push(f64::from_bits(bits));
            // Moderate magnitudes too, where textures live.
            values.push((bits >> 11) as f64 / (1u64 << 40) as f64 - 4096.0);
        }
        values
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn floor_is_std_floor_bit_for_bit() {
        for x in awkward_values() {
            assert!(
                same(floor(x), x.floor()),
                "floor({x:e}) = {:e}, std {:e}",
                floor(x),
                x.floor()
            );
        }
    }

    #[test]
    fn power_of_two_remainder_is_rem_euclid_bit_for_bit() {
        for modulus in [1.0, 2.0, 0.25, 1024.0] {
            for x in awkward_values() {
                let (ours, std) = (rem_euclid_by_power_of_two(x, modulus), x.rem_euclid(modulus));
                assert!(same(ours, std), "{x:e} mod {modulus}: {ours:e}, std {std:e}");
            }
        }
    }
}
