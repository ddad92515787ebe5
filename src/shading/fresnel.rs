//! The laws of specular transport at a smooth interface: mirror reflection,
//! Snell's refraction and the exact Fresnel split between the two.

use glam::DVec3;

use crate::geometry::math::safe_sqrt;

/// Mirror direction of `direction` about `normal`, renormalised so that
/// long mirror chains do not drift off unit length.
pub fn reflect(direction: DVec3, normal: DVec3) -> DVec3 {
    (direction - normal * (2.0 * direction.dot(normal))).normalize()
}

/// Reflectance of unpolarised light at a smooth dielectric boundary, from
/// the exact Fresnel equations. `cos_incident` is measured on the side the
/// light arrives from, `eta_ratio = n_incident / n_transmitted`. Returns 1 for
/// total internal reflection.
pub fn fresnel_dielectric(cos_incident: f64, eta_ratio: f64) -> f64 {
    let cos_i = cos_incident.clamp(0.0, 1.0);
    let Some(cos_t) = refracted_cosine(cos_i, eta_ratio) else {
        return 1.0;
    };
    let r_perpendicular = (eta_ratio * cos_i - cos_t) / (eta_ratio * cos_i + cos_t);
    let r_parallel = (cos_i - eta_ratio * cos_t) / (cos_i + eta_ratio * cos_t);
    let reflectance = 0.5 * (r_perpendicular * r_perpendicular + r_parallel * r_parallel);
    if reflectance.is_finite() {
        reflectance.clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// The cosine of the refracted angle by Snell's law, or `None` under total
/// internal reflection. Written as `(1 - eta^2) + eta^2 cos_i^2` so that
/// `eta = 1` returns `cos_i` exactly (an index-1 object is invisible) and
/// grazing angles keep their digits.
pub fn refracted_cosine(cos_incident: f64, eta_ratio: f64) -> Option<f64> {
    let eta2 = eta_ratio * eta_ratio;
    let cos2_t = (1.0 - eta2) + eta2 * cos_incident * cos_incident;
    (cos2_t > 0.0).then(|| safe_sqrt(cos2_t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_incidence_reflectance_matches_closed_form() {
        let n = 1.5f64;
        let expected = ((n - 1.0) / (n + 1.0)).powi(2);
        assert!((fresnel_dielectric(1.0, 1.0 / n) - expected).abs() < 1e-12);
        assert!((fresnel_dielectric(1.0, n) - expected).abs() < 1e-12);
    }

    #[test]
    fn index_one_reflects_nothing() {
        for i in 0..=10 {
            assert_eq!(fresnel_dielectric(i as f64 / 10.0 + 1e-9, 1.0), 0.0);
        }
    }

    #[test]
    fn beyond_the_critical_angle_everything_reflects() {
        let n = 1.6f64;
        let critical = (1.0 / n).asin();
        assert_eq!(fresnel_dielectric((critical + 1e-6).cos(), n), 1.0);
        let below = fresnel_dielectric((critical - 1e-6).cos(), n);
        assert!(below.is_finite() && below < 1.0 && below > 0.9);
    }
}
