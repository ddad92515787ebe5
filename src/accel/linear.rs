//! The linear scan: every ray tests every primitive, in order.
//!
//! It is the reference the BVH is checked against, and the fastest choice
//! for scenes of a handful of primitives. Transformed primitives are first
//! tested against a bounding sphere, so most rays skip the transform.

use super::SharedGeometry;
use super::primitive::Primitive;
use crate::geometry::bounds::BoundingSphere;
use crate::geometry::ray::Ray;

/// The scan's own data: a bounding sphere per transformed primitive.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinearScan {
    bounds: Vec<Option<BoundingSphere>>,
}

impl LinearScan {
    pub fn build(primitives: &[Primitive], shared: &SharedGeometry) -> LinearScan {
        LinearScan {
            bounds: primitives.iter().map(|p| p.bounding_sphere(shared)).collect(),
        }
    }

    /// Bytes held by the bounding spheres.
    pub fn memory_bytes(&self) -> usize {
        self.bounds.len() * std::mem::size_of::<Option<BoundingSphere>>()
    }

    #[inline(always)]
    fn hit(
        &self,
        index: usize,
        primitive: &Primitive,
        shared: &SharedGeometry,
        ray: &Ray,
    ) -> Option<(f64, u32)> {
        // Only transformed primitives have a bounding sphere.
        if primitive.transform.is_some()
            && let Some(Some(bound)) = self.bounds.get(index)
            && !bound.may_hit(ray)
        {
            return None;
        }
        primitive.nearest_hit(ray, shared)
    }

    /// The nearest `(t, part, primitive)` along `ray` within
    /// `(0, ray.t_max)`; of equal hits the first primitive wins.
    pub fn intersect(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
    ) -> Option<(f64, u32, u32)> {
        let mut nearest = *ray;
        let mut winner = None;
        for (index, primitive) in primitives.iter().enumerate() {
            if let Some((t, part)) = self.hit(index, primitive, shared, &nearest) {
                nearest.t_max = t;
                winner = Some((t, part, index as u32));
            }
        }
        winner
    }

    /// Whether anything lies along `ray` within `(0, ray.t_max)`.
    pub fn occluded(&self, primitives: &[Primitive], shared: &SharedGeometry, ray: &Ray) -> bool {
        primitives
            .iter()
            .enumerate()
            .any(|(index, primitive)| self.hit(index, primitive, shared, ray).is_some())
    }
}
