//! Lights as the file writes them.

use serde::Deserialize;

use super::{Triple, one, white};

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

fn default_light_radius() -> f64 {
    0.3
}
fn default_cone_angle() -> f64 {
    30.0
}
