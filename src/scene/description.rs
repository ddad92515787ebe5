//! What the scene file says: the serde layer, before any validation.
//!
//! These types mirror the RON syntax one to one and hold no derived state.
//! Every optional field has a default documented in `docs/scene-format.md`,
//! so a scene names only what it uses. Unknown fields and variants are
//! rejected by serde (`deny_unknown_fields`), with the file position of the
//! offending token. Checks that need more than the grammar (a material that
//! exists, a positive radius) happen in [`crate::scene::load`], which turns
//! this description into the runtime [`crate::scene::Scene`].

use std::collections::BTreeMap;
use std::fmt;

use serde::Deserialize;
use serde::de::{self, Deserializer, SeqAccess, Visitor};

/// A vector, point or linear RGB colour written `(x, y, z)`.
pub type Triple = (f64, f64, f64);

/// The root of a scene file.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDescription {
    #[serde(default)]
    pub camera: CameraDescription,
    #[serde(default)]
    pub render: RenderDescription,
    /// Materials by name. The presets need no entry here.
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialDescription>,
    #[serde(default)]
    pub lights: Vec<LightDescription>,
    #[serde(default)]
    pub objects: Vec<ObjectDescription>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraDescription {
    pub eye: Triple,
    pub look_at: Triple,
    pub up: Triple,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov: f64,
    pub width: u32,
    pub height: u32,
}

impl Default for CameraDescription {
    fn default() -> Self {
        CameraDescription {
            eye: (0.0, 0.0, 5.0),
            look_at: (0.0, 0.0, 0.0),
            up: (0.0, 1.0, 0.0),
            fov: 45.0,
            width: 640,
            height: 480,
        }
    }
}

/// The report's `_render_mode` flags, by their names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Deserialize)]
pub enum ModeFlag {
    FullPhong,
    Shadow,
    Reflection,
    Refraction,
    Multithread,
    SSAA4,
    SSAA16,
    SSAA36,
    SSAA64,
    SoftShadowLow,
    SoftShadowHigh,
    SoftShadowExtreme,
}

impl ModeFlag {
    pub const ALL: [ModeFlag; 12] = [
        ModeFlag::FullPhong,
        ModeFlag::Shadow,
        ModeFlag::Reflection,
        ModeFlag::Refraction,
        ModeFlag::Multithread,
        ModeFlag::SSAA4,
        ModeFlag::SSAA16,
        ModeFlag::SSAA36,
        ModeFlag::SSAA64,
        ModeFlag::SoftShadowLow,
        ModeFlag::SoftShadowHigh,
        ModeFlag::SoftShadowExtreme,
    ];

    /// The name as written in a scene file.
    pub fn name(self) -> &'static str {
        match self {
            ModeFlag::FullPhong => "FullPhong",
            ModeFlag::Shadow => "Shadow",
            ModeFlag::Reflection => "Reflection",
            ModeFlag::Refraction => "Refraction",
            ModeFlag::Multithread => "Multithread",
            ModeFlag::SSAA4 => "SSAA4",
            ModeFlag::SSAA16 => "SSAA16",
            ModeFlag::SSAA36 => "SSAA36",
            ModeFlag::SSAA64 => "SSAA64",
            ModeFlag::SoftShadowLow => "SoftShadowLow",
            ModeFlag::SoftShadowHigh => "SoftShadowHigh",
            ModeFlag::SoftShadowExtreme => "SoftShadowExtreme",
        }
    }

    /// Samples per pixel for an anti-aliasing flag.
    pub fn samples_per_pixel(self) -> Option<u32> {
        match self {
            ModeFlag::SSAA4 => Some(4),
            ModeFlag::SSAA16 => Some(16),
            ModeFlag::SSAA36 => Some(36),
            ModeFlag::SSAA64 => Some(64),
            _ => None,
        }
    }

    /// Shadow rays per shading point and light for a soft-shadow flag.
    pub fn soft_shadow_rays(self) -> Option<u32> {
        match self {
            ModeFlag::SoftShadowLow => Some(10),
            ModeFlag::SoftShadowHigh => Some(50),
            ModeFlag::SoftShadowExtreme => Some(500),
            _ => None,
        }
    }

    /// Parses a name case-insensitively, ignoring `-` and `_`
    /// (`soft-shadow-low` and `SoftShadowLow` are the same flag).
    pub fn from_name(name: &str) -> Option<ModeFlag> {
        let wanted: String = name
            .chars()
            .filter(|c| *c != '-' && *c != '_')
            .collect::<String>()
            .to_ascii_lowercase();
        ModeFlag::ALL
            .into_iter()
            .find(|flag| flag.name().to_ascii_lowercase() == wanted)
    }
}

impl fmt::Display for ModeFlag {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The mode of a scene that writes no `render.mode`.
pub const DEFAULT_MODE: [ModeFlag; 3] = [ModeFlag::FullPhong, ModeFlag::Shadow, ModeFlag::Multithread];

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RenderDescription {
    /// The complete set of enabled features; `None` (not written) means
    /// [`DEFAULT_MODE`].
    pub mode: Option<Vec<ModeFlag>>,
    /// Maximum number of reflection/refraction bounces after the camera ray.
    pub reflection_depth: u32,
    /// Colour of rays that leave the scene.
    pub background: Triple,
    /// Global ambient light, multiplied by each material's `ambient`.
    pub ambient: Triple,
    /// Seed for every random decision (pixel jitter, soft-shadow points).
    pub seed: u64,
    /// Pixel sample pattern when supersampling.
    pub sampler: crate::sampling::SamplerKind,
    /// The report's soft-shadow early exit: stop after 15 unoccluded or 40
    /// occluded first rays.
    pub early_exit: bool,
}

impl Default for RenderDescription {
    fn default() -> Self {
        RenderDescription {
            mode: None,
            reflection_depth: 4,
            background: (0.0, 0.0, 0.0),
            ambient: (0.1, 0.1, 0.1),
            seed: 0,
            sampler: crate::sampling::SamplerKind::Stratified,
            early_exit: true,
        }
    }
}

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
    pub filter: crate::texture::FilterMode,
    /// Wrap mode for u, and for v unless `wrap_v` is given.
    #[serde(default)]
    pub wrap: crate::texture::WrapMode,
    pub wrap_v: Option<crate::texture::WrapMode>,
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

#[derive(Clone, Debug, Deserialize)]
pub enum LightDescription {
    Point(PointLightDescription),
    Spot(SpotLightDescription),
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointLightDescription {
    pub position: Triple,
    #[serde(default = "white")]
    pub color: Triple,
    #[serde(default = "one")]
    pub intensity: f64,
    #[serde(default = "default_light_radius")]
    pub radius: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpotLightDescription {
    pub position: Triple,
    /// Axis of the cone, from the light outwards.
    pub direction: Triple,
    /// Half-angle of the cone in degrees, in (0, 180].
    #[serde(default = "default_cone_angle")]
    pub cone_angle: f64,
    /// Exponent of the fade from the axis to the cone's edge; 0 is a hard edge.
    #[serde(default = "one")]
    pub falloff: f64,
    #[serde(default = "white")]
    pub color: Triple,
    #[serde(default = "one")]
    pub intensity: f64,
    #[serde(default = "default_light_radius")]
    pub radius: f64,
}

fn white() -> Triple {
    (1.0, 1.0, 1.0)
}
fn one() -> f64 {
    1.0
}
fn default_light_radius() -> f64 {
    0.3
}
fn default_cone_angle() -> f64 {
    30.0
}

#[derive(Clone, Debug, Deserialize)]
pub enum ObjectDescription {
    Sphere(SphereDescription),
    Plane(PlaneDescription),
    Rectangle(RectangleDescription),
    Disc(DiscDescription),
    Hyperboloid(HyperboloidDescription),
    Group(GroupDescription),
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SphereDescription {
    pub center: Triple,
    pub radius: f64,
    pub material: Option<String>,
    pub transform: Option<TransformDescription>,
}

impl Default for SphereDescription {
    fn default() -> Self {
        SphereDescription {
            center: (0.0, 0.0, 0.0),
            radius: 1.0,
            material: None,
            transform: None,
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlaneDescription {
    pub point: Triple,
    pub normal: Triple,
    pub material: Option<String>,
    pub transform: Option<TransformDescription>,
}

impl Default for PlaneDescription {
    fn default() -> Self {
        PlaneDescription {
            point: (0.0, 0.0, 0.0),
            normal: (0.0, 1.0, 0.0),
            material: None,
            transform: None,
        }
    }
}

/// The points `center + s * edge_u + t * edge_v`, `s, t` in [-1/2, 1/2]; the
/// default is the report's unit square in the xz plane, facing +y.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RectangleDescription {
    pub center: Triple,
    pub edge_u: Triple,
    pub edge_v: Triple,
    pub material: Option<String>,
    pub transform: Option<TransformDescription>,
}

impl Default for RectangleDescription {
    fn default() -> Self {
        RectangleDescription {
            center: (0.0, 0.0, 0.0),
            edge_u: (1.0, 0.0, 0.0),
            edge_v: (0.0, 0.0, -1.0),
            material: None,
            transform: None,
        }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DiscDescription {
    pub center: Triple,
    pub normal: Triple,
    pub radius: f64,
    pub material: Option<String>,
    pub transform: Option<TransformDescription>,
}

impl Default for DiscDescription {
    fn default() -> Self {
        DiscDescription {
            center: (0.0, 0.0, 0.0),
            normal: (0.0, 1.0, 0.0),
            radius: 1.0,
            material: None,
            transform: None,
        }
    }
}

/// The report's compound hyperboloid: `x^2 + z^2 - slope^2 y^2 = waist_radius^2`
/// for `y_min <= y <= y_max`, closed by two cap discs unless `caps: false`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HyperboloidDescription {
    pub waist_radius: f64,
    pub slope: f64,
    pub y_min: f64,
    pub y_max: f64,
    pub caps: bool,
    pub material: Option<String>,
    /// Material of the caps; defaults to `material`.
    pub cap_material: Option<String>,
    pub transform: Option<TransformDescription>,
}

impl Default for HyperboloidDescription {
    fn default() -> Self {
        HyperboloidDescription {
            waist_radius: 0.5,
            slope: 1.0,
            y_min: -1.0,
            y_max: 1.0,
            caps: true,
            material: None,
            cap_material: None,
            transform: None,
        }
    }
}

/// A compound of objects sharing a transform and a default material.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GroupDescription {
    pub objects: Vec<ObjectDescription>,
    /// Material for members that name none.
    pub material: Option<String>,
    pub transform: Option<TransformDescription>,
}

/// Scale, then rotate about x, y, z (degrees), then translate.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TransformDescription {
    pub scale: Option<ScaleDescription>,
    pub rotate: Option<Triple>,
    pub translate: Option<Triple>,
}

/// `scale: 2.0` (uniform) or `scale: (1.0, 2.0, 1.0)` (per axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ScaleDescription {
    Uniform(f64),
    PerAxis(Triple),
}

impl<'de> Deserialize<'de> for ScaleDescription {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ScaleVisitor;
        impl<'de> Visitor<'de> for ScaleVisitor {
            type Value = ScaleDescription;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number (uniform scale) or a triple (x, y, z)")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(ScaleDescription::Uniform(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(ScaleDescription::Uniform(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(ScaleDescription::Uniform(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut next = |index: usize| -> Result<f64, A::Error> {
                    seq.next_element::<f64>()?
                        .ok_or_else(|| de::Error::invalid_length(index, &"three components"))
                };
                let triple = (next(0)?, next(1)?, next(2)?);
                if seq.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &"three components"));
                }
                Ok(ScaleDescription::PerAxis(triple))
            }
        }
        deserializer.deserialize_any(ScaleVisitor)
    }
}

/// Parses scene text with the RON extensions rtx enables for every file:
/// `Some(..)` may be left out around optional values, and a variant's struct
/// is written inline (`Sphere(radius: 1)` rather than `Sphere((radius: 1))`).
pub fn parse_scene_text(text: &str) -> Result<SceneDescription, ron::error::SpannedError> {
    ron::Options::default()
        .with_default_extension(
            ron::extensions::Extensions::IMPLICIT_SOME | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
        )
        .from_str(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimal_scene_uses_defaults() {
        let scene = parse_scene_text("(objects: [Sphere()])").expect("parses");
        assert_eq!(scene.camera.width, 640);
        assert_eq!(scene.objects.len(), 1);
        assert_eq!(scene.render.reflection_depth, 4);
    }

    #[test]
    fn integers_are_accepted_where_numbers_are_expected() {
        let scene = parse_scene_text("(camera: (eye: (0, 1, 5), fov: 60))").expect("parses");
        assert_eq!(scene.camera.eye, (0.0, 1.0, 5.0));
        assert_eq!(scene.camera.fov, 60.0);
    }

    #[test]
    fn scale_is_a_number_or_a_triple() {
        let scene = parse_scene_text(
            "(objects: [Sphere(transform: (scale: 2)), Sphere(transform: (scale: (1, 2, 3)))])",
        )
        .expect("parses");
        let scales: Vec<_> = scene
            .objects
            .iter()
            .map(|o| match o {
                ObjectDescription::Sphere(s) => s.transform.as_ref().and_then(|t| t.scale),
                _ => None,
            })
            .collect();
        assert_eq!(
            scales,
            vec![
                Some(ScaleDescription::Uniform(2.0)),
                Some(ScaleDescription::PerAxis((1.0, 2.0, 3.0)))
            ]
        );
    }

    #[test]
    fn unknown_field_is_rejected_with_position() {
        let error = parse_scene_text("(\n  camera: (fvo: 3),\n)").expect_err("rejects");
        assert_eq!(error.span.start.line, 2);
        assert!(error.code.to_string().contains("fvo"), "{}", error.code);
    }

    #[test]
    fn mode_flag_names_parse_loosely() {
        assert_eq!(
            ModeFlag::from_name("soft-shadow-low"),
            Some(ModeFlag::SoftShadowLow)
        );
        assert_eq!(ModeFlag::from_name("ssaa16"), Some(ModeFlag::SSAA16));
        assert_eq!(ModeFlag::from_name("bogus"), None);
    }
}
