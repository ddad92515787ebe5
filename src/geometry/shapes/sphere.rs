//! Sphere, intersected with the precise discriminant form.

use glam::DVec3;

use crate::geometry::lanes::Lane;
use crate::geometry::math::max_abs_component;
use crate::geometry::quadratic::{nearest_root_in_range, quadratic_roots};
use crate::geometry::ray::{Ray, SurfacePoint, position_error_bound};

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    pub center: DVec3,
    pub radius: f64,
}

impl Sphere {
    /// With `f = origin - center`, `h = f.d` and `a = d.d`, the discriminant
    /// `h^2 - a (f.f - r^2)` cancels catastrophically for far spheres; the
    /// equal form `a (r^2 - |l|^2)`, where `l = f - (h/a) d` is the offset
    /// of the closest approach from the centre, does not
    /// (Haines et al., Ray Tracing Gems, ch. 7).
    #[inline(always)]
    pub fn nearest_hit_distance(&self, ray: &Ray) -> Option<f64> {
        self.nearest_hit_distance_with(self.origin_terms(ray.origin), ray)
    }

    /// The terms of the test that depend on the ray's origin only:
    /// `f = origin - center` and `c = f.f - r^2`. Rays that share an origin
    /// (the shadow rays of one soft shadow) share them.
    #[inline(always)]
    pub fn origin_terms(&self, origin: DVec3) -> SphereOriginTerms {
        let f = origin - self.center;
        let f_squared = f.length_squared();
        SphereOriginTerms {
            f,
            f_squared,
            c: f_squared - self.radius * self.radius,
        }
    }

    /// [`Sphere::nearest_hit_distance`] with the origin's terms given
    /// (computed by [`Sphere::origin_terms`] for `ray.origin`): the same
    /// operations, so the same bits.
    #[inline(always)]
    pub fn nearest_hit_distance_with(&self, terms: SphereOriginTerms, ray: &Ray) -> Option<f64> {
        let SphereOriginTerms { f, f_squared, c } = terms;
        let d = ray.direction;
        let a = d.length_squared();
        let h = f.dot(d);
        // From outside (c > 0) and moving away (h > 0) both roots are
        // negative: the roots below would reject them too, at the cost of
        // three divisions and a square root. Most rays miss most spheres.
        if c > 0.0 && h > 0.0 {
            return None;
        }
        // A ray whose line passes clearly wide of the sphere, found without
        // the division below: `a |f|^2 - h^2` is `a` times the squared
        // distance from the centre to the line. It is off by at most ~16
        // ulps of `a |f|^2`, and the discriminant below by ~40; past this
        // allowance the discriminant is certainly negative, so the answer
        // (None) is the one the full test gives, bit for bit.
        if self.line_passes_wide(f_squared, a, h) {
            return None;
        }
        self.precise_hit_distance(f, c, a, h, ray)
    }

    /// The wide-miss check of [`Sphere::nearest_hit_distance_with`], for
    /// one ray (`f64`) or several side by side ([`Lane`], the same
    /// operations in every lane): whether the line with `a = d.d` and
    /// `h = f.d` passes clearly wide of the sphere, `f_squared` being
    /// `|origin - center|^2`. Where it does, the precise test answers None.
    #[inline(always)]
    pub(crate) fn line_passes_wide<T: Lane>(&self, f_squared: f64, a: T, h: T) -> T::Mask {
        line_passes_wide_of(a.constant(self.radius * self.radius), a.constant(f_squared), a, h)
    }

    /// The test's precise part, from the origin's terms `f` and `c`, `a =
    /// d.d` and `h = f.d` on: the closest approach, the discriminant and
    /// the roots.
    #[inline(always)]
    pub(crate) fn precise_hit_distance(&self, f: DVec3, c: f64, a: f64, h: f64, ray: &Ray) -> Option<f64> {
        let closest_offset_squared = (f - ray.direction * (h / a)).length_squared();
        let discriminant = a * (self.radius * self.radius - closest_offset_squared);
        if discriminant < 0.0 {
            return None;
        }
        nearest_root_in_range(quadratic_roots(a, h, c, discriminant), ray.t_max)
    }

    /// The hit reprojected onto the sphere, which leaves an error of a few
    /// ulps of the centre and radius.
    pub fn surface_point(&self, ray: &Ray, t: f64) -> SurfacePoint {
        let outward = ray.at(t) - self.center;
        let length = outward.length();
        let normal = if length > 0.0 { outward / length } else { DVec3::Y };
        SurfacePoint {
            position: self.center + normal * self.radius,
            normal,
            shading_normal: normal,
            error_bound: position_error_bound(max_abs_component(self.center) + self.radius),
        }
    }
}

/// What a sphere test needs from a ray's origin (see
/// [`Sphere::origin_terms`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereOriginTerms {
    pub(crate) f: DVec3,
    /// `f.f`.
    pub(crate) f_squared: f64,
    pub(crate) c: f64,
}

/// [`Sphere::line_passes_wide`] with the sphere's `radius_squared` and
/// `f_squared` in lanes too (several spheres against one ray): the same
/// operations in every lane.
#[inline(always)]
pub(crate) fn line_passes_wide_of<T: Lane>(radius_squared: T, f_squared: T, a: T, h: T) -> T::Mask {
    let scaled_distance = a * f_squared;
    (scaled_distance - h * h).greater_than(
        a * radius_squared
            + a.constant(WIDE_MISS_ALLOWANCE) * scaled_distance
            + a.constant(f64::MIN_POSITIVE),
    )
}

/// The relative rounding allowance of the sphere test's wide-miss check:
/// 128 ulps of `a |f|^2`, several times the error of the check plus that
/// of the discriminant it stands in for (`f64::MIN_POSITIVE` absolutely,
/// for subnormal products).
const WIDE_MISS_ALLOWANCE: f64 = 128.0 * f64::EPSILON;

impl Sphere {
    /// The report's mapping: `u` is the angle around +y from +x (a fraction
    /// of a turn, increasing to the right seen from outside), `v` the angle
    /// from the north pole (+y) over pi. At the poles `u` is undefined and
    /// taken as 0: the whole top (bottom) row of an image meets there.
    pub fn texture_coordinates(&self, point: DVec3) -> glam::DVec2 {
        let d = (point - self.center) / self.radius;
        glam::DVec2::new(
            super::turn_fraction(d.x, -d.z),
            crate::geometry::math::safe_acos(d.y) / std::f64::consts::PI,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes::Shape;
    use crate::geometry::shapes::test_support::*;

    /// The sphere test without its wide-miss check: what the check must
    /// never change.
    fn hit_without_wide_miss_check(sphere: &Sphere, ray: &Ray) -> Option<f64> {
        let f = ray.origin - sphere.center;
        let c = f.length_squared() - sphere.radius * sphere.radius;
        let d = ray.direction;
        let a = d.length_squared();
        let h = f.dot(d);
        if c > 0.0 && h > 0.0 {
            return None;
        }
        sphere.precise_hit_distance(f, c, a, h, ray)
    }

    /// Rays whose lines pass the rim at every relative distance from 1 down
    /// to 1e-17 (inside and outside), from near and far, at scales from
    /// 1e-150 to 1e150, some not unit length: the test with its wide-miss
    /// check gives the bits of the test without it.
    #[test]
    fn wide_miss_check_never_changes_a_sphere_hit() {
        let mut uniform = signed_uniforms(0x1405_7b7e_f767_814f);
        let (mut hits, mut misses) = (0, 0);
        for scale in [1e-150, 1e-9, 1.0, 1e7, 1e150] {
            for shift in [0.0, 1e5] {
                let center = DVec3::new(uniform(), uniform() + shift, uniform()) * scale;
                let sphere = Sphere {
                    center,
                    radius: (1.5 + uniform()) * scale,
                };
                for _ in 0..3_000 {
                    // The line's closest approach to the centre is at
                    // `closest`, a relative `across` outside (or inside)
                    // the rim; the origin before it (or, for some, past it).
                    let direction = DVec3::new(uniform(), uniform(), uniform()).normalize_or(DVec3::Z);
                    let across = 10f64.powf(-17.0 * uniform().abs()) * uniform().signum();
                    let closest =
                        center + direction.any_orthonormal_vector() * (sphere.radius * (1.0 + across));
                    let distance = 10f64.powf(4.0 * uniform().abs()) * 2.0 * sphere.radius;
                    let origin = closest - direction * (distance * (0.2 + uniform()));
                    let length = if uniform() > 0.0 {
                        1.0
                    } else {
                        0.25 + 4.0 * uniform().abs()
                    };
                    let ray = Ray {
                        direction: direction * length,
                        ..Ray::new(origin, DVec3::X)
                    };
                    let expected = hit_without_wide_miss_check(&sphere, &ray);
                    let got = sphere.nearest_hit_distance(&ray);
                    assert_eq!(
                        got.map(f64::to_bits),
                        expected.map(f64::to_bits),
                        "{sphere:?} {ray:?}"
                    );
                    if expected.is_some() {
                        hits += 1;
                    } else {
                        misses += 1;
                    }
                }
            }
        }
        assert!(hits > 5_000 && misses > 5_000, "{hits} hits, {misses} misses");
    }

    fn unit_sphere() -> Shape {
        Shape::Sphere(Sphere {
            center: DVec3::ZERO,
            radius: 1.0,
        })
    }

    #[test]
    fn hit_from_outside_has_outward_normal() {
        let p = hit(&unit_sphere(), &ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0])).expect("hit");
        assert_close(p.position, DVec3::new(0.0, 0.0, -1.0), 1e-12);
        assert_close(p.normal, DVec3::new(0.0, 0.0, -1.0), 1e-12);
    }

    #[test]
    fn miss_beside_the_sphere() {
        assert!(hit(&unit_sphere(), &ray([0.0, 1.001, -5.0], [0.0, 0.0, 1.0])).is_none());
    }

    #[test]
    fn tangent_ray_is_finite_either_way() {
        let r = ray([0.0, 1.0, -5.0], [0.0, 0.0, 1.0]);
        if let Some(p) = hit(&unit_sphere(), &r) {
            assert!(p.position.is_finite() && p.normal.is_finite());
            assert_close(p.position, DVec3::new(0.0, 1.0, 0.0), 1e-6);
        }
    }

    #[test]
    fn hit_from_inside_finds_the_far_wall() {
        let p = hit(&unit_sphere(), &ray([0.0, 0.0, 0.0], [1.0, 0.0, 0.0])).expect("hit");
        assert_close(p.position, DVec3::X, 1e-12);
        assert_close(p.normal, DVec3::X, 1e-12);
    }

    #[test]
    fn sphere_behind_the_ray_is_missed() {
        assert!(hit(&unit_sphere(), &ray([0.0, 0.0, 5.0], [0.0, 0.0, 1.0])).is_none());
    }

    #[test]
    fn far_small_sphere_is_hit_near_its_centre_line() {
        let sphere = Shape::Sphere(Sphere {
            center: DVec3::new(0.0, 0.0, 1e5),
            radius: 1.0,
        });
        let p = hit(&sphere, &ray([0.0, 0.999, 0.0], [0.0, 0.0, 1.0])).expect("hit");
        let expected_z = 1e5 - (1.0f64 - 0.999 * 0.999).sqrt();
        assert!((p.position.z - expected_z).abs() < 1e-9, "{}", p.position.z);
        assert!(hit(&sphere, &ray([0.0, 1.001, 0.0], [0.0, 0.0, 1.0])).is_none());
    }

    #[test]
    fn t_max_limits_the_hit() {
        let mut r = ray([0.0, 0.0, -5.0], [0.0, 0.0, 1.0]);
        r.t_max = 3.0;
        assert!(unit_sphere().nearest_hit_distance(&r).is_none());
    }
}
