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
}
