//! Point and spot lights.
//!
//! Lights have no distance falloff (the classic Whitted/Phong convention the
//! report follows): a light of colour `c` and intensity `i` delivers `c * i`
//! to every point it sees. A spot light scales that by its cone factor.
//! `radius` is the size of the disc that soft shadows sample.

use glam::DVec3;

use crate::color::Color;

#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    pub position: DVec3,
    /// Colour times intensity.
    pub radiance: Color,
    pub radius: f64,
    pub kind: LightKind,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    Point,
    Spot(SpotCone),
}

/// A cone of half-angle `θc` around `axis`. At angle `θ` from the axis the
/// light is scaled by `((cos θ - cos θc) / (1 - cos θc))^falloff` inside the
/// cone and 0 outside: 1 on the axis, fading to 0 at the edge; `falloff = 0`
/// gives a hard-edged cone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpotCone {
    pub axis: DVec3,
    pub cos_cone_angle: f64,
    pub falloff: f64,
}

impl Light {
    /// The cone factor for a point in unit direction `from_light` from the
    /// light (1 for point lights).
    pub fn emission_factor(&self, from_light: DVec3) -> f64 {
        match self.kind {
            LightKind::Point => 1.0,
            LightKind::Spot(cone) => {
                let cos_angle = cone.axis.dot(from_light);
                if cos_angle < cone.cos_cone_angle {
                    return 0.0;
                }
                let span = 1.0 - cone.cos_cone_angle;
                if span <= 0.0 {
                    return 1.0;
                }
                ((cos_angle - cone.cos_cone_angle) / span)
                    .clamp(0.0, 1.0)
                    .powf(cone.falloff)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spot(falloff: f64) -> Light {
        Light {
            position: DVec3::ZERO,
            radiance: Color::ONE,
            radius: 0.0,
            kind: LightKind::Spot(SpotCone {
                axis: -DVec3::Y,
                cos_cone_angle: 30f64.to_radians().cos(),
                falloff,
            }),
        }
    }

    #[test]
    fn spot_is_full_on_axis_and_dark_outside() {
        assert_eq!(spot(1.0).emission_factor(-DVec3::Y), 1.0);
        let outside = DVec3::new(40f64.to_radians().sin(), -40f64.to_radians().cos(), 0.0);
        assert_eq!(spot(1.0).emission_factor(outside), 0.0);
    }

    #[test]
    fn spot_fades_towards_the_edge_unless_hard() {
        let inside = DVec3::new(20f64.to_radians().sin(), -20f64.to_radians().cos(), 0.0);
        let soft = spot(1.0).emission_factor(inside);
        assert!(soft > 0.0 && soft < 1.0);
        assert_eq!(spot(0.0).emission_factor(inside), 1.0);
    }
}
