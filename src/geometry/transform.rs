//! Affine transforms between an object's own space and world space.
//!
//! Shapes intersect in their own (object) space, where their equations are
//! simplest. A [`Transform`] stores both directions and the matrix for
//! normals, so nothing is inverted per ray. Rays are mapped into object space
//! without renormalising their direction, which keeps the ray parameter `t`
//! identical in both spaces.

use glam::{DAffine3, DMat3, DVec3};

use crate::geometry::lanes::{Lane, VectorLanes};
use crate::geometry::math::max_abs_component;
use crate::geometry::ray::Ray;

/// A non-singular affine map with its inverse and normal matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    world_from_object: DAffine3,
    object_from_world: DAffine3,
    /// Inverse transpose of the linear part, for normals.
    normal_world_from_object: DMat3,
    /// Infinity norm of the linear part: how much it can magnify an error.
    magnification: f64,
    /// An upper bound on how much the linear part can stretch a vector
    /// (see [`largest_stretch_bound`]).
    largest_stretch: f64,
    /// The linear part is the identity (a placement by `translate`
    /// alone): points move by the translation, directions stay as they
    /// are. The products with the identity's ones and zeros give those
    /// same numbers (up to the sign of a zero sum), so the mapping skips
    /// them.
    translation_only: bool,
}

impl Transform {
    /// Builds a transform from its world-from-object map, or `None` when the
    /// map is singular (or too close to singular to invert reliably).
    pub fn new(world_from_object: DAffine3) -> Option<Self> {
        let linear = world_from_object.matrix3;
        let determinant = linear.determinant();
        let column_scale = linear.x_axis.length() * linear.y_axis.length() * linear.z_axis.length();
        if !determinant.is_finite() || column_scale == 0.0 {
            return None;
        }
        // Relative determinant: 1 for a rotation-scale, 0 for a flattening map.
        if (determinant / column_scale).abs() < 1e-12 {
            return None;
        }
        let object_from_world = world_from_object.inverse();
        let normal_world_from_object = linear.inverse().transpose();
        let magnification = largest_absolute_row_sum(linear);
        Some(Transform {
            world_from_object,
            object_from_world,
            normal_world_from_object,
            magnification,
            largest_stretch: largest_stretch_bound(linear),
            translation_only: linear == DMat3::IDENTITY,
        })
    }

    /// Scale, then rotate about x, then y, then z (degrees), then translate.
    pub fn from_scale_rotation_translation(
        scale: DVec3,
        rotation_degrees: DVec3,
        translation: DVec3,
    ) -> Option<Self> {
        let rotation = DMat3::from_rotation_z(rotation_degrees.z.to_radians())
            * DMat3::from_rotation_y(rotation_degrees.y.to_radians())
            * DMat3::from_rotation_x(rotation_degrees.x.to_radians());
        let linear = rotation * DMat3::from_diagonal(scale);
        Transform::new(DAffine3::from_mat3_translation(linear, translation))
    }

    /// The transform that applies `self` first and then `outer`.
    pub fn followed_by(&self, outer: &Transform) -> Option<Self> {
        Transform::new(outer.world_from_object * self.world_from_object)
    }

    pub fn world_from_object(&self) -> &DAffine3 {
        &self.world_from_object
    }

    /// The map [`Transform::ray_to_object`] applies.
    pub fn object_from_world(&self) -> &DAffine3 {
        &self.object_from_world
    }

    /// Maps a world-space ray into object space, keeping `t` meaningful.
    #[inline(always)]
    pub fn ray_to_object(&self, ray: &Ray) -> Ray {
        Ray {
            origin: self.point_to_object(ray.origin),
            direction: self.vector_to_object(ray.direction),
            t_max: ray.t_max,
        }
    }

    #[inline(always)]
    pub fn point_to_object(&self, point: DVec3) -> DVec3 {
        if self.translation_only {
            point + self.object_from_world.translation
        } else {
            self.object_from_world.transform_point3(point)
        }
    }

    /// A world-space direction (or any vector) in object space.
    #[inline(always)]
    pub fn vector_to_object(&self, vector: DVec3) -> DVec3 {
        if self.translation_only {
            vector
        } else {
            self.object_from_world.transform_vector3(vector)
        }
    }

    /// World-space vectors side by side (a camera packet's directions)
    /// in object space: per lane [`Transform::vector_to_object`].
    #[inline(always)]
    pub fn vector_lanes_to_object<T: Lane>(&self, vectors: &VectorLanes<T>) -> VectorLanes<T> {
        if self.translation_only {
            *vectors
        } else {
            vectors.transformed_by(&self.object_from_world)
        }
    }

    /// Whether the linear part is the identity (see the field).
    #[inline(always)]
    pub fn is_translation_only(&self) -> bool {
        self.translation_only
    }

    /// For a placement by translation alone, what its mappings add: the
    /// translation into object space, the one back to world space, and
    /// the factor [`Transform::error_bound_to_world`] scales an error by.
    #[inline(always)]
    pub fn translations(&self) -> Option<(DVec3, DVec3, f64)> {
        self.translation_only.then_some((
            self.object_from_world.translation,
            self.world_from_object.translation,
            self.magnification,
        ))
    }

    #[inline(always)]
    pub fn point_to_world(&self, point: DVec3) -> DVec3 {
        if self.translation_only {
            point + self.world_from_object.translation
        } else {
            self.world_from_object.transform_point3(point)
        }
    }

    /// Maps an object-space normal to a unit world-space normal
    /// (renormalised after a translation too: the caller's normal may be
    /// a rounding away from unit, and the result's length is promised).
    #[inline(always)]
    pub fn normal_to_world(&self, normal: DVec3) -> DVec3 {
        if self.translation_only {
            normal.normalize()
        } else {
            (self.normal_world_from_object * normal).normalize()
        }
    }

    /// An upper bound on the world-space length of an object-space vector
    /// of length `length`: `length` times [`largest_stretch_bound`] of the
    /// linear part.
    pub fn length_bound_to_world(&self, length: f64) -> f64 {
        length * self.largest_stretch
    }

    /// The world-space error bound of a point mapped from object space: the
    /// object-space error magnified by the linear part, plus the rounding of
    /// the mapping itself.
    pub fn error_bound_to_world(&self, object_error: f64, world_point: DVec3) -> f64 {
        object_error * self.magnification
            + crate::geometry::ray::position_error_bound(max_abs_component(world_point))
    }
}

/// An upper bound on the largest factor by which `linear` stretches a
/// vector (its spectral norm, the square root of the largest eigenvalue of
/// `linearᵀ linear`): the square root of that matrix's largest absolute row
/// sum (Gershgorin's bound on its eigenvalues), or the Frobenius norm where
/// that is smaller, each padded for its rounding.
///
/// Bounding spheres of transformed shapes are this much larger than the
/// object-space sphere, so the bound decides how many rays pass a cheap
/// bound test only to miss the exact one. For any rotation times a scale
/// `linearᵀ linear` is diagonal and the bound is exact: 1 for a pure
/// translation, where the Frobenius norm alone says sqrt 3 and so makes
/// the sphere 5.2 times the volume it needs.
pub fn largest_stretch_bound(linear: DMat3) -> f64 {
    let largest_row_sum = largest_absolute_row_sum(linear.transpose() * linear);
    let frobenius_squared =
        linear.x_axis.length_squared() + linear.y_axis.length_squared() + linear.z_axis.length_squared();
    // Each entry of either sum is a sum of at most nine products, its
    // rounding a few units in the last place of the whole; 16 covers it.
    let padding = 1.0 + 16.0 * f64::EPSILON;
    (largest_row_sum.min(frobenius_squared) * padding).sqrt() * padding
}

/// The largest sum of absolute values along a row of `matrix`: its
/// infinity norm.
fn largest_absolute_row_sum(matrix: DMat3) -> f64 {
    [matrix.row(0), matrix.row(1), matrix.row(2)]
        .iter()
        .map(|row| row.abs().element_sum())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shortcut for a placement by translation alone gives the
    /// numbers of the full affine maps it skips (for rays, points and
    /// normals), and rotations and scales still take the full maps.
    #[test]
    fn translation_shortcut_gives_the_affine_maps_numbers() {
        let shift = DVec3::new(0.3, -1.7e3, 2.5e-4);
        let translated =
            Transform::from_scale_rotation_translation(DVec3::ONE, DVec3::ZERO, shift).expect("invertible");
        assert!(translated.is_translation_only());
        let rotated =
            Transform::from_scale_rotation_translation(DVec3::ONE, DVec3::new(0.0, 30.0, 0.0), shift)
                .expect("invertible");
        assert!(!rotated.is_translation_only());
        let scaled = Transform::from_scale_rotation_translation(DVec3::splat(2.0), DVec3::ZERO, shift)
            .expect("invertible");
        assert!(!scaled.is_translation_only());
        let mut uniforms = crate::geometry::shapes::test_support::signed_uniforms(11);
        for _ in 0..10_000 {
            let point = DVec3::new(uniforms(), uniforms(), uniforms()) * 1e3;
            let direction = DVec3::new(uniforms(), uniforms(), uniforms());
            let ray = Ray {
                origin: point,
                direction,
                t_max: 5.0,
            };
            let object = translated.ray_to_object(&ray);
            assert_eq!(
                object.origin,
                translated.object_from_world().transform_point3(point)
            );
            assert_eq!(
                object.direction,
                translated.object_from_world().transform_vector3(direction)
            );
            assert_eq!(object.t_max, 5.0);
            assert_eq!(
                translated.point_to_world(point),
                translated.world_from_object().transform_point3(point)
            );
            assert_eq!(
                translated.normal_to_world(direction),
                (translated.normal_world_from_object * direction).normalize()
            );
        }
    }

    #[test]
    fn stretch_bound_is_exact_for_rotation_scale_and_never_below_a_stretch() {
        let translation =
            Transform::from_scale_rotation_translation(DVec3::ONE, DVec3::ZERO, DVec3::new(0.0, 1.0, 0.0))
                .expect("non-singular");
        assert!((translation.length_bound_to_world(1.5) - 1.5).abs() < 1e-14);
        let rotated_scaled = Transform::from_scale_rotation_translation(
            DVec3::new(0.5, 3.0, 2.0),
            DVec3::new(10.0, 20.0, 30.0),
            DVec3::new(1.0, 2.0, 3.0),
        )
        .expect("non-singular");
        assert!((rotated_scaled.length_bound_to_world(1.0) - 3.0).abs() < 1e-12);
        // A shear, where the bound is not exact: it must still hold for
        // every direction, including the most stretched one.
        let sheared = DMat3::from_cols(
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(2.0, 1.0, 0.0),
            DVec3::new(0.0, -3.0, 0.5),
        );
        let bound = largest_stretch_bound(sheared);
        let mut uniforms = crate::geometry::shapes::test_support::signed_uniforms(7);
        let mut largest: f64 = 0.0;
        for _ in 0..20_000 {
            let direction = DVec3::new(uniforms(), uniforms(), uniforms());
            if let Some(unit) = direction.try_normalize() {
                largest = largest.max((sheared * unit).length());
            }
        }
        assert!(largest <= bound, "{largest} > {bound}");
        assert!(bound < 1.2 * largest, "{bound} is far from the stretch {largest}");
    }

    #[test]
    fn zero_scale_is_singular() {
        let t =
            Transform::from_scale_rotation_translation(DVec3::new(1.0, 0.0, 1.0), DVec3::ZERO, DVec3::ZERO);
        assert!(t.is_none());
    }

    #[test]
    fn scale_applies_before_rotation_and_translation() {
        let t = Transform::from_scale_rotation_translation(
            DVec3::new(2.0, 1.0, 1.0),
            DVec3::new(0.0, 0.0, 90.0),
            DVec3::new(0.0, 0.0, 5.0),
        )
        .expect("non-singular");
        // (1,0,0) -> scaled (2,0,0) -> rotated about z to (0,2,0) -> (0,2,5).
        let p = t.point_to_world(DVec3::X);
        assert!((p - DVec3::new(0.0, 2.0, 5.0)).length() < 1e-12);
    }

    #[test]
    fn normals_stay_perpendicular_under_non_uniform_scale() {
        let t =
            Transform::from_scale_rotation_translation(DVec3::new(4.0, 1.0, 1.0), DVec3::ZERO, DVec3::ZERO)
                .expect("non-singular");
        // The plane x + y = 1 has normal (1,1,0); its tangent (1,-1,0) maps to (4,-1,0).
        let normal = t.normal_to_world(DVec3::new(1.0, 1.0, 0.0));
        let tangent = t
            .world_from_object()
            .transform_vector3(DVec3::new(1.0, -1.0, 0.0));
        assert!(normal.dot(tangent).abs() < 1e-12);
        assert!((normal.length() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn object_space_ray_keeps_the_parameter() {
        let t = Transform::from_scale_rotation_translation(
            DVec3::splat(3.0),
            DVec3::new(10.0, 20.0, 30.0),
            DVec3::new(1.0, 2.0, 3.0),
        )
        .expect("non-singular");
        let ray = Ray::new(DVec3::new(0.5, -1.0, 2.0), DVec3::new(0.0, 0.6, 0.8));
        let local = t.ray_to_object(&ray);
        let back = t.point_to_world(local.at(2.5));
        assert!((back - ray.at(2.5)).length() < 1e-12);
    }
}
