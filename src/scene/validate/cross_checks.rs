//! Checks that need the whole world: mode flags the scene gives nothing to
//! do, and lights placed inside closed opaque solids.

use glam::DVec3;

use super::Validator;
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

    /// Warns about each light inside a closed opaque object: it lights
    /// nothing outside it.
    pub(super) fn lights_inside_solids(&mut self, world: &World) {
        if world.lights.is_empty() {
            return;
        }
        let caps = cap_counts(world);
        for (index, light) in world.lights.iter().enumerate() {
            if let Some(primitive) = inside_opaque_solid(world, &caps, light.position) {
                let element = world.element_of(primitive).path.clone();
                self.warning(
                    &format!("lights[{index}].position"),
                    format!(
                        "the light is inside the opaque closed object {element} and lights nothing outside it"
                    ),
                );
            }
        }
    }
}

/// How many disc caps each element has: a hyperboloid is closed only with
/// both. Counted once, so the inside test is linear in the primitives.
fn cap_counts(world: &World) -> Vec<u8> {
    let mut caps = vec![0u8; world.elements.len()];
    for primitive in &world.primitives {
        if matches!(primitive.shape, Shape::Disc(_)) {
            caps[primitive.element] = caps[primitive.element].saturating_add(1);
        }
    }
    caps
}

/// The first closed, opaque primitive that contains `point`.
fn inside_opaque_solid(world: &World, caps: &[u8], point: DVec3) -> Option<usize> {
    world.primitives.iter().position(|primitive| {
        let local = match &primitive.transform {
            Some(t) => t.point_to_object(point),
            None => point,
        };
        let opaque = !world.materials[primitive.material].is_dielectric();
        opaque
            && match primitive.shape {
                Shape::Sphere(s) => (local - s.center).length() < s.radius,
                Shape::HyperboloidSurface(h) => {
                    caps[primitive.element] == 2
                        && local.y > h.y_min
                        && local.y < h.y_max
                        && local.x.hypot(local.z) < h.radius_at(local.y)
                }
                _ => false,
            }
    })
}
