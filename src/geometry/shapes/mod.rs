//! The closed set of primitive shapes, each in its own object space.
//!
//! Every shape answers two questions, split so the nearest-hit search stays
//! cheap: [`Shape::nearest_hit_distance`] finds only the ray parameter, and
//! [`Shape::surface_point`] builds the full hit (refined position, normal,
//! error bound) once, for the winning shape alone. Dispatch is a `match` on a
//! closed enum: no trait objects, no allocation.

mod disc;
mod hyperboloid;
mod plane;
mod rectangle;
mod sphere;

pub use disc::Disc;
pub use hyperboloid::HyperboloidSurface;
pub use plane::Plane;
pub use rectangle::Rectangle;
pub(crate) use sphere::line_passes_wide_of;
pub use sphere::{Sphere, SphereOriginTerms};

use crate::geometry::ray::{Ray, SurfacePoint};

/// A primitive shape in object space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    Sphere(Sphere),
    Plane(Plane),
    Rectangle(Rectangle),
    Disc(Disc),
    HyperboloidSurface(HyperboloidSurface),
}

impl Shape {
    /// The smallest `t` in `(0, ray.t_max)` where the ray meets the shape.
    ///
    /// The sphere and plane tests are short and inlined into the
    /// accelerators' loops; the longer ones stay behind one call, so that
    /// inlining this dispatch does not bloat every loop that tests shapes.
    #[inline(always)]
    pub fn nearest_hit_distance(&self, ray: &Ray) -> Option<f64> {
        match self {
            Shape::Sphere(s) => s.nearest_hit_distance(ray),
            Shape::Plane(s) => s.nearest_hit_distance(ray),
            _ => self.nearest_hit_distance_of_longer_tests(ray),
        }
    }

    #[inline(always)]
    fn nearest_hit_distance_of_longer_tests(&self, ray: &Ray) -> Option<f64> {
        match self {
            Shape::Sphere(s) => s.nearest_hit_distance(ray),
            Shape::Plane(s) => s.nearest_hit_distance(ray),
            Shape::Rectangle(s) => s.nearest_hit_distance(ray),
            Shape::Disc(s) => s.nearest_hit_distance(ray),
            Shape::HyperboloidSurface(s) => s.nearest_hit_distance(ray),
        }
    }

    /// The surface point at a `t` returned by `nearest_hit_distance`.
    #[inline(always)]
    pub fn surface_point(&self, ray: &Ray, t: f64) -> SurfacePoint {
        match self {
            Shape::Sphere(s) => s.surface_point(ray, t),
            Shape::Plane(s) => s.surface_point(ray, t),
            Shape::Rectangle(s) => s.surface_point(ray, t),
            Shape::Disc(s) => s.surface_point(ray, t),
            Shape::HyperboloidSurface(s) => s.surface_point(ray, t),
        }
    }

    /// A sphere (centre, radius) enclosing the shape in object space;
    /// `None` for the unbounded plane.
    pub fn bounding_sphere(&self) -> Option<(glam::DVec3, f64)> {
        match self {
            Shape::Sphere(s) => Some((s.center, s.radius)),
            Shape::Plane(_) => None,
            Shape::Rectangle(s) => Some((s.center, s.half_diagonal())),
            Shape::Disc(s) => Some((s.center, s.radius)),
            Shape::HyperboloidSurface(s) => {
                let half_height = 0.5 * (s.y_max - s.y_min);
                let widest = s.radius_at(s.y_min).max(s.radius_at(s.y_max));
                Some((
                    glam::DVec3::new(0.0, 0.5 * (s.y_min + s.y_max), 0.0),
                    widest.hypot(half_height),
                ))
            }
        }
    }

    /// An axis-aligned box `(min, max)` around the shape in object space;
    /// `None` for the unbounded plane.
    pub fn bounding_box(&self) -> Option<(glam::DVec3, glam::DVec3)> {
        use glam::DVec3;
        match self {
            Shape::Sphere(s) => Some((
                s.center - DVec3::splat(s.radius),
                s.center + DVec3::splat(s.radius),
            )),
            Shape::Plane(_) => None,
            Shape::Rectangle(s) => Some((s.center - s.half_extent(), s.center + s.half_extent())),
            Shape::Disc(s) => {
                // Extent of a circle of radius r with unit normal n along
                // axis i: r sqrt(1 - n_i^2).
                let n2 = s.normal * s.normal;
                let half = (DVec3::ONE - n2).max(DVec3::ZERO).map(f64::sqrt) * s.radius;
                Some((s.center - half, s.center + half))
            }
            Shape::HyperboloidSurface(s) => {
                let widest = s.radius_at(s.y_min).max(s.radius_at(s.y_max));
                Some((
                    DVec3::new(-widest, s.y_min, -widest),
                    DVec3::new(widest, s.y_max, widest),
                ))
            }
        }
    }

    /// Texture coordinates of an object-space point on the shape; see
    /// `docs/scene-format.md` for each shape's mapping.
    #[inline(always)]
    pub fn texture_coordinates(&self, point: glam::DVec3) -> glam::DVec2 {
        match self {
            Shape::Sphere(s) => s.texture_coordinates(point),
            Shape::Plane(s) => s.texture_coordinates(point),
            Shape::Rectangle(s) => s.texture_coordinates(point),
            Shape::Disc(s) => s.texture_coordinates(point),
            Shape::HyperboloidSurface(s) => s.texture_coordinates(point),
        }
    }
}

impl Shape {
    /// The unit normal of the shape's surface continued to a point `point`
    /// near it (object space): the direction of its implicit function's
    /// gradient there, on the side of the normal at the surface. For a
    /// point on the surface this is the geometric normal; for a point on a
    /// hit's tangent plane it is the normal to first order in the offset
    /// (the normal's derivative applied to it, as pbrt does with `dndu` and
    /// `dndv`), without a second intersection. `None` where the gradient
    /// vanishes (a sphere's centre, a hyperboloid's axis at the waist's
    /// height).
    #[inline(always)]
    pub fn normal_continued_to(&self, point: glam::DVec3) -> Option<glam::DVec3> {
        match self {
            Shape::Sphere(s) => (point - s.center).try_normalize(),
            Shape::Plane(s) => Some(s.normal),
            Shape::Rectangle(s) => Some(s.normal),
            Shape::Disc(s) => Some(s.normal),
            Shape::HyperboloidSurface(s) => s.gradient(point).try_normalize(),
        }
    }

    /// Whether the normal is the same everywhere on the shape.
    pub fn is_flat(&self) -> bool {
        matches!(self, Shape::Plane(_) | Shape::Rectangle(_) | Shape::Disc(_))
    }

    /// Whether `u` of [`Shape::texture_coordinates`] is an angle that wraps
    /// from 1 back to 0 (so differences of `u` are taken modulo 1).
    pub fn texture_u_is_periodic(&self) -> bool {
        matches!(
            self,
            Shape::Sphere(_) | Shape::Disc(_) | Shape::HyperboloidSurface(_)
        )
    }
}

/// The intersection of a ray with the plane through `point` with unit
/// `normal`: the parameter, or `None` when the ray is parallel to it.
#[inline(always)]
pub(crate) fn plane_hit_parameter(ray: &Ray, point: glam::DVec3, normal: glam::DVec3) -> Option<f64> {
    plane_hit_parameter_with(plane_origin_term(ray.origin, point, normal), normal, ray)
}

/// The part of the plane test that depends on the ray's origin only: the
/// origin's signed distance times the normal's length, `n.(point - origin)`.
#[inline(always)]
pub(crate) fn plane_origin_term(origin: glam::DVec3, point: glam::DVec3, normal: glam::DVec3) -> f64 {
    normal.dot(point - origin)
}

/// [`plane_hit_parameter`] with the origin's term given (from
/// [`plane_origin_term`] for `ray.origin`): the same operations, so the
/// same bits.
#[inline(always)]
pub(crate) fn plane_hit_parameter_with(origin_term: f64, normal: glam::DVec3, ray: &Ray) -> Option<f64> {
    let denominator = normal.dot(ray.direction);
    if denominator == 0.0 {
        return None;
    }
    let t = origin_term / denominator;
    (t > 0.0 && t < ray.t_max).then_some(t)
}

/// The point at `t` on a ray, projected back onto the plane through `point`
/// with unit `normal`, with its error bound.
pub(crate) fn point_on_plane(ray: &Ray, t: f64, point: glam::DVec3, normal: glam::DVec3) -> SurfacePoint {
    let raw = ray.at(t);
    let position = raw - normal * normal.dot(raw - point);
    let magnitude =
        crate::geometry::math::max_abs_component(position) + crate::geometry::math::max_abs_component(point);
    SurfacePoint {
        position,
        normal,
        shading_normal: normal,
        error_bound: crate::geometry::ray::position_error_bound(magnitude),
    }
}

/// The angle of `(x, -z)` around the y axis from +x as a fraction of a
/// turn in [0, 1): increasing to the right seen from outside.
pub(crate) fn turn_fraction(x: f64, minus_z: f64) -> f64 {
    let turn = minus_z.atan2(x) / std::f64::consts::TAU;
    let wrapped = crate::geometry::math::rem_euclid_by_power_of_two(turn, 1.0);
    if wrapped >= 1.0 { 0.0 } else { wrapped }
}

#[cfg(test)]
pub(crate) mod test_support {
    use super::*;
    use glam::DVec3;

    /// A deterministic stream of numbers in [-1, 1) (xorshift64 from a
    /// nonzero `seed`), for tests that throw many rays.
    pub fn signed_uniforms(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    pub fn ray(origin: [f64; 3], direction: [f64; 3]) -> Ray {
        Ray::new(DVec3::from(origin), DVec3::from(direction).normalize())
    }

    pub fn assert_close(a: DVec3, b: DVec3, tolerance: f64) {
        assert!(
            (a - b).length() <= tolerance,
            "{a} != {b} (tolerance {tolerance})"
        );
    }

    pub fn hit(shape: &Shape, ray: &Ray) -> Option<SurfacePoint> {
        shape
            .nearest_hit_distance(ray)
            .map(|t| shape.surface_point(ray, t))
    }
}
