//! Infinite plane through a point.

use glam::DVec3;

use super::{plane_hit_parameter, point_on_plane};
use crate::geometry::ray::{Ray, SurfacePoint};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub point: DVec3,
    /// Unit normal; the plane is two-sided for shading.
    pub normal: DVec3,
    /// The texture axes, kept: every textured hit and its two footprint
    /// offsets map through them.
    tangent_u: DVec3,
    tangent_v: DVec3,
}

impl Plane {
    /// The plane through `point` with unit `normal`.
    pub fn new(point: DVec3, normal: DVec3) -> Plane {
        let (tangent_u, tangent_v) = crate::geometry::math::orthonormal_basis(normal);
        Plane {
            point,
            normal,
            tangent_u,
            tangent_v,
        }
    }

    #[inline(always)]
    pub fn nearest_hit_distance(&self, ray: &Ray) -> Option<f64> {
        plane_hit_parameter(ray, self.point, self.normal)
    }

    pub fn surface_point(&self, ray: &Ray, t: f64) -> SurfacePoint {
        point_on_plane(ray, t, self.point, self.normal)
    }
}

impl Plane {
    /// Planar: scene units along the two tangents that complete the normal
    /// (for a +y normal: u along +x, v along -z), from `point`.
    pub fn texture_coordinates(&self, point: DVec3) -> glam::DVec2 {
        let offset = point - self.point;
        glam::DVec2::new(offset.dot(self.tangent_u), offset.dot(self.tangent_v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes::Shape;
    use crate::geometry::shapes::test_support::*;

    fn floor() -> Shape {
        Shape::Plane(Plane::new(DVec3::ZERO, DVec3::Y))
    }

    #[test]
    fn hit_from_above() {
        let p = hit(&floor(), &ray([1.0, 2.0, 3.0], [0.0, -1.0, 0.0])).expect("hit");
        assert_close(p.position, DVec3::new(1.0, 0.0, 3.0), 1e-12);
        assert_eq!(p.normal, DVec3::Y);
    }

    #[test]
    fn parallel_ray_misses() {
        assert!(hit(&floor(), &ray([0.0, 1.0, 0.0], [1.0, 0.0, 0.0])).is_none());
    }

    #[test]
    fn grazing_ray_lands_exactly_on_the_plane() {
        let angle = 1e-6f64;
        let r = ray([0.0, 1.0, 0.0], [angle.cos(), -angle.sin(), 0.0]);
        let p = hit(&floor(), &r).expect("hit");
        assert!(p.position.is_finite());
        assert!(p.position.y.abs() <= p.error_bound);
        assert!((p.position.x - 1.0 / angle.tan()).abs() / p.position.x < 1e-9);
    }

    #[test]
    fn hit_from_below_is_found_too() {
        assert!(hit(&floor(), &ray([0.0, -1.0, 0.0], [0.0, 1.0, 0.0])).is_some());
    }
}
