//! Rays, surface points, and the one rule that offsets secondary ray origins.
//!
//! A hit point computed in floating point lies a little off the true surface.
//! A ray spawned exactly there can re-hit the surface it leaves ("shadow acne",
//! speckled self-reflection). Instead of sprinkling `0.001` through the tracer,
//! every intersection routine returns a [`SurfacePoint`] that carries a
//! conservative absolute bound on its position error, and every secondary ray
//! is born through [`SurfacePoint::spawn_ray`] or
//! [`SurfacePoint::spawn_ray_towards`], which push the origin past that bound
//! along the normal, to the side the new ray travels. The bound scales with the
//! magnitude of the coordinates, so the rule holds at 1e-6 and at 1e6 alike.

use glam::DVec3;

/// A half-line `origin + t * direction` for `t` in `(0, t_max)`.
///
/// World-space rays carry unit directions, so `t` is a distance. Rays mapped
/// into an object's space keep the unnormalised direction, so the same `t`
/// names the same point in both spaces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: DVec3,
    pub direction: DVec3,
    pub t_max: f64,
}

impl Ray {
    /// A ray with no far limit.
    pub fn new(origin: DVec3, direction: DVec3) -> Self {
        Ray {
            origin,
            direction,
            t_max: f64::INFINITY,
        }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f64) -> DVec3 {
        self.origin + self.direction * t
    }
}

/// How many units in the last place of the largest coordinate a computed
/// surface position may be off by. Intersection routines refine their hit
/// points back onto the surface (reprojection or a Newton step), which leaves
/// an error of a few ulps; 64 leaves a wide margin at no visible cost.
pub const POSITION_ERROR_ULPS: f64 = 64.0;

/// Fraction of the distance to a target point that a shadow ray covers, so a
/// surface that passes exactly through a light does not occlude it.
pub const SHADOW_RAY_REACH: f64 = 1.0 - 1e-9;

/// The absolute error bound for a position whose largest coordinate
/// magnitude is `magnitude`.
pub fn position_error_bound(magnitude: f64) -> f64 {
    POSITION_ERROR_ULPS * f64::EPSILON * magnitude
}

/// A point on a surface, its unit geometric normal and its error bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    pub position: DVec3,
    /// Unit normal; for closed shapes it points out of the enclosed volume.
    pub normal: DVec3,
    /// Bound on the absolute error of each coordinate of `position`.
    pub error_bound: f64,
}

impl SurfacePoint {
    /// The origin for a ray leaving this point in `direction`: the position
    /// pushed along the normal past the error bound, on the side that
    /// `direction` points to.
    pub fn offset_origin(&self, direction: DVec3) -> DVec3 {
        let distance = self.error_bound * self.normal.abs().element_sum();
        if self.normal.dot(direction) < 0.0 {
            self.position - self.normal * distance
        } else {
            self.position + self.normal * distance
        }
    }

    /// A ray leaving the surface in the unit `direction`.
    pub fn spawn_ray(&self, direction: DVec3) -> Ray {
        Ray::new(self.offset_origin(direction), direction)
    }

    /// A ray from the surface towards `target` that stops just short of it,
    /// and the distance to `target`. Used for shadow rays.
    pub fn spawn_ray_towards(&self, target: DVec3) -> (Ray, f64) {
        let towards = target - self.position;
        let origin = self.offset_origin(towards);
        let to_target = target - origin;
        let distance = to_target.length();
        let direction = if distance > 0.0 {
            to_target / distance
        } else {
            self.normal
        };
        (
            Ray {
                origin,
                direction,
                t_max: distance * SHADOW_RAY_REACH,
            },
            distance,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_origin_moves_to_the_side_of_the_new_direction() {
        let point = SurfacePoint {
            position: DVec3::new(0.0, 1.0, 0.0),
            normal: DVec3::Y,
            error_bound: 1e-10,
        };
        assert!(point.offset_origin(DVec3::Y).y > 1.0);
        assert!(point.offset_origin(-DVec3::Y).y < 1.0);
    }

    #[test]
    fn shadow_ray_stops_short_of_its_target() {
        let point = SurfacePoint {
            position: DVec3::ZERO,
            normal: DVec3::Y,
            error_bound: 1e-12,
        };
        let (ray, distance) = point.spawn_ray_towards(DVec3::new(0.0, 2.0, 0.0));
        assert!((distance - 2.0).abs() < 1e-9);
        assert!(ray.t_max < distance);
        assert!((ray.direction.length() - 1.0).abs() < 1e-15);
    }
}
