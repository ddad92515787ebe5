//! The open surface of a one-sheet hyperboloid about the y axis.
//!
//! `x^2 + z^2 - s^2 y^2 = a^2`, clipped to `y_min <= y <= y_max`: waist radius
//! `a` at `y = 0`, radius `sqrt(a^2 + s^2 y^2)` elsewhere, asymptotic cone of
//! slope `s`. The scene loader closes it with two cap discs into the report's
//! compound object.
//!
//! Two degenerate cases matter. A ray parallel to the asymptotic cone makes
//! the quadratic's leading coefficient vanish (handled by
//! [`quadratic_roots`]); a ray lying on one of the surface's ruling lines
//! makes every coefficient vanish and counts as a miss.

use glam::DVec3;

use crate::geometry::lanes::{Lane, RaysFromOneOrigin};
use crate::geometry::math::{difference_of_products, max_abs_component};
use crate::geometry::quadratic::{QuadraticRoots, quadratic_roots};
use crate::geometry::ray::{Ray, SurfacePoint, position_error_bound};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HyperboloidSurface {
    pub waist_radius: f64,
    pub slope: f64,
    pub y_min: f64,
    pub y_max: f64,
}

impl HyperboloidSurface {
    /// The radius of the surface at height `y`.
    pub fn radius_at(&self, y: f64) -> f64 {
        self.waist_radius.hypot(self.slope * y)
    }

    fn implicit(&self, p: DVec3) -> f64 {
        let s2 = self.slope * self.slope;
        p.x * p.x + p.z * p.z - s2 * p.y * p.y - self.waist_radius * self.waist_radius
    }

    /// The gradient of the implicit function (outward, away from the axis).
    pub(crate) fn gradient(&self, p: DVec3) -> DVec3 {
        DVec3::new(2.0 * p.x, -2.0 * self.slope * self.slope * p.y, 2.0 * p.z)
    }

    #[inline(always)]
    pub fn nearest_hit_distance(&self, ray: &Ray) -> Option<f64> {
        let (o, d) = (ray.origin, ray.direction);
        let s2 = self.slope * self.slope;
        let a = d.x * d.x + d.z * d.z - s2 * d.y * d.y;
        let h = o.x * d.x + o.z * d.z - s2 * o.y * d.y;
        let c = o.x * o.x + o.z * o.z - s2 * o.y * o.y - self.waist_radius * self.waist_radius;
        let discriminant = difference_of_products(h, h, a, c);
        let within = |t: f64| {
            let y = o.y + t * d.y;
            t > 0.0 && t < ray.t_max && y >= self.y_min && y <= self.y_max
        };
        match quadratic_roots(a, h, c, discriminant) {
            QuadraticRoots::None => None,
            QuadraticRoots::One(t) => within(t).then_some(t),
            QuadraticRoots::Two(t0, t1) => {
                if within(t0) {
                    Some(t0)
                } else {
                    within(t1).then_some(t1)
                }
            }
        }
    }

    /// [`HyperboloidSurface::nearest_hit_distance`] of each ray of
    /// `rays`: the same operations on the same numbers, so the same bits.
    /// Returns each lane's parameter (infinite for a miss) and the lanes
    /// whose quadratic the lanes do not solve (a vanishing leading
    /// coefficient, a root at zero or a root that overflows), which the
    /// caller must ask the scalar test about.
    #[inline(always)]
    pub fn nearest_hits_side_by_side<T: Lane>(&self, rays: &RaysFromOneOrigin<T>) -> (T, T::Mask) {
        let (o, d, t_max) = (rays.origin, &rays.directions, rays.t_max);
        let number = |value: f64| t_max.constant(value);
        // (`number` only splats a constant: it needs no CPU features.)
        let s2 = self.slope * self.slope;
        let a = d.x * d.x + d.z * d.z - number(s2) * d.y * d.y;
        let h = number(o.x) * d.x + number(o.z) * d.z - number(s2 * o.y) * d.y;
        let c = o.x * o.x + o.z * o.z - s2 * o.y * o.y - self.waist_radius * self.waist_radius;
        // `difference_of_products(h, h, a, c)`, step by step.
        let cd = a * number(c);
        let error = (-a).mul_add(number(c), cd);
        let discriminant = h.mul_add(h, -cd) + error;
        // `quadratic_roots`, for the lanes where it takes its main path.
        let zero = number(0.0);
        let infinity = number(f64::INFINITY);
        let leading_vanishes = a.equal(zero);
        let real = discriminant.at_least(zero);
        let q = -(h + discriminant.sqrt().copysign(h));
        let (near, far) = (number(c) / q, q / a);
        let regular = T::both(
            q.abs().greater_than(zero),
            T::both(
                infinity.greater_than(near.abs()),
                infinity.greater_than(far.abs()),
            ),
        );
        let rerun = T::either(leading_vanishes, T::both(real, T::not(regular)));
        // The two roots in order. (Equal roots are equal numbers, or both
        // zero and outside the range: either order answers the same.)
        let swapped = near.greater_than(far);
        let (t0, t1) = (T::select(swapped, far, near), T::select(swapped, near, far));
        let solved = T::both(real, regular);
        let nearest = T::select(
            self.within_side_by_side(o.y, d.y, t0, t_max),
            t0,
            T::select(self.within_side_by_side(o.y, d.y, t1, t_max), t1, infinity),
        );
        (T::select(solved, nearest, infinity), rerun)
    }

    /// Per lane, whether the root `t` of a ray from height `origin_y`
    /// with direction `direction_y` lies in `(0, t_max)` and between the
    /// clipping heights. (A function, not a closure: a closure is not
    /// compiled for the CPU features of the function that calls it, see
    /// `render::cpu`.)
    #[inline(always)]
    fn within_side_by_side<T: Lane>(&self, origin_y: f64, direction_y: T, t: T, t_max: T) -> T::Mask {
        let y = t.constant(origin_y) + t * direction_y;
        T::both(
            T::both(t.greater_than(t.constant(0.0)), t_max.greater_than(t)),
            T::both(
                y.at_least(t.constant(self.y_min)),
                t.constant(self.y_max).at_least(y),
            ),
        )
    }

    /// The hit refined by one Newton step along the gradient onto the
    /// surface, with the outward (away from the axis) normal.
    #[inline(always)]
    pub fn surface_point(&self, ray: &Ray, t: f64) -> SurfacePoint {
        let raw = ray.at(t);
        let gradient = self.gradient(raw);
        let gradient_squared = gradient.length_squared();
        let position = if gradient_squared > 0.0 {
            raw - gradient * (self.implicit(raw) / gradient_squared)
        } else {
            raw
        };
        let normal_direction = self.gradient(position);
        let normal = if normal_direction.length_squared() > 0.0 {
            normal_direction.normalize()
        } else {
            DVec3::X
        };
        SurfacePoint {
            position,
            normal,
            shading_normal: normal,
            error_bound: position_error_bound(max_abs_component(position) + self.waist_radius),
        }
    }
}

impl HyperboloidSurface {
    /// `u` is the angle around the axis as for the sphere, `v` runs from 0
    /// at `y_max` to 1 at `y_min`.
    pub fn texture_coordinates(&self, point: DVec3) -> glam::DVec2 {
        glam::DVec2::new(
            super::turn_fraction(point.x, -point.z),
            ((self.y_max - point.y) / (self.y_max - self.y_min)).clamp(0.0, 1.0),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes::Shape;
    use crate::geometry::shapes::test_support::*;

    fn surface() -> HyperboloidSurface {
        HyperboloidSurface {
            waist_radius: 0.5,
            slope: 1.0,
            y_min: -1.0,
            y_max: 1.0,
        }
    }

    #[test]
    fn hit_at_the_waist_from_outside() {
        let p = hit(
            &Shape::HyperboloidSurface(surface()),
            &ray([3.0, 0.0, 0.0], [-1.0, 0.0, 0.0]),
        )
        .expect("hit");
        assert_close(p.position, DVec3::new(0.5, 0.0, 0.0), 1e-12);
        assert_close(p.normal, DVec3::X, 1e-12);
    }

    #[test]
    fn normal_tilts_with_the_flare() {
        let y = 0.75;
        let r = surface().radius_at(y);
        let p = hit(
            &Shape::HyperboloidSurface(surface()),
            &ray([3.0, y, 0.0], [-1.0, 0.0, 0.0]),
        )
        .expect("hit");
        assert_close(p.position, DVec3::new(r, y, 0.0), 1e-12);
        // Gradient (2x, -2 s^2 y, 2z) points outwards and downwards above the waist.
        assert!(p.normal.x > 0.0 && p.normal.y < 0.0);
        assert!((p.normal.length() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn clipped_above_y_max() {
        assert!(
            hit(
                &Shape::HyperboloidSurface(surface()),
                &ray([3.0, 1.2, 0.0], [-1.0, 0.0, 0.0])
            )
            .is_none()
        );
    }

    #[test]
    fn hit_from_inside_on_the_axis() {
        let p = hit(
            &Shape::HyperboloidSurface(surface()),
            &ray([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        )
        .expect("hit");
        assert_close(p.position, DVec3::new(0.0, 0.0, 0.5), 1e-12);
    }

    #[test]
    fn ray_parallel_to_the_asymptote_has_one_accurate_root() {
        // Direction (1,1,0)/sqrt2 makes a = 0: a single root of the linear equation.
        let r = ray([-2.0, 0.0, 0.0], [1.0, 1.0, 0.0]);
        let t = surface().nearest_hit_distance(&r).expect("hit");
        let p = r.at(t);
        assert!(surface().implicit(p).abs() < 1e-12, "{p}");
    }

    #[test]
    fn ray_on_a_ruling_line_is_a_finite_miss() {
        // The line (a, 0, 0) + u (0, 1, s) lies in the surface: all coefficients vanish.
        let r = ray([0.5, 0.0, 0.0], [0.0, 1.0, 1.0]);
        assert!(surface().nearest_hit_distance(&r).is_none());
    }

    #[test]
    fn tangent_at_the_waist_is_finite() {
        let r = ray([0.5, 0.0, -3.0], [0.0, 0.0, 1.0]);
        if let Some(p) = hit(&Shape::HyperboloidSurface(surface()), &r) {
            assert!(p.position.is_finite() && p.normal.is_finite());
        }
    }
}
