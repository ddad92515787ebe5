//! Objects and transforms as the file writes them.

use std::fmt;

use serde::Deserialize;
use serde::de::{self, Deserializer, SeqAccess, Visitor};

use super::Triple;

#[derive(Clone, Debug, Deserialize)]
pub enum ObjectDescription {
    Sphere(SphereDescription),
    Plane(PlaneDescription),
    Rectangle(RectangleDescription),
    Disc(DiscDescription),
    Hyperboloid(HyperboloidDescription),
    Mesh(MeshDescription),
    Group(GroupDescription),
}

/// A triangle mesh from an OBJ file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshDescription {
    /// The OBJ file, relative to the scene file's folder (or absolute).
    pub path: String,
    /// Interpolate vertex normals (from the file, or computed) for smooth
    /// shading; `false` shades each triangle flat.
    #[serde(default = "yes")]
    pub smooth: bool,
    /// The OBJ's object or group names mapped to rtx materials; groups not
    /// named use `material`.
    #[serde(default)]
    pub materials: std::collections::BTreeMap<String, String>,
    #[serde(default)]
    pub material: Option<String>,
    #[serde(default)]
    pub transform: Option<Box<TransformDescription>>,
}

fn yes() -> bool {
    true
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SphereDescription {
    pub center: Triple,
    pub radius: f64,
    pub material: Option<String>,
    pub transform: Option<Box<TransformDescription>>,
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
    pub transform: Option<Box<TransformDescription>>,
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
    pub transform: Option<Box<TransformDescription>>,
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
    pub transform: Option<Box<TransformDescription>>,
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
    pub transform: Option<Box<TransformDescription>>,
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
    pub transform: Option<Box<TransformDescription>>,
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
