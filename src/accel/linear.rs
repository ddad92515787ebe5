//! The linear scan: every ray tests every primitive, in order.
//!
//! It is the reference the other accelerators are checked against, and the
//! fastest choice for scenes of a handful of primitives.

use super::primitive::{Primitive, SurfaceHit};
use crate::geometry::ray::Ray;

/// The nearest hit along `ray` within `(0, ray.t_max)`.
pub fn intersect(primitives: &[Primitive], ray: &Ray) -> Option<SurfaceHit> {
    let mut nearest = *ray;
    let mut winner = None;
    for (index, primitive) in primitives.iter().enumerate() {
        if let Some(t) = primitive.nearest_hit_distance(&nearest) {
            nearest.t_max = t;
            winner = Some(index);
        }
    }
    winner.map(|index| {
        let (point, object_position) = primitives[index].surface_point(ray, nearest.t_max);
        SurfaceHit {
            distance: nearest.t_max,
            point,
            object_position,
            primitive: index,
        }
    })
}

/// Whether anything lies along `ray` within `(0, ray.t_max)`.
pub fn occluded(primitives: &[Primitive], ray: &Ray) -> bool {
    primitives
        .iter()
        .any(|primitive| primitive.nearest_hit_distance(ray).is_some())
}
