//! A primitive: one object's shape (or compound of shapes) with its
//! placement, materials and source element.
//!
//! A compound object is one primitive: the report's capped hyperboloid is
//! its surface and two cap discs under one transform, so a ray pays one
//! bound test and one transform into object space for all three. A hit
//! names the part it struck ([`SurfaceHit::part`]), which picks the
//! material and the texture mapping.
//!
//! Transforms live once per object in the world's transform table; a
//! primitive holds an index into it. Data only one accelerator needs (the
//! linear scan's bounding spheres, the BVH's boxes) lives with that
//! accelerator, not here.

use glam::DVec3;

use glam::DVec2;

use super::SharedGeometry;
use crate::geometry::bounds::BoundingSphere;
use crate::geometry::lanes::{Lane, RaysFromOneOrigin};
use crate::geometry::ray::{Ray, SurfacePoint};
use crate::geometry::shapes::{Disc, HyperboloidSurface, Shape};
use crate::geometry::transform::Transform;

/// The shape of a primitive, in its object space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PrimitiveShape {
    /// One shape (part 0).
    Single(Shape),
    /// The report's compound hyperboloid: the surface (part 0) closed by a
    /// bottom cap at `y_min` (part 1) and a top cap at `y_max` (part 2).
    CappedHyperboloid(CappedHyperboloid),
    /// An instance of a triangle mesh (an index into the shared meshes);
    /// the part is the triangle.
    Mesh(u32),
}

/// Part numbers of a capped hyperboloid.
/// The compound hyperboloid's parts, with its discs' radii kept so that
/// the discs every ray tests cost no square root to build.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CappedHyperboloid {
    pub surface: HyperboloidSurface,
    pub bottom_radius: f64,
    pub top_radius: f64,
}

impl CappedHyperboloid {
    pub fn new(surface: HyperboloidSurface) -> CappedHyperboloid {
        CappedHyperboloid {
            surface,
            bottom_radius: surface.radius_at(surface.y_min),
            top_radius: surface.radius_at(surface.y_max),
        }
    }

    /// A cap's disc: `BOTTOM_CAP_PART` or `TOP_CAP_PART`.
    #[inline(always)]
    pub(crate) fn cap(&self, part: u32) -> Disc {
        if part == BOTTOM_CAP_PART {
            Disc {
                center: DVec3::new(0.0, self.surface.y_min, 0.0),
                normal: -DVec3::Y,
                radius: self.bottom_radius,
            }
        } else {
            Disc {
                center: DVec3::new(0.0, self.surface.y_max, 0.0),
                normal: DVec3::Y,
                radius: self.top_radius,
            }
        }
    }

    /// The object-space point of `part` at `t`.
    #[inline(always)]
    fn surface_point(&self, part: u32, ray: &Ray, t: f64) -> SurfacePoint {
        match part {
            SURFACE_PART => self.surface.surface_point(ray, t),
            _ => self.cap(part).surface_point(ray, t),
        }
    }

    /// Whether any of the three parts lies along the object-space ray
    /// within `(0, ray.t_max)`: the surface first, the discs only when it
    /// misses (a shadow ray needs no nearest part).
    #[inline(always)]
    fn hit_by(&self, ray: &Ray) -> bool {
        self.surface.nearest_hit_distance(ray).is_some()
            || self.cap(BOTTOM_CAP_PART).nearest_hit_distance(ray).is_some()
            || self.cap(TOP_CAP_PART).nearest_hit_distance(ray).is_some()
    }

    /// The nearest `(t, part)` of the three parts (in object space), tried
    /// in order and a later part kept only when strictly nearer; each part
    /// tested directly, not through the shape dispatch.
    #[inline(always)]
    fn nearest_hit(&self, ray: &Ray) -> Option<(f64, u32)> {
        let mut limited = *ray;
        let mut best = None;
        if let Some(t) = self.surface.nearest_hit_distance(&limited) {
            limited.t_max = t;
            best = Some((t, SURFACE_PART));
        }
        for part in [BOTTOM_CAP_PART, TOP_CAP_PART] {
            if let Some(t) = self.cap(part).nearest_hit_distance(&limited) {
                limited.t_max = t;
                best = Some((t, part));
            }
        }
        best
    }
}

impl CappedHyperboloid {
    /// `CappedHyperboloid::nearest_hit` of each object-space ray of
    /// `rays`: per lane the nearest parameter (infinite for a miss) and
    /// its part (as a number), with the same bits as the scalar test, and
    /// the lanes the caller must ask the scalar test about instead (see
    /// [`HyperboloidSurface::nearest_hits_side_by_side`]).
    #[inline(always)]
    pub fn nearest_hits_side_by_side<T: Lane>(&self, rays: &RaysFromOneOrigin<T>) -> (T, T, T::Mask) {
        let t_max = rays.t_max;
        let infinity = t_max.constant(f64::INFINITY);
        let (surface, rerun) = self.surface.nearest_hits_side_by_side(rays);
        let surface_hit = infinity.greater_than(surface);
        let mut nearest = surface;
        let mut part = t_max.constant(f64::from(SURFACE_PART));
        let mut limit = T::select(surface_hit, surface, t_max);
        for cap in [BOTTOM_CAP_PART, TOP_CAP_PART] {
            let t = self.cap(cap).nearest_hits_side_by_side(&rays.limited_to(limit));
            let hit = infinity.greater_than(t);
            nearest = T::select(hit, t, nearest);
            part = T::select(hit, t_max.constant(f64::from(cap)), part);
            limit = T::select(hit, t, limit);
        }
        (nearest, part, rerun)
    }
}

pub const SURFACE_PART: u32 = 0;
pub const BOTTOM_CAP_PART: u32 = 1;
pub const TOP_CAP_PART: u32 = 2;

impl PrimitiveShape {
    /// The analytic shape of one part; `None` for a mesh triangle.
    #[inline]
    pub fn analytic_part(&self, part: u32) -> Option<Shape> {
        match self {
            PrimitiveShape::Mesh(_) => None,
            _ => Some(self.part(part)),
        }
    }

    /// The shape of one part of an analytic primitive (a mesh's triangles
    /// are not [`Shape`]s; a mesh answers a plane through its first
    /// vertex, never used for intersection).
    #[inline]
    pub fn part(&self, part: u32) -> Shape {
        match self {
            PrimitiveShape::Single(shape) => *shape,
            PrimitiveShape::Mesh(_) => {
                Shape::Plane(crate::geometry::shapes::Plane::new(DVec3::ZERO, DVec3::Y))
            }
            PrimitiveShape::CappedHyperboloid(capped) => match part {
                SURFACE_PART => Shape::HyperboloidSurface(capped.surface),
                _ => Shape::Disc(capped.cap(part)),
            },
        }
    }

    /// Whether the normal of `part` is the same everywhere on it (a mesh
    /// triangle's geometric normal is; its shading normal need not be).
    #[inline]
    pub fn part_is_flat(&self, part: u32) -> bool {
        match self {
            PrimitiveShape::Single(shape) => shape.is_flat(),
            PrimitiveShape::CappedHyperboloid(_) => part != SURFACE_PART,
            PrimitiveShape::Mesh(_) => true,
        }
    }

    /// The texture coordinates of an analytic part at the object-space
    /// `point`.
    #[inline]
    pub fn texture_coordinates(&self, part: u32, point: DVec3) -> DVec2 {
        match self {
            PrimitiveShape::Single(shape) => shape.texture_coordinates(point),
            _ => self.part(part).texture_coordinates(point),
        }
    }

    /// The nearest part hit in `(0, ray.t_max)` by an object-space ray,
    /// parts tried in order and a later part kept only when strictly
    /// nearer.
    #[inline(always)]
    fn nearest_hit(&self, ray: &Ray, shared: &SharedGeometry) -> Option<(f64, u32)> {
        match self {
            PrimitiveShape::Single(shape) => shape.nearest_hit_distance(ray).map(|t| (t, SURFACE_PART)),
            PrimitiveShape::CappedHyperboloid(capped) => capped.nearest_hit(ray),
            PrimitiveShape::Mesh(mesh) => shared.meshes[*mesh as usize].nearest_hit(ray),
        }
    }

    /// Whether an object-space ray meets any part within `(0, ray.t_max)`:
    /// [`PrimitiveShape::nearest_hit`]`.is_some()`, stopping at the first
    /// part found.
    #[inline(always)]
    fn hit_by(&self, ray: &Ray, shared: &SharedGeometry) -> bool {
        match self {
            PrimitiveShape::Single(shape) => shape.nearest_hit_distance(ray).is_some(),
            PrimitiveShape::CappedHyperboloid(capped) => capped.hit_by(ray),
            PrimitiveShape::Mesh(mesh) => shared.meshes[*mesh as usize].nearest_hit(ray).is_some(),
        }
    }

    /// A sphere (centre, radius) enclosing the whole shape in object space;
    /// `None` for the unbounded plane.
    pub fn bounding_sphere(&self, shared: &SharedGeometry) -> Option<(DVec3, f64)> {
        match self {
            PrimitiveShape::Single(shape) => shape.bounding_sphere(),
            PrimitiveShape::CappedHyperboloid(capped) => {
                Shape::HyperboloidSurface(capped.surface).bounding_sphere()
            }
            PrimitiveShape::Mesh(_) => {
                let (min, max) = self.bounding_box(shared)?;
                Some((0.5 * (min + max), 0.5 * (max - min).length()))
            }
        }
    }

    /// An axis-aligned box `(min, max)` around the shape in object space;
    /// `None` for the unbounded plane.
    pub fn bounding_box(&self, shared: &SharedGeometry) -> Option<(DVec3, DVec3)> {
        match self {
            PrimitiveShape::Single(shape) => shape.bounding_box(),
            PrimitiveShape::CappedHyperboloid(capped) => {
                Shape::HyperboloidSurface(capped.surface).bounding_box()
            }
            PrimitiveShape::Mesh(mesh) => shared.meshes[*mesh as usize].bounds(),
        }
    }
}

/// One object's shape with its placement and materials.
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    pub shape: PrimitiveShape,
    /// Index into the world's transforms; `None` when the shape is already
    /// in world space.
    pub transform: Option<u32>,
    /// Material of part 0 (and of every part of a single shape).
    pub material: u32,
    /// Material of a capped hyperboloid's caps; for a mesh instance that
    /// maps its groups to materials, the index of its table in
    /// [`SharedGeometry::group_materials`] (`u32::MAX` without one).
    pub cap_material: u32,
    /// Index into the world's elements (where in the file it came from).
    pub element: u32,
    /// Whether the shape is closed (a sphere, a capped hyperboloid), so that
    /// its normal separates an inside from an outside. Refraction into an
    /// open surface has no inside to enter.
    pub encloses_volume: bool,
}

/// A hit on a primitive, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    pub distance: f64,
    pub point: SurfacePoint,
    /// The hit in the primitive's object space (for texture mapping).
    pub object_position: DVec3,
    /// Index of the primitive hit.
    pub primitive: usize,
    /// Which part of a compound primitive was hit (0 for a single shape,
    /// the triangle for a mesh).
    pub part: u32,
    /// Texture coordinates interpolated on a mesh (analytic shapes map
    /// `object_position` instead).
    pub mesh_uv: Option<DVec2>,
}

impl Primitive {
    pub fn new(
        shape: PrimitiveShape,
        transform: Option<u32>,
        materials: (u32, u32),
        element: u32,
        encloses_volume: bool,
    ) -> Primitive {
        Primitive {
            shape,
            transform,
            material: materials.0,
            cap_material: materials.1,
            element,
            encloses_volume,
        }
    }

    /// A world-space sphere around a transformed bounded primitive, for a
    /// quick test before the ray transform; `None` when untransformed or
    /// unbounded.
    pub fn bounding_sphere(&self, shared: &SharedGeometry) -> Option<BoundingSphere> {
        let t = self.transform(shared)?;
        let (center, radius) = self.shape.bounding_sphere(shared)?;
        Some(BoundingSphere::with_margin(
            t.point_to_world(center),
            t.length_bound_to_world(radius),
        ))
    }

    /// The material of a part.
    #[inline(always)]
    pub fn material_of_part(&self, part: u32, shared: &SharedGeometry) -> usize {
        match self.shape {
            PrimitiveShape::Mesh(mesh) => {
                let table = shared.group_materials.get(self.cap_material as usize);
                let group = shared.meshes[mesh as usize].triangle_groups[part as usize];
                table
                    .and_then(|t| t.get(usize::from(group)).copied().flatten())
                    .unwrap_or(self.material) as usize
            }
            _ if part == SURFACE_PART => self.material as usize,
            _ => self.cap_material as usize,
        }
    }

    /// The transform from object to world space, if any.
    #[inline]
    pub fn transform<'t>(&self, shared: &'t SharedGeometry) -> Option<&'t Transform> {
        self.transform.map(|index| &shared.transforms[index as usize])
    }

    /// The nearest `(t, part)` in `(0, ray.t_max)` where the world-space
    /// ray meets the primitive.
    #[inline(always)]
    pub fn nearest_hit(&self, ray: &Ray, shared: &SharedGeometry) -> Option<(f64, u32)> {
        // The common case (one shape, placed in world space) inlined into
        // the accelerators' loops; the rest behind one call.
        match (self.transform, &self.shape) {
            (None, PrimitiveShape::Single(shape)) => {
                shape.nearest_hit_distance(ray).map(|t| (t, SURFACE_PART))
            }
            _ => self.nearest_hit_through_transform_or_parts(ray, shared),
        }
    }

    #[inline(always)]
    fn nearest_hit_through_transform_or_parts(
        &self,
        ray: &Ray,
        shared: &SharedGeometry,
    ) -> Option<(f64, u32)> {
        match self.transform(shared) {
            None => self.shape.nearest_hit(ray, shared),
            Some(transform) => self.shape.nearest_hit(&transform.ray_to_object(ray), shared),
        }
    }

    /// Whether the world-space ray meets the primitive within
    /// `(0, ray.t_max)`: [`Primitive::nearest_hit`]`.is_some()`, without
    /// finding the nearest part.
    #[inline(always)]
    pub fn hit_by(&self, ray: &Ray, shared: &SharedGeometry) -> bool {
        match (self.transform, &self.shape) {
            (None, PrimitiveShape::Single(shape)) => shape.nearest_hit_distance(ray).is_some(),
            _ => self.hit_by_through_transform_or_parts(ray, shared),
        }
    }

    #[inline(always)]
    fn hit_by_through_transform_or_parts(&self, ray: &Ray, shared: &SharedGeometry) -> bool {
        match self.transform(shared) {
            None => self.shape.hit_by(ray, shared),
            Some(transform) => self.shape.hit_by(&transform.ray_to_object(ray), shared),
        }
    }

    /// The object-space surface point (and a mesh's interpolated texture
    /// coordinates) at `(t, part)` of an object-space ray.
    #[inline(always)]
    fn object_surface_point(
        &self,
        ray: &Ray,
        t: f64,
        part: u32,
        shared: &SharedGeometry,
    ) -> (SurfacePoint, Option<DVec2>) {
        match self.shape {
            PrimitiveShape::Mesh(mesh) => {
                let (point, uv) = shared.meshes[mesh as usize].surface_point(ray, part);
                (point, Some(uv))
            }
            // By reference: a `Shape` is too large to copy per hit.
            PrimitiveShape::Single(ref shape) => (shape.surface_point(ray, t), None),
            PrimitiveShape::CappedHyperboloid(ref capped) => (capped.surface_point(part, ray, t), None),
        }
    }

    /// The world-space surface point and the object-space position at a
    /// `(t, part)` returned by [`Primitive::nearest_hit`].
    #[inline(always)]
    pub fn surface_point(
        &self,
        ray: &Ray,
        t: f64,
        part: u32,
        shared: &SharedGeometry,
    ) -> (SurfacePoint, DVec3, Option<DVec2>) {
        match self.transform(shared) {
            None => {
                let (point, uv) = self.object_surface_point(ray, t, part, shared);
                (point, point.position, uv)
            }
            Some(transform) => {
                let (local, uv) = self.object_surface_point(&transform.ray_to_object(ray), t, part, shared);
                let position = transform.point_to_world(local.position);
                let normal = transform.normal_to_world(local.normal);
                let shading_normal = if local.shading_normal == local.normal {
                    normal
                } else {
                    transform.normal_to_world(local.shading_normal)
                };
                let world = SurfacePoint {
                    position,
                    normal,
                    shading_normal,
                    error_bound: transform.error_bound_to_world(local.error_bound, position),
                };
                (world, local.position, uv)
            }
        }
    }

    /// The world-space unit geometric normal of an analytic `part`
    /// continued to a world-space point near it
    /// ([`Shape::normal_continued_to`]); `None` for a mesh triangle (flat:
    /// its hit's normal holds) or where the continued normal is undefined.
    #[inline(always)]
    pub fn normal_continued_to(&self, point: DVec3, part: u32, shared: &SharedGeometry) -> Option<DVec3> {
        let shape = self.shape.analytic_part(part)?;
        match self.transform(shared) {
            None => shape.normal_continued_to(point),
            Some(transform) => shape
                .normal_continued_to(transform.point_to_object(point))
                .map(|normal| transform.normal_to_world(normal)),
        }
    }

    /// The full hit at `(t, part)`.
    #[inline(always)]
    pub fn hit(&self, index: usize, ray: &Ray, t: f64, part: u32, shared: &SharedGeometry) -> SurfaceHit {
        let (point, object_position, mesh_uv) = self.surface_point(ray, t, part, shared);
        SurfaceHit {
            distance: t,
            point,
            object_position,
            primitive: index,
            part,
            mesh_uv,
        }
    }

    /// A world-space axis-aligned box around the primitive, or `None` when
    /// it is unbounded.
    pub fn world_bounds(&self, shared: &SharedGeometry) -> Option<(DVec3, DVec3)> {
        let (min, max) = self.shape.bounding_box(shared)?;
        match self.transform(shared) {
            None => Some((min, max)),
            Some(transform) => {
                let mut world_min = DVec3::splat(f64::INFINITY);
                let mut world_max = DVec3::splat(f64::NEG_INFINITY);
                for corner in 0..8 {
                    let p = DVec3::new(
                        if corner & 1 == 0 { min.x } else { max.x },
                        if corner & 2 == 0 { min.y } else { max.y },
                        if corner & 4 == 0 { min.z } else { max.z },
                    );
                    let w = transform.point_to_world(p);
                    world_min = world_min.min(w);
                    world_max = world_max.max(w);
                }
                Some((world_min, world_max))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes::Sphere;

    /// The any-hit answer of shadow rays is the nearest-hit answer's
    /// `is_some()`, for every kind of primitive, placed or not, with and
    /// without a far limit.
    #[test]
    fn hit_by_agrees_with_nearest_hit() {
        let surface = HyperboloidSurface {
            waist_radius: 0.5,
            slope: 1.0,
            y_min: -1.0,
            y_max: 1.0,
        };
        let shared = SharedGeometry {
            transforms: vec![
                Transform::from_scale_rotation_translation(
                    DVec3::new(1.0, 2.0, 0.5),
                    DVec3::new(30.0, 10.0, 0.0),
                    DVec3::new(0.0, 1.0, 0.0),
                )
                .expect("invertible"),
            ],
            ..SharedGeometry::default()
        };
        let shapes = [
            PrimitiveShape::CappedHyperboloid(CappedHyperboloid::new(surface)),
            PrimitiveShape::Single(Shape::Sphere(Sphere {
                center: DVec3::new(0.2, 0.8, -0.1),
                radius: 0.7,
            })),
        ];
        let mut uniform = crate::geometry::shapes::test_support::signed_uniforms(0x853c_49e6_748f_ea9bu64);
        let mut hits = 0;
        for shape in shapes {
            for transform in [None, Some(0)] {
                let primitive = Primitive::new(shape, transform, (0, 0), 0, true);
                for _ in 0..5_000 {
                    let origin = DVec3::new(uniform(), uniform(), uniform()) * 3.0;
                    // Aimed near the objects, so that many rays hit.
                    let target = DVec3::new(uniform(), uniform() + 1.0, uniform()) * 1.2;
                    let direction = (target - origin).normalize_or(DVec3::Y);
                    let mut ray = Ray::new(origin, direction);
                    if uniform() > 0.0 {
                        ray.t_max = 1.5 + uniform();
                    }
                    let expected = primitive.nearest_hit(&ray, &shared).is_some();
                    assert_eq!(primitive.hit_by(&ray, &shared), expected, "{ray:?}");
                    hits += u32::from(expected);
                }
            }
        }
        assert!(hits > 2_000 && hits < 18_000, "{hits} of 20000 rays hit");
    }
}
