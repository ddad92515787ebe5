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

use glam::DVec3;

use crate::accel::{PrimitiveShape, SurfaceHit};
use crate::geometry::ray::RayDifferential;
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
    let primitive = &world.primitives[hit.primitive];
    let transform = world.transform_of(hit.primitive);
    let to_object = |p: DVec3| match transform {
        Some(transform) => transform.point_to_object(p),
        None => p,
    };
    // Texture coordinates of an object-space point on (the plane of) the
    // part that was hit.
    let uv_at = |p: DVec3| match primitive.shape {
        PrimitiveShape::Mesh(mesh) => world.shared.meshes[mesh as usize].uv_at(hit.part, p),
        _ => primitive.shape.texture_coordinates(hit.part, p),
    };
    let uv = hit.mesh_uv.unwrap_or_else(|| uv_at(hit.object_position));
    let periodic = primitive
        .shape
        .analytic_part(hit.part)
        .is_some_and(|shape| shape.texture_u_is_periodic());
    let difference = |p: DVec3| {
        let mut d = uv_at(to_object(p)) - uv;
        if periodic {
            d.x -= d.x.round();
        }
        d
    };
    UvFootprint {
        along_x: difference(offsets.x.position),
        along_y: difference(offsets.y.position),
    }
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
