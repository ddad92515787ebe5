//! The validated runtime scene: what the tracer needs, nothing more.
//!
//! [`description`] is what the file says; [`load`] checks it and builds a
//! [`Scene`]: flattened primitives with their transforms, only the materials
//! that objects use, resolved indices instead of names. Every primitive keeps
//! the element path and file location it came from.

pub mod description;
pub mod diagnostics;
pub mod load;
pub mod source_map;

use glam::DVec3;

use crate::camera::Camera;
use crate::color::Color;
use crate::light::Light;
use crate::material::Material;
use crate::ray::{Ray, SurfacePoint};
use crate::sampling::SamplerKind;
use crate::shapes::Shape;
use crate::transform::Transform;
use source_map::Location;

pub use diagnostics::{Diagnostic, SceneError, Severity};
pub use load::{LoadedScene, SceneOverrides, load_scene_file, load_scene_text};

/// The features a render uses: the report's mode flags after overrides.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderMode {
    /// Specular highlights (without it: ambient and diffuse only).
    pub full_phong: bool,
    pub shadow: bool,
    pub reflection: bool,
    pub refraction: bool,
    pub multithread: bool,
}

/// How many rays sample each pixel and each light.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplingSettings {
    /// Camera rays per pixel (1: through the centre, no anti-aliasing).
    pub samples_per_pixel: u32,
    pub sampler: SamplerKind,
    /// Shadow rays per shading point and light; `None` for hard shadows.
    pub soft_shadow_rays: Option<u32>,
    /// The report's early exit for soft shadows.
    pub early_exit: bool,
}

impl Default for SamplingSettings {
    fn default() -> Self {
        SamplingSettings {
            samples_per_pixel: 1,
            sampler: SamplerKind::Stratified,
            soft_shadow_rays: None,
            early_exit: true,
        }
    }
}

/// Where a scene element came from.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneElement {
    /// Element path such as `objects[3]` or `objects[0].objects[1]`.
    pub path: String,
    pub location: Option<Location>,
}

/// One shape with its placement and material.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    pub shape: Shape,
    /// `None` when the shape is already in world space.
    pub transform: Option<Transform>,
    pub material: usize,
    /// Index into [`Scene::elements`].
    pub element: usize,
    /// For transformed bounded shapes: a world-space sphere around the
    /// shape, tested first so most rays skip the transform.
    bound: Option<BoundingSphere>,
}

/// A conservative sphere around a primitive.
#[derive(Clone, Copy, Debug, PartialEq)]
struct BoundingSphere {
    center: DVec3,
    radius: f64,
}

impl BoundingSphere {
    /// False only when the ray certainly misses the sphere within
    /// `(0, t_max)`. The radius carries a relative margin, so rounding here
    /// can only let more rays through, never fewer.
    #[inline]
    fn may_hit(&self, ray: &Ray) -> bool {
        let f = ray.origin - self.center;
        let a = ray.direction.length_squared();
        let h = f.dot(ray.direction);
        let radius_squared = self.radius * self.radius;
        let outside = f.length_squared() > radius_squared;
        if outside && h > 0.0 {
            return false;
        }
        let closest_squared = (f - ray.direction * (h / a)).length_squared();
        if closest_squared > radius_squared {
            return false;
        }
        // Entry distance (along a unit direction: (-h - sqrt(...)) / a).
        let entry = (-h - (a * (radius_squared - closest_squared)).max(0.0).sqrt()) / a;
        !(outside && entry > ray.t_max)
    }
}

impl Primitive {
    /// A primitive, with the bounding sphere it earns when transformed.
    pub fn new(shape: Shape, transform: Option<Transform>, material: usize, element: usize) -> Primitive {
        /// Relative margin on the bound; far above any rounding in it.
        const BOUND_MARGIN: f64 = 1e-6;
        let bound = transform.as_ref().and_then(|t| {
            let (center, radius) = shape.bounding_sphere()?;
            let world_center = t.point_to_world(center);
            let world_radius = t.length_bound_to_world(radius);
            let magnitude = crate::ray::max_abs_component(world_center) + world_radius;
            Some(BoundingSphere {
                center: world_center,
                radius: world_radius * (1.0 + BOUND_MARGIN) + magnitude * BOUND_MARGIN,
            })
        });
        Primitive {
            shape,
            transform,
            material,
            element,
            bound,
        }
    }
}

/// A hit on a primitive, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    pub distance: f64,
    pub point: SurfacePoint,
    /// The hit in the primitive's object space (for texture mapping).
    pub object_position: DVec3,
    pub primitive: usize,
}

impl Primitive {
    #[inline]
    fn nearest_hit_distance(&self, ray: &Ray) -> Option<f64> {
        if let Some(bound) = &self.bound {
            if !bound.may_hit(ray) {
                return None;
            }
        }
        match &self.transform {
            None => self.shape.nearest_hit_distance(ray),
            Some(transform) => self.shape.nearest_hit_distance(&transform.ray_to_object(ray)),
        }
    }

    /// The world-space surface point and the object-space position.
    fn surface_point(&self, ray: &Ray, t: f64) -> (SurfacePoint, DVec3) {
        match &self.transform {
            None => {
                let point = self.shape.surface_point(ray, t);
                (point, point.position)
            }
            Some(transform) => {
                let local = self.shape.surface_point(&transform.ray_to_object(ray), t);
                let position = transform.point_to_world(local.position);
                let world = SurfacePoint {
                    position,
                    normal: transform.normal_to_world(local.normal),
                    error_bound: transform.error_bound_to_world(local.error_bound, position),
                };
                (world, local.position)
            }
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    pub mode: RenderMode,
    pub sampling: SamplingSettings,
    pub reflection_depth: u32,
    pub background: Color,
    pub ambient: Color,
    pub seed: u64,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub primitives: Vec<Primitive>,
    pub elements: Vec<SceneElement>,
    /// Decoded image textures, each file once, only those a used material
    /// needs.
    pub images: Vec<crate::texture::ImageTexture>,
}

impl Scene {
    /// The nearest hit along `ray` within `(0, ray.t_max)`.
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceHit> {
        let mut nearest = *ray;
        let mut winner = None;
        for (index, primitive) in self.primitives.iter().enumerate() {
            if let Some(t) = primitive.nearest_hit_distance(&nearest) {
                nearest.t_max = t;
                winner = Some(index);
            }
        }
        winner.map(|index| {
            let (point, object_position) = self.primitives[index].surface_point(ray, nearest.t_max);
            SurfaceHit {
                distance: nearest.t_max,
                point,
                object_position,
                primitive: index,
            }
        })
    }

    /// Whether anything lies along `ray` within `(0, ray.t_max)`.
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.primitives
            .iter()
            .any(|primitive| primitive.nearest_hit_distance(ray).is_some())
    }

    /// The texture colour at a hit, or white for an untextured material.
    pub fn base_color(&self, hit: &SurfaceHit, material: &Material) -> Color {
        match &material.texture {
            None => Color::ONE,
            Some(texture) => {
                let uv = self.primitives[hit.primitive]
                    .shape
                    .texture_coordinates(hit.object_position);
                texture.evaluate(uv, &self.images)
            }
        }
    }

    /// Bytes held by decoded textures.
    pub fn texture_memory_bytes(&self) -> usize {
        self.images
            .iter()
            .map(crate::texture::ImageTexture::memory_bytes)
            .sum()
    }

    pub fn material_of(&self, hit: &SurfaceHit) -> &Material {
        &self.materials[self.primitives[hit.primitive].material]
    }

    /// Whether any material the scene uses is a dielectric.
    pub fn has_dielectrics(&self) -> bool {
        self.materials.iter().any(Material::is_dielectric)
    }

    /// The element a primitive came from.
    pub fn element_of(&self, primitive: usize) -> &SceneElement {
        &self.elements[self.primitives[primitive].element]
    }

    /// Whether `point` lies inside a closed, opaque primitive.
    pub fn inside_opaque_solid(&self, point: DVec3) -> Option<usize> {
        self.primitives.iter().position(|primitive| {
            let local = match &primitive.transform {
                Some(t) => t.point_to_object(point),
                None => point,
            };
            let opaque = !self.materials[primitive.material].is_dielectric();
            opaque
                && match primitive.shape {
                    Shape::Sphere(s) => (local - s.center).length() < s.radius,
                    // Closed only with both caps, which come from the same element.
                    Shape::HyperboloidSurface(h) => {
                        let caps = self
                            .primitives
                            .iter()
                            .filter(|p| p.element == primitive.element && matches!(p.shape, Shape::Disc(_)))
                            .count();
                        caps == 2
                            && local.y > h.y_min
                            && local.y < h.y_max
                            && local.x.hypot(local.z) < h.radius_at(local.y)
                    }
                    _ => false,
                }
        })
    }
}
