//! Ray differentials through the tracer: where a pixel's neighbours meet a
//! surface, the texture footprint that gives, and the differentials of the
//! reflected and refracted rays.
//!
//! The offset rays meet the hit's tangent plane (pbrt's approach), so the
//! footprint is that of a flat surface there. Their own normals are the
//! surface's normal continued to those tangent-plane points (the gradient
//! of the shape's implicit function there: the normal to first order in
//! the offset, which is what pbrt's `dndu`/`dndv` give), so a curved hit
//! costs no second intersection per offset ray, and the normals keep
//! turning smoothly past a silhouette, where an offset ray would miss the
//! surface. Reflecting and refracting each offset ray about its own normal
//! makes the footprint grow behind curved mirrors and lenses as it should.
//!
//! Only scenes with a footprint-filtered texture pay for any of this
//! ([`crate::world::World::needs_footprints`]).

use glam::{DVec2, DVec3};

use crate::accel::{Primitive, PrimitiveShape, SurfaceHit};
use crate::geometry::ray::RayDifferential;
use crate::geometry::transform::Transform;
use crate::shading::fresnel::{reflect, refracted_cosine};
use crate::shading::texture::UvFootprint;
use crate::world::World;

/// Where an offset ray meets the tangent plane of a hit, and the surface
/// normal there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OffsetHit {
    pub position: DVec3,
    /// Unit geometric normal, on the same side as the hit's normal.
    pub normal: DVec3,
}

/// The two offset hits of a differential.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OffsetHits {
    pub x: OffsetHit,
    pub y: OffsetHit,
}

/// Where the offset rays of `differential` meet the surface at `hit`, or
/// `None` when one runs parallel to the tangent plane.
#[inline(always)]
pub fn offset_hits(world: &World, hit: &SurfaceHit, differential: &RayDifferential) -> Option<OffsetHits> {
    Some(OffsetHits {
        x: offset_hit(world, hit, differential.x_origin, differential.x_direction)?,
        y: offset_hit(world, hit, differential.y_origin, differential.y_direction)?,
    })
}

/// Where the offset ray from `origin` in `direction` meets the tangent
/// plane of `hit`, with the surface's normal continued to that point.
#[inline(always)]
fn offset_hit(world: &World, hit: &SurfaceHit, origin: DVec3, direction: DVec3) -> Option<OffsetHit> {
    let normal = hit.point.normal;
    let denominator = normal.dot(direction);
    if denominator == 0.0 {
        return None;
    }
    let t = normal.dot(hit.point.position - origin) / denominator;
    let position = origin + direction * t;
    if !position.is_finite() {
        return None;
    }
    let primitive = &world.primitives[hit.primitive];
    let own_normal = if primitive.shape.part_is_flat(hit.part) {
        normal
    } else {
        primitive
            .normal_continued_to(position, hit.part, &world.shared)
            .map_or(normal, |n| if n.dot(normal) < 0.0 { -n } else { n })
    };
    Some(OffsetHit {
        position,
        normal: own_normal,
    })
}

/// The change of the hit primitive's texture coordinates towards the two
/// offset hits.
#[inline(always)]
pub fn uv_footprint(world: &World, hit: &SurfaceHit, offsets: &OffsetHits) -> UvFootprint {
    // Helper functions rather than closures: the optimiser left the
    // closures out of line, and so out of the CPU-specific build of the
    // pixel loop (docs/performance.md).
    let primitive = &world.primitives[hit.primitive];
    let transform = world.transform_of(hit.primitive);
    let uv = match hit.mesh_uv {
        Some(uv) => uv,
        None => uv_on_part(world, primitive, hit.part, hit.object_position),
    };
    let periodic = match primitive.shape.analytic_part(hit.part) {
        Some(shape) => shape.texture_u_is_periodic(),
        None => false,
    };
    UvFootprint {
        along_x: uv_difference(
            world,
            primitive,
            hit.part,
            transform,
            offsets.x.position,
            uv,
            periodic,
        ),
        along_y: uv_difference(
            world,
            primitive,
            hit.part,
            transform,
            offsets.y.position,
            uv,
            periodic,
        ),
    }
}

/// Texture coordinates of an object-space point on (the plane of) `part`
/// of `primitive`.
#[inline(always)]
fn uv_on_part(world: &World, primitive: &Primitive, part: u32, object_point: DVec3) -> DVec2 {
    match primitive.shape {
        PrimitiveShape::Mesh(mesh) => world.shared.meshes[mesh as usize].uv_at(part, object_point),
        _ => primitive.shape.texture_coordinates(part, object_point),
    }
}

/// The change of texture coordinates from `uv` to those at the
/// world-space `position` on `part` of `primitive` (with the whole turns
/// taken out where `u` is periodic).
#[inline(always)]
fn uv_difference(
    world: &World,
    primitive: &Primitive,
    part: u32,
    transform: Option<&Transform>,
    position: DVec3,
    uv: DVec2,
    periodic: bool,
) -> DVec2 {
    let object_point = match transform {
        Some(transform) => transform.point_to_object(position),
        None => position,
    };
    let mut difference = uv_on_part(world, primitive, part, object_point) - uv;
    if periodic {
        difference.x -= difference.x.round();
    }
    difference
}

/// The normal of `offset` on the side `facing` (the main ray's facing
/// normal) is on.
fn facing(offset: &OffsetHit, facing: DVec3) -> DVec3 {
    if offset.normal.dot(facing) < 0.0 {
        -offset.normal
    } else {
        offset.normal
    }
}

/// The differential of the mirror-reflected ray.
#[inline(always)]
pub fn reflected(incoming: &RayDifferential, offsets: &OffsetHits, facing_normal: DVec3) -> RayDifferential {
    RayDifferential {
        x_origin: offsets.x.position,
        x_direction: reflect(incoming.x_direction, facing(&offsets.x, facing_normal)),
        y_origin: offsets.y.position,
        y_direction: reflect(incoming.y_direction, facing(&offsets.y, facing_normal)),
    }
}

/// The differential of the refracted ray for the index ratio `eta_ratio`,
/// or `None` when an offset ray is totally reflected.
#[inline(always)]
pub fn refracted(
    incoming: &RayDifferential,
    offsets: &OffsetHits,
    facing_normal: DVec3,
    eta_ratio: f64,
) -> Option<RayDifferential> {
    let bend = |direction: DVec3, offset: &OffsetHit| {
        // Near a silhouette an offset ray meets the surface where it faces
        // away from that ray; the hit's own normal stands in there.
        let own = facing(offset, facing_normal);
        let normal = if -direction.dot(own) > 0.0 {
            own
        } else {
            facing_normal
        };
        let cos_incident = (-direction.dot(normal)).clamp(0.0, 1.0);
        let cos_refracted = refracted_cosine(cos_incident, eta_ratio)?;
        Some((direction * eta_ratio + normal * (eta_ratio * cos_incident - cos_refracted)).normalize())
    };
    Some(RayDifferential {
        x_origin: offsets.x.position,
        x_direction: bend(incoming.x_direction, &offsets.x)?,
        y_origin: offsets.y.position,
        y_direction: bend(incoming.y_direction, &offsets.y)?,
    })
}

/// The differential of a ray that passes straight on (a false interface or
/// a thin sheet).
pub fn passed_through(incoming: &RayDifferential, offsets: &OffsetHits) -> RayDifferential {
    RayDifferential {
        x_origin: offsets.x.position,
        y_origin: offsets.y.position,
        ..*incoming
    }
}
