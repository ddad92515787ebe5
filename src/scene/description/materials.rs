//! Materials and textures as the file writes them.

use serde::Deserialize;

use super::{Triple, one};

/// A material; every field left out comes from `preset` or the defaults.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialDescription {
    /// Start from `"water"`, `"glass"`, `"diamond"` or `"mirror"`.
    pub preset: Option<String>,
    pub ambient: Option<Triple>,
    pub diffuse: Option<Triple>,
    pub specular: Option<Triple>,
    pub shininess: Option<f64>,
    pub reflectivity: Option<f64>,
    pub perfect_mirror: Option<bool>,
    pub refractive_index: Option<f64>,
    pub absorption: Option<Triple>,
    pub reflection_falloff: Option<f64>,
    /// Base colour that multiplies the material's Phong result.
    pub texture: Option<TextureDescription>,
}

/// A texture: an image file, a checkerboard, or a solid colour.
#[derive(Clone, Debug, Deserialize)]
pub enum TextureDescription {
    Image(ImageTextureDescription),
    Checker(CheckerTextureDescription),
    Solid(SolidTextureDescription),
}

/// An image file, relative to the scene file's folder (or absolute).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageTextureDescription {
    pub path: String,
    #[serde(default)]
    pub filter: FilterName,
    /// Wrap mode for u, and for v unless `wrap_v` is given.
    #[serde(default)]
    pub wrap: WrapName,
    pub wrap_v: Option<WrapName>,
    #[serde(default = "unit_pair")]
    pub uv_scale: (f64, f64),
    #[serde(default)]
    pub uv_offset: (f64, f64),
    /// Degrees, counter-clockwise in (u, v).
    #[serde(default)]
    pub uv_rotation: f64,
}

/// Squares of two colours; `scale` squares per unit of (u, v).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckerTextureDescription {
    #[serde(default = "checker_colors")]
    pub colors: (Triple, Triple),
    /// `Nearest` turns the footprint filter off; any other filter
    /// box-filters the squares over the pixel's footprint.
    #[serde(default)]
    pub filter: FilterName,
    #[serde(default = "one")]
    pub scale: f64,
    #[serde(default = "unit_pair")]
    pub uv_scale: (f64, f64),
    #[serde(default)]
    pub uv_offset: (f64, f64),
    #[serde(default)]
    pub uv_rotation: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolidTextureDescription {
    pub color: Triple,
}

fn unit_pair() -> (f64, f64) {
    (1.0, 1.0)
}

fn checker_colors() -> (Triple, Triple) {
    ((1.0, 1.0, 1.0), (0.0, 0.0, 0.0))
}

/// Texture filtering, by the name the file writes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
pub enum FilterName {
    Nearest,
    Bilinear,
    Trilinear,
    #[default]
    Anisotropic,
}

/// What (u, v) outside [0, 1) does, by the name the file writes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
pub enum WrapName {
    #[default]
    Repeat,
    Clamp,
    Mirror,
}
