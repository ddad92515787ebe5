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
/// range reduction on this interval. The concentric disc map only ever asks
/// for angles in it, and a polynomial there costs a fraction of libm's
/// general `sin_cos` (which reduces the argument and branches on its size).
// The coefficients are written as fdlibm prints them, past f64 precision.
#[allow(clippy::excessive_precision)]
#[inline]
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
}
