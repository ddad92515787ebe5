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
    pub texture: Option<super::texture::Texture>,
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

    /// Whether light sources shade the material at all: its ambient or
    /// diffuse colour, or (with `FullPhong`, `full_phong`) its specular
    /// colour, is not black. A black one (a clear dielectric or a mirror
    /// made only of its reflections) needs no shadow rays.
    pub fn reflects_direct_light(&self, full_phong: bool) -> bool {
        self.ambient != Color::ZERO
            || self.diffuse != Color::ZERO
            || (full_phong && self.specular != Color::ZERO)
    }

    /// Whether a hit on the material spawns secondary rays in a render
    /// with `reflection` and `refraction` on or off: a dielectric
    /// reflects and refracts where either is on, an opaque material
    /// reflects where reflection is on and it is reflective.
    #[inline(always)]
    pub fn spawns_rays(&self, reflection: bool, refraction: bool) -> bool {
        match self.refractive_index {
            Some(_) => reflection || refraction,
            None => reflection && self.reflectivity > 0.0,
        }
    }

    pub fn is_dielectric(&self) -> bool {
        self.refractive_index.is_some()
    }

    pub fn is_reflective(&self) -> bool {
        self.is_dielectric() || self.reflectivity > 0.0
    }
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
}
