//! Conservative bounding volumes: cheap tests that may say "maybe" but never
//! "no" for a ray that reaches the bounded shape.

use glam::DVec3;

use super::lanes::{Lane, RaysFromOneOrigin};
use super::math::max_abs_component;
use super::ray::Ray;

/// A conservative sphere around a shape, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoundingSphere {
    pub center: DVec3,
    pub radius: f64,
}

/// Relative margin on a bound; far above any rounding in it.
pub const BOUND_MARGIN: f64 = 1e-6;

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
    /// `(0, t_max)`. The radius carries a relative margin, and each test
    /// below allows for its own rounding, so rounding here can only let
    /// more rays through, never fewer.
    ///
    /// No division and no square root: this runs for every ray and every
    /// bounded primitive of the linear scan, and only decides whether the
    /// exact test runs, so a looser but cheaper bound gives the same hits.
    #[inline]
    pub fn may_hit(&self, ray: &Ray) -> bool {
        let f = ray.origin - self.center;
        let a = ray.direction.length_squared();
        let h = f.dot(ray.direction);
        let radius_squared = self.radius * self.radius;
        let distance_squared = f.length_squared();
        let outside = distance_squared > radius_squared;
        if outside && h > 0.0 {
            return false;
        }
        // a |f - d h/a|^2 = a |f|^2 - h^2: `a` times the squared distance
        // from the centre to the ray's line. Its rounding error is a few
        // ulps of a |f|^2 (h^2 <= a |f|^2 by Cauchy-Schwarz).
        let scaled_distance = a * distance_squared;
        if scaled_distance - h * h
            > a * radius_squared + BOUND_TEST_ROUNDING * scaled_distance + f64::MIN_POSITIVE
        {
            return false;
        }
        // From outside, the ray travels at least |f| - r before it can
        // reach the sphere, which takes it past t_max when
        // |f| > r + t_max |d|; |d| = sqrt(a) <= (1 + a) / 2.
        let reach = self.radius + ray.t_max * (0.5 + 0.5 * a);
        !(outside && distance_squared > reach * reach * (1.0 + BOUND_TEST_ROUNDING) + f64::MIN_POSITIVE)
    }

    /// Per lane, [`BoundingSphere::may_hit`] of each ray of `rays`, given
    /// `a`, each direction's squared length: the same operations, so the
    /// same answers (the origin's terms computed once).
    #[inline(always)]
    pub fn may_hit_side_by_side<T: Lane>(&self, rays: &RaysFromOneOrigin<T>, a: T) -> T::Mask {
        let (t_max, number) = (rays.t_max, |value: f64| a.constant(value));
        let f = rays.origin - self.center;
        let h = rays.directions.dot(f);
        let radius_squared = self.radius * self.radius;
        let distance_squared = f.length_squared();
        let outside = distance_squared > radius_squared;
        let scaled_distance = a * number(distance_squared);
        let line_passes_wide = (scaled_distance - h * h).greater_than(
            a * number(radius_squared)
                + number(BOUND_TEST_ROUNDING) * scaled_distance
                + number(f64::MIN_POSITIVE),
        );
        if !outside {
            return T::not(line_passes_wide);
        }
        let reach = number(self.radius) + t_max * (number(0.5) + number(0.5) * a);
        let out_of_reach = number(distance_squared)
            .greater_than(reach * reach * number(1.0 + BOUND_TEST_ROUNDING) + number(f64::MIN_POSITIVE));
        let moving_away = h.greater_than(number(0.0));
        T::not(T::either(moving_away, T::either(line_passes_wide, out_of_reach)))
    }
}

/// Relative allowance for the rounding of [`BoundingSphere::may_hit`]'s
/// comparisons: many times the few ulps each side can be off. (Each also
/// allows `f64::MIN_POSITIVE` absolutely, far above the absolute error of
/// subnormal products, where relative bounds do not hold.)
const BOUND_TEST_ROUNDING: f64 = 64.0 * f64::EPSILON;

impl BoundingSphere {
    /// False only when no segment from `start` to a point within
    /// `target_radius` of `end` can reach the sphere. Every such segment
    /// lies within `target_radius` of the segment `start`-`end` (the point
    /// at fraction `s` of it is `s` times the target's offset away), so it
    /// suffices that the sphere keeps that far from `start`-`end`; a
    /// relative margin covers the rounding of this test and of the rays'.
    pub fn may_meet_segments_towards_ball(&self, start: DVec3, end: DVec3, target_radius: f64) -> bool {
        let axis = end - start;
        let length_squared = axis.length_squared();
        let along = if length_squared > 0.0 {
            ((self.center - start).dot(axis) / length_squared).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let closest = start + axis * along;
        let reach = self.radius + target_radius;
        let magnitude = max_abs_component(start) + max_abs_component(end) + max_abs_component(self.center);
        let reach = reach * (1.0 + BOUND_MARGIN) + magnitude * BOUND_MARGIN;
        (self.center - closest).length_squared() <= reach * reach
    }
}

/// Where every segment from a point to a ball lies against a plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SegmentsAgainstPlane {
    /// Start and ball are on one side, clear of the plane: no segment
    /// crosses it.
    NeverCross,
    /// Start and ball are on opposite sides, clear of the plane: every
    /// segment crosses it.
    AlwaysCross,
    /// Some may, some may not.
    Undecided,
}

/// How the segments from `start` to the points within `target_radius` of
/// `end` meet the plane through `point` with unit `normal`; a relative
/// margin keeps rounding (here and in the rays' tests) from deciding.
pub fn segments_towards_ball_against_plane(
    start: DVec3,
    end: DVec3,
    target_radius: f64,
    point: DVec3,
    normal: DVec3,
) -> SegmentsAgainstPlane {
    let magnitude =
        max_abs_component(start) + max_abs_component(end) + max_abs_component(point) + target_radius;
    let margin = magnitude * BOUND_MARGIN;
    let start_height = normal.dot(start - point);
    let end_height = normal.dot(end - point);
    let clear = |height: f64, radius: f64| height.abs() > radius * (1.0 + BOUND_MARGIN) + margin;
    if !clear(start_height, 0.0) || !clear(end_height, target_radius) {
        SegmentsAgainstPlane::Undecided
    } else if (start_height > 0.0) == (end_height > 0.0) {
        SegmentsAgainstPlane::NeverCross
    } else {
        SegmentsAgainstPlane::AlwaysCross
    }
}

/// Whether every point within `radius` of `center` lies strictly on the
/// side of the plane through `point` that the unit `normal` points to,
/// clear of it by a relative margin (so that a rounded side test of any of
/// those points agrees).
pub fn ball_clear_above_plane(center: DVec3, radius: f64, point: DVec3, normal: DVec3) -> bool {
    let magnitude = max_abs_component(center) + max_abs_component(point) + radius;
    normal.dot(center - point) > radius * (1.0 + BOUND_MARGIN) + magnitude * BOUND_MARGIN
}

/// An axis-aligned box in `f32`, enclosing an `f64` box with a margin.
///
/// Boxes are stored in `f32` to halve the memory a BVH node takes. The
/// conversion pads the box by [`BOUND_MARGIN`] of its size and position and
/// then rounds each face outward, so the `f32` box strictly contains every
/// point of the shape, its hit points' rounding included. Tests in `f64`
/// against it can then only let more rays through, never fewer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaddedBox {
    pub min: [f32; 3],
    pub max: [f32; 3],
}

/// Largest coordinate magnitude a [`PaddedBox`] represents; boxes beyond it
/// are treated as unbounded.
pub const LARGEST_BOXED_COORDINATE: f64 = 1e30;

impl PaddedBox {
    /// The padded `f32` box around `(min, max)`, or `None` when the box is
    /// not finite or too large for `f32`.
    pub fn around(min: DVec3, max: DVec3) -> Option<PaddedBox> {
        let magnitude = min.abs().max(max.abs()).max_element();
        if !(min.is_finite() && max.is_finite()) || magnitude > LARGEST_BOXED_COORDINATE {
            return None;
        }
        let pad = BOUND_MARGIN * ((max - min).max_element() + magnitude);
        let (lower, upper) = (min - DVec3::splat(pad), max + DVec3::splat(pad));
        let down = |v: f64| {
            let f = v as f32;
            if f64::from(f) > v { f.next_down() } else { f }
        };
        let up = |v: f64| {
            let f = v as f32;
            if f64::from(f) < v { f.next_up() } else { f }
        };
        Some(PaddedBox {
            min: [down(lower.x), down(lower.y), down(lower.z)],
            max: [up(upper.x), up(upper.y), up(upper.z)],
        })
    }

    /// The smallest box holding both.
    pub fn union(&self, other: &PaddedBox) -> PaddedBox {
        PaddedBox {
            min: [
                self.min[0].min(other.min[0]),
                self.min[1].min(other.min[1]),
                self.min[2].min(other.min[2]),
            ],
            max: [
                self.max[0].max(other.max[0]),
                self.max[1].max(other.max[1]),
                self.max[2].max(other.max[2]),
            ],
        }
    }

    /// Half the surface area (the SAH's cost weight), in `f64`.
    pub fn half_area(&self) -> f64 {
        let d = [0, 1, 2].map(|i| f64::from(self.max[i]) - f64::from(self.min[i]));
        d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
    }

    /// The box's centre.
    pub fn center(&self) -> DVec3 {
        DVec3::new(
            0.5 * (f64::from(self.min[0]) + f64::from(self.max[0])),
            0.5 * (f64::from(self.min[1]) + f64::from(self.max[1])),
            0.5 * (f64::from(self.min[2]) + f64::from(self.max[2])),
        )
    }

    /// The ray parameter where the ray enters the box, if it meets it within
    /// `[0, limit]`. `inverse_direction` is `1 / ray.direction`.
    #[inline]
    pub fn entry(&self, origin: DVec3, inverse_direction: DVec3, limit: f64) -> Option<f64> {
        let mut near = 0.0f64;
        let mut far = limit;
        for axis in 0..3 {
            let t0 = (f64::from(self.min[axis]) - origin[axis]) * inverse_direction[axis];
            let t1 = (f64::from(self.max[axis]) - origin[axis]) * inverse_direction[axis];
            // `min`/`max` skip a NaN (0 * inf for a ray lying in a face's
            // plane); such a ray cannot reach the strictly padded inside.
            near = near.max(t0.min(t1));
            far = far.min(t0.max(t1));
        }
        (near <= far).then_some(near)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::lanes::VectorLanes;
    use crate::geometry::shapes::Sphere;
    use crate::geometry::shapes::test_support::signed_uniforms;

    /// Rays at every scale, from outside and inside, aimed at, beside and
    /// past a sphere, some with a `t_max` short of it or just past their
    /// hit and some not of unit length: whenever the exact test of the
    /// sphere the bound was made for hits, the bound lets the ray through.
    /// And the bound is not a pass-through: it rejects every ray whose line
    /// passes wide of it. Its test in lanes answers every ray as it does.
    /// [`BoundingSphere::may_hit_side_by_side`] answers as
    /// [`BoundingSphere::may_hit`]: on one `f64` lane, and (where the CPU
    /// has AVX2) on four lanes of the ray's direction with four limits.
    fn assert_side_by_side_answers_as_alone(bound: &BoundingSphere, ray: &Ray) {
        let d = ray.direction;
        let a = d.length_squared();
        let one = RaysFromOneOrigin {
            origin: ray.origin,
            directions: VectorLanes {
                x: d.x,
                y: d.y,
                z: d.z,
            },
            t_max: ray.t_max,
        };
        assert_eq!(bound.may_hit_side_by_side(&one, a), bound.may_hit(ray), "{ray:?}");
        #[cfg(target_arch = "x86_64")]
        if crate::cpu_features::has_avx2_and_fma() {
            use crate::geometry::lanes::avx::F64x4Avx;
            let limits = [ray.t_max, ray.t_max * 0.5, f64::INFINITY, ray.t_max * 2.0];
            // SAFETY: the features were detected above.
            let lanes = unsafe {
                RaysFromOneOrigin {
                    origin: ray.origin,
                    directions: VectorLanes {
                        x: F64x4Avx::load([d.x; 4]),
                        y: F64x4Avx::load([d.y; 4]),
                        z: F64x4Avx::load([d.z; 4]),
                    },
                    t_max: F64x4Avx::load(limits),
                }
            };
            let bits = bound.may_hit_side_by_side(&lanes, lanes.t_max.constant(a)).bits();
            for (lane, t_max) in limits.into_iter().enumerate() {
                let alone = bound.may_hit(&Ray { t_max, ..*ray });
                assert_eq!(bits & (1 << lane) != 0, alone, "lane {lane} of {ray:?}");
            }
        }
    }

    #[test]
    fn bounding_sphere_never_rejects_a_ray_that_reaches_its_sphere() {
        let mut uniform = signed_uniforms(0x5851_f42d_4c95_7f2d);
        let (mut hits, mut wide_misses, mut wide_misses_rejected) = (0, 0, 0);
        for scale in [1e-9, 1e-3, 1.0, 1e4, 1e9] {
            for shift in [DVec3::ZERO, DVec3::new(3e5, -2e5, 1e5) * scale] {
                let center = shift + DVec3::new(uniform(), uniform(), uniform()) * scale;
                let radius = (1.5 + uniform()) * scale;
                let bound = BoundingSphere::with_margin(center, radius);
                let inner = Sphere { center, radius };
                for _ in 0..4_000 {
                    let origin = center + DVec3::new(uniform(), uniform(), uniform()) * 8.0 * scale;
                    // Aimed at a point near the centre (where the ray
                    // travels least before reaching the sphere), near the
                    // rim (so that many rays graze it) or well beside it.
                    let reach = match uniform() {
                        u if u > 0.6 => 0.001 * u,
                        u if u > 0.0 => 1.0 + 0.01 * uniform(),
                        _ => 3.0 + uniform(),
                    };
                    let aim = center
                        + DVec3::new(uniform(), uniform(), uniform()).normalize_or(DVec3::X) * radius * reach;
                    let length = if uniform() > 0.0 {
                        1.0
                    } else {
                        0.5 + uniform().abs() * 3.0
                    };
                    let direction = (aim - origin).normalize_or(DVec3::Y) * length;
                    let mut ray = Ray {
                        direction,
                        ..Ray::new(origin, DVec3::X)
                    };
                    let choice = uniform();
                    if choice > 0.3 {
                        ray.t_max = (origin - center).length() / length * (0.5 + uniform().abs());
                    } else if choice > -0.3
                        && let Some(t) = inner.nearest_hit_distance(&ray)
                    {
                        // Just past the hit: the ray barely reaches it.
                        ray.t_max = t * (1.0 + 1e-12);
                    }
                    if inner.nearest_hit_distance(&ray).is_some() {
                        hits += 1;
                        assert!(bound.may_hit(&ray), "scale {scale}: {ray:?} hits {inner:?}");
                    }
                    assert_side_by_side_answers_as_alone(&bound, &ray);
                    let line_distance = (origin - center).cross(direction).length() / direction.length();
                    // (The bound's margin grows with the distance from the
                    // origin of coordinates, so a wide miss is wide of it.)
                    if line_distance > 1.5 * bound.radius {
                        wide_misses += 1;
                        wide_misses_rejected += u32::from(!bound.may_hit(&ray));
                    }
                }
            }
        }
        assert!(hits > 10_000, "{hits} hits");
        assert_eq!(wide_misses_rejected, wide_misses, "every wide miss rejected");
        assert!(wide_misses > 1_000, "{wide_misses} wide misses");
    }

    #[test]
    fn padded_box_contains_its_f64_box_at_every_scale() {
        for scale in [1e-9, 1e-3, 1.0, 1e3, 1e6, 1e12] {
            let (min, max) = (
                DVec3::new(0.1, -0.3, 0.7) * scale,
                DVec3::new(0.2, -0.1, 0.7) * scale,
            );
            let b = PaddedBox::around(min, max).expect("finite");
            for axis in 0..3 {
                assert!(f64::from(b.min[axis]) < min[axis], "{scale} axis {axis}");
                assert!(f64::from(b.max[axis]) > max[axis], "{scale} axis {axis}");
            }
        }
        assert!(PaddedBox::around(DVec3::ZERO, DVec3::splat(f64::INFINITY)).is_none());
        assert!(PaddedBox::around(DVec3::ZERO, DVec3::splat(1e300)).is_none());
    }

    #[test]
    fn flat_box_is_entered_by_a_ray_through_it() {
        // A disc's box is flat in y; a ray straight down must still enter.
        let b = PaddedBox::around(DVec3::new(-1.0, 0.0, -1.0), DVec3::new(1.0, 0.0, 1.0)).expect("finite");
        let origin = DVec3::new(0.5, 3.0, 0.5);
        let direction = DVec3::new(0.0, -1.0, 0.0);
        assert!(b.entry(origin, direction.recip(), f64::INFINITY).is_some());
        assert!(b.entry(origin, direction.recip(), 2.0).is_none());
    }
}
