//! `lights`: point and spot lights with finite positions, non-negative
//! intensities and cones inside (0, 180] degrees.

use super::{Validator, field};
use crate::scene::description::LightDescription;
use crate::shading::light::{Light, LightKind, SpotCone};

impl Validator<'_> {
    pub(super) fn light(&mut self, light: &LightDescription, path: &str) -> Option<Light> {
        let (position, color, intensity, radius, kind) = match light {
            LightDescription::Point(p) => (p.position, p.color, p.intensity, p.radius, LightKind::Point),
            LightDescription::Spot(s) => {
                let axis = self.direction(field(path, "direction"), s.direction);
                let cone_path = field(path, "cone_angle");
                if self.finite(cone_path, s.cone_angle) && !(s.cone_angle > 0.0 && s.cone_angle <= 180.0) {
                    self.error(
                        cone_path,
                        format!("cone_angle must be in (0, 180] degrees, got {}", s.cone_angle),
                    );
                }
                let falloff = self.non_negative(field(path, "falloff"), s.falloff, "falloff");
                let kind = LightKind::Spot(SpotCone {
                    axis,
                    cos_cone_angle: s.cone_angle.to_radians().cos(),
                    falloff,
                });
                (s.position, s.color, s.intensity, s.radius, kind)
            }
        };
        let position = self.point(field(path, "position"), position);
        let color = self.color(field(path, "color"), color);
        let intensity = self.non_negative(field(path, "intensity"), intensity, "intensity");
        let radius = self.non_negative(field(path, "radius"), radius, "radius");
        if intensity == 0.0 || (color.is_finite() && color.max_element() == 0.0) {
            self.warning(path, "light has zero intensity and contributes nothing");
        }
        Some(Light {
            position,
            radiance: color * intensity,
            radius,
            kind,
        })
    }
}
