//! Rays, surface points, and the one rule that offsets secondary ray origins.
//!
//! A hit point computed in floating point lies a little off the true surface.
//! A ray spawned exactly there can re-hit the surface it leaves ("shadow acne",
//! speckled self-reflection). Instead of sprinkling `0.001` through the tracer,
//! every intersection routine returns a [`SurfacePoint`] that carries a
//! conservative absolute bound on its position error, and every secondary ray
//! is born through [`SurfacePoint::spawn_ray`] or
//! [`SurfacePoint::spawn_ray_towards`], which push the origin past that bound
//! along the normal, to the side the new ray travels. Which side that is is
//! decided by one test, [`SurfacePoint::side_towards`], so a shading point
//! that sees a light and the shadow ray it sends can never disagree, and
//! shadow rays stop [`shadow_stop_short`] of their target by the same kind
//! of bound. The bound scales with the
//! magnitude of the coordinates, so the rule holds at 1e-6 and at 1e6 alike.

use glam::DVec3;

/// A half-line `origin + t * direction` for `t` in `(0, t_max)`.
///
/// World-space rays carry unit directions, so `t` is a distance. Rays mapped
/// into an object's space keep the unnormalised direction, so the same `t`
/// names the same point in both spaces.
///
/// The layout is fixed for the copies the tracer makes: one cache line
/// (aligned to 64 bytes), copied as two 32-byte halves, with the origin's
/// and the direction's `x, y` pairs (read as 16-byte loads) each inside one
/// half. A load that straddles two recent stores waits for both to reach
/// the cache instead of taking its bytes from the store buffer; with
/// `t_max` last, the direction's pair straddled the halves, the largest
/// single stall of the pixel loop (docs/performance.md, eleventh round).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct Ray {
    pub origin: DVec3,
    pub t_max: f64,
    pub direction: DVec3,
}

impl Ray {
    /// The origin and direction, each number read on its own
    /// ([`crate::geometry::lanes::read_number_alone`]). Where the ray was
    /// just written number by number, as the tracer writes a shadow ray, a
    /// 16-byte load of a pair waits for the two stores to reach the cache.
    /// For readers out of line that start from a fresh ray.
    #[inline(always)]
    pub fn read_field_by_field(&self) -> (DVec3, DVec3) {
        use crate::geometry::lanes::read_number_alone as read;
        (
            DVec3::new(read(&self.origin.x), read(&self.origin.y), read(&self.origin.z)),
            DVec3::new(
                read(&self.direction.x),
                read(&self.direction.y),
                read(&self.direction.z),
            ),
        )
    }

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

/// Two rays beside a ray, offset by one pixel (or a fraction of one when
/// supersampling) to the right and downwards on the film: where they meet a
/// surface tells how large the pixel's footprint is there (Igehy 1999,
/// pbrt's `RayDifferential`). They follow the main ray through reflection
/// and refraction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayDifferential {
    pub x_origin: DVec3,
    pub x_direction: DVec3,
    pub y_origin: DVec3,
    pub y_direction: DVec3,
}

/// How many units in the last place of the largest coordinate a computed
/// surface position may be off by. Intersection routines refine their hit
/// points back onto the surface (reprojection or a Newton step), which leaves
/// an error of a few ulps; 64 leaves a wide margin at no visible cost.
pub const POSITION_ERROR_ULPS: f64 = 64.0;

/// The absolute error bound for a position whose largest coordinate
/// magnitude is `magnitude`.
pub fn position_error_bound(magnitude: f64) -> f64 {
    POSITION_ERROR_ULPS * f64::EPSILON * magnitude
}

/// A point on a surface, its unit geometric normal and its error bound.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    pub position: DVec3,
    /// Unit geometric normal; for closed shapes it points out of the
    /// enclosed volume. Every side decision uses it.
    pub normal: DVec3,
    /// Unit normal for shading, on the same side as `normal`: an
    /// interpolated vertex normal on a smooth mesh, `normal` elsewhere.
    pub shading_normal: DVec3,
    /// Bound on the absolute error of each coordinate of `position`.
    pub error_bound: f64,
}

/// How far short of its target a shadow ray stops, so that a surface
/// passing through the target within rounding does not occlude it: the
/// same error bound as for positions, at the magnitude of the target and of
/// the distance to it (the rounding of a hit's `t` scales with both).
pub fn shadow_stop_short(target: DVec3, distance: f64) -> f64 {
    position_error_bound(target.abs().max_element() + distance)
}

/// A shadow ray from `origin` (a surface point's
/// [`SurfacePoint::offset_origin_on_side`] towards `side_normal`) to
/// `target`, stopping [`shadow_stop_short`] of it. The rays of one soft
/// shadow share the origin, computed once.
#[inline]
pub fn shadow_ray_from_offset_origin(origin: DVec3, target: DVec3, side_normal: DVec3) -> Ray {
    let to_target = target - origin;
    let distance = to_target.length();
    let direction = if distance > 0.0 {
        to_target / distance
    } else {
        side_normal
    };
    Ray {
        origin,
        direction,
        t_max: (distance - shadow_stop_short(target, distance)).max(0.0),
    }
}

impl SurfacePoint {
    /// How far an origin moves along the normal to clear the error bound.
    fn offset_distance(&self) -> f64 {
        self.error_bound * self.normal.abs().element_sum()
    }

    /// The side of the surface a direction points to: `normal` or
    /// `-normal`. Every decision about sides (is a light above the surface,
    /// which way does a ray leave) goes through this one test.
    pub fn side_towards(&self, direction: DVec3) -> DVec3 {
        if self.normal.dot(direction) < 0.0 {
            -self.normal
        } else {
            self.normal
        }
    }

    /// Whether `direction` points to the side of the surface that
    /// `against_normal` names (`true`: the side `-normal` faces): the
    /// decision of [`SurfacePoint::side_towards`], `side_towards(direction)
    /// == side` for that side, without making the side's normal to compare
    /// (a test run for every shadow ray of a soft shadow).
    #[inline(always)]
    pub fn points_to_side(&self, direction: DVec3, against_normal: bool) -> bool {
        (self.normal.dot(direction) < 0.0) == against_normal
    }

    /// The position pushed past the error bound to the side `side_normal`
    /// (`normal` or `-normal`).
    pub fn offset_origin_on_side(&self, side_normal: DVec3) -> DVec3 {
        self.position + side_normal * self.offset_distance()
    }

    /// The origin for a ray leaving this point in `direction`: the position
    /// pushed along the normal past the error bound, on the side that
    /// `direction` points to.
    pub fn offset_origin(&self, direction: DVec3) -> DVec3 {
        self.offset_origin_on_side(self.side_towards(direction))
    }

    /// A ray leaving the surface in the unit `direction`.
    pub fn spawn_ray(&self, direction: DVec3) -> Ray {
        Ray::new(self.offset_origin(direction), direction)
    }

    /// A shadow ray from the side `side_normal` of the surface towards
    /// `target`, stopping [`shadow_stop_short`] of it. The caller has
    /// decided that `target` lies on that side.
    pub fn spawn_ray_towards_from_side(&self, target: DVec3, side_normal: DVec3) -> Ray {
        shadow_ray_from_offset_origin(self.offset_origin_on_side(side_normal), target, side_normal)
    }

    /// A shadow ray towards `target` whose unit `direction` and `distance`
    /// from this point's position are known (the shading worked them
    /// out), from the side `side_normal` that `target` lies on: it leaves
    /// the offset origin in `direction`, and stops [`shadow_stop_short`]
    /// of the target and the offset besides. Moving the origin by the
    /// offset moves the ray by at most the offset (a few units in the last
    /// place of the position) beside the target, and never brings the
    /// target nearer by more than it: so the ray ends short of the target,
    /// as [`SurfacePoint::spawn_ray_towards_from_side`]'s does, without
    /// its second square root and division.
    #[inline(always)]
    pub fn spawn_ray_along_from_side(
        &self,
        target: DVec3,
        direction: DVec3,
        distance: f64,
        side_normal: DVec3,
    ) -> Ray {
        Ray {
            origin: self.offset_origin_on_side(side_normal),
            direction,
            t_max: (distance - shadow_stop_short(target, distance) - self.offset_distance()).max(0.0),
        }
    }

    /// A ray from the surface towards `target` that stops short of it, on
    /// the side `target` lies. Used for shadow rays.
    pub fn spawn_ray_towards(&self, target: DVec3) -> Ray {
        self.spawn_ray_towards_from_side(target, self.side_towards(target - self.position))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_to_side_decides_as_side_towards() {
        let mut state = 0x51f1_5eed_u64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        let mut checked = 0;
        for _ in 0..20_000 {
            let normal = DVec3::new(uniform(), uniform(), uniform()).normalize_or(DVec3::Y);
            let point = SurfacePoint {
                position: DVec3::new(uniform(), uniform(), uniform()),
                normal,
                shading_normal: normal,
                error_bound: 1e-15,
            };
            // Random directions, directions in the tangent plane (a zero
            // or tiny dot product of either sign) and the zero vector.
            let tangent = normal.any_orthonormal_vector();
            let direction = match (uniform() * 3.0) as i32 {
                0 => DVec3::new(uniform(), uniform(), uniform()),
                1 | -1 => tangent * uniform() + normal * (uniform() * 1e-300),
                _ => DVec3::ZERO,
            };
            for side in [normal, -normal] {
                assert_eq!(
                    point.points_to_side(direction, side != normal),
                    point.side_towards(direction) == side,
                    "{normal} {direction} {side}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 40_000);
    }

    #[test]
    fn offset_origin_moves_to_the_side_of_the_new_direction() {
        let point = SurfacePoint {
            position: DVec3::new(0.0, 1.0, 0.0),
            normal: DVec3::Y,
            shading_normal: DVec3::Y,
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
            shading_normal: DVec3::Y,
            error_bound: 1e-12,
        };
        let ray = point.spawn_ray_towards(DVec3::new(0.0, 2.0, 0.0));
        assert!(ray.t_max < 2.0 && ray.t_max > 2.0 - 2e-12);
        assert!((ray.direction.length() - 1.0).abs() < 1e-15);
    }

    /// The shadow ray made from a known direction and distance leaves the
    /// offset origin the aimed ray leaves, and ends short of its target
    /// (of the target's foot on the ray) at every scale, not much sooner
    /// than the aimed ray.
    #[test]
    fn shadow_ray_along_a_known_direction_stops_short_of_its_target() {
        let mut uniforms = crate::geometry::shapes::test_support::signed_uniforms(23);
        for exponent in [-6, -3, 0, 3, 6] {
            let scale = 10f64.powi(exponent);
            for _ in 0..2_000 {
                let normal = DVec3::new(uniforms(), uniforms(), uniforms()).normalize();
                let position = DVec3::new(uniforms(), uniforms(), uniforms()) * scale;
                let magnitude = position.abs().max_element();
                let point = SurfacePoint {
                    position,
                    normal,
                    shading_normal: normal,
                    error_bound: position_error_bound(magnitude),
                };
                let target = position + DVec3::new(uniforms(), uniforms(), uniforms()) * scale;
                let to_target = target - position;
                let side = point.side_towards(to_target);
                let distance = to_target.length();
                let direction = to_target / distance;
                let along = point.spawn_ray_along_from_side(target, direction, distance, side);
                let aimed = point.spawn_ray_towards_from_side(target, side);
                assert_eq!(along.origin, aimed.origin);
                let foot = (target - along.origin).dot(along.direction);
                assert!(along.t_max < foot, "ends at {} past the foot {foot}", along.t_max);
                let slack = 4.0 * point.offset_distance() + position_error_bound(distance);
                assert!(
                    along.t_max >= aimed.t_max - slack,
                    "{} much shorter than {}",
                    along.t_max,
                    aimed.t_max
                );
            }
        }
    }
}
