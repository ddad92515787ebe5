//! Numerically stable roots of `a t^2 + 2 h t + c = 0`.
//!
//! The schoolbook formula `(-b ± sqrt(b^2 - 4ac)) / 2a` loses every digit of
//! the smaller root when `b^2 >> ac` (a far sphere, a ray nearly parallel to a
//! hyperboloid's asymptotic cone), and divides by zero when `a = 0`. Here the
//! root of larger magnitude comes from `q = -(h + sign(h) sqrt(Δ))`, which adds
//! numbers of the same sign, and the other root from Vieta's `c / q`. Callers
//! pass the discriminant `Δ = h^2 - a c` computed in the most accurate form
//! their geometry allows.

/// Real roots in increasing order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum QuadraticRoots {
    None,
    One(f64),
    Two(f64, f64),
}

/// Solves `a t^2 + 2 h t + c = 0` given `discriminant = h^2 - a c`.
///
/// Degenerate cases never produce NaN: `a = 0` falls back to the linear
/// equation, and `a = h = 0` (a line lying in the surface, or no equation at
/// all) has no isolated root.
#[inline(always)]
pub fn quadratic_roots(a: f64, h: f64, c: f64, discriminant: f64) -> QuadraticRoots {
    if a == 0.0 {
        if h == 0.0 {
            return QuadraticRoots::None;
        }
        let t = -c / (2.0 * h);
        return if t.is_finite() {
            QuadraticRoots::One(t)
        } else {
            QuadraticRoots::None
        };
    }
    if discriminant.is_nan() || discriminant < 0.0 {
        return QuadraticRoots::None;
    }
    let q = -(h + discriminant.sqrt().copysign(h));
    if q == 0.0 {
        // h = 0 and Δ = 0, hence c = 0: a double root at zero.
        return QuadraticRoots::Two(0.0, 0.0);
    }
    let near = c / q;
    let far = q / a;
    match (near.is_finite(), far.is_finite()) {
        (true, true) => QuadraticRoots::Two(near.min(far), near.max(far)),
        (true, false) => QuadraticRoots::One(near),
        (false, true) => QuadraticRoots::One(far),
        (false, false) => QuadraticRoots::None,
    }
}

/// The smallest root in `(0, t_max)`, if any.
#[inline(always)]
pub fn nearest_root_in_range(roots: QuadraticRoots, t_max: f64) -> Option<f64> {
    let accept = |t: f64| t > 0.0 && t < t_max;
    match roots {
        QuadraticRoots::None => None,
        QuadraticRoots::One(t) => accept(t).then_some(t),
        QuadraticRoots::Two(t0, t1) => {
            if accept(t0) {
                Some(t0)
            } else if accept(t1) {
                Some(t1)
            } else {
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn roots_of(a: f64, b: f64, c: f64) -> QuadraticRoots {
        let h = 0.5 * b;
        quadratic_roots(a, h, c, h * h - a * c)
    }

    #[test]
    fn two_simple_roots_come_sorted() {
        assert_eq!(roots_of(1.0, -3.0, 2.0), QuadraticRoots::Two(1.0, 2.0));
        assert_eq!(roots_of(-1.0, 3.0, -2.0), QuadraticRoots::Two(1.0, 2.0));
    }

    #[test]
    fn small_root_keeps_its_digits_when_b_dominates() {
        // Roots 1e-9 and 1e9: t^2 - (1e9 + 1e-9) t + 1 = 0.
        let b = -(1e9 + 1e-9);
        let QuadraticRoots::Two(small, large) = roots_of(1.0, b, 1.0) else {
            panic!("expected two roots");
        };
        assert!((small - 1e-9).abs() / 1e-9 < 1e-12, "small root {small}");
        assert!((large - 1e9).abs() / 1e9 < 1e-12);
    }

    #[test]
    fn zero_leading_coefficient_is_linear() {
        assert_eq!(roots_of(0.0, 2.0, -4.0), QuadraticRoots::One(2.0));
    }

    #[test]
    fn all_zero_coefficients_have_no_isolated_root() {
        assert_eq!(roots_of(0.0, 0.0, 0.0), QuadraticRoots::None);
    }

    #[test]
    fn tiny_leading_coefficient_keeps_the_finite_root() {
        let roots = roots_of(1e-300, 2.0, -4.0);
        let QuadraticRoots::Two(t0, t1) = roots else {
            panic!("expected two roots, got {roots:?}");
        };
        assert!((t1 - 2.0).abs() < 1e-15 || (t0 - 2.0).abs() < 1e-15);
    }

    #[test]
    fn negative_discriminant_has_no_root() {
        assert_eq!(roots_of(1.0, 0.0, 1.0), QuadraticRoots::None);
    }

    #[test]
    fn nearest_root_skips_roots_behind_the_origin() {
        let roots = QuadraticRoots::Two(-1.0, 3.0);
        assert_eq!(nearest_root_in_range(roots, 10.0), Some(3.0));
        assert_eq!(nearest_root_in_range(roots, 2.0), None);
    }
}
