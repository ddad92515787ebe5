//! Pinhole camera: eye, look-at point, up vector and vertical field of view.

use glam::DVec3;

use crate::geometry::ray::{Ray, RayDifferential};

#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub eye: DVec3,
    /// Orthonormal camera basis: `forward` looks at the target.
    forward: DVec3,
    right: DVec3,
    up: DVec3,
    /// Half the film's height at distance 1, `tan(fov / 2)`.
    half_height: f64,
    pub width: u32,
    pub height: u32,
}

impl Camera {
    /// `up` must not be parallel to `look_at - eye`; the loader checks.
    pub fn new(eye: DVec3, look_at: DVec3, up: DVec3, fov_degrees: f64, width: u32, height: u32) -> Camera {
        let forward = (look_at - eye).normalize();
        let right = forward.cross(up).normalize();
        let up = right.cross(forward);
        Camera {
            eye,
            forward,
            right,
            up,
            half_height: (0.5 * fov_degrees.to_radians()).tan(),
            width,
            height,
        }
    }

    /// The ray through film position (`x`, `y`) in pixels: (0, 0) is the
    /// top-left corner of the image, (width, height) the bottom-right.
    #[inline(always)]
    pub fn primary_ray(&self, x: f64, y: f64) -> Ray {
        let aspect = self.width as f64 / self.height as f64;
        let ndc_x = 2.0 * x / self.width as f64 - 1.0;
        let ndc_y = 1.0 - 2.0 * y / self.height as f64;
        let direction = self.forward
            + self.right * (ndc_x * self.half_height * aspect)
            + self.up * (ndc_y * self.half_height);
        Ray::new(self.eye, direction.normalize())
    }

    /// The ray through film position (`x`, `y`) and its differential: the
    /// rays `spacing` pixels to the right and below, for texture filtering.
    #[inline(always)]
    pub fn primary_ray_with_differential(&self, x: f64, y: f64, spacing: f64) -> (Ray, RayDifferential) {
        (self.primary_ray(x, y), self.differential_at(x, y, spacing))
    }

    /// The differential of the ray through film position (`x`, `y`): the
    /// rays `spacing` pixels to the right and below.
    #[inline(always)]
    pub fn differential_at(&self, x: f64, y: f64, spacing: f64) -> RayDifferential {
        RayDifferential {
            x_origin: self.eye,
            x_direction: self.primary_ray(x + spacing, y).direction,
            y_origin: self.eye,
            y_direction: self.primary_ray(x, y + spacing).direction,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_pixel_looks_at_the_target_and_corners_span_the_fov() {
        let camera = Camera::new(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, DVec3::Y, 90.0, 200, 100);
        let centre = camera.primary_ray(100.0, 50.0);
        assert!((centre.direction - DVec3::new(0.0, 0.0, -1.0)).length() < 1e-12);
        let top = camera.primary_ray(100.0, 0.0);
        assert!((top.direction.y / -top.direction.z - 1.0).abs() < 1e-12);
        let left = camera.primary_ray(0.0, 50.0);
        assert!((left.direction.x / left.direction.z - 2.0).abs() < 1e-12);
    }
}
