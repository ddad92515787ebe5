//! A primitive: one shape with its placement, material and source element.

use glam::DVec3;

use crate::geometry::bounds::BoundingSphere;
use crate::geometry::ray::{Ray, SurfacePoint};
use crate::geometry::shapes::Shape;
use crate::geometry::transform::Transform;

/// One shape with its placement and material.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    pub shape: Shape,
    /// `None` when the shape is already in world space.
    pub transform: Option<Transform>,
    /// Index into the world's materials.
    pub material: usize,
    /// Index into the world's elements (where in the file it came from).
    pub element: usize,
    /// Whether the primitive is part of a closed surface (a sphere, a
    /// capped hyperboloid), so that its normal separates an inside from an
    /// outside. Refraction into an open surface has no inside to enter.
    pub encloses_volume: bool,
    /// For transformed bounded shapes: a world-space sphere around the
    /// shape, tested first so most rays skip the transform.
    bound: Option<BoundingSphere>,
}

/// A hit on a primitive, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    pub distance: f64,
    pub point: SurfacePoint,
    /// The hit in the primitive's object space (for texture mapping).
    pub object_position: DVec3,
    /// Index of the primitive hit.
    pub primitive: usize,
}

impl Primitive {
    /// A primitive, with the bounding sphere it earns when transformed.
    pub fn new(
        shape: Shape,
        transform: Option<Transform>,
        material: usize,
        element: usize,
        encloses_volume: bool,
    ) -> Primitive {
        let bound = transform.as_ref().and_then(|t| {
            let (center, radius) = shape.bounding_sphere()?;
            Some(BoundingSphere::with_margin(
                t.point_to_world(center),
                t.length_bound_to_world(radius),
            ))
        });
        Primitive {
            shape,
            transform,
            material,
            element,
            encloses_volume,
            bound,
        }
    }

    /// The smallest `t` in `(0, ray.t_max)` where the world-space ray meets
    /// the primitive.
    #[inline]
    pub fn nearest_hit_distance(&self, ray: &Ray) -> Option<f64> {
        if let Some(bound) = &self.bound
            && !bound.may_hit(ray)
        {
            return None;
        }
        match &self.transform {
            None => self.shape.nearest_hit_distance(ray),
            Some(transform) => self.shape.nearest_hit_distance(&transform.ray_to_object(ray)),
        }
    }

    /// The world-space surface point and the object-space position at a `t`
    /// returned by [`Primitive::nearest_hit_distance`].
    pub fn surface_point(&self, ray: &Ray, t: f64) -> (SurfacePoint, DVec3) {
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
