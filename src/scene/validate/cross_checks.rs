//! Checks that need the whole world: mode flags the scene gives nothing to
//! do, and lights placed inside closed opaque solids.

use glam::DVec3;

use super::Validator;
use crate::accel::PrimitiveShape;
use crate::geometry::math::max_abs_component;
use crate::geometry::ray::position_error_bound;
use crate::geometry::shapes::Shape;
use crate::scene::description::{ModeFlag, RenderDescription};
use crate::shading::material::Material;
use crate::world::World;

impl Validator<'_> {
    /// Warns about mode flags the scene gives nothing to do.
    pub(super) fn unused_flags(&mut self, render: &RenderDescription, world: &World) {
        // Only flags the file writes; the defaults are not the author's doing.
        for (index, flag) in render.mode.iter().flatten().enumerate() {
            let unused = match flag {
                ModeFlag::Reflection => (!world.materials.iter().any(Material::is_reflective))
                    .then_some("no material reflects (set reflectivity, mirror or a refractive index)"),
                ModeFlag::Refraction => {
                    (!world.has_dielectrics()).then_some("no material has a refractive index")
                }
                ModeFlag::Shadow => world.lights.is_empty().then_some("the scene has no lights"),
                ModeFlag::SoftShadowLow | ModeFlag::SoftShadowHigh | ModeFlag::SoftShadowExtreme => world
                    .lights
                    .iter()
                    .all(|light| light.radius == 0.0)
                    .then_some("every light has radius 0, so soft shadows equal hard ones"),
                _ => None,
            };
            if let Some(reason) = unused {
                self.warning(
                    &format!("render.mode[{index}]"),
                    format!("{flag} is enabled but {reason}; remove it"),
                );
            }
        }
    }

    /// Warns about each light inside a closed opaque object (it lights
    /// nothing outside it) or on its surface within rounding (it lights the
    /// outside only: shadow rays stop [`crate::geometry::ray::shadow_stop_short`] of a light, so a
    /// surface through it does not block it).
    pub(super) fn lights_inside_solids(&mut self, world: &World) {
        if world.lights.is_empty() {
            return;
        }
        for (index, light) in world.lights.iter().enumerate() {
            let Some((primitive, place)) = place_in_opaque_solid(world, light.position) else {
                continue;
            };
            let element = world.element_of(primitive).path.clone();
            let message = match place {
                Place::Inside => format!(
                    "the light is inside the opaque closed object {element} and lights nothing outside it"
                ),
                Place::OnSurface => format!(
                    "the light lies on the surface of the opaque closed object {element} (within rounding); it lights only the outside"
                ),
            };
            self.warning(&format!("lights[{index}].position"), message);
        }
    }
}

/// Where a point is relative to a closed solid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Place {
    /// Inside by more than the error bound.
    Inside,
    /// Within the error bound of the surface, on either side.
    OnSurface,
}

/// The first closed, opaque primitive (a sphere, a capped hyperboloid)
/// that contains `point` or has it on its surface, and which of the two.
/// "On the surface" uses the same error bound as the shadow rays'
/// stop-short rule, in object space.
fn place_in_opaque_solid(world: &World, point: DVec3) -> Option<(usize, Place)> {
    world
        .primitives
        .iter()
        .enumerate()
        .find_map(|(index, primitive)| {
            if world.materials[primitive.material as usize].is_dielectric() {
                return None;
            }
            let local = match world.transform_of(index) {
                Some(t) => t.point_to_object(point),
                None => point,
            };
            let place = match primitive.shape {
                PrimitiveShape::Single(Shape::Sphere(s)) => {
                    let bound = position_error_bound(max_abs_component(local) + s.radius);
                    let depth = s.radius - (local - s.center).length();
                    classify(depth, bound)
                }
                PrimitiveShape::CappedHyperboloid(capped) => {
                    let h = capped.surface;
                    let radial = local.x.hypot(local.z);
                    let bound = position_error_bound(max_abs_component(local) + h.radius_at(local.y));
                    // Depth below the nearest boundary: either cap or the wall.
                    let depth = (local.y - h.y_min)
                        .min(h.y_max - local.y)
                        .min(h.radius_at(local.y) - radial);
                    classify(depth, bound)
                }
                _ => None,
            }?;
            Some((index, place))
        })
}

/// Inside by more than `bound`, within `bound` of the surface, or outside.
fn classify(depth: f64, bound: f64) -> Option<Place> {
    if depth > bound {
        Some(Place::Inside)
    } else if depth >= -bound {
        Some(Place::OnSurface)
    } else {
        None
    }
}
