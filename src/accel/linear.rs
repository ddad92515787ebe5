//! The linear scan: every ray tests every primitive.
//!
//! It is the reference the BVH is checked against, and the fastest choice
//! for scenes of a handful of primitives. For speed the primitives are kept
//! in three lists by kind, each scanned by its own loop: spheres placed in
//! world space, planes placed in world space (the two tests a room of
//! spheres spends its time in, inlined into loops over packed arrays with
//! no dispatch), and every other primitive behind the general test.
//! Transformed primitives in that last list are first tested against a
//! bounding sphere, so most rays skip the transform.
//!
//! The lists change the order of the tests, never the answer: of equal
//! nearest hits the primitive first in the world's order wins, as if every
//! primitive were tested in order (the same rule the BVH follows).

use glam::DVec3;

use super::SharedGeometry;
use super::primitive::{Primitive, PrimitiveShape, SURFACE_PART};
use crate::geometry::bounds::BoundingSphere;
use crate::geometry::ray::Ray;
use crate::geometry::shapes::{Shape, Sphere, plane_hit_parameter};

/// A world-space plane as the scan tests it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ScannedPlane {
    point: DVec3,
    normal: DVec3,
    /// The primitive's index in the world.
    index: u32,
}

/// A world-space sphere as the scan tests it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ScannedSphere {
    sphere: Sphere,
    index: u32,
}

/// Any other primitive, with a world-space bounding sphere when it is
/// transformed and bounded.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ScannedPrimitive {
    bound: Option<BoundingSphere>,
    index: u32,
}

/// The scan's own data: the primitives sorted into lists by kind, each in
/// the world's order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinearScan {
    spheres: Vec<ScannedSphere>,
    planes: Vec<ScannedPlane>,
    others: Vec<ScannedPrimitive>,
}

/// The nearest hit so far, `(t, part, primitive)`.
type Nearest = Option<(f64, u32, u32)>;

/// Keeps `(t, part, index)` when it is nearer than `nearest`, or as near
/// and first in the world's order.
#[inline(always)]
fn keep_nearer(nearest: &mut Nearest, t: f64, part: u32, index: u32) {
    let nearer = match *nearest {
        None => true,
        Some((best_t, _, best_index)) => t < best_t || (t == best_t && index < best_index),
    };
    if nearer {
        *nearest = Some((t, part, index));
    }
}

/// The ray limited to hits no farther than `nearest` (just above its `t`,
/// so that an equal hit is seen and the tie decided by order).
#[inline(always)]
fn limited_to(ray: &Ray, nearest: Nearest) -> Ray {
    let mut limited = *ray;
    if let Some((t, _, _)) = nearest {
        limited.t_max = t.next_up();
    }
    limited
}

impl LinearScan {
    pub fn build(primitives: &[Primitive], shared: &SharedGeometry) -> LinearScan {
        let mut scan = LinearScan::default();
        for (index, primitive) in primitives.iter().enumerate() {
            let index = u32::try_from(index).expect("fewer than 2^32 primitives");
            match (primitive.transform, &primitive.shape) {
                (None, PrimitiveShape::Single(Shape::Sphere(sphere))) => scan.spheres.push(ScannedSphere {
                    sphere: *sphere,
                    index,
                }),
                (None, PrimitiveShape::Single(Shape::Plane(plane))) => scan.planes.push(ScannedPlane {
                    point: plane.point,
                    normal: plane.normal,
                    index,
                }),
                _ => scan.others.push(ScannedPrimitive {
                    bound: primitive.bounding_sphere(shared),
                    index,
                }),
            }
        }
        scan
    }

    /// Bytes held by the lists.
    pub fn memory_bytes(&self) -> usize {
        self.spheres.len() * std::mem::size_of::<ScannedSphere>()
            + self.planes.len() * std::mem::size_of::<ScannedPlane>()
            + self.others.len() * std::mem::size_of::<ScannedPrimitive>()
    }

    /// The general test of one primitive of the `others` list.
    #[inline(always)]
    fn other_hit(
        other: &ScannedPrimitive,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
    ) -> Option<(f64, u32)> {
        if let Some(bound) = &other.bound
            && !bound.may_hit(ray)
        {
            return None;
        }
        primitives[other.index as usize].nearest_hit(ray, shared)
    }

    /// The nearest `(t, part, primitive)` along `ray` within
    /// `(0, ray.t_max)`; of equal hits the first primitive wins.
    pub fn intersect(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
    ) -> Option<(f64, u32, u32)> {
        let mut nearest: Nearest = None;
        // Each list is in the world's order, so inside one list a strictly
        // nearer hit is the only one to keep; ties across lists go by index.
        let mut limited = *ray;
        for scanned in &self.spheres {
            if let Some(t) = scanned.sphere.nearest_hit_distance(&limited) {
                limited.t_max = t;
                nearest = Some((t, SURFACE_PART, scanned.index));
            }
        }
        let mut limited = limited_to(ray, nearest);
        for plane in &self.planes {
            if let Some(t) = plane_hit_parameter(&limited, plane.point, plane.normal) {
                keep_nearer(&mut nearest, t, SURFACE_PART, plane.index);
                limited.t_max = t.next_up();
            }
        }
        if !self.others.is_empty() {
            let mut limited = limited_to(ray, nearest);
            for other in &self.others {
                if let Some((t, part)) = Self::other_hit(other, primitives, shared, &limited) {
                    keep_nearer(&mut nearest, t, part, other.index);
                    limited.t_max = t.next_up();
                }
            }
        }
        nearest
    }

    /// Whether anything lies along `ray` within `(0, ray.t_max)`.
    pub fn occluded(&self, primitives: &[Primitive], shared: &SharedGeometry, ray: &Ray) -> bool {
        self.spheres
            .iter()
            .any(|scanned| scanned.sphere.nearest_hit_distance(ray).is_some())
            || self
                .planes
                .iter()
                .any(|plane| plane_hit_parameter(ray, plane.point, plane.normal).is_some())
            || self
                .others
                .iter()
                .any(|other| Self::other_hit(other, primitives, shared, ray).is_some())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes::Plane;
    use crate::geometry::transform::Transform;

    /// Every primitive tested in the world's order, a later one kept only
    /// when strictly nearer: the answer the kind lists must reproduce.
    fn in_order_scan(primitives: &[Primitive], shared: &SharedGeometry, ray: &Ray) -> Nearest {
        let mut limited = *ray;
        let mut nearest = None;
        for (index, primitive) in primitives.iter().enumerate() {
            if let Some((t, part)) = primitive.nearest_hit(&limited, shared) {
                limited.t_max = t;
                nearest = Some((t, part, index as u32));
            }
        }
        nearest
    }

    fn single(shape: Shape, transform: Option<u32>, element: u32) -> Primitive {
        Primitive::new(
            PrimitiveShape::Single(shape),
            transform,
            (element, element),
            element,
            false,
        )
    }

    /// A plane and spheres that share hit distances exactly (a sphere
    /// resting on the floor, copies of one sphere, a transformed copy), in
    /// an order that puts later kinds first, so that ties cross lists.
    fn tied_world() -> (Vec<Primitive>, SharedGeometry) {
        let sphere = Sphere {
            center: DVec3::new(0.0, 1.0, 0.0),
            radius: 1.0,
        };
        let shared = SharedGeometry {
            transforms: vec![Transform::new(glam::DAffine3::IDENTITY).expect("invertible")],
            ..SharedGeometry::default()
        };
        let floor = Shape::Plane(Plane::new(DVec3::ZERO, DVec3::Y));
        let copy_of_floor = Shape::Plane(Plane::new(DVec3::new(3.0, 0.0, -2.0), DVec3::Y));
        let primitives = vec![
            single(Shape::Sphere(sphere), Some(0), 0),
            single(floor, None, 1),
            single(Shape::Sphere(sphere), None, 2),
            single(copy_of_floor, None, 3),
            single(Shape::Sphere(sphere), None, 4),
            single(floor, Some(0), 5),
        ];
        (primitives, shared)
    }

    #[test]
    fn ties_across_kind_lists_go_to_the_first_primitive_in_world_order() {
        let (primitives, shared) = tied_world();
        let scan = LinearScan::build(&primitives, &shared);
        assert_eq!(
            (scan.spheres.len(), scan.planes.len(), scan.others.len()),
            (2, 2, 2)
        );
        // Straight down onto the sphere's top, through its bottom (where it
        // touches the floor) and at the floor beside it.
        let rays = [
            Ray::new(DVec3::new(0.0, 5.0, 0.0), -DVec3::Y),
            Ray::new(DVec3::new(0.0, 1.0, 0.0), -DVec3::Y),
            Ray::new(DVec3::new(2.0, 5.0, 0.5), -DVec3::Y),
            Ray::new(DVec3::new(0.0, 0.5, 4.0), DVec3::new(0.0, 0.0, -1.0)),
        ];
        for ray in rays {
            let expected = in_order_scan(&primitives, &shared, &ray);
            assert!(expected.is_some());
            assert_eq!(scan.intersect(&primitives, &shared, &ray), expected, "{ray:?}");
            assert!(scan.occluded(&primitives, &shared, &ray));
        }
        // The sphere's top from above: three copies tie, the transformed
        // one (primitive 0, in the `others` list) first in world order.
        let top = scan.intersect(&primitives, &shared, &rays[0]).expect("hit");
        assert_eq!((top.0, top.2), (3.0, 0));
    }

    #[test]
    fn kind_lists_agree_with_the_in_order_scan_on_random_rays() {
        let (primitives, shared) = tied_world();
        let scan = LinearScan::build(&primitives, &shared);
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut uniform = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..2_000 {
            let origin = DVec3::new(uniform() * 3.0, uniform() * 3.0 + 1.0, uniform() * 3.0);
            let direction = DVec3::new(uniform(), uniform(), uniform()).normalize_or(DVec3::Y);
            let mut ray = Ray::new(origin, direction);
            if uniform() > 0.5 {
                ray.t_max = 2.0 + uniform();
            }
            let expected = in_order_scan(&primitives, &shared, &ray);
            assert_eq!(scan.intersect(&primitives, &shared, &ray), expected, "{ray:?}");
            assert_eq!(
                scan.occluded(&primitives, &shared, &ray),
                expected.is_some(),
                "{ray:?}"
            );
        }
    }
}
