//! Materials: Phong coefficients plus reflection and refraction, and the
//! built-in presets.
//!
//! A material is *opaque* unless it has a refractive index. An opaque material
//! reflects a share `reflectivity` of the mirror direction's colour; unless it
//! is a perfect mirror that share fades with the reflected ray's length `t`
//! as `exp(-reflection_falloff * t)` (the report's Beer's-law attenuation). A
//! *dielectric* splits each ray by the exact Fresnel equations into a
//! reflected share `F` and a refracted share `1 - F`; `absorption` (per unit
//! length, per channel) dims light travelling inside it.

use crate::color::Color;
use crate::ray::safe_sqrt;

#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    pub ambient: Color,
    pub diffuse: Color,
    pub specular: Color,
    pub shininess: f64,
    pub reflectivity: f64,
    pub perfect_mirror: bool,
    pub refractive_index: Option<f64>,
    pub absorption: Color,
    pub reflection_falloff: f64,
    /// Base colour multiplying the ambient, diffuse and specular terms.
    pub texture: Option<crate::texture::Texture>,
}

/// Defaults for a material that starts from no preset.
pub const DEFAULT_DIFFUSE: f64 = 0.8;
pub const DEFAULT_SPECULAR: f64 = 0.3;
pub const DEFAULT_SHININESS: f64 = 32.0;
pub const DEFAULT_REFLECTION_FALLOFF: f64 = 0.2;

/// The name objects get when they name no material.
pub const DEFAULT_MATERIAL_NAME: &str = "default";

/// The presets usable by name without defining them.
pub const PRESET_NAMES: [&str; 4] = ["water", "glass", "diamond", "mirror"];

impl Material {
    /// The default material: a matte light grey with a soft highlight.
    pub fn plain(name: &str) -> Material {
        let diffuse = Color::splat(DEFAULT_DIFFUSE);
        Material {
            name: name.to_string(),
            ambient: diffuse,
            diffuse,
            specular: Color::splat(DEFAULT_SPECULAR),
            shininess: DEFAULT_SHININESS,
            reflectivity: 0.0,
            perfect_mirror: false,
            refractive_index: None,
            absorption: Color::ZERO,
            reflection_falloff: DEFAULT_REFLECTION_FALLOFF,
            texture: None,
        }
    }

    /// A preset by name (`water` 1.33, `glass` 1.6, `diamond` 2.24, `mirror`).
    pub fn preset(name: &str) -> Option<Material> {
        let dielectric = |index: f64, highlight: f64, shininess: f64| Material {
            ambient: Color::ZERO,
            diffuse: Color::ZERO,
            specular: Color::splat(highlight),
            shininess,
            refractive_index: Some(index),
            ..Material::plain(name)
        };
        match name {
            "water" => Some(dielectric(1.33, 0.6, 120.0)),
            "glass" => Some(dielectric(1.6, 0.8, 200.0)),
            "diamond" => Some(dielectric(2.24, 1.0, 400.0)),
            "mirror" => Some(Material {
                ambient: Color::ZERO,
                diffuse: Color::ZERO,
                specular: Color::ZERO,
                reflectivity: 1.0,
                perfect_mirror: true,
                ..Material::plain(name)
            }),
            _ => None,
        }
    }

    pub fn is_dielectric(&self) -> bool {
        self.refractive_index.is_some()
    }

    pub fn is_reflective(&self) -> bool {
        self.is_dielectric() || self.reflectivity > 0.0
    }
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
    fn presets_carry_the_reports_indices() {
        assert_eq!(
            Material::preset("water").and_then(|m| m.refractive_index),
            Some(1.33)
        );
        assert_eq!(
            Material::preset("glass").and_then(|m| m.refractive_index),
            Some(1.6)
        );
        assert_eq!(
            Material::preset("diamond").and_then(|m| m.refractive_index),
            Some(2.24)
        );
        assert!(Material::preset("mirror").is_some_and(|m| m.perfect_mirror));
        assert!(Material::preset("marble").is_none());
    }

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
