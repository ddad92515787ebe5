//! The linear scan: every ray tests every primitive, in order.
//!
//! It is the reference the BVH is checked against, and the fastest choice
//! for scenes of a handful of primitives. Transformed primitives are first
//! tested against a bounding sphere, so most rays skip the transform.

use super::primitive::Primitive;
use crate::geometry::ray::Ray;
use crate::geometry::transform::Transform;

/// The nearest `(t, part, primitive)` along `ray` within `(0, ray.t_max)`;
/// of equal hits the first primitive wins.
pub fn intersect(primitives: &[Primitive], transforms: &[Transform], ray: &Ray) -> Option<(f64, u8, u32)> {
    let mut nearest = *ray;
    let mut winner = None;
    for (index, primitive) in primitives.iter().enumerate() {
        if let Some((t, part)) = primitive.nearest_hit(&nearest, transforms, true) {
            nearest.t_max = t;
            winner = Some((t, part, index as u32));
        }
    }
    winner
}

/// Whether anything lies along `ray` within `(0, ray.t_max)`.
pub fn occluded(primitives: &[Primitive], transforms: &[Transform], ray: &Ray) -> bool {
    primitives
        .iter()
        .any(|primitive| primitive.nearest_hit(ray, transforms, true).is_some())
}
