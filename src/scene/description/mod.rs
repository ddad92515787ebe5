//! What the scene file says: the serde layer, before any validation.
//!
//! These types mirror the RON syntax one to one and hold no derived state.
//! Every optional field has a default documented in `docs/scene-format.md`,
//! so a scene names only what it uses. Unknown fields and variants are
//! rejected by serde (`deny_unknown_fields`), with the file position of the
//! offending token. Checks that need more than the grammar (a material that
//! exists, a positive radius) happen in [`crate::scene::validate`], which
//! turns this description into the runtime [`crate::world::World`] and
//! [`crate::render::RenderSettings`].
//!
//! The description has its own enums (sampler, filter, wrap names) even
//! where a runtime enum looks the same: renaming a runtime variant must
//! never change the file format, and a format change is a change here.

use std::collections::BTreeMap;
use std::fmt;

use serde::Deserialize;

mod lights;
mod materials;
mod objects;

pub use lights::*;
pub use materials::*;
pub use objects::*;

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
    pub materials: MaterialMap,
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
    pub sampler: SamplerName,
    /// The report's soft-shadow early exit: stop after 15 unoccluded or 40
    /// occluded first rays.
    pub early_exit: bool,
    /// Independent sample sets per pixel, for an unbiased noise estimate
    /// (1: one stratified set, the report's).
    pub replicates: u32,
}

impl Default for RenderDescription {
    fn default() -> Self {
        RenderDescription {
            mode: None,
            reflection_depth: 4,
            background: (0.0, 0.0, 0.0),
            ambient: (0.1, 0.1, 0.1),
            seed: 0,
            sampler: SamplerName::Stratified,
            early_exit: true,
            replicates: 1,
        }
    }
}

/// Parses scene text with the RON extensions rtx enables for every file:
/// `Some(..)` may be left out around optional values, and a variant's struct
/// is written inline (`Sphere(radius: 1)` rather than `Sphere((radius: 1))`).
pub fn parse_scene_text(text: &str) -> Result<SceneDescription, ron::error::SpannedError> {
    ron::Options::default()
        // Each group level takes about six levels of RON nesting; this
        // leaves room for more than MAX_GROUP_DEPTH groups, and the
        // validator enforces that limit with its own message.
        .with_recursion_limit(PARSE_NESTING_LIMIT)
        .with_default_extension(
            ron::extensions::Extensions::IMPLICIT_SOME | ron::extensions::Extensions::UNWRAP_VARIANT_NEWTYPES,
        )
        .from_str(text)
}

/// The `materials` map, which (unlike a plain map) remembers names written
/// twice, so that the second definition is an error instead of silently
/// replacing the first.
#[derive(Clone, Debug, Default)]
pub struct MaterialMap {
    entries: BTreeMap<String, MaterialDescription>,
    /// Names defined more than once, in file order (a name appears once per
    /// repeat).
    pub duplicates: Vec<String>,
}

impl std::ops::Deref for MaterialMap {
    type Target = BTreeMap<String, MaterialDescription>;

    fn deref(&self) -> &Self::Target {
        &self.entries
    }
}

impl<'de> Deserialize<'de> for MaterialMap {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct MapVisitor;
        impl<'de> serde::de::Visitor<'de> for MapVisitor {
            type Value = MaterialMap;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a map of material names to materials")
            }

            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut access: A) -> Result<MaterialMap, A::Error> {
                let mut map = MaterialMap::default();
                while let Some((name, material)) = access.next_entry::<String, MaterialDescription>()? {
                    match map.entries.entry(name) {
                        std::collections::btree_map::Entry::Occupied(first) => {
                            map.duplicates.push(first.key().clone());
                        }
                        std::collections::btree_map::Entry::Vacant(slot) => {
                            slot.insert(material);
                        }
                    }
                }
                Ok(map)
            }
        }
        deserializer.deserialize_map(MapVisitor)
    }
}

/// Deepest RON nesting parsed; deeper input is refused before it can
/// exhaust the stack.
pub const PARSE_NESTING_LIMIT: usize = 512;

/// A pixel sampler, by the name the file writes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
pub enum SamplerName {
    /// Jittered strata (the report's).
    #[default]
    Stratified,
    /// Owen-scrambled Sobol.
    Sobol,
}

/// Default colour of lights: white.
fn white() -> Triple {
    (1.0, 1.0, 1.0)
}
/// Default of intensities and scales.
fn one() -> f64 {
    1.0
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
