//! The linear scan: every ray tests every primitive.
//!
//! It is the reference the BVH is checked against, and the fastest choice
//! for scenes of a handful of primitives. For speed the primitives are kept
//! in three lists by kind, each scanned by its own loop: spheres placed in
//! world space, planes placed in world space (the two tests a room of
//! spheres spends its time in, inlined into loops over packed arrays with
//! no dispatch), and every other primitive behind the general test.
//! Transformed primitives in that last list are first tested against a
//! bounding sphere, so most rays skip the transform.
//!
//! Camera rays, which all leave the eye, can be tested four at a time
//! ([`LinearScan::intersect_from_one_origin`]): each sphere's and plane's
//! origin terms once for the four, the rest in AVX2 lanes. A shadow ray
//! goes the other way round where the scan has more than four spheres and
//! planes: one ray against four of them per lane operation
//! ([`LinearScan::occluded`]). A soft shadow's rays, which share an
//! origin, go the camera's way again: four rays of its bundle against
//! each primitive the bundle kept ([`LinearScan::occluded_in_bundle_avx2`]).
//!
//! The lists change the order of the tests, never the answer: of equal
//! nearest hits the primitive first in the world's order wins, as if every
//! primitive were tested in order (the same rule the BVH follows).

use glam::DVec3;

use super::SharedGeometry;
use super::primitive::{Primitive, PrimitiveShape, SURFACE_PART};
use crate::geometry::bounds::{BoundingSphere, SegmentsAgainstPlane, segments_towards_ball_against_plane};
use crate::geometry::lanes::{LANES, RaysFromOneOrigin, VectorLanes};
use crate::geometry::ray::Ray;
use crate::geometry::shapes::{
    Shape, Sphere, SphereOriginTerms, plane_hit_parameter, plane_hit_parameter_with, plane_origin_term,
};

/// A world-space plane as the scan tests it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ScannedPlane {
    point: DVec3,
    normal: DVec3,
    /// The primitive's index in the world.
    index: u32,
}

/// A world-space sphere as the scan tests it.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ScannedSphere {
    sphere: Sphere,
    index: u32,
}

/// Any other primitive, with a world-space bounding sphere when it is
/// transformed and bounded.
#[derive(Clone, Copy, Debug, PartialEq)]
struct ScannedPrimitive {
    bound: Option<BoundingSphere>,
    /// A world-space bounding sphere whenever the primitive is bounded
    /// (transformed or not), for culling shadow bundles.
    cull_bound: Option<BoundingSphere>,
    index: u32,
}

impl ScannedPrimitive {
    /// Whether the primitive's bound (if it has one) shows the ray misses.
    #[inline(always)]
    fn bound_rejects(&self, ray: &Ray) -> bool {
        self.bound.is_some_and(|bound| !bound.may_hit(ray))
    }
}

/// The scan's own data: the primitives sorted into lists by kind, each in
/// the world's order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinearScan {
    spheres: Vec<ScannedSphere>,
    /// Per entry of `spheres`, a bound with margin for culling shadow
    /// bundles (apart, so that the nearest-hit loop reads only spheres).
    sphere_cull_bounds: Vec<BoundingSphere>,
    planes: Vec<ScannedPlane>,
    others: Vec<ScannedPrimitive>,
    /// `spheres`, four to an entry, for one ray against four spheres.
    sphere_quads: Vec<SphereQuad>,
    /// `planes`, four to an entry.
    plane_quads: Vec<PlaneQuad>,
    /// Whether a camera packet's test pays: every entry of `others` is a
    /// capped hyperboloid (which has a test in lanes).
    others_side_by_side: bool,
}

/// Four spheres of the sphere list side by side, one per lane (a last
/// quad may have fewer: `lanes` marks those present).
#[derive(Clone, Copy, Debug, PartialEq)]
struct SphereQuad {
    center_x: [f64; LANES],
    center_y: [f64; LANES],
    center_z: [f64; LANES],
    /// `radius * radius`, as the scalar test computes it.
    radius_squared: [f64; LANES],
    /// The quad's spheres, lane `i` in bit `i`.
    lanes: u32,
    /// The position of lane 0's sphere in the sphere list.
    first: usize,
}

/// Four planes of the plane list side by side (see [`SphereQuad`]).
#[derive(Clone, Copy, Debug, PartialEq)]
struct PlaneQuad {
    point_x: [f64; LANES],
    point_y: [f64; LANES],
    point_z: [f64; LANES],
    normal_x: [f64; LANES],
    normal_y: [f64; LANES],
    normal_z: [f64; LANES],
    lanes: u32,
}

impl SphereQuad {
    fn of(spheres: &[ScannedSphere], first: usize) -> SphereQuad {
        let mut quad = SphereQuad {
            center_x: [0.0; LANES],
            center_y: [0.0; LANES],
            center_z: [0.0; LANES],
            radius_squared: [0.0; LANES],
            lanes: 0,
            first,
        };
        for (lane, scanned) in spheres.iter().enumerate() {
            let sphere = &scanned.sphere;
            quad.center_x[lane] = sphere.center.x;
            quad.center_y[lane] = sphere.center.y;
            quad.center_z[lane] = sphere.center.z;
            quad.radius_squared[lane] = sphere.radius * sphere.radius;
            quad.lanes |= 1 << lane;
        }
        quad
    }
}

impl PlaneQuad {
    fn of(planes: &[ScannedPlane]) -> PlaneQuad {
        let mut quad = PlaneQuad {
            point_x: [0.0; LANES],
            point_y: [0.0; LANES],
            point_z: [0.0; LANES],
            normal_x: [0.0; LANES],
            normal_y: [0.0; LANES],
            normal_z: [0.0; LANES],
            lanes: 0,
        };
        for (lane, plane) in planes.iter().enumerate() {
            quad.point_x[lane] = plane.point.x;
            quad.point_y[lane] = plane.point.y;
            quad.point_z[lane] = plane.point.z;
            quad.normal_x[lane] = plane.normal.x;
            quad.normal_y[lane] = plane.normal.y;
            quad.normal_z[lane] = plane.normal.z;
            quad.lanes |= 1 << lane;
        }
        quad
    }
}

/// What the scan knows about a bundle of shadow rays: rays that all leave
/// one origin for targets within a ball (the 10 to 500 rays of one soft
/// shadow, aimed at points of the light's disc). Prepared once for the
/// bundle, it keeps only the primitives some ray of it may meet (a plane
/// that no segment from the origin to the ball crosses, a sphere that keeps
/// clear of the capsule around those segments, is left out), with the
/// origin's part of each sphere and plane test done; a plane that every
/// segment crosses answers every ray at once. The answers are those of the
/// full scan. Reused from bundle to bundle, so preparing allocates nothing
/// once warm.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShadowBundle {
    origin: DVec3,
    /// Whether the bundle is prepared for `origin` (false before the first
    /// preparation, and for accelerators other than the scan).
    prepared: bool,
    /// A plane that every ray of the bundle crosses.
    always_blocked: bool,
    /// The spheres some ray may meet, with their origin terms.
    spheres: Vec<(Sphere, SphereOriginTerms)>,
    /// The planes some ray may cross: normal and origin term.
    planes: Vec<(DVec3, f64)>,
    /// Positions in the scan's `others` list some ray may meet.
    others: Vec<u32>,
}

impl ShadowBundle {
    /// Whether the bundle was prepared for rays from `origin`.
    #[inline]
    pub fn prepared_for(&self, origin: DVec3) -> bool {
        self.prepared && self.origin == origin
    }

    /// Marks the bundle as prepared for no origin.
    pub fn clear(&mut self) {
        self.prepared = false;
    }

    /// Whether the bundle was prepared for `origin` and found that no ray
    /// of it can meet anything: every ray is answered "not occluded"
    /// without a test.
    #[inline]
    pub fn meets_nothing_from(&self, origin: DVec3) -> bool {
        self.prepared_for(origin) && !self.always_blocked && self.candidate_count() == 0
    }

    /// How many primitives the bundle's rays are tested against.
    pub fn candidate_count(&self) -> usize {
        self.spheres.len() + self.planes.len() + self.others.len()
    }
}

/// The nearest hit so far, `(t, part, primitive)`.
type Nearest = Option<(f64, u32, u32)>;

/// How many rays [`LinearScan::intersect_from_one_origin`] tests side by
/// side.
pub const PACKET_RAYS: usize = LANES;

/// Keeps `(t, part, index)` when it is nearer than `nearest`, or as near
/// and first in the world's order.
#[inline(always)]
fn keep_nearer(nearest: &mut Nearest, t: f64, part: u32, index: u32) {
    let nearer = match *nearest {
        None => true,
        Some((best_t, _, best_index)) => t < best_t || (t == best_t && index < best_index),
    };
    if nearer {
        *nearest = Some((t, part, index));
    }
}

/// The precise test of `scanned` for each lane of a camera packet that
/// `missed` leaves open (on the numbers the lanes computed), each hit
/// kept as the lane's nearest and limit. Out of line, so that the lanes'
/// loop keeps its registers.
#[inline(never)]
fn keep_precise_sphere_hits(
    scanned: &ScannedSphere,
    terms: SphereOriginTerms,
    a_per_lane: &[f64; PACKET_RAYS],
    h_per_lane: &[f64; PACKET_RAYS],
    missed: u32,
    limited: &mut [Ray; PACKET_RAYS],
    nearest: &mut [Nearest; PACKET_RAYS],
) {
    for lane in 0..PACKET_RAYS {
        if missed & (1 << lane) != 0 {
            continue;
        }
        let hit = scanned.sphere.precise_hit_distance(
            terms.f,
            terms.c,
            a_per_lane[lane],
            h_per_lane[lane],
            &limited[lane],
        );
        if let Some(t) = hit {
            limited[lane].t_max = t;
            nearest[lane] = Some((t, SURFACE_PART, scanned.index));
        }
    }
}

/// The planes' part of [`LinearScan::intersect_from_one_origin_avx2`]:
/// each lane's nearest hit so far (`best_t`, infinite for none, and its
/// primitive `best_index`) and its limit `t_max` updated by every plane
/// of `planes`, by `keep_nearer`'s and `limited_to`'s rules as selects.
/// (A function of its own, so that its two uses, with and without a
/// general list after it, each get their own registers.)
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn keep_nearer_plane_hits_side_by_side(
    planes: &[ScannedPlane],
    origin: DVec3,
    directions: &VectorLanes<crate::geometry::lanes::avx::F64x4Avx>,
    best_t: &mut crate::geometry::lanes::avx::F64x4Avx,
    best_index: &mut crate::geometry::lanes::avx::F64x4Avx,
    t_max: &mut crate::geometry::lanes::avx::F64x4Avx,
) {
    use crate::geometry::lanes::Lane;
    use crate::geometry::lanes::avx::F64x4Avx;
    let dx = directions.x;
    let zero = dx.constant(0.0);
    let (mut best_t_lanes, mut best_index_lanes, mut t_max_lanes) = (*best_t, *best_index, *t_max);
    for plane in planes {
        let denominator = directions.dot(plane.normal);
        let t = dx.constant(plane_origin_term(origin, plane.point, plane.normal)) / denominator;
        // `plane_hit_parameter_with`'s rule, a parameter within
        // (0, t_max). (Its "no hit parallel to the plane" needs no
        // lane test: there the quotient is infinite or NaN, which
        // the range rejects.)
        let accepted = F64x4Avx::both(t.greater_than(zero), t_max_lanes.greater_than(t));
        let index = dx.constant(f64::from(plane.index));
        let nearer = nearer_side_by_side(accepted, t, index, best_t_lanes, best_index_lanes);
        best_t_lanes = F64x4Avx::select(nearer, t, best_t_lanes);
        best_index_lanes = F64x4Avx::select(nearer, index, best_index_lanes);
        t_max_lanes = F64x4Avx::select(accepted, t.next_up_of_positive_finite(), t_max_lanes);
    }
    (*best_t, *best_index, *t_max) = (best_t_lanes, best_index_lanes, t_max_lanes);
}

/// Per lane, whether a hit at `t` on primitive `index` (where `hit`)
/// replaces the nearest so far (`best_t` on `best_index`):
/// [`keep_nearer`]'s rule side by side, nearer, or as near and first in
/// the world's order.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn nearer_side_by_side(
    hit: crate::geometry::lanes::avx::MaskAvx,
    t: crate::geometry::lanes::avx::F64x4Avx,
    index: crate::geometry::lanes::avx::F64x4Avx,
    best_t: crate::geometry::lanes::avx::F64x4Avx,
    best_index: crate::geometry::lanes::avx::F64x4Avx,
) -> crate::geometry::lanes::avx::MaskAvx {
    use crate::geometry::lanes::Lane;
    use crate::geometry::lanes::avx::F64x4Avx;
    let tied_and_first = F64x4Avx::both(t.equal(best_t), best_index.greater_than(index));
    F64x4Avx::both(hit, best_t.greater_than(t).or(tied_and_first))
}

/// Each lane's nearest hit of a camera packet (`best_t`, infinite for
/// none; its primitive and, where the scan has a general list, its part,
/// as numbers) written to `nearest`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn write_packet_nearest(
    nearest: &mut [Nearest; PACKET_RAYS],
    best_t: crate::geometry::lanes::avx::F64x4Avx,
    best_index: crate::geometry::lanes::avx::F64x4Avx,
    best_part: Option<crate::geometry::lanes::avx::F64x4Avx>,
) {
    let (best_t, best_index) = (best_t.to_array(), best_index.to_array());
    let best_part = best_part.map_or([f64::from(SURFACE_PART); PACKET_RAYS], |part| part.to_array());
    for lane in 0..PACKET_RAYS {
        // Every hit is nearer than an (at most infinite) limit.
        if best_t[lane] != f64::INFINITY {
            nearest[lane] = Some((best_t[lane], best_part[lane] as u32, best_index[lane] as u32));
        }
    }
}

/// The ray limited to hits no farther than `nearest` (just above its `t`,
/// so that an equal hit is seen and the tie decided by order).
#[inline(always)]
fn limited_to(ray: &Ray, nearest: Nearest) -> Ray {
    Ray {
        t_max: limited_t_max(ray.t_max, nearest),
        ..*ray
    }
}

/// The far limit of [`limited_to`]'s ray, for a ray whose limit is `t_max`.
#[inline(always)]
fn limited_t_max(t_max: f64, nearest: Nearest) -> f64 {
    match nearest {
        Some((t, _, _)) => t.next_up(),
        None => t_max,
    }
}

impl LinearScan {
    pub fn build(primitives: &[Primitive], shared: &SharedGeometry) -> LinearScan {
        let mut scan = LinearScan::default();
        for (index, primitive) in primitives.iter().enumerate() {
            let index = u32::try_from(index).expect("fewer than 2^32 primitives");
            match (primitive.transform, &primitive.shape) {
                (None, PrimitiveShape::Single(Shape::Sphere(sphere))) => {
                    scan.spheres.push(ScannedSphere {
                        sphere: *sphere,
                        index,
                    });
                    scan.sphere_cull_bounds
                        .push(BoundingSphere::with_margin(sphere.center, sphere.radius));
                }
                (None, PrimitiveShape::Single(Shape::Plane(plane))) => scan.planes.push(ScannedPlane {
                    point: plane.point,
                    normal: plane.normal,
                    index,
                }),
                _ => {
                    let bound = primitive.bounding_sphere(shared);
                    let cull_bound = bound.or_else(|| {
                        let (center, radius) = primitive.shape.bounding_sphere(shared)?;
                        Some(BoundingSphere::with_margin(center, radius))
                    });
                    scan.others.push(ScannedPrimitive {
                        bound,
                        cull_bound,
                        index,
                    });
                }
            }
        }
        scan.others_side_by_side = scan.others.iter().all(|other| {
            matches!(
                primitives[other.index as usize].shape,
                PrimitiveShape::CappedHyperboloid(_)
            )
        });
        if !scan.occlusion_in_lanes_pays() {
            // A scan whose shadow rays never take the lanes holds no quads.
            return scan;
        }
        scan.sphere_quads = (0..scan.spheres.len())
            .step_by(LANES)
            .map(|first| {
                SphereQuad::of(
                    &scan.spheres[first..(first + LANES).min(scan.spheres.len())],
                    first,
                )
            })
            .collect();
        scan.plane_quads = scan.planes.chunks(LANES).map(PlaneQuad::of).collect();
        scan
    }

    /// Bytes held by the lists.
    pub fn memory_bytes(&self) -> usize {
        self.spheres.len() * (std::mem::size_of::<ScannedSphere>() + std::mem::size_of::<BoundingSphere>())
            + self.planes.len() * std::mem::size_of::<ScannedPlane>()
            + self.others.len() * std::mem::size_of::<ScannedPrimitive>()
            + self.sphere_quads.len() * std::mem::size_of::<SphereQuad>()
            + self.plane_quads.len() * std::mem::size_of::<PlaneQuad>()
    }

    /// The general test of one primitive of the `others` list.
    #[inline(always)]
    fn other_hit(
        other: &ScannedPrimitive,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
    ) -> Option<(f64, u32)> {
        if other.bound_rejects(ray) {
            return None;
        }
        primitives[other.index as usize].nearest_hit(ray, shared)
    }

    /// Whether one primitive of the `others` list lies along the ray
    /// within `(0, ray.t_max)` (any of its parts will do).
    #[inline(always)]
    fn other_blocks(
        other: &ScannedPrimitive,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
    ) -> bool {
        if other.bound_rejects(ray) {
            return false;
        }
        primitives[other.index as usize].hit_by(ray, shared)
    }

    /// The nearest `(t, part, primitive)` along `ray` within
    /// `(0, ray.t_max)`; of equal hits the first primitive wins.
    #[inline(always)]
    pub fn intersect(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
    ) -> Option<(f64, u32, u32)> {
        let mut nearest: Nearest = None;
        // Each list is in the world's order, so inside one list a strictly
        // nearer hit is the only one to keep; ties across lists go by index.
        let mut limited = *ray;
        for scanned in &self.spheres {
            if let Some(t) = scanned.sphere.nearest_hit_distance(&limited) {
                limited.t_max = t;
                nearest = Some((t, SURFACE_PART, scanned.index));
            }
        }
        let mut limited = limited_to(ray, nearest);
        for plane in &self.planes {
            if let Some(t) = plane_hit_parameter(&limited, plane.point, plane.normal) {
                keep_nearer(&mut nearest, t, SURFACE_PART, plane.index);
                limited.t_max = t.next_up();
            }
        }
        self.keep_nearest_of_others(primitives, shared, ray, &mut nearest);
        nearest
    }

    /// The last part of [`LinearScan::intersect`]: `nearest` (the nearest
    /// sphere or plane hit along `ray`) replaced by a hit on a primitive of
    /// the `others` list that is nearer, or as near and first in the
    /// world's order.
    #[inline(always)]
    fn keep_nearest_of_others(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
        nearest: &mut Nearest,
    ) {
        if self.others.is_empty() {
            return;
        }
        let mut limited = limited_to(ray, *nearest);
        for other in &self.others {
            if let Some((t, part)) = Self::other_hit(other, primitives, shared, &limited) {
                keep_nearer(nearest, t, part, other.index);
                limited.t_max = t.next_up();
            }
        }
    }

    /// Whether [`LinearScan::intersect_from_one_origin`] pays: the scan
    /// holds world-space spheres and planes and capped hyperboloids, which
    /// all have tests in lanes. (It answers right for any scan, but other
    /// primitives of the `others` list, taken one lane at a time there,
    /// ran slower than inlined in the tracer: docs/performance.md.)
    #[inline(always)]
    pub fn intersects_side_by_side(&self) -> bool {
        self.others_side_by_side
    }

    /// [`LinearScan::intersect`] of [`PACKET_RAYS`] rays that leave one
    /// origin (a pinhole camera's rays), written to `nearest`: the same
    /// answers, bit for bit.
    /// Where the CPU has AVX2, the four rays go through the sphere and
    /// plane lists, and the capped hyperboloids of the general list, side
    /// by side in vector lanes (the origin's part of each test done once
    /// for all four); elsewhere one after another.
    #[inline(always)]
    pub fn intersect_from_one_origin(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        rays: &[Ray; PACKET_RAYS],
        nearest: &mut [Nearest; PACKET_RAYS],
    ) {
        debug_assert!(rays.iter().all(|ray| ray.origin == rays[0].origin));
        #[cfg(target_arch = "x86_64")]
        if crate::cpu_features::has_avx2_and_fma() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { self.intersect_from_one_origin_avx2(primitives, shared, rays, nearest) };
        }
        for lane in 0..PACKET_RAYS {
            nearest[lane] = self.intersect(primitives, shared, &rays[lane]);
        }
    }

    /// [`LinearScan::intersect_from_one_origin`] in AVX2 registers, a
    /// function of its own (not inlined into the pixel loop, whose code
    /// the optimiser arranges worse with more in it: docs/performance.md).
    ///
    /// Each sphere's and plane's origin terms are computed once, as the
    /// scalar test computes them. The lanes then compute what depends on
    /// the directions with the scalar test's operations, in its order:
    /// for spheres `a = d.d`, `h = f.d` and the two checks that answer
    /// "miss" without a division (a lane they clear goes on to the
    /// precise test, run per lane on the same numbers); for planes the
    /// denominator `n.d` and the parameter. Each lane then keeps its
    /// nearest hit by the scalar scan's rules (strictly nearer within a
    /// list, ties across lists to the first primitive), so every lane
    /// ends with the scalar scan's answer for its ray. A capped
    /// hyperboloid's bound is tested per lane; the lanes it leaves open
    /// are mapped into object space together (the origin once) and meet
    /// the surface and the caps in lanes, except where the surface's
    /// quadratic leaves its main path (see
    /// [`crate::geometry::shapes::HyperboloidSurface::nearest_hits_side_by_side`]):
    /// those lanes take the scalar test.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline(never)]
    unsafe fn intersect_from_one_origin_avx2(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        rays: &[Ray; PACKET_RAYS],
        nearest: &mut [Nearest; PACKET_RAYS],
    ) {
        use crate::geometry::lanes::Lane;
        use crate::geometry::lanes::avx::F64x4Avx;
        const EVERY_LANE: u32 = (1 << PACKET_RAYS) - 1;
        let origin = rays[0].origin;
        // SAFETY: the function runs only where the CPU has AVX2 and FMA.
        let (dx, dy, dz) = unsafe {
            (
                F64x4Avx::load(std::array::from_fn(|lane| rays[lane].direction.x)),
                F64x4Avx::load(std::array::from_fn(|lane| rays[lane].direction.y)),
                F64x4Avx::load(std::array::from_fn(|lane| rays[lane].direction.z)),
            )
        };
        let zero = dx.constant(0.0);
        // `d.length_squared()` and `v.dot(d)` as glam computes them.
        let directions = VectorLanes { x: dx, y: dy, z: dz };
        let a = dx * dx + dy * dy + dz * dz;
        let a_per_lane = a.to_array();
        *nearest = [None; PACKET_RAYS];
        if !self.spheres.is_empty() {
            // The rays limited by each lane's nearest sphere so far, for
            // the precise test (a copy that a scan without spheres, which
            // never reads it, does not make).
            let mut limited = *rays;
            for scanned in &self.spheres {
                let sphere = &scanned.sphere;
                let terms = sphere.origin_terms(origin);
                let h = directions.dot(terms.f);
                // The scalar test's two early "miss" answers: from outside
                // and moving away, and the wide-miss check.
                let mut missed = sphere.line_passes_wide(terms.f_squared, a, h).bits();
                if terms.c > 0.0 {
                    missed |= h.greater_than(zero).bits();
                }
                if missed == EVERY_LANE {
                    continue;
                }
                keep_precise_sphere_hits(
                    scanned,
                    terms,
                    &a_per_lane,
                    &h.to_array(),
                    missed,
                    &mut limited,
                    nearest,
                );
            }
        }
        if self.planes.is_empty() && self.others.is_empty() {
            return;
        }
        // From here each lane's nearest hit (its t, primitive and part as
        // numbers, t infinite for none) and its limit stay in the lanes,
        // kept by `keep_nearer`'s and `limited_to`'s rules as selects, and
        // are written to `nearest` once at the end.
        let infinity = dx.constant(f64::INFINITY);
        // SAFETY: the function runs only where the CPU has AVX2 and FMA.
        let (mut best_t, mut best_index, mut t_max) = unsafe {
            if self.spheres.is_empty() {
                (
                    infinity,
                    infinity,
                    F64x4Avx::load(std::array::from_fn(|lane| rays[lane].t_max)),
                )
            } else {
                let mut best_t = [f64::INFINITY; PACKET_RAYS];
                let mut best_index = [f64::INFINITY; PACKET_RAYS];
                let mut t_max = [0.0; PACKET_RAYS];
                for lane in 0..PACKET_RAYS {
                    if let Some((t, _, index)) = nearest[lane] {
                        (best_t[lane], best_index[lane]) = (t, f64::from(index));
                    }
                    t_max[lane] = limited_t_max(rays[lane].t_max, nearest[lane]);
                }
                (
                    F64x4Avx::load(best_t),
                    F64x4Avx::load(best_index),
                    F64x4Avx::load(t_max),
                )
            }
        };
        keep_nearer_plane_hits_side_by_side(
            &self.planes,
            origin,
            &directions,
            &mut best_t,
            &mut best_index,
            &mut t_max,
        );
        if self.others.is_empty() {
            // Every part is the surface.
            write_packet_nearest(nearest, best_t, best_index, None);
            return;
        }
        // Spheres and planes have one part.
        let mut best_part = dx.constant(f64::from(SURFACE_PART));
        // The general list: capped hyperboloids in the lanes, anything
        // else one ray at a time (rendering asks for packets only where
        // every entry is a capped hyperboloid: `intersects_side_by_side`).
        for other in &self.others {
            let primitive = &primitives[other.index as usize];
            // Each lane limited by its nearest hit so far (`t_max`), as
            // `keep_nearest_of_others` limits it; the lanes the bound
            // leaves open go on to the exact test.
            let packet = RaysFromOneOrigin {
                origin,
                directions,
                t_max,
            };
            let mut open = match other.bound {
                Some(bound) => bound.may_hit_side_by_side(&packet, a).bits(),
                None => EVERY_LANE,
            };
            if open == 0 {
                continue;
            }
            let index = dx.constant(f64::from(other.index));
            if let PrimitiveShape::CappedHyperboloid(capped) = &primitive.shape {
                let in_object_space = match primitive.transform(shared) {
                    Some(transform) => RaysFromOneOrigin {
                        origin: transform.point_to_object(origin),
                        directions: transform.vector_lanes_to_object(&directions),
                        t_max,
                    },
                    None => packet,
                };
                let (t, part, rerun) = capped.nearest_hits_side_by_side(&in_object_space);
                // A hit is within the limit, so no farther than the
                // nearest so far: it is kept where it is nearer, or as
                // near and first in the world's order.
                let solved_hit = F64x4Avx::both(F64x4Avx::not(rerun), infinity.greater_than(t));
                let nearer = nearer_side_by_side(solved_hit, t, index, best_t, best_index);
                best_t = F64x4Avx::select(nearer, t, best_t);
                best_index = F64x4Avx::select(nearer, index, best_index);
                best_part = F64x4Avx::select(nearer, part, best_part);
                open &= rerun.bits();
            }
            if open != 0 {
                let (mut t_lanes, mut index_lanes, mut part_lanes) =
                    (best_t.to_array(), best_index.to_array(), best_part.to_array());
                let t_max_lanes = t_max.to_array();
                for lane in 0..PACKET_RAYS {
                    if open & (1 << lane) == 0 {
                        continue;
                    }
                    let limited = Ray {
                        t_max: t_max_lanes[lane],
                        ..rays[lane]
                    };
                    if let Some((t, part)) = primitive.nearest_hit(&limited, shared) {
                        let mut lane_nearest = if t_lanes[lane] == f64::INFINITY {
                            None
                        } else {
                            Some((t_lanes[lane], part_lanes[lane] as u32, index_lanes[lane] as u32))
                        };
                        keep_nearer(&mut lane_nearest, t, part, other.index);
                        if let Some((t, part, index)) = lane_nearest {
                            (t_lanes[lane], index_lanes[lane], part_lanes[lane]) =
                                (t, f64::from(index), f64::from(part));
                        }
                    }
                }
                // SAFETY: the function runs only where the CPU has AVX2 and FMA.
                unsafe {
                    (best_t, best_index, best_part) = (
                        F64x4Avx::load(t_lanes),
                        F64x4Avx::load(index_lanes),
                        F64x4Avx::load(part_lanes),
                    );
                }
            }
            // The limit `limited_to` gives: just above the nearest hit.
            t_max = F64x4Avx::select(
                infinity.greater_than(best_t),
                best_t.next_up_of_positive_finite(),
                t_max,
            );
        }
        write_packet_nearest(nearest, best_t, best_index, Some(best_part));
    }

    /// Prepares `bundle` for shadow rays from `origin` to targets within
    /// `target_radius` of `target_center`.
    #[inline(always)]
    pub fn prepare_shadow_bundle(
        &self,
        origin: DVec3,
        target_center: DVec3,
        target_radius: f64,
        bundle: &mut ShadowBundle,
    ) {
        bundle.origin = origin;
        bundle.prepared = true;
        bundle.always_blocked = false;
        bundle.spheres.clear();
        bundle.planes.clear();
        bundle.others.clear();
        for plane in &self.planes {
            match segments_towards_ball_against_plane(
                origin,
                target_center,
                target_radius,
                plane.point,
                plane.normal,
            ) {
                SegmentsAgainstPlane::NeverCross => {}
                SegmentsAgainstPlane::AlwaysCross => {
                    bundle.always_blocked = true;
                    return;
                }
                SegmentsAgainstPlane::Undecided => bundle
                    .planes
                    .push((plane.normal, plane_origin_term(origin, plane.point, plane.normal))),
            }
        }
        for (scanned, bound) in self.spheres.iter().zip(&self.sphere_cull_bounds) {
            if bound.may_meet_segments_towards_ball(origin, target_center, target_radius) {
                bundle
                    .spheres
                    .push((scanned.sphere, scanned.sphere.origin_terms(origin)));
            }
        }
        for (position, other) in self.others.iter().enumerate() {
            let may_meet = other.cull_bound.is_none_or(|bound| {
                bound.may_meet_segments_towards_ball(origin, target_center, target_radius)
            });
            if may_meet {
                bundle.others.push(position as u32);
            }
        }
    }

    /// [`LinearScan::occluded`] for a ray of the bundle (from its origin to
    /// a target within its ball): the same answer, testing only the
    /// bundle's primitives.
    #[inline(always)]
    pub fn occluded_in_bundle(
        &self,
        bundle: &ShadowBundle,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
    ) -> bool {
        debug_assert!(bundle.prepared_for(ray.origin));
        // Plain loops rather than `Iterator::any`, which the optimiser
        // left out of line (and so out of the CPU-specific build).
        if bundle.always_blocked {
            return true;
        }
        for (sphere, terms) in &bundle.spheres {
            if sphere.nearest_hit_distance_with(*terms, ray).is_some() {
                return true;
            }
        }
        for &(normal, term) in &bundle.planes {
            if plane_hit_parameter_with(term, normal, ray).is_some() {
                return true;
            }
        }
        for &position in &bundle.others {
            if Self::other_blocks(&self.others[position as usize], primitives, shared, ray) {
                return true;
            }
        }
        false
    }

    /// Whether anything lies along `ray` within `(0, ray.t_max)`. Where
    /// the CPU has AVX2, the ray meets four spheres, then four planes, at
    /// a time (`LinearScan::occluded_avx2`); the answer is the same.
    #[inline(always)]
    pub fn occluded(&self, primitives: &[Primitive], shared: &SharedGeometry, ray: &Ray) -> bool {
        self.occluded_leaving(primitives, shared, ray, None)
    }

    /// [`LinearScan::occluded`] for a shadow ray that leaves the surface
    /// of primitive `leaving` (when `Some`) from its offset origin, towards
    /// a target on that side: the same answer, without the test of that
    /// primitive where it is a plane. A ray from the side of a plane the
    /// origin was pushed to, aimed at a point on the same side, cannot
    /// cross it: its origin term has the sign of the side by more than the
    /// error bound, its denominator the other sign or zero (a miss), and
    /// where a grazing direction rounds the denominator's sign over, the
    /// light sits at the horizon, where its term is zero seen or not.
    /// (`leaving_a_plane_skips_only_what_the_full_scan_answers_as_a_miss`
    /// checks it.) Most shading points of a scene with a floor lie on it.
    #[inline(always)]
    pub fn occluded_leaving(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
        leaving: Option<u32>,
    ) -> bool {
        #[cfg(target_arch = "x86_64")]
        if self.occlusion_in_lanes_pays() && crate::cpu_features::has_avx2_and_fma() {
            // SAFETY: the CPU has AVX2 and FMA. (A quad's four planes
            // cost one test whichever lanes count, so all are tested.)
            return unsafe { self.occluded_avx2(primitives, shared, ray) };
        }
        self.occluded_one_by_one(primitives, shared, ray, leaving.unwrap_or(u32::MAX))
    }

    /// Whether [`LinearScan::occluded_avx2`] pays: more spheres and planes
    /// than one quad holds, and no general list (whose test ran slower in
    /// that function than inlined in the tracer). Measured in
    /// docs/performance.md.
    #[inline(always)]
    fn occlusion_in_lanes_pays(&self) -> bool {
        self.others.is_empty() && self.spheres.len() + self.planes.len() > LANES
    }

    /// [`LinearScan::occluded_leaving`] one primitive after another, the
    /// plane numbered `leaving` passed over (`u32::MAX`: none).
    #[inline(always)]
    fn occluded_one_by_one(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
        leaving: u32,
    ) -> bool {
        for scanned in &self.spheres {
            if scanned.sphere.nearest_hit_distance(ray).is_some() {
                return true;
            }
        }
        for plane in &self.planes {
            if plane.index != leaving && plane_hit_parameter(ray, plane.point, plane.normal).is_some() {
                return true;
            }
        }
        for other in &self.others {
            if Self::other_blocks(other, primitives, shared, ray) {
                return true;
            }
        }
        false
    }
}

impl LinearScan {
    /// [`LinearScan::occluded_in_bundle`] for four rays of the bundle at
    /// once, one per lane (from the bundle's origin to targets within its
    /// ball): the bits of the lanes among `lanes` (lane `i` in bit `i`)
    /// whose ray is occluded. Each candidate sphere's and plane's test
    /// runs in the lanes with the scalar test's operations in their order
    /// (for a sphere `a = d.d`, `h = f.d` and the two checks that answer
    /// "miss" before a division, a lane they clear going on to the precise
    /// test on the same numbers; for a plane the denominator, the quotient
    /// and its range), and the general list's tests one lane at a time. A
    /// lane is occluded when any test says so, which the order of the
    /// tests cannot change, so every lane gets the answer its ray gets
    /// from [`LinearScan::occluded_in_bundle`]. The loop stops once every
    /// asked lane is occluded. (Lanes exist only where the CPU has AVX2;
    /// inlined into a function compiled for it, as the tracer's is.)
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub fn occluded_in_bundle_avx2(
        &self,
        bundle: &ShadowBundle,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        rays: &RaysFromOneOrigin<crate::geometry::lanes::avx::F64x4Avx>,
        lanes: u32,
    ) -> u32 {
        use crate::geometry::lanes::Lane;
        use crate::geometry::lanes::avx::F64x4Avx;
        use crate::geometry::shapes::line_passes_wide_of;
        debug_assert!(bundle.prepared_for(rays.origin));
        if bundle.always_blocked || lanes == 0 {
            return lanes;
        }
        let d = &rays.directions;
        let zero = d.x.constant(0.0);
        // `d.length_squared()` per lane.
        let a = d.x * d.x + d.y * d.y + d.z * d.z;
        let mut occluded = 0u32;
        // The rays as numbers, for the tests that run one lane at a time.
        let one_by_one = LaneRays {
            origin: rays.origin,
            direction: [d.x.to_array(), d.y.to_array(), d.z.to_array()],
            t_max: rays.t_max.to_array(),
        };
        for (sphere, terms) in &bundle.spheres {
            let h = d.dot(terms.f);
            let radius_squared = zero.constant(sphere.radius * sphere.radius);
            let missed = F64x4Avx::both(zero.constant(terms.c).greater_than(zero), h.greater_than(zero))
                .or(line_passes_wide_of(
                    radius_squared,
                    zero.constant(terms.f_squared),
                    a,
                    h,
                ))
                .bits();
            let mut open = lanes & !occluded & !missed;
            if open == 0 {
                continue;
            }
            let (a, h) = (a.to_array(), h.to_array());
            while open != 0 {
                let lane = open.trailing_zeros() as usize;
                open &= open - 1;
                if sphere
                    .precise_hit_distance(terms.f, terms.c, a[lane], h[lane], &one_by_one.ray(lane))
                    .is_some()
                {
                    occluded |= 1 << lane;
                }
            }
            if occluded == lanes {
                return occluded;
            }
        }
        for &(normal, term) in &bundle.planes {
            // `plane_hit_parameter_with`: a zero denominator misses.
            let denominator = d.dot(normal);
            let t = zero.constant(term) / denominator;
            let hit = F64x4Avx::both(
                F64x4Avx::not(denominator.equal(zero)),
                F64x4Avx::both(t.greater_than(zero), rays.t_max.greater_than(t)),
            );
            occluded |= hit.bits() & lanes;
            if occluded == lanes {
                return occluded;
            }
        }
        for &position in &bundle.others {
            let mut open = lanes & !occluded;
            while open != 0 {
                let lane = open.trailing_zeros() as usize;
                open &= open - 1;
                if Self::other_blocks(
                    &self.others[position as usize],
                    primitives,
                    shared,
                    &one_by_one.ray(lane),
                ) {
                    occluded |= 1 << lane;
                }
            }
            if occluded == lanes {
                return occluded;
            }
        }
        occluded
    }

    /// [`LinearScan::occluded`] in AVX2 registers: one ray against the
    /// spheres and then the planes four at a time, the general list after
    /// them one by one. A function of its own, not inlined into the pixel
    /// loop (see [`LinearScan::intersect_from_one_origin_avx2`]).
    ///
    /// Each lane computes its primitive's scalar test with the same
    /// operations in the same order: for spheres `f = origin - center`,
    /// `f.f`, `c`, `h = f.d` and the two checks that answer "miss" before
    /// a division (a lane they clear goes on to the precise test, on the
    /// same numbers), for planes the origin term, the denominator, the
    /// quotient and its range. Each lane so answers as its primitive's
    /// scalar test does, and the ray is occluded when any does: the order
    /// of the tests cannot change that answer.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline(never)]
    unsafe fn occluded_avx2(&self, primitives: &[Primitive], shared: &SharedGeometry, ray: &Ray) -> bool {
        use crate::geometry::lanes::Lane;
        use crate::geometry::lanes::avx::F64x4Avx;
        use crate::geometry::shapes::line_passes_wide_of;
        let (origin, direction) = ray.read_field_by_field();
        // SAFETY (every `load` below): the function runs only where the
        // CPU has AVX2 and FMA.
        let zero = unsafe { F64x4Avx::load([0.0; LANES]) };
        let a_scalar = direction.length_squared();
        let a = zero.constant(a_scalar);
        let (ox, oy, oz) = (
            zero.constant(origin.x),
            zero.constant(origin.y),
            zero.constant(origin.z),
        );
        let (dx, dy, dz) = (
            zero.constant(direction.x),
            zero.constant(direction.y),
            zero.constant(direction.z),
        );
        for quad in &self.sphere_quads {
            let (fx, fy, fz) = unsafe {
                (
                    ox - F64x4Avx::load(quad.center_x),
                    oy - F64x4Avx::load(quad.center_y),
                    oz - F64x4Avx::load(quad.center_z),
                )
            };
            let radius_squared = unsafe { F64x4Avx::load(quad.radius_squared) };
            let f_squared = fx * fx + fy * fy + fz * fz;
            let c = f_squared - radius_squared;
            let h = fx * dx + fy * dy + fz * dz;
            let missed = F64x4Avx::both(c.greater_than(zero), h.greater_than(zero))
                .or(line_passes_wide_of(radius_squared, f_squared, a, h))
                .bits();
            let open = quad.lanes & !missed;
            if open == 0 {
                continue;
            }
            let terms = OpenSphereLanes {
                f: [fx.to_array(), fy.to_array(), fz.to_array()],
                c: c.to_array(),
                h: h.to_array(),
                a: a_scalar,
                open,
            };
            if self.open_sphere_lanes_hit(quad, &terms, ray) {
                return true;
            }
        }
        let t_max = zero.constant(ray.t_max);
        for quad in &self.plane_quads {
            let (nx, ny, nz) = unsafe {
                (
                    F64x4Avx::load(quad.normal_x),
                    F64x4Avx::load(quad.normal_y),
                    F64x4Avx::load(quad.normal_z),
                )
            };
            let (px, py, pz) = unsafe {
                (
                    F64x4Avx::load(quad.point_x),
                    F64x4Avx::load(quad.point_y),
                    F64x4Avx::load(quad.point_z),
                )
            };
            // `normal.dot(point - origin)` and `normal.dot(direction)`.
            let origin_term = nx * (px - ox) + ny * (py - oy) + nz * (pz - oz);
            let denominator = nx * dx + ny * dy + nz * dz;
            let t = origin_term / denominator;
            // `plane_hit_parameter_with`'s range; a zero denominator gives
            // an infinite or NaN quotient, which the range rejects as that
            // function's own check does.
            let accepted = F64x4Avx::both(t.greater_than(zero), t_max.greater_than(t)).bits();
            if accepted & quad.lanes != 0 {
                return true;
            }
        }
        for other in &self.others {
            if Self::other_blocks(other, primitives, shared, ray) {
                return true;
            }
        }
        false
    }

    /// The precise test of the lanes of `quad` that `terms.open` marks, on
    /// the numbers the lanes computed. Out of line, so that the lanes'
    /// loop keeps its registers.
    #[inline(never)]
    fn open_sphere_lanes_hit(&self, quad: &SphereQuad, terms: &OpenSphereLanes, ray: &Ray) -> bool {
        for lane in 0..LANES {
            if terms.open & (1 << lane) == 0 {
                continue;
            }
            let sphere = &self.spheres[quad.first + lane].sphere;
            let f = DVec3::new(terms.f[0][lane], terms.f[1][lane], terms.f[2][lane]);
            if sphere
                .precise_hit_distance(f, terms.c[lane], terms.a, terms.h[lane], ray)
                .is_some()
            {
                return true;
            }
        }
        false
    }
}

/// Four shadow rays with origins of their own, as numbers, lane `i` at
/// index `i` (what [`LinearScan::occluded_rays_side_by_side_avx2`] tests).
#[derive(Clone, Copy, Debug)]
pub struct ShadowRayLanes {
    pub origin: [[f64; LANES]; 3],
    pub direction: [[f64; LANES]; 3],
    pub t_max: [f64; LANES],
    /// Per lane, the primitive the ray leaves (see
    /// [`LinearScan::occluded_leaving`]).
    pub leaving: [u32; LANES],
}

impl ShadowRayLanes {
    /// The ray of lane `lane`.
    #[inline(always)]
    pub fn ray(&self, lane: usize) -> Ray {
        Ray {
            origin: DVec3::new(self.origin[0][lane], self.origin[1][lane], self.origin[2][lane]),
            direction: DVec3::new(
                self.direction[0][lane],
                self.direction[1][lane],
                self.direction[2][lane],
            ),
            t_max: self.t_max[lane],
        }
    }
}

impl LinearScan {
    /// [`LinearScan::occluded_leaving`] of the four rays of `rays` whose
    /// lanes `lanes` marks (lane `i` in bit `i`): the bits of those that
    /// are occluded. Each sphere's and plane's test runs in the lanes, one
    /// ray per lane, with the scalar test's operations in their order, and
    /// the lanes a sphere's quick checks leave open go to its precise test
    /// one by one; every other primitive is asked one ray at a time. The
    /// answers are the scalar query's: the plane a ray leaves is passed
    /// over exactly where [`LinearScan::occluded_leaving`] passes it over.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub unsafe fn occluded_rays_side_by_side_avx2(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        rays: &ShadowRayLanes,
        lanes: u32,
    ) -> u32 {
        use crate::geometry::lanes::Lane;
        use crate::geometry::lanes::avx::F64x4Avx;
        use crate::geometry::shapes::line_passes_wide_of;
        // SAFETY: the function runs only where the CPU has AVX2 and FMA.
        let (ox, oy, oz, dx, dy, dz, t_max) = unsafe {
            (
                F64x4Avx::load(rays.origin[0]),
                F64x4Avx::load(rays.origin[1]),
                F64x4Avx::load(rays.origin[2]),
                F64x4Avx::load(rays.direction[0]),
                F64x4Avx::load(rays.direction[1]),
                F64x4Avx::load(rays.direction[2]),
                F64x4Avx::load(rays.t_max),
            )
        };
        let zero = t_max.constant(0.0);
        let mut blocked = 0u32;
        if !self.spheres.is_empty() {
            // `d.length_squared()` per ray.
            let a = dx * dx + dy * dy + dz * dz;
            let a_numbers = a.to_array();
            for scanned in &self.spheres {
                let sphere = &scanned.sphere;
                let (fx, fy, fz) = (
                    ox - zero.constant(sphere.center.x),
                    oy - zero.constant(sphere.center.y),
                    oz - zero.constant(sphere.center.z),
                );
                let f_squared = fx * fx + fy * fy + fz * fz;
                let radius_squared = zero.constant(sphere.radius * sphere.radius);
                let c = f_squared - radius_squared;
                let h = fx * dx + fy * dy + fz * dz;
                let missed = F64x4Avx::both(c.greater_than(zero), h.greater_than(zero))
                    .or(line_passes_wide_of(radius_squared, f_squared, a, h))
                    .bits();
                let open = lanes & !blocked & !missed;
                if open == 0 {
                    continue;
                }
                let (f, c, h) = (
                    [fx.to_array(), fy.to_array(), fz.to_array()],
                    c.to_array(),
                    h.to_array(),
                );
                for lane in 0..LANES {
                    if open & (1 << lane) != 0 {
                        let offset = DVec3::new(f[0][lane], f[1][lane], f[2][lane]);
                        let ray = rays.ray(lane);
                        if sphere
                            .precise_hit_distance(offset, c[lane], a_numbers[lane], h[lane], &ray)
                            .is_some()
                        {
                            blocked |= 1 << lane;
                        }
                    }
                }
                if blocked == lanes {
                    return blocked;
                }
            }
        }
        // The scalar query passes over the plane a ray leaves only where it
        // scans one primitive after another.
        let skips_leaving = !self.occlusion_in_lanes_pays();
        for plane in &self.planes {
            let (nx, ny, nz) = (
                zero.constant(plane.normal.x),
                zero.constant(plane.normal.y),
                zero.constant(plane.normal.z),
            );
            // `normal.dot(point - origin)` and `normal.dot(direction)`; a
            // zero denominator gives an infinite or NaN quotient, which the
            // range rejects as `plane_hit_parameter_with`'s own check does.
            let origin_term = nx * (zero.constant(plane.point.x) - ox)
                + ny * (zero.constant(plane.point.y) - oy)
                + nz * (zero.constant(plane.point.z) - oz);
            let denominator = nx * dx + ny * dy + nz * dz;
            let t = origin_term / denominator;
            let mut accepted = F64x4Avx::both(t.greater_than(zero), t_max.greater_than(t)).bits();
            if skips_leaving {
                for lane in 0..LANES {
                    if rays.leaving[lane] == plane.index {
                        accepted &= !(1 << lane);
                    }
                }
            }
            blocked |= accepted & lanes;
            if blocked == lanes {
                return blocked;
            }
        }
        for other in &self.others {
            for lane in 0..LANES {
                if (lanes & !blocked) & (1 << lane) != 0
                    && Self::other_blocks(other, primitives, shared, &rays.ray(lane))
                {
                    blocked |= 1 << lane;
                }
            }
            if blocked == lanes {
                return blocked;
            }
        }
        blocked
    }
}

/// Rays from one origin as numbers, lane `i` at index `i`.
struct LaneRays {
    origin: DVec3,
    direction: [[f64; LANES]; 3],
    t_max: [f64; LANES],
}

impl LaneRays {
    /// The ray of lane `lane`.
    #[inline(always)]
    fn ray(&self, lane: usize) -> Ray {
        Ray {
            origin: self.origin,
            direction: DVec3::new(
                self.direction[0][lane],
                self.direction[1][lane],
                self.direction[2][lane],
            ),
            t_max: self.t_max[lane],
        }
    }
}

/// What [`LinearScan::open_sphere_lanes_hit`] needs from the lanes: per
/// lane `f`, `c` and `h`, the ray's `a`, and the lanes to test.
struct OpenSphereLanes {
    f: [[f64; LANES]; 3],
    c: [f64; LANES],
    h: [f64; LANES],
    a: f64,
    open: u32,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes::Plane;
    use crate::geometry::transform::Transform;

    /// Every primitive tested in the world's order, a later one kept only
    /// when strictly nearer: the answer the kind lists must reproduce.
    fn in_order_scan(primitives: &[Primitive], shared: &SharedGeometry, ray: &Ray) -> Nearest {
        let mut limited = *ray;
        let mut nearest = None;
        for (index, primitive) in primitives.iter().enumerate() {
            if let Some((t, part)) = primitive.nearest_hit(&limited, shared) {
                limited.t_max = t;
                nearest = Some((t, part, index as u32));
            }
        }
        nearest
    }

    fn single(shape: Shape, transform: Option<u32>, element: u32) -> Primitive {
        Primitive::new(
            PrimitiveShape::Single(shape),
            transform,
            (element, element),
            element,
            false,
        )
    }

    /// A plane and spheres that share hit distances exactly (a sphere
    /// resting on the floor, copies of one sphere, a transformed copy), in
    /// an order that puts later kinds first, so that ties cross lists.
    fn tied_world() -> (Vec<Primitive>, SharedGeometry) {
        tied_world_placed(1.0, DVec3::ZERO)
    }

    /// [`tied_world`] scaled by `scale` about the origin, then moved by
    /// `shift`.
    fn tied_world_placed(scale: f64, shift: DVec3) -> (Vec<Primitive>, SharedGeometry) {
        let place = |p: DVec3| p * scale + shift;
        let sphere = Sphere {
            center: place(DVec3::new(0.0, 1.0, 0.0)),
            radius: scale,
        };
        let shared = SharedGeometry {
            transforms: vec![Transform::new(glam::DAffine3::IDENTITY).expect("invertible")],
            ..SharedGeometry::default()
        };
        let floor = Shape::Plane(Plane::new(place(DVec3::ZERO), DVec3::Y));
        let copy_of_floor = Shape::Plane(Plane::new(place(DVec3::new(3.0, 0.0, -2.0)), DVec3::Y));
        let primitives = vec![
            single(Shape::Sphere(sphere), Some(0), 0),
            single(floor, None, 1),
            single(Shape::Sphere(sphere), None, 2),
            single(copy_of_floor, None, 3),
            single(Shape::Sphere(sphere), None, 4),
            single(floor, Some(0), 5),
        ];
        (primitives, shared)
    }

    #[test]
    fn ties_across_kind_lists_go_to_the_first_primitive_in_world_order() {
        let (primitives, shared) = tied_world();
        let scan = LinearScan::build(&primitives, &shared);
        assert_eq!(
            (scan.spheres.len(), scan.planes.len(), scan.others.len()),
            (2, 2, 2)
        );
        // Straight down onto the sphere's top, through its bottom (where it
        // touches the floor) and at the floor beside it.
        let rays = [
            Ray::new(DVec3::new(0.0, 5.0, 0.0), -DVec3::Y),
            Ray::new(DVec3::new(0.0, 1.0, 0.0), -DVec3::Y),
            Ray::new(DVec3::new(2.0, 5.0, 0.5), -DVec3::Y),
            Ray::new(DVec3::new(0.0, 0.5, 4.0), DVec3::new(0.0, 0.0, -1.0)),
        ];
        for ray in rays {
            let expected = in_order_scan(&primitives, &shared, &ray);
            assert!(expected.is_some());
            assert_eq!(scan.intersect(&primitives, &shared, &ray), expected, "{ray:?}");
            assert!(scan.occluded(&primitives, &shared, &ray));
        }
        // The sphere's top from above: three copies tie, the transformed
        // one (primitive 0, in the `others` list) first in world order.
        let top = scan.intersect(&primitives, &shared, &rays[0]).expect("hit");
        assert_eq!((top.0, top.2), (3.0, 0));
    }

    #[test]
    fn kind_lists_agree_with_the_in_order_scan_on_random_rays() {
        let (primitives, shared) = tied_world();
        let scan = LinearScan::build(&primitives, &shared);
        let mut uniform = crate::geometry::shapes::test_support::signed_uniforms(0x2545_f491_4f6c_dd1du64);
        for _ in 0..2_000 {
            let origin = DVec3::new(uniform() * 3.0, uniform() * 3.0 + 1.0, uniform() * 3.0);
            let direction = DVec3::new(uniform(), uniform(), uniform()).normalize_or(DVec3::Y);
            let mut ray = Ray::new(origin, direction);
            if uniform() > 0.5 {
                ray.t_max = 2.0 + uniform();
            }
            let expected = in_order_scan(&primitives, &shared, &ray);
            assert_eq!(scan.intersect(&primitives, &shared, &ray), expected, "{ray:?}");
            assert_eq!(
                scan.occluded(&primitives, &shared, &ray),
                expected.is_some(),
                "{ray:?}"
            );
        }
    }

    /// Every ray of four bundles against the tied world (placed by
    /// `scale` and `shift`) answered as the full scan answers it; per
    /// bundle, whether it was blocked at once, its candidates and its
    /// blocked rays.
    /// Four rays from one point, as the camera casts them, get from the
    /// side-by-side test exactly the answers of four lone scans: on the
    /// world of ties (with transformed primitives in the general list) and
    /// on one of world-space spheres and planes only, from the tiny to the
    /// huge, with rays aimed at the spheres' rims (grazing and tangent)
    /// and limited ones among them.
    #[test]
    fn rays_from_one_origin_side_by_side_get_the_lone_scans_answers() {
        let mut uniform = crate::geometry::shapes::test_support::signed_uniforms(0x9e37_79b9_7f4a_7c15u64);
        let mut compared = 0;
        for (scale, shift) in [
            (1.0, DVec3::ZERO),
            (1e-6, DVec3::new(3e-6, -1e-6, 2e-6)),
            (1e6, DVec3::new(-2e6, 5e5, 1e6)),
            (1e-3, DVec3::new(1e3, 1e3, -1e3)),
        ] {
            let (mut primitives, shared) = tied_world_placed(scale, shift);
            let tied = LinearScan::build(&primitives, &shared);
            assert!(!tied.intersects_side_by_side());
            primitives.retain(|primitive| primitive.transform.is_none());
            let world_space_only = LinearScan::build(&primitives, &shared);
            assert!(world_space_only.intersects_side_by_side());
            let (all_primitives, _) = tied_world_placed(scale, shift);
            for (scan, primitives) in [(&tied, &all_primitives), (&world_space_only, &primitives)] {
                for _ in 0..500 {
                    let origin = DVec3::new(uniform() * 3.0, uniform() * 3.0 + 1.5, uniform() * 3.0 + 4.0)
                        * scale
                        + shift;
                    let rim = |uniform: &mut dyn FnMut() -> f64| {
                        // A point on the unit sphere's rim as seen from
                        // `origin`, or just inside or outside it.
                        let center = DVec3::new(0.0, 1.0, 0.0) * scale + shift;
                        let to_center = center - origin;
                        let across = to_center
                            .cross(DVec3::new(uniform(), uniform(), uniform()))
                            .normalize_or(DVec3::X);
                        let offset = scale * (1.0 + uniform() * 1e-9 * f64::from(u8::from(uniform() > 0.0)));
                        (to_center + across * offset).normalize_or(DVec3::Y)
                    };
                    let rays: [Ray; PACKET_RAYS] = std::array::from_fn(|lane| {
                        let direction = if lane % 2 == 0 {
                            DVec3::new(uniform(), uniform() - 0.5, uniform() - 0.5).normalize_or(DVec3::Y)
                        } else {
                            rim(&mut uniform)
                        };
                        let mut ray = Ray::new(origin, direction);
                        if uniform() > 0.6 {
                            ray.t_max = (4.0 + uniform()) * scale;
                        }
                        ray
                    });
                    // Filled with a hit no test gives, so that a lane left unwritten fails.
                    let mut side_by_side = [Some((-1.0, u32::MAX, u32::MAX)); PACKET_RAYS];
                    scan.intersect_from_one_origin(primitives, &shared, &rays, &mut side_by_side);
                    for lane in 0..PACKET_RAYS {
                        let alone = scan.intersect(primitives, &shared, &rays[lane]);
                        assert_eq!(side_by_side[lane], alone, "scale {scale}, {:?}", rays[lane]);
                        compared += 1;
                    }
                }
            }
        }
        assert_eq!(compared, 4 * 2 * 500 * PACKET_RAYS);
    }

    /// A floor (below), a sphere and two capped hyperboloids (one in world space,
    /// one scaled, turned and moved), placed by `scale` and `shift`.
    fn hyperboloid_world_placed(scale: f64, shift: DVec3) -> (Vec<Primitive>, SharedGeometry) {
        use crate::accel::CappedHyperboloid;
        use crate::geometry::shapes::HyperboloidSurface;
        let capped = |waist_radius: f64, slope: f64, y_min: f64, y_max: f64| {
            PrimitiveShape::CappedHyperboloid(CappedHyperboloid::new(HyperboloidSurface {
                waist_radius,
                slope,
                y_min,
                y_max,
            }))
        };
        let place = glam::DAffine3::from_scale_rotation_translation(
            DVec3::splat(scale),
            glam::DQuat::IDENTITY,
            shift,
        );
        let turned = glam::DAffine3::from_scale_rotation_translation(
            DVec3::new(0.7, 1.3, 0.9),
            glam::DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.8, 0.2),
            DVec3::new(2.0, 1.0, -1.5),
        );
        let shared = SharedGeometry {
            transforms: vec![
                Transform::new(place).expect("invertible"),
                Transform::new(place * turned).expect("invertible"),
            ],
            ..SharedGeometry::default()
        };
        let primitives = vec![
            single(
                Shape::Plane(Plane::new(shift - DVec3::Y * (6.0 * scale), DVec3::Y)),
                None,
                0,
            ),
            Primitive::new(capped(0.5, 1.0, -1.0, 1.0), Some(0), (1, 1), 1, true),
            single(
                Shape::Sphere(Sphere {
                    center: DVec3::new(-2.0, 1.0, 0.5) * scale + shift,
                    radius: scale,
                }),
                None,
                2,
            ),
            Primitive::new(capped(0.3, 2.0, -0.5, 0.8), Some(1), (3, 3), 3, true),
        ];
        (primitives, shared)
    }

    /// A ray from `origin` parallel to the asymptotic cone of the world's
    /// first capped hyperboloid (slope 1), exactly: an integer direction
    /// `(x, ±y, z)` with `x^2 + z^2 = y^2`, left unnormalised so that the
    /// quadratic's leading coefficient is zero. Where one of them meets the
    /// hyperboloid's surface, that one.
    fn cone_parallel_ray(
        scan: &LinearScan,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        origin: DVec3,
        uniform: &mut dyn FnMut() -> f64,
    ) -> Ray {
        let mut candidates = Vec::new();
        for (x, z, y) in [
            (3.0, 4.0, 5.0),
            (5.0, 12.0, 13.0),
            (8.0, 15.0, 17.0),
            (7.0, 24.0, 25.0),
        ] {
            for (sx, sz, sy) in [
                (1.0, 1.0, 1.0),
                (-1.0, 1.0, 1.0),
                (1.0, -1.0, 1.0),
                (-1.0, -1.0, 1.0),
            ] {
                for sign in [sy, -sy] {
                    candidates.push(DVec3::new(sx * x, sign * y, sz * z));
                    candidates.push(DVec3::new(sx * z, sign * y, sz * x));
                }
            }
        }
        let first = (uniform().abs() * candidates.len() as f64) as usize % candidates.len();
        candidates.rotate_left(first);
        let rays = candidates.iter().map(|&direction| Ray::new(origin, direction));
        let meets_surface = |ray: &Ray| {
            matches!(
                scan.intersect(primitives, shared, ray),
                Some((_, SURFACE_PART, 1))
            )
        };
        rays.clone()
            .find(meets_surface)
            .unwrap_or_else(|| Ray::new(origin, candidates[0]))
    }

    /// Four camera rays side by side through capped hyperboloids (their
    /// test in lanes) get exactly the lone scans' answers, from the tiny to
    /// the huge: rays at random, at points of the surface and of the caps'
    /// rims (grazing the edges between the parts), and rays parallel to
    /// the asymptotic cone, where the quadratic's leading coefficient
    /// vanishes and the lane asks the scalar test.
    #[test]
    fn capped_hyperboloids_side_by_side_get_the_lone_scans_answers() {
        let mut uniform = crate::geometry::shapes::test_support::signed_uniforms(0x5851_f42d_4c95_7f2du64);
        let mut parts_hit = [0; 3];
        let mut compared = 0;
        for (scale, shift) in [
            (1.0, DVec3::ZERO),
            (1e-6, DVec3::new(3e-6, -1e-6, 2e-6)),
            (1e6, DVec3::new(-2e6, 5e5, 1e6)),
        ] {
            let (primitives, shared) = hyperboloid_world_placed(scale, shift);
            let scan = LinearScan::build(&primitives, &shared);
            assert!(scan.intersects_side_by_side());
            for _ in 0..1_000 {
                // Above and below the hyperboloids, so that both caps are seen.
                let origin =
                    DVec3::new(uniform() * 4.0, uniform() * 4.5 + 0.5, uniform() * 2.0 + 5.0) * scale + shift;
                let rays: [Ray; PACKET_RAYS] = std::array::from_fn(|lane| {
                    // A point of the world-space hyperboloid: on its surface
                    // at height y, on a cap's rim, or near either.
                    let angle = uniform() * std::f64::consts::PI;
                    let y = if lane == 1 { uniform() } else { uniform().signum() };
                    let nudge = 1e-9 * [1.0, 1e-4, 1e-7][(uniform().abs() * 2.999) as usize];
                    let radius = 0.5f64.hypot(y) * (1.0 + nudge * uniform());
                    let target =
                        DVec3::new(radius * angle.cos(), y + nudge * uniform(), radius * angle.sin());
                    let direction = match lane {
                        0 => DVec3::new(uniform(), uniform() - 0.5, uniform() - 0.5),
                        3 => return cone_parallel_ray(&scan, &primitives, &shared, origin, &mut uniform),
                        _ => target * scale + shift - origin,
                    };
                    let mut ray = Ray::new(origin, direction.normalize_or(DVec3::Y));
                    if uniform() > 0.7 {
                        ray.t_max = (5.0 + 2.0 * uniform()) * scale;
                    }
                    ray
                });
                let mut side_by_side = [Some((-1.0, u32::MAX, u32::MAX)); PACKET_RAYS];
                scan.intersect_from_one_origin(&primitives, &shared, &rays, &mut side_by_side);
                for lane in 0..PACKET_RAYS {
                    let alone = scan.intersect(&primitives, &shared, &rays[lane]);
                    assert_eq!(side_by_side[lane], alone, "scale {scale}, {:?}", rays[lane]);
                    if let Some((_, part, 1 | 3)) = alone {
                        parts_hit[part as usize] += 1;
                    }
                    compared += 1;
                }
            }
        }
        assert_eq!(compared, 3 * 1_000 * PACKET_RAYS);
        // Every part was met often enough for the lanes to be tried on it.
        assert!(parts_hit.iter().all(|&hits| hits > 100), "{parts_hit:?}");
    }

    /// A room of planes and spheres large enough for the occlusion test in
    /// lanes (two quads of each, the last one part full).
    /// The scales and shifts the room's tests place it at: unit, tiny,
    /// huge, and small far from the origin.
    const ROOM_PLACEMENTS: [(f64, DVec3); 4] = [
        (1.0, DVec3::ZERO),
        (1e-6, DVec3::new(3e-6, -1e-6, 2e-6)),
        (1e6, DVec3::new(-2e6, 5e5, 1e6)),
        (1e-3, DVec3::new(1e3, 1e3, -1e3)),
    ];

    fn room_placed(scale: f64, shift: DVec3) -> Vec<Primitive> {
        let place = |p: DVec3| p * scale + shift;
        let mut primitives = Vec::new();
        for (point, normal) in [
            (DVec3::ZERO, DVec3::Y),
            (DVec3::new(0.0, 5.0, 0.0), -DVec3::Y),
            (DVec3::new(0.0, 0.0, -6.0), DVec3::Z),
            (DVec3::new(-4.0, 0.0, 0.0), DVec3::X),
            (DVec3::new(4.0, 0.0, 0.0), -DVec3::X),
            (DVec3::new(0.0, 0.0, 8.0), DVec3::new(0.48, 0.6, -0.64)),
        ] {
            let index = primitives.len() as u32;
            primitives.push(single(
                Shape::Plane(Plane::new(place(point), normal)),
                None,
                index,
            ));
        }
        for (center, radius) in [
            (DVec3::new(-1.5, 1.0, -2.5), 1.0),
            (DVec3::new(1.6, 0.8, -1.5), 0.8),
            (DVec3::new(0.2, 0.6, 0.4), 0.6),
            (DVec3::new(0.2, 0.6, 0.4), 0.6),
            (DVec3::new(-2.0, 3.5, 1.0), 0.5),
        ] {
            let sphere = Sphere {
                center: place(center),
                radius: radius * scale,
            };
            let index = primitives.len() as u32;
            primitives.push(single(Shape::Sphere(sphere), None, index));
        }
        primitives
    }

    #[test]
    fn occlusion_in_lanes_answers_as_one_primitive_after_another() {
        let mut uniform = crate::geometry::shapes::test_support::signed_uniforms(0x2545_f491_4f6c_dd1du64);
        let shared = SharedGeometry::default();
        let (mut compared, mut occluded) = (0, 0);
        for (scale, shift) in ROOM_PLACEMENTS {
            let primitives = room_placed(scale, shift);
            let scan = LinearScan::build(&primitives, &shared);
            assert!(scan.occlusion_in_lanes_pays());
            let spheres: Vec<Sphere> = scan.spheres.iter().map(|scanned| scanned.sphere).collect();
            for _ in 0..4000 {
                let origin =
                    DVec3::new(uniform() * 3.9, uniform() * 2.5 + 2.5, uniform() * 5.0) * scale + shift;
                // Towards a random point, a point on the tilted plane
                // (where its parameter and the limit nearly tie), or grazing a
                // sphere's rim (just inside or outside it), as far as the
                // target or a little beyond.
                let sphere = spheres[(uniform().abs() * 4.99) as usize];
                let choice = uniform();
                let target = if choice > 0.3 {
                    DVec3::new(uniform() * 4.0, uniform() * 2.5 + 2.5, uniform() * 6.0) * scale + shift
                } else if choice > -0.3 {
                    let normal = DVec3::new(0.48, 0.6, -0.64);
                    let along = normal.cross(DVec3::Y).normalize();
                    let across = normal.cross(along);
                    let on_tilted =
                        DVec3::new(0.0, 0.0, 8.0) + along * (uniform() * 4.0) + across * (uniform() * 2.0);
                    on_tilted * scale + shift
                } else {
                    let across = (sphere.center - origin)
                        .cross(DVec3::new(uniform(), uniform(), uniform()))
                        .normalize_or(DVec3::X);
                    sphere.center + across * sphere.radius * (1.0 + uniform() * 1e-9)
                };
                let mut ray = Ray::new(origin, (target - origin).normalize_or(DVec3::Y));
                let tilted = &scan.planes[5];
                let tilted_at = plane_hit_parameter(&ray, tilted.point, tilted.normal);
                let rim_at = sphere.nearest_hit_distance(&ray);
                if choice <= -0.3
                    && let Some(t) = rim_at.filter(|_| uniform() > 0.0)
                {
                    // The same for the grazed sphere.
                    ray.t_max = if uniform() > 0.0 { t } else { t.next_up() };
                } else if choice > 0.3 || choice <= -0.3 {
                    if uniform() > -0.5 {
                        ray.t_max =
                            (target - origin).length() * (1.0 + f64::from(u8::from(uniform() > 0.0)) * 1e-3);
                    }
                } else if let Some(t) = tilted_at {
                    // The limit at the plane's parameter, or one step past
                    // it: the plane blocks only in the second case, and
                    // any other rounding of its test gets some wrong.
                    ray.t_max = if uniform() > 0.0 { t } else { t.next_up() };
                }
                let one_by_one = scan.occluded_one_by_one(&primitives, &shared, &ray, u32::MAX);
                assert_eq!(
                    scan.occluded(&primitives, &shared, &ray),
                    one_by_one,
                    "scale {scale}, {ray:?}"
                );
                compared += 1;
                occluded += usize::from(one_by_one);
            }
        }
        assert_eq!(compared, 4 * 4000);
        // Both answers are common, so neither is answered by default.
        assert!(
            occluded > compared / 10 && occluded < compared * 9 / 10,
            "{occluded} of {compared}"
        );
    }

    /// A shadow ray from a point of one of the room's planes, aimed at a
    /// target on the side its origin was pushed to, is never blocked by
    /// that plane (or only where a grazing direction rounds it below the
    /// horizon, where the light's term is zero): so passing over the plane
    /// gives the full scan's answer, at every scale.
    #[test]
    fn leaving_a_plane_skips_only_what_the_full_scan_answers_as_a_miss() {
        let mut uniform = crate::geometry::shapes::test_support::signed_uniforms(0x9c1f_33a7_51e2_04bdu64);
        let shared = SharedGeometry::default();
        let (mut compared, mut occluded, mut grazing) = (0, 0, 0);
        for (scale, shift) in ROOM_PLACEMENTS {
            let primitives = room_placed(scale, shift);
            let scan = LinearScan::build(&primitives, &shared);
            for _ in 0..4000 {
                let plane = scan.planes[(uniform().abs() * 5.99) as usize];
                let (along, across) = crate::geometry::math::orthonormal_basis(plane.normal);
                let on_plane = plane.point + (along * (uniform() * 3.9) + across * (uniform() * 3.9)) * scale;
                let eye = DVec3::new(uniform() * 3.9, uniform() * 2.4 + 2.5, uniform() * 5.0) * scale + shift;
                let camera_ray = Ray::new(eye, (on_plane - eye).normalize_or(DVec3::Y));
                let Some(t) = plane_hit_parameter(&camera_ray, plane.point, plane.normal) else {
                    continue;
                };
                let point = Shape::Plane(Plane::new(plane.point, plane.normal)).surface_point(&camera_ray, t);
                // A light anywhere in the room, or a hair off the plane
                // (either side), where the direction grazes it.
                let target = if uniform() > -0.4 {
                    DVec3::new(uniform() * 3.9, uniform() * 2.4 + 2.5, uniform() * 5.0) * scale + shift
                } else {
                    point.position
                        + (along * uniform() + across * uniform()) * scale
                        + plane.normal * (uniform() * 1e-12 * scale)
                };
                let to_target = target - point.position;
                let side = point.side_towards(to_target);
                let distance = to_target.length();
                if distance == 0.0 {
                    continue;
                }
                let direction = to_target / distance;
                let ray = point.spawn_ray_along_from_side(target, direction, distance, side);
                let own_plane_blocks = plane_hit_parameter(&ray, plane.point, plane.normal).is_some();
                assert!(
                    !own_plane_blocks || side.dot(direction) <= 0.0,
                    "scale {scale}: the plane it leaves blocks {ray:?}"
                );
                grazing += usize::from(side.dot(direction).abs() < 1e-6);
                let full = scan.occluded_one_by_one(&primitives, &shared, &ray, u32::MAX);
                let passing_over = scan.occluded_one_by_one(&primitives, &shared, &ray, plane.index);
                assert!(
                    full == passing_over || side.dot(direction) <= 0.0,
                    "scale {scale}, {ray:?}"
                );
                compared += 1;
                occluded += usize::from(full);
            }
        }
        assert!(compared > 4 * 3000, "{compared}");
        assert!(grazing > compared / 20, "{grazing} grazing of {compared}");
        assert!(
            occluded > compared / 20 && occluded < compared * 19 / 20,
            "{occluded} of {compared}"
        );
    }

    fn bundle_answers_at(scale: f64, shift: DVec3) -> Vec<(bool, usize, u32)> {
        let (primitives, shared) = tied_world_placed(scale, shift);
        let scan = LinearScan::build(&primitives, &shared);
        let mut bundle = ShadowBundle::default();
        let place = |p: DVec3| p * scale + shift;
        let cases = [
            (
                place(DVec3::new(4.0, 0.5, 4.0)),
                place(DVec3::new(4.0, 5.0, 4.0)),
                0.3 * scale,
            ),
            (
                place(DVec3::new(0.0, 2.5, 0.0)),
                place(DVec3::new(0.3, 1.5, 0.2)),
                0.5 * scale,
            ),
            (
                place(DVec3::new(2.0, -1.0, 2.0)),
                place(DVec3::new(2.0, 3.0, 2.0)),
                0.3 * scale,
            ),
            (
                place(DVec3::new(1.0, 2.0, 3.0)),
                place(DVec3::new(3.0, 0.1, 3.0)),
                0.4 * scale,
            ),
        ];
        let mut uniform = crate::geometry::shapes::test_support::signed_uniforms(0x9e37_79b9_7f4a_7c15u64);
        let mut kept = Vec::new();
        for (origin, center, radius) in cases {
            assert!(!bundle.prepared_for(origin));
            scan.prepare_shadow_bundle(origin, center, radius, &mut bundle);
            assert!(bundle.prepared_for(origin) && !bundle.prepared_for(origin + DVec3::X));
            let mut blocked = 0;
            let mut rays = Vec::new();
            for _ in 0..2_000 {
                let offset = DVec3::new(uniform(), uniform(), uniform()).clamp_length_max(1.0) * radius;
                let ray =
                    crate::geometry::ray::shadow_ray_from_offset_origin(origin, center + offset, DVec3::Y);
                let expected = scan.occluded(&primitives, &shared, &ray);
                assert_eq!(
                    scan.occluded_in_bundle(&bundle, &primitives, &shared, &ray),
                    expected,
                    "{ray:?}"
                );
                blocked += u32::from(expected);
                rays.push(ray);
            }
            // A lane parallel to the floor and other planes (a zero
            // denominator) among them.
            rays[5].direction = DVec3::X;
            rays[10].direction = DVec3::Z;
            check_bundle_lanes(&scan, &bundle, &primitives, &shared, &rays);
            assert_eq!(
                bundle.meets_nothing_from(origin),
                blocked == 0 && bundle.candidate_count() == 0
            );
            kept.push((bundle.always_blocked, bundle.candidate_count(), blocked));
            bundle.clear();
        }
        kept
    }

    /// Checks [`LinearScan::occluded_in_bundle_avx2`] on `rays` (of
    /// `bundle`) four at a time, under every mask of lanes in turn, against
    /// each ray's [`LinearScan::occluded_in_bundle`].
    fn check_bundle_lanes(
        scan: &LinearScan,
        bundle: &ShadowBundle,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        rays: &[Ray],
    ) {
        #[cfg(target_arch = "x86_64")]
        if crate::cpu_features::has_avx2_and_fma() {
            use crate::geometry::lanes::avx::F64x4Avx;
            for (number, quad) in rays.chunks_exact(LANES).enumerate() {
                let lanes = (number % (1 << LANES)) as u32;
                let expected = (0..LANES)
                    .filter(|&lane| {
                        lanes & (1 << lane) != 0
                            && scan.occluded_in_bundle(bundle, primitives, shared, &quad[lane])
                    })
                    .fold(0, |bits, lane| bits | 1 << lane);
                // SAFETY: the CPU has AVX2 and FMA.
                let answered = unsafe {
                    let packet = RaysFromOneOrigin {
                        origin: quad[0].origin,
                        directions: VectorLanes {
                            x: F64x4Avx::load(std::array::from_fn(|lane| quad[lane].direction.x)),
                            y: F64x4Avx::load(std::array::from_fn(|lane| quad[lane].direction.y)),
                            z: F64x4Avx::load(std::array::from_fn(|lane| quad[lane].direction.z)),
                        },
                        t_max: F64x4Avx::load(std::array::from_fn(|lane| quad[lane].t_max)),
                    };
                    scan.occluded_in_bundle_avx2(bundle, primitives, shared, &packet, lanes)
                };
                assert_eq!(answered, expected, "lanes {lanes:04b}: {quad:?}");
            }
        }
    }

    /// Huge and tiny scenes, and one far from the origin (where the
    /// bounds' margins, relative to the coordinates, grow large against
    /// the scene): the answers stay the full scan's.
    #[test]
    fn shadow_bundles_answer_as_the_full_scan_at_extreme_scales() {
        for (scale, shift) in [
            (1e-6, DVec3::ZERO),
            (1e6, DVec3::ZERO),
            (1.0, DVec3::new(1e5, -3e4, 2e5)),
            (1e-3, DVec3::splat(1e3)),
        ] {
            let kept = bundle_answers_at(scale, shift);
            // From under the floor every ray is blocked, at any scale.
            assert_eq!(kept[2].2, 2_000, "scale {scale}, shift {shift}");
        }
        // What is left out does not depend on the unit of length.
        let culled = |kept: Vec<(bool, usize, u32)>| {
            kept.into_iter()
                .map(|(all, kept, _)| (all, kept))
                .collect::<Vec<_>>()
        };
        assert_eq!(
            culled(bundle_answers_at(1e-6, DVec3::ZERO)),
            culled(bundle_answers_at(1.0, DVec3::ZERO))
        );
        assert_eq!(
            culled(bundle_answers_at(1e6, DVec3::ZERO)),
            culled(bundle_answers_at(1.0, DVec3::ZERO))
        );
    }

    /// Shadow bundles placed to leave the planes and spheres out, to keep
    /// the spheres, to cross the floor with every ray and to straddle it:
    /// every ray's answer is the full scan's.
    #[test]
    fn shadow_bundles_answer_as_the_full_scan() {
        let kept = bundle_answers_at(1.0, DVec3::ZERO);
        // Left out: everything beside the spheres but the transformed
        // floor (unbounded, so never left out; no ray blocked); over them
        // the three spheres stay with it (the other planes, below, are left out)
        // and block some rays; from under the floor every ray is blocked at
        // once; the straddled floors stay and block some.
        assert_eq!(kept[0], (false, 1, 0));
        assert!(
            kept[1].1 == 4 && kept[1].2 > 0 && kept[1].2 < 2_000,
            "{:?}",
            kept[1]
        );
        assert!(kept[2].0 && kept[2].2 == 2_000, "{:?}", kept[2]);
        assert!(
            !kept[3].0 && kept[3].1 == 3 && kept[3].2 > 0 && kept[3].2 < 2_000,
            "{:?}",
            kept[3]
        );
    }
}
