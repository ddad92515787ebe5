//! Conservative bounding volumes: cheap tests that may say "maybe" but never
//! "no" for a ray that reaches the bounded shape.

use glam::DVec3;

use super::math::max_abs_component;
use super::ray::Ray;

/// A conservative sphere around a shape, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundingSphere {
    pub center: DVec3,
    pub radius: f64,
}

/// Relative margin on a bound; far above any rounding in it.
const BOUND_MARGIN: f64 = 1e-6;

impl BoundingSphere {
    /// A sphere around a sphere of `radius` at `center`, widened by a
    /// relative margin that covers the rounding of the bound's own test.
    pub fn with_margin(center: DVec3, radius: f64) -> BoundingSphere {
        let magnitude = max_abs_component(center) + radius;
        BoundingSphere {
            center,
            radius: radius * (1.0 + BOUND_MARGIN) + magnitude * BOUND_MARGIN,
        }
    }

    /// False only when the ray certainly misses the sphere within
    /// `(0, t_max)`. The radius carries a relative margin, so rounding here
    /// can only let more rays through, never fewer.
    #[inline]
    pub fn may_hit(&self, ray: &Ray) -> bool {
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
