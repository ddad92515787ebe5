//! Flat disc: a plane clipped to a radius around its centre.

use glam::DVec3;

use super::{plane_hit_parameter, plane_origin_term, point_on_plane};
use crate::geometry::lanes::{Lane, RaysFromOneOrigin};
use crate::geometry::ray::{Ray, SurfacePoint};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Disc {
    pub center: DVec3,
    /// Unit normal; for the hyperboloid's caps it points out of the solid.
    pub normal: DVec3,
    pub radius: f64,
}

impl Disc {
    #[inline(always)]
    pub fn nearest_hit_distance(&self, ray: &Ray) -> Option<f64> {
        let t = plane_hit_parameter(ray, self.center, self.normal)?;
        let offset = ray.at(t) - self.center;
        (offset.length_squared() <= self.radius * self.radius).then_some(t)
    }

    /// [`Disc::nearest_hit_distance`] of each ray of `rays`: the same
    /// operations, so the same bits. Infinite where a lane misses.
    #[inline(always)]
    pub fn nearest_hits_side_by_side<T: Lane>(&self, rays: &RaysFromOneOrigin<T>) -> T {
        let t_max = rays.t_max;
        let number = |value: f64| t_max.constant(value);
        // `plane_hit_parameter`: parallel rays get an infinite or NaN
        // quotient, which the range test rejects as the scalar test's
        // zero check does.
        let t = number(plane_origin_term(rays.origin, self.center, self.normal))
            / rays.directions.dot(self.normal);
        let in_range = T::both(t.greater_than(number(0.0)), t_max.greater_than(t));
        let point = rays.at(t);
        let (x, y, z) = (
            point.x - number(self.center.x),
            point.y - number(self.center.y),
            point.z - number(self.center.z),
        );
        let inside = number(self.radius * self.radius).at_least(x * x + y * y + z * z);
        T::select(T::both(in_range, inside), t, number(f64::INFINITY))
    }

    #[inline(always)]
    pub fn surface_point(&self, ray: &Ray, t: f64) -> SurfacePoint {
        point_on_plane(ray, t, self.center, self.normal)
    }
}

impl Disc {
    /// Polar: `u` is the angle around the normal (from the first tangent of
    /// [`crate::geometry::math::orthonormal_basis`]) as a fraction of a turn, `v`
    /// the distance from the centre over the radius (0 at the centre, 1 at
    /// the rim). The image's top row meets at the centre.
    pub fn texture_coordinates(&self, point: DVec3) -> glam::DVec2 {
        let (tangent_u, tangent_v) = crate::geometry::math::orthonormal_basis(self.normal);
        let offset = point - self.center;
        let (x, y) = (offset.dot(tangent_u), offset.dot(tangent_v));
        glam::DVec2::new(super::turn_fraction(x, y), (x.hypot(y) / self.radius).min(1.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes::Shape;
    use crate::geometry::shapes::test_support::*;

    fn disc() -> Shape {
        Shape::Disc(Disc {
            center: DVec3::new(0.0, 1.0, 0.0),
            normal: DVec3::Y,
            radius: 2.0,
        })
    }

    #[test]
    fn hit_inside_the_radius() {
        let p = hit(&disc(), &ray([1.9, 5.0, 0.0], [0.0, -1.0, 0.0])).expect("hit");
        assert_close(p.position, DVec3::new(1.9, 1.0, 0.0), 1e-12);
    }

    #[test]
    fn miss_outside_the_radius() {
        assert!(hit(&disc(), &ray([2.1, 5.0, 0.0], [0.0, -1.0, 0.0])).is_none());
    }

    #[test]
    fn edge_on_ray_misses() {
        assert!(hit(&disc(), &ray([-5.0, 1.0, 0.0], [1.0, 0.0, 0.0])).is_none());
    }
}
