//! Pinhole camera: eye, look-at point, up vector and vertical field of view.
//!
//! Every camera ray comes from one formula, [`Camera::primary_ray`]'s,
//! written over [`Lane`] so that a pixel's samples can make their
//! directions four at a time in AVX2 registers
//! ([`Camera::directions_through`]): a camera direction costs a division
//! and a square root on the critical path of every sample, and four of
//! each take one instruction. The lanes give the lone ray's bits.

use glam::DVec3;

use crate::geometry::lanes::{LANES, Lane};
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
        Ray::new(self.eye, DVec3::from_array(self.direction_through(x, y)))
    }

    /// The unit directions through the film positions `film`: per lane
    /// the direction [`Camera::primary_ray`] gives, bit for bit. Where the
    /// CPU has AVX2 the four come side by side in vector lanes (the
    /// divisions and square roots of four samples in one instruction
    /// each); elsewhere one after another.
    #[inline(always)]
    pub fn directions_through(&self, film: &[(f64, f64); LANES]) -> [DVec3; LANES] {
        #[cfg(target_arch = "x86_64")]
        if crate::cpu_features::has_avx2_and_fma() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { self.directions_through_avx2(film) };
        }
        film.map(|(x, y)| DVec3::from_array(self.direction_through(x, y)))
    }

    /// [`Camera::directions_through`] in AVX2 registers.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn directions_through_avx2(&self, film: &[(f64, f64); LANES]) -> [DVec3; LANES] {
        use crate::geometry::lanes::avx::F64x4Avx;
        // Each number read on its own: the pairs were just stored, and a
        // 32-byte load across two of them (which the optimiser makes of
        // the gather) waits until they reach the cache.
        let (mut x, mut y) = ([0.0; LANES], [0.0; LANES]);
        for lane in 0..LANES {
            x[lane] = crate::geometry::lanes::read_number_alone(&film[lane].0);
            y[lane] = crate::geometry::lanes::read_number_alone(&film[lane].1);
        }
        // SAFETY: the caller checked the CPU.
        let [dx, dy, dz] = unsafe { self.direction_through(F64x4Avx::load(x), F64x4Avx::load(y)) };
        let (dx, dy, dz) = (dx.to_array(), dy.to_array(), dz.to_array());
        let mut directions = [DVec3::ZERO; LANES];
        for lane in 0..LANES {
            directions[lane] = DVec3::new(dx[lane], dy[lane], dz[lane]);
        }
        directions
    }

    /// The unit direction through film position (`x`, `y`), per lane: the
    /// one formula of the camera's rays, written over [`Lane`] so that a
    /// lane of four computes exactly what one `f64` does. The operations
    /// and their order are those of glam's vector arithmetic, which the
    /// formula was first written in: `forward + right * sx + up * sy`
    /// component by component, and `normalize` as `v * (1 / sqrt(v . v))`.
    #[inline(always)]
    fn direction_through<T: Lane>(&self, x: T, y: T) -> [T; 3] {
        // No closures: inlined into an AVX2 function, a closure the
        // optimiser left out of line would lack its CPU features.
        let aspect = self.width as f64 / self.height as f64;
        let (two, one) = (x.constant(2.0), x.constant(1.0));
        let ndc_x = two * x / x.constant(self.width as f64) - one;
        let ndc_y = one - two * y / x.constant(self.height as f64);
        let right_scale = ndc_x * x.constant(self.half_height) * x.constant(aspect);
        let up_scale = ndc_y * x.constant(self.half_height);
        let (forward, right, up) = (self.forward, self.right, self.up);
        let dx = x.constant(forward.x) + x.constant(right.x) * right_scale + x.constant(up.x) * up_scale;
        let dy = x.constant(forward.y) + x.constant(right.y) * right_scale + x.constant(up.y) * up_scale;
        let dz = x.constant(forward.z) + x.constant(right.z) * right_scale + x.constant(up.z) * up_scale;
        let inverse_length = one / (dx * dx + dy * dy + dz * dz).sqrt();
        [dx * inverse_length, dy * inverse_length, dz * inverse_length]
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
    fn directions_side_by_side_are_the_lone_rays_bit_for_bit() {
        let camera = Camera::new(
            DVec3::new(0.3, -1.7, 5.0),
            DVec3::new(-0.2, 0.4, -1.0),
            DVec3::new(0.1, 1.0, 0.2),
            38.5,
            641,
            479,
        );
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let film: [(f64, f64); LANES] = std::array::from_fn(|_| (next() * 641.0, next() * 479.0));
            let side_by_side = camera.directions_through(&film);
            for (lane, (x, y)) in film.iter().enumerate() {
                let lone = camera.primary_ray(*x, *y).direction;
                assert_eq!(
                    side_by_side[lane].to_array().map(f64::to_bits),
                    lone.to_array().map(f64::to_bits)
                );
            }
        }
    }

    #[test]
    fn the_lane_formula_is_glams_vector_arithmetic() {
        // The formula as first written, in glam's operators.
        let camera = Camera::new(DVec3::new(1.0, 2.0, 3.0), DVec3::ZERO, DVec3::Y, 47.0, 640, 480);
        for (x, y) in [(0.0, 0.0), (320.5, 240.25), (639.999, 1e-9), (17.3, 471.9)] {
            let aspect = camera.width as f64 / camera.height as f64;
            let ndc_x = 2.0 * x / camera.width as f64 - 1.0;
            let ndc_y = 1.0 - 2.0 * y / camera.height as f64;
            let direction = (camera.forward
                + camera.right * (ndc_x * camera.half_height * aspect)
                + camera.up * (ndc_y * camera.half_height))
                .normalize();
            let lane_formula = camera.primary_ray(x, y).direction;
            assert_eq!(
                lane_formula.to_array().map(f64::to_bits),
                direction.to_array().map(f64::to_bits)
            );
        }
    }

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
