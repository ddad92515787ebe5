//! The Whitted tracer: the colour seen along one camera ray.
//!
//! Whitted shading is linear in the colours of the secondary rays it spawns:
//! `colour = local + w_r * trace(reflected) + w_t * trace(refracted)`. So
//! instead of recursing (400 mirror bounces would need 400 stack frames on a
//! worker thread), the tracer keeps a work list of pending rays, each with
//! the weight its colour contributes to the pixel, and sums as it goes. The
//! list lives in a [`TraceScratch`] reused across rays, so tracing allocates
//! nothing once it has warmed up, and stack use is constant at any depth.
//!
//! Branches whose weight falls below [`MIN_RAY_WEIGHT`] are dropped: a glass
//! panel splits every ray in two, and 2^400 branches are not traceable. A
//! perfect mirror has weight 1, so mirror chains always run to full depth.
//!
//! Attenuation along a segment is `exp(-(a + k) t)`: `a` is the absorption
//! of the medium the ray travels in (see [`super::media`]), `k` the
//! `reflection_falloff` of the one non-mirror reflector the segment leaves,
//! if any. Each reflector's falloff applies to its own outgoing segment
//! only, so a path through reflectors A then B is weighted
//! `r_A exp(-k_A t_A) r_B exp(-k_B t_B)`, as the scene format documents.

use glam::DVec3;

use super::RayCounts;
use super::differentials::{self, OffsetHits};
use super::disc_pattern::{DISC_POINT_BATCH, DiscPointChunk, DiscPoints};
use super::media::MediumStack;
use super::visibility::{
    ADAPTIVE_SHADOW_REPLICATES, MIN_ADAPTIVE_SHADOW_RAYS, ShadowRays, VisibilityEstimate,
    disc_point_chunk_end, estimate_visibility, estimate_visibility_to_target, replicate_scramble,
};
use crate::accel::{ShadowBundle, SurfaceHit};
use crate::color::Color;
use crate::geometry::bounds::ball_clear_above_plane;
use crate::geometry::lanes::Lane;
use crate::geometry::math::orthonormal_basis;
use crate::geometry::ray::{POSITION_ERROR_ULPS, Ray, RayDifferential, SurfacePoint};
use crate::render::{RenderSettings, SampleBudget};
use crate::sampling::{FIRST_SHADING_DIMENSION, SampleKey};
use crate::shading::fresnel::{fresnel_dielectric, reflect, refracted_cosine};
use crate::shading::light::Light;
use crate::shading::material::Material;
use crate::world::World;

/// Weight below which a secondary branch is not traced: 1/16 of one 8-bit
/// step at full brightness.
pub const MIN_RAY_WEIGHT: f64 = 1.0 / (255.0 * 16.0);

/// Why a ray was cast.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RayKind {
    Camera,
    Reflection,
    Refraction,
}

/// What became of one light at one shading point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightOutcome {
    /// The light is below this side's horizon: no shadow ray.
    BelowHorizon,
    /// The point is at the light itself.
    AtTheLight,
    /// Outside a spot light's cone.
    OutsideCone,
    /// Shadows are off: the light counts as seen.
    NotShadowTested,
    /// `fraction` of the light is seen, from `rays_cast` shadow rays.
    Tested { fraction: f64, rays_cast: u32 },
    /// The material reflects no direct light (black ambient, diffuse and,
    /// with `FullPhong`, specular colours): the term is zero whatever the
    /// light's visibility, so no shadow ray is cast.
    NoDirectResponse,
}

/// What `rtx explain` learns from the tracer: each event in the order the
/// work list meets it. Every method does nothing by default, and the
/// renderer traces with [`NoObserver`], whose calls compile away, so the
/// hook costs a render nothing.
pub trait TraceObserver {
    /// Whether the observer notes anything; with `false` the tracer skips
    /// every call and the work for its arguments.
    const ACTIVE: bool = true;
    /// Pixel sample `sample` starts, through film position `film`.
    fn sample_started(&mut self, _sample: u32, _film: (f64, f64)) {}
    /// The sample's colour, as it enters the pixel's mean (a non-finite
    /// colour already replaced by black).
    fn sample_finished(&mut self, _color: Color) {}
    /// A ray is taken from the work list. Rays come out in the reverse of
    /// the order [`TraceObserver::ray_queued`] put them in (the list is a
    /// stack), so an observer can keep a mirror stack to find parents.
    fn ray_started(&mut self, _kind: RayKind, _depth: u32, _ray: &Ray, _weight: Color) {}
    /// The ray left the scene: `term` (weight x background) is added.
    fn ray_missed(&mut self, _term: Color) {}
    /// The ray hit `hit`; `weight` includes the attenuation along the
    /// segment. (Arguments are what the tracer has at hand anyway: work
    /// done only for an observer would not compile away.)
    fn ray_hit(&mut self, _hit: &SurfaceHit, _weight: Color) {}
    /// The ray went on, unshaded, past a false interface (leaving a medium
    /// it is not innermost in).
    fn passed_false_interface(&mut self) {}
    /// The ambient term of this hit, before [`TraceObserver::shaded`]'s factor.
    fn ambient_term(&mut self, _term: Color) {}
    /// One light's term of this hit, before the factor.
    fn light_term(&mut self, _light: usize, _outcome: LightOutcome, _term: Color) {}
    /// The hit's local terms are scaled by `factor` (weight x base
    /// colour) and `factor * local` is added.
    fn shaded(&mut self, _factor: Color, _local: Color) {}
    /// A secondary ray: `share` is its Fresnel or reflectivity weight,
    /// `weight` its weight in the pixel; it is traced when `queued`, and
    /// dropped below [`MIN_RAY_WEIGHT`] otherwise.
    fn ray_queued(&mut self, _kind: RayKind, _share: Color, _weight: Color, _queued: bool) {}
}

/// The observer of an ordinary render: it notes nothing.
pub struct NoObserver;

impl TraceObserver for NoObserver {
    const ACTIVE: bool = false;
}

#[derive(Clone, Copy, Debug)]
struct PendingRay {
    ray: Ray,
    /// Share of this ray's colour in the pixel.
    weight: Color,
    /// Bounces since the camera ray.
    depth: u32,
    kind: RayKind,
    /// Per-unit-length attenuation along this ray: the medium's absorption
    /// plus, for rays leaving a non-mirror reflector, its distance falloff.
    extinction: Color,
    /// The dielectric solids enclosing the ray.
    media: MediumStack,
}

/// The rays waiting to be traced (a stack), with their differentials on a
/// stack of their own that only a world filtering textures by footprint
/// fills: a ray is copied onto the list and off it again, and elsewhere
/// the 104 bytes of an absent differential would be copied with it.
#[derive(Debug, Default)]
struct WorkList {
    rays: Vec<PendingRay>,
    /// When the world tracks differentials, one per ray of `rays`, in the
    /// same order; empty otherwise.
    differentials: Vec<Option<RayDifferential>>,
    tracks_differentials: bool,
}

impl WorkList {
    fn reset(&mut self, tracks_differentials: bool) {
        self.rays.clear();
        self.differentials.clear();
        self.tracks_differentials = tracks_differentials;
    }

    #[inline(always)]
    fn push(&mut self, ray: PendingRay, differential: Option<RayDifferential>) {
        self.rays.push(ray);
        if self.tracks_differentials {
            self.differentials.push(differential);
        }
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<(PendingRay, Option<RayDifferential>)> {
        let ray = self.rays.pop()?;
        let differential = if self.tracks_differentials {
            self.differentials.pop().flatten()
        } else {
            None
        };
        Some((ray, differential))
    }
}

/// Per-thread memory of the tracer, reused from ray to ray.
#[derive(Debug, Default)]
pub struct TraceScratch {
    pending: WorkList,
    /// Variance of the last camera ray's colour that comes from soft-shadow
    /// estimates (per channel), for the noise estimate at one sample per
    /// pixel.
    pub shadow_variance: Color,
    /// Per light, the primitive that last blocked a shadow ray towards it:
    /// tested first by the next one (neighbouring points and the rays of
    /// one soft shadow are usually blocked by the same object). Only the
    /// order of the any-hit search depends on it, never its answer.
    shadow_hints: Vec<Option<u32>>,
    /// What the occlusion tests know about the soft shadow being
    /// estimated.
    shadow_bundle: ShadowBundle,
}

/// The colour along a camera ray, with every ray it causes counted. `key`
/// identifies the pixel sample; every random choice derives from it.
/// `differential` (when the world filters textures by footprint) follows
/// the ray through every bounce.
#[allow(clippy::too_many_arguments)]
pub fn trace_camera_ray(
    world: &World,
    settings: &RenderSettings,
    ray: Ray,
    differential: Option<RayDifferential>,
    key: &SampleKey,
    scratch: &mut TraceScratch,
    counts: &mut RayCounts,
) -> Color {
    trace_camera_ray_observed(
        world,
        settings,
        ray,
        differential,
        key,
        scratch,
        counts,
        &mut NoObserver,
    )
}

/// [`trace_camera_ray`], telling `observer` every step.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn trace_camera_ray_observed<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    ray: Ray,
    differential: Option<RayDifferential>,
    key: &SampleKey,
    scratch: &mut TraceScratch,
    counts: &mut RayCounts,
    observer: &mut O,
) -> Color {
    trace_camera_ray_with_first_hit(
        world,
        settings,
        ray,
        None,
        differential,
        key,
        scratch,
        counts,
        observer,
    )
}

/// [`trace_camera_ray_observed`] with the camera ray's nearest hit
/// `(t, part, primitive)`, when `known_first_hit` is `Some`, already
/// found as [`World::intersect`] finds it (several camera rays are
/// intersected side by side by [`World::nearest_from_one_origin`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn trace_camera_ray_with_first_hit<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    ray: Ray,
    known_first_hit: Option<Option<(f64, u32, u32)>>,
    differential: Option<RayDifferential>,
    key: &SampleKey,
    scratch: &mut TraceScratch,
    counts: &mut RayCounts,
    observer: &mut O,
) -> Color {
    scratch.shadow_hints.resize(world.lights.len(), None);
    let pending = &mut scratch.pending;
    pending.reset(world.needs_footprints);
    let mut tracer = RayTracer {
        world,
        settings,
        key,
        next_dimension: FIRST_SHADING_DIMENSION,
        hints: &mut scratch.shadow_hints,
        shadow_bundle: &mut scratch.shadow_bundle,
        counts,
        observer,
        total: Color::ZERO,
        shadow_variance: Color::ZERO,
    };
    // The camera ray is traced first, where it is built (so it is never
    // copied, and its constant fields fold into the code); the list holds
    // the rays it causes.
    tracer.trace(
        PendingRay {
            ray,
            weight: Color::ONE,
            depth: 0,
            kind: RayKind::Camera,
            extinction: Color::ZERO,
            media: MediumStack::default(),
        },
        differential.as_ref(),
        known_first_hit,
        pending,
    );
    while let Some((current, differential)) = pending.pop() {
        tracer.trace(current, differential.as_ref(), None, pending);
    }
    scratch.shadow_variance = tracer.shadow_variance;
    tracer.total
}

/// The state of one camera ray's trace: what every ray of its tree reads,
/// and the sums they add to.
struct RayTracer<'a, O: TraceObserver> {
    world: &'a World,
    settings: &'a RenderSettings,
    key: &'a SampleKey,
    /// The next random dimension for a soft-shadow estimate.
    next_dimension: u32,
    hints: &'a mut [Option<u32>],
    shadow_bundle: &'a mut ShadowBundle,
    counts: &'a mut RayCounts,
    observer: &'a mut O,
    /// The colour so far.
    total: Color,
    /// The soft-shadow variance so far (see [`TraceScratch`]).
    shadow_variance: Color,
}

impl<O: TraceObserver> RayTracer<'_, O> {
    /// Traces `current` (from its nearest hit `(t, part, primitive)` when
    /// `known_first_hit` is `Some`): adds its hit's local shading to the
    /// sums and its secondary rays to `pending`.
    #[inline(always)]
    fn trace(
        &mut self,
        current: PendingRay,
        differential: Option<&RayDifferential>,
        known_first_hit: Option<Option<(f64, u32, u32)>>,
        pending: &mut WorkList,
    ) {
        let RayTracer {
            world, settings, key, ..
        } = *self;
        match current.kind {
            RayKind::Camera => self.counts.camera += 1,
            RayKind::Reflection => self.counts.reflection += 1,
            RayKind::Refraction => self.counts.refraction += 1,
        }
        if O::ACTIVE {
            self.observer
                .ray_started(current.kind, current.depth, &current.ray, current.weight);
        }
        // Only the camera ray, the first traced, can have its hit known.
        let found = match known_first_hit {
            Some(Some(nearest)) => Some(world.hit_at(&current.ray, nearest)),
            Some(None) => None,
            None => world.intersect(&current.ray),
        };
        let Some(hit) = found else {
            if O::ACTIVE {
                self.observer.ray_missed(current.weight * world.background);
            }
            self.total += current.weight * world.background;
            return;
        };
        let weight = if current.extinction == Color::ZERO {
            current.weight
        } else {
            current.weight * (-current.extinction * hit.distance).exp()
        };
        let material = world.material_of(&hit);
        if O::ACTIVE {
            self.observer.ray_hit(&hit, weight);
        }
        let offsets = differential.and_then(|d| differentials::offset_hits(world, &hit, d));
        if let Some(continued) = past_false_interface(world, &hit, &current, weight) {
            if O::ACTIVE {
                self.observer.passed_false_interface();
            }
            if O::ACTIVE {
                self.observer
                    .ray_queued(continued.kind, Color::ONE, continued.weight, true);
            }
            pending.push(continued, passed_through(differential, offsets.as_ref()));
            return;
        }
        let mut sampler = ShadowSampler {
            key,
            next_dimension: &mut self.next_dimension,
            variance: Color::ZERO,
            hints: self.hints,
            shadow_bundle: self.shadow_bundle,
        };
        let local = shade_direct(
            world,
            settings,
            &hit,
            &current.ray,
            material,
            &mut sampler,
            self.counts,
            self.observer,
        );
        // Only a texture filtered over the footprint needs it (other
        // materials of a scene that has one skip the texture lookups).
        let footprint = offsets
            .as_ref()
            .filter(|_| {
                material
                    .texture
                    .as_ref()
                    .is_some_and(|texture| texture.uses_footprint())
            })
            .map(|offsets| differentials::uv_footprint(world, &hit, offsets));
        let factor = weight * world.base_color(&hit, material, footprint.as_ref());
        if O::ACTIVE {
            self.observer.shaded(factor, local);
        }
        self.total += factor * local;
        self.shadow_variance += factor * factor * sampler.variance;
        if current.depth < settings.reflection_depth {
            spawn_secondary_rays(
                world,
                settings,
                &hit,
                &current,
                differential,
                weight,
                material,
                offsets.as_ref(),
                pending,
                self.observer,
            );
        }
    }
}

/// The normal on the side the ray arrived from.
/// The point's shading normal turned to the side of the geometric normal
/// `side` (the side the ray arrived from).
fn shading_normal_on_side(point: &SurfacePoint, side: DVec3) -> DVec3 {
    if point.shading_normal.dot(side) < 0.0 {
        -point.shading_normal
    } else {
        point.shading_normal
    }
}

/// The mirror direction about the shading normal, or about the geometric
/// normal where a smooth normal would send it below the surface.
fn reflect_on_side(direction: DVec3, shading: DVec3, side: DVec3) -> DVec3 {
    let reflected = reflect(direction, shading);
    if reflected.dot(side) > 0.0 || shading == side {
        reflected
    } else {
        reflect(direction, side)
    }
}

fn facing_normal(normal: DVec3, incoming: DVec3) -> DVec3 {
    if normal.dot(incoming) < 0.0 {
        normal
    } else {
        -normal
    }
}

/// Ambient plus, for each light the point sees, Phong diffuse and (with
/// `FullPhong`) specular terms, both weighted by the cosine at the light. With `Shadow` on, one shadow ray per light
/// decides whether the light is seen; any object blocks it, the hit object
/// included, as in the report.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn shade_direct<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    hit: &SurfaceHit,
    ray: &Ray,
    material: &Material,
    sampler: &mut ShadowSampler,
    counts: &mut RayCounts,
    observer: &mut O,
) -> Color {
    let point = &hit.point;
    // Sides are decided on the geometric normal; shading uses the shading
    // normal turned to the same side (they are one on analytic shapes).
    let side = facing_normal(point.normal, ray.direction);
    let normal = shading_normal_on_side(point, side);
    let to_viewer = -ray.direction;
    let mut color = material.ambient * world.ambient;
    if O::ACTIVE {
        observer.ambient_term(color);
    }
    let reflects_direct_light = material.reflects_direct_light(settings.mode.full_phong);
    let draws_soft_shadow_dimensions = settings.mode.shadow && settings.sampling.soft_shadow_rays.is_some();
    let casts_hard_shadows = settings.mode.shadow && settings.sampling.soft_shadow_rays.is_none();
    if !reflects_direct_light && !draws_soft_shadow_dimensions && !O::ACTIVE {
        // No light adds anything here, and no estimate's random dimension
        // needs passing over: the lights need not be looked at (an
        // observer still hears why each adds nothing).
        return color;
    }
    // One loop per kind of shadow, its kind a constant in the inlined
    // term: with a single loop the optimiser hoisted values only the soft
    // estimate uses out of the loop over lights, where they were worked
    // out at every shading point, hard-shadowed scenes included
    // (docs/performance.md, tenth round).
    let lit = LitPoint {
        world,
        settings,
        point,
        primitive: hit.primitive,
        side,
        side_against_normal: side != point.normal,
        normal,
        to_viewer,
        material,
        reflects_direct_light,
        draws_soft_shadow_dimensions,
    };
    if casts_hard_shadows {
        lit.add_light_terms::<true, O>(sampler, counts, observer, &mut color);
    } else {
        lit.add_light_terms::<false, O>(sampler, counts, observer, &mut color);
    }
    color
}

/// What [`light_term`] reads about the shading point and the render.
struct LitPoint<'a> {
    world: &'a World,
    settings: &'a RenderSettings,
    point: &'a SurfacePoint,
    /// The primitive the point lies on.
    primitive: usize,
    /// The geometric normal on the side the ray arrived from.
    side: DVec3,
    /// Whether that side is the one `-normal` faces.
    side_against_normal: bool,
    /// The shading normal on that side.
    normal: DVec3,
    to_viewer: DVec3,
    material: &'a Material,
    reflects_direct_light: bool,
    draws_soft_shadow_dimensions: bool,
}

impl LitPoint<'_> {
    /// Adds each light's [`light_term`] to `color`, in the lights' order,
    /// for a render with hard shadows (`HARD_SHADOWS`) or without.
    #[inline(always)]
    fn add_light_terms<const HARD_SHADOWS: bool, O: TraceObserver>(
        &self,
        sampler: &mut ShadowSampler,
        counts: &mut RayCounts,
        observer: &mut O,
        color: &mut Color,
    ) {
        let kind = (HARD_SHADOWS, !HARD_SHADOWS && self.draws_soft_shadow_dimensions);
        for (light_index, light) in self.world.lights.iter().enumerate() {
            if let Some(term) = light_term(self, light_index, light, kind, sampler, counts, observer) {
                *color += term;
            }
        }
    }
}

/// One light's term at a shading point (its contribution times its
/// visibility), or `None` where it adds nothing; adds the term's variance
/// to `sampler`. `casts_hard_shadows` and `draws_soft_shadow_dimensions`
/// are the render's shadow kind, constants in each loop of
/// [`LitPoint::add_light_terms`].
#[inline(always)]
fn light_term<O: TraceObserver>(
    lit: &LitPoint,
    light_index: usize,
    light: &Light,
    (casts_hard_shadows, draws_soft_shadow_dimensions): (bool, bool),
    sampler: &mut ShadowSampler,
    counts: &mut RayCounts,
    observer: &mut O,
) -> Option<Color> {
    let LitPoint {
        world,
        settings,
        point,
        primitive,
        side,
        side_against_normal,
        normal,
        to_viewer,
        material,
        reflects_direct_light,
        ..
    } = *lit;
    let (light_direction, light_distance, emission) =
        match light_towards_side(point, side_against_normal, light) {
            Ok(seen) => seen,
            Err(outcome) => {
                if O::ACTIVE {
                    observer.light_term(light_index, outcome, Color::ZERO);
                }
                return None;
            }
        };
    if !reflects_direct_light {
        // The term is zero (a black material's response is zero, and
        // so is any visibility times it): no shadow ray. The random
        // dimension a soft-shadow estimate would have taken is passed
        // over, so the estimates after this one draw the numbers they
        // always drew, and the image is the one the rays would give.
        if draws_soft_shadow_dimensions {
            *sampler.next_dimension += 1;
        }
        if O::ACTIVE {
            observer.light_term(light_index, LightOutcome::NoDirectResponse, Color::ZERO);
        }
        return None;
    }
    // A hard shadow is tested before the light's response is worked
    // out: where its ray is blocked the term is zero, and the response
    // (with a power for the highlight) is not needed.
    let hard_shadow = if casts_hard_shadows {
        let visibility = hard_shadow_visibility(
            world,
            (point, primitive),
            side,
            (light, light_index),
            (light_direction, light_distance),
            sampler,
            counts,
        );
        if visibility.fraction == 0.0 {
            if O::ACTIVE {
                observer.light_term(light_index, tested(&visibility), Color::ZERO);
            }
            return None;
        }
        Some(visibility)
    } else {
        None
    };
    let cos_light = normal.dot(light_direction).max(0.0);
    let mut response = material.diffuse * cos_light;
    if settings.mode.full_phong && material.specular != Color::ZERO {
        let mirrored = normal * (2.0 * cos_light) - light_direction;
        let cos_highlight = mirrored.dot(to_viewer);
        if cos_highlight > 0.0 {
            // Weighted by n.l like the diffuse term, so a highlight fades
            // out as the light reaches the horizon instead of switching
            // off there at full strength.
            response += material.specular * (cos_highlight.powf(material.shininess) * cos_light);
        }
    }
    let contribution = light.radiance * emission * response;
    let visibility = match (hard_shadow, settings.sampling.soft_shadow_rays) {
        (Some(visibility), _) => visibility,
        (None, Some(ray_count)) if draws_soft_shadow_dimensions => {
            let visibility = soft_shadow_visibility(
                world,
                settings,
                point,
                (side, side_against_normal),
                light,
                light_index,
                light_direction,
                ray_count,
                contribution,
                sampler,
                counts,
            );
            if visibility.fraction == 0.0 {
                if O::ACTIVE {
                    observer.light_term(light_index, tested(&visibility), Color::ZERO);
                }
                return None;
            }
            visibility
        }
        _ => VisibilityEstimate {
            fraction: 1.0,
            rays_cast: 0,
        },
    };
    let outcome = if settings.mode.shadow {
        tested(&visibility)
    } else {
        LightOutcome::NotShadowTested
    };
    if O::ACTIVE {
        observer.light_term(light_index, outcome, contribution * visibility.fraction);
    }
    // An estimate from fewer than two rays has no variance (a hard shadow
    // is seen or not): adding its zero would only cost the products.
    if visibility.rays_cast > 1 {
        sampler.variance += contribution * contribution * visibility.variance();
    }
    Some(contribution * visibility.fraction)
}

/// What a visibility estimate says about its light.
fn tested(visibility: &VisibilityEstimate) -> LightOutcome {
    LightOutcome::Tested {
        fraction: visibility.fraction,
        rays_cast: visibility.rays_cast,
    }
}

/// The unit direction to `light`, its distance and its emission factor
/// that way, when the light is above the side of `point` that
/// `side_against_normal` names (the decision the shadow ray's origin
/// offset shares), apart from it, and emits towards it; otherwise why not.
#[inline(always)]
fn light_towards_side(
    point: &SurfacePoint,
    side_against_normal: bool,
    light: &Light,
) -> Result<(DVec3, f64, f64), LightOutcome> {
    let to_light = light.position - point.position;
    if !point.points_to_side(to_light, side_against_normal) {
        return Err(LightOutcome::BelowHorizon);
    }
    let distance = to_light.length();
    if distance == 0.0 {
        return Err(LightOutcome::AtTheLight);
    }
    let light_direction = to_light / distance;
    let emission = light.emission_factor(-light_direction);
    if emission == 0.0 {
        return Err(LightOutcome::OutsideCone);
    }
    Ok((light_direction, distance, emission))
}

/// Hands out one random dimension per light visibility estimate, and
/// collects the variance those estimates add to the shading point.
struct ShadowSampler<'a> {
    key: &'a SampleKey,
    next_dimension: &'a mut u32,
    variance: Color,
    /// The last blocker per light (see [`TraceScratch`]).
    hints: &'a mut [Option<u32>],
    shadow_bundle: &'a mut ShadowBundle,
}

/// Whether `light` (number `light_index`) is seen from the `side` (a unit
/// normal) of `point`, by one ray at its centre: a hard shadow. The ray
/// leaves in the direction the shading found towards the light, over the
/// distance it found (see [`SurfacePoint::spawn_ray_along_from_side`]):
/// the square root and division a ray aimed from its offset origin would
/// take again, on every shaded point's path, are not paid twice. The
/// query is told the point's `primitive`, which the ray cannot cross
/// where it is a plane ([`World::occluded_leaving`]).
#[inline(always)]
fn hard_shadow_visibility(
    world: &World,
    (point, primitive): (&SurfacePoint, usize),
    side: DVec3,
    (light, light_index): (&Light, usize),
    (light_direction, light_distance): (DVec3, f64),
    sampler: &mut ShadowSampler,
    counts: &mut RayCounts,
) -> VisibilityEstimate {
    counts.light_queries += 1;
    counts.shadow += 1;
    let shadow_ray = point.spawn_ray_along_from_side(light.position, light_direction, light_distance, side);
    let fraction = if world.occluded_leaving(&shadow_ray, primitive, &mut sampler.hints[light_index]) {
        0.0
    } else {
        1.0
    };
    VisibilityEstimate {
        fraction,
        rays_cast: 1,
    }
}

/// The fraction of `light` seen from the `side` (a unit normal) of
/// `point`: the soft-shadow estimate over its disc from up to `ray_count`
/// rays. Disc points below the side's horizon count as occluded without
/// a ray: no light from there reaches this side, and a ray towards them
/// would start on the other side of an open surface.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn soft_shadow_visibility(
    world: &World,
    settings: &RenderSettings,
    point: &SurfacePoint,
    (side, side_against_normal): (DVec3, bool),
    light: &Light,
    light_index: usize,
    light_direction: DVec3,
    ray_count: u32,
    contribution: Color,
    sampler: &mut ShadowSampler,
    counts: &mut RayCounts,
) -> VisibilityEstimate {
    counts.light_queries += 1;
    let hint = &mut sampler.hints[light_index];
    let scramble = sampler.key.hash(*sampler.next_dimension) as u32;
    *sampler.next_dimension += 1;
    let (disc_u, disc_v) = orthonormal_basis(light_direction);
    // Every ray of the estimate leaves the same offset origin for a point
    // of the light's disc: what the occlusion tests can learn from that
    // is learnt once for all of them.
    let origin = point.offset_origin_on_side(side);
    let bundle = &mut *sampler.shadow_bundle;
    world.prepare_shadow_bundle(origin, light.position, light.radius, bundle);
    let bundle = &*bundle;
    // Where no ray can meet anything and the whole disc is above this
    // side's horizon, every ray is unoccluded: the estimate counts them
    // without making their disc points.
    let lit_without_tests = bundle.meets_nothing_from(origin)
        && ball_clear_above_plane(light.position, light.radius, point.position, side);
    let rays = DiscShadowRays {
        world,
        bundle,
        point,
        side,
        side_against_normal,
        origin,
        light,
        disc_u,
        disc_v,
    };
    let estimate = match settings.sampling.budget {
        // Under a noise target the shading point's rays adapt too: enough
        // for this light's share of the pixel to meet the target (with
        // fewer rays than an adaptive query's first batch, all are cast).
        SampleBudget::TargetNoise { noise, .. } if ray_count >= MIN_ADAPTIVE_SHADOW_RAYS => {
            let share = contribution.max_element();
            let target = if share > 0.0 { noise / share } else { f64::INFINITY };
            let patterns: [DiscPoints; ADAPTIVE_SHADOW_REPLICATES as usize] =
                std::array::from_fn(|replicate| {
                    DiscPoints::new(replicate_scramble(scramble, replicate as u32))
                });
            estimate_visibility_to_target(ray_count, target, |replicate, index| {
                !lit_without_tests && rays.occluded_towards(patterns[replicate as usize].point(index), hint)
            })
        }
        _ => {
            let pattern = DiscPoints::new(scramble);
            if lit_without_tests {
                estimate_visibility(ray_count, settings.sampling.early_exit, |_| false)
            } else if crate::cpu_features::has_avx2_and_fma() {
                estimate_visibility(
                    ray_count,
                    settings.sampling.early_exit,
                    PatternShadowRays::new(&rays, &pattern, hint, ray_count, settings.sampling.early_exit),
                )
            } else {
                // Batches cost more than they save without vector lanes.
                estimate_visibility(ray_count, settings.sampling.early_exit, |index| {
                    rays.occluded_towards(pattern.point(index), hint)
                })
            }
        }
    };
    counts.shadow += u64::from(estimate.rays_cast);
    estimate
}

/// The shadow rays of one soft-shadow estimate: from one offset origin
/// to points of the light's disc.
struct DiscShadowRays<'a> {
    world: &'a World,
    bundle: &'a ShadowBundle,
    point: &'a SurfacePoint,
    side: DVec3,
    /// Whether `side` is the one `-normal` faces.
    side_against_normal: bool,
    origin: DVec3,
    light: &'a Light,
    disc_u: DVec3,
    disc_v: DVec3,
}

impl DiscShadowRays<'_> {
    /// Whether the ray to the point `disc` of the unit disc (scaled to the
    /// light's) is blocked; a point below this side's horizon counts as
    /// blocked. (A method rather than a closure so that it is inlined into
    /// the pixel loop's CPU-specific build, see `render::cpu`.)
    #[inline(always)]
    fn occluded_towards(&self, disc: glam::DVec2, hint: &mut Option<u32>) -> bool {
        match self.ray_towards(disc) {
            Some(shadow_ray) => self.world.occluded_in_bundle(self.bundle, &shadow_ray, hint),
            None => true,
        }
    }

    /// The ray to the point `disc` of the unit disc (scaled to the
    /// light's), or `None` where the point lies below this side's horizon:
    /// [`DiscShadowRays::rays_towards_lanes`] in one lane, the formula
    /// every soft-shadow ray comes from.
    #[inline(always)]
    fn ray_towards(&self, disc: glam::DVec2) -> Option<Ray> {
        let ([x, y, z], t_max, below_horizon) = self.rays_towards_lanes(disc.x, disc.y);
        if below_horizon != 0.0 {
            return None;
        }
        Some(Ray {
            origin: self.origin,
            direction: DVec3::new(x, y, z),
            t_max,
        })
    }

    /// The soft shadow's rays to the unit disc points `(x, y)`, per lane:
    /// the direction, the limit, and 1 where the point lies below this
    /// side's horizon (no ray; 0 elsewhere). The one formula of these rays,
    /// in one lane ([`DiscShadowRays::ray_towards`]) or four (the AVX2
    /// batch): the target on the disc, [`SurfacePoint::points_to_side`]
    /// and [`crate::geometry::ray::shadow_ray_from_offset_origin`], their
    /// operations in their order, so the same bits; only a limit of zero
    /// may come out `+0.0` where `f64::max` might give `-0.0`, which
    /// answers every test alike. (No closures: inlined into an AVX2
    /// function, a closure left out of line would lack its CPU features.)
    #[inline(always)]
    fn rays_towards_lanes<T: Lane>(&self, x: T, y: T) -> ([T; 3], T, T) {
        let (light, u, v) = (self.light.position, self.disc_u, self.disc_v);
        let radius = x.constant(self.light.radius);
        let (offset_x, offset_y) = (x * radius, y * radius);
        // `light.position + disc_u * offset.x + disc_v * offset.y`.
        let target_x = x.constant(light.x) + x.constant(u.x) * offset_x + x.constant(v.x) * offset_y;
        let target_y = x.constant(light.y) + x.constant(u.y) * offset_x + x.constant(v.y) * offset_y;
        let target_z = x.constant(light.z) + x.constant(u.z) * offset_x + x.constant(v.z) * offset_y;
        // `points_to_side(target - position, side_against_normal)`.
        let (position, normal) = (self.point.position, self.point.normal);
        let facing = x.constant(normal.x) * (target_x - x.constant(position.x))
            + x.constant(normal.y) * (target_y - x.constant(position.y))
            + x.constant(normal.z) * (target_z - x.constant(position.z));
        let against = x.constant(0.0).greater_than(facing);
        let (zero, one) = (x.constant(0.0), x.constant(1.0));
        let below_horizon = if self.side_against_normal {
            T::select(against, zero, one)
        } else {
            T::select(against, one, zero)
        };
        // `shadow_ray_from_offset_origin(origin, target, side)`.
        let origin = self.origin;
        let to_x = target_x - x.constant(origin.x);
        let to_y = target_y - x.constant(origin.y);
        let to_z = target_z - x.constant(origin.z);
        let distance = (to_x * to_x + to_y * to_y + to_z * to_z).sqrt();
        let positive = distance.greater_than(zero);
        let side = self.side;
        let direction = [
            T::select(positive, to_x / distance, x.constant(side.x)),
            T::select(positive, to_y / distance, x.constant(side.y)),
            T::select(positive, to_z / distance, x.constant(side.z)),
        ];
        // `shadow_stop_short(target, distance)`: the error bound of
        // `target.abs().max_element() + distance`, glam's `max_element`
        // being `max(max(x, y), z)` with `max(a, b) = if a > b { a } else { b }`.
        let (ax, ay, az) = (target_x.abs(), target_y.abs(), target_z.abs());
        let xy = T::select(ax.greater_than(ay), ax, ay);
        let largest = T::select(xy.greater_than(az), xy, az);
        let stop_short = x.constant(POSITION_ERROR_ULPS * f64::EPSILON) * (largest + distance);
        let limit = distance - stop_short;
        (
            direction,
            T::select(limit.greater_than(zero), limit, zero),
            below_horizon,
        )
    }

    /// [`DiscShadowRays::rays_towards_lanes`] of the four points `discs`,
    /// in AVX2 registers: the four rays side by side, and the lanes below
    /// the horizon as bits (lane `i` in bit `i`). (Safe: lanes exist only
    /// where the CPU has AVX2; inlined into functions compiled for it.)
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn ray_lanes_avx2(
        &self,
        x: crate::geometry::lanes::avx::F64x4Avx,
        y: crate::geometry::lanes::avx::F64x4Avx,
    ) -> (
        crate::geometry::lanes::RaysFromOneOrigin<crate::geometry::lanes::avx::F64x4Avx>,
        u32,
    ) {
        use crate::geometry::lanes::{RaysFromOneOrigin, VectorLanes};
        let ([dx, dy, dz], limit, below) = self.rays_towards_lanes(x, y);
        let below_bits = below.greater_than(x.constant(0.0)).bits();
        let rays = RaysFromOneOrigin {
            origin: self.origin,
            directions: VectorLanes { x: dx, y: dy, z: dz },
            t_max: limit,
        };
        (rays, below_bits)
    }

    /// The four points `discs` as lanes.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    unsafe fn disc_lanes(
        discs: &DiscPointLanes,
    ) -> (
        crate::geometry::lanes::avx::F64x4Avx,
        crate::geometry::lanes::avx::F64x4Avx,
    ) {
        use crate::geometry::lanes::avx::F64x4Avx;
        // SAFETY: the caller checked the CPU.
        unsafe { (F64x4Avx::load(discs.x), F64x4Avx::load(discs.y)) }
    }

    /// The batch of rays to the four points `discs`, aimed once: which
    /// are blocked among the lanes `asked` (lane `i` in bit `i`: below the
    /// horizon, or occluded as the world's bundle test finds them side by
    /// side), or, where the world answers one ray at a time, the rays and
    /// the lanes below the horizon.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    unsafe fn batch_avx2(&self, discs: &DiscPointLanes, asked: u32) -> BatchOfRays {
        // SAFETY: the caller checked the CPU.
        let (x, y) = unsafe { Self::disc_lanes(discs) };
        let (rays, below_horizon) = self.ray_lanes_avx2(x, y);
        match self
            .world
            .occluded_in_bundle_avx2(self.bundle, &rays, asked & !below_horizon)
        {
            Some(occluded) => BatchOfRays::Answered(below_horizon | occluded),
            None => BatchOfRays::OneByOne(self.rays_of_lanes(&rays), below_horizon),
        }
    }

    /// [`DiscShadowRays::ray_lanes_avx2`] as four rays.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[cfg(all(test, target_arch = "x86_64"))]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn rays_towards_avx2(&self, discs: &DiscPointLanes) -> ([Ray; DISC_POINT_BATCH], u32) {
        // SAFETY: the caller checked the CPU.
        let (x, y) = unsafe { Self::disc_lanes(discs) };
        let (lanes, below_bits) = self.ray_lanes_avx2(x, y);
        (self.rays_of_lanes(&lanes), below_bits)
    }

    /// Rays side by side as four rays.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn rays_of_lanes(
        &self,
        lanes: &crate::geometry::lanes::RaysFromOneOrigin<crate::geometry::lanes::avx::F64x4Avx>,
    ) -> [Ray; DISC_POINT_BATCH] {
        let (dx, dy, dz, limit) = (
            lanes.directions.x.to_array(),
            lanes.directions.y.to_array(),
            lanes.directions.z.to_array(),
            lanes.t_max.to_array(),
        );
        std::array::from_fn(|lane| Ray {
            origin: self.origin,
            direction: DVec3::new(dx[lane], dy[lane], dz[lane]),
            t_max: limit[lane],
        })
    }

    /// [`DiscShadowRays::ray_towards`] of four points, for
    /// other CPUs (where [`PatternShadowRays`] is not used: the function
    /// only has to exist).
    #[cfg(not(target_arch = "x86_64"))]
    fn rays_towards_one_by_one(&self, discs: &DiscPointLanes) -> ([Ray; DISC_POINT_BATCH], u32) {
        let mut rays = [Ray::default(); DISC_POINT_BATCH];
        let mut below_bits = 0;
        for lane in 0..DISC_POINT_BATCH {
            match self.ray_towards(glam::DVec2::new(discs.x[lane], discs.y[lane])) {
                Some(ray) => rays[lane] = ray,
                None => below_bits |= 1 << lane,
            }
        }
        (rays, below_bits)
    }
}

/// A batch of soft-shadow rays as [`DiscShadowRays::batch_avx2`] leaves it.
/// (Returned by value and taken apart at once, never stored: the size of
/// the rarer variant costs nothing.)
#[cfg(target_arch = "x86_64")]
#[allow(clippy::large_enum_variant)]
enum BatchOfRays {
    /// The blocked lanes, every answer of the batch.
    Answered(u32),
    /// The rays, to be tested one by one, and the lanes below the horizon.
    OneByOne([Ray; DISC_POINT_BATCH], u32),
}

/// Four disc points side by side: point `i` is `(x[i], y[i])`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct DiscPointLanes {
    x: [f64; DISC_POINT_BATCH],
    y: [f64; DISC_POINT_BATCH],
}

/// The rays of [`DiscShadowRays`] to the points of one disc pattern, for
/// CPUs with AVX2 (elsewhere the points are made one at a time, which is
/// faster there). The estimate asks for the rays in order from 0, so the
/// points are made up to a chunk at a time ([`disc_point_chunk_end`]), in
/// vector lanes, and their rays aimed [`DISC_POINT_BATCH`] side by side;
/// where the world's accelerator tests a bundle's rays side by side too
/// (the linear scan), a batch's answers come from one test of its four
/// rays. An estimate that stops early leaves at most the rest of one
/// batch unused.
struct PatternShadowRays<'a, 'b> {
    rays: &'a DiscShadowRays<'b>,
    pattern: &'a DiscPoints,
    hint: &'a mut Option<u32>,
    /// The estimate's rays (a last batch tests only the lanes below it).
    ray_count: u32,
    early_exit: bool,
    /// Points `chunk_start .. chunk_end` of the pattern.
    chunk: DiscPointChunk,
    chunk_start: u32,
    chunk_end: u32,
    /// The rays to points `batch_start .. batch_start + DISC_POINT_BATCH`,
    /// once `batch_made`, where they are tested one by one (`!answered`).
    batch: [Ray; DISC_POINT_BATCH],
    /// The batch's points whose ray counts as blocked (bit `i`: lane `i`):
    /// below the side's horizon, and once `answered`, occluded.
    blocked: u32,
    /// Whether `blocked` holds every answer of the batch.
    answered: bool,
    batch_start: u32,
    batch_made: bool,
}

impl<'a, 'b> PatternShadowRays<'a, 'b> {
    #[inline(always)]
    fn new(
        rays: &'a DiscShadowRays<'b>,
        pattern: &'a DiscPoints,
        hint: &'a mut Option<u32>,
        ray_count: u32,
        early_exit: bool,
    ) -> Self {
        PatternShadowRays {
            rays,
            pattern,
            hint,
            ray_count,
            early_exit,
            chunk: DiscPointChunk::default(),
            chunk_start: 0,
            chunk_end: 0,
            batch: [Ray::default(); DISC_POINT_BATCH],
            blocked: 0,
            answered: false,
            batch_start: 0,
            batch_made: false,
        }
    }

    /// Makes the batch of rays from point `first` on.
    #[inline(always)]
    fn make_batch(&mut self, first: u32) {
        if !(self.chunk_start..self.chunk_end).contains(&first) {
            let end = disc_point_chunk_end(first, self.ray_count, self.early_exit);
            let batches = (end - first) as usize / DISC_POINT_BATCH;
            self.chunk = self.pattern.point_chunk(first, batches);
            (self.chunk_start, self.chunk_end) = (first, end);
        }
        let offset = (first - self.chunk_start) as usize;
        let mut points = DiscPointLanes::default();
        points
            .x
            .copy_from_slice(&self.chunk.x[offset..offset + DISC_POINT_BATCH]);
        points
            .y
            .copy_from_slice(&self.chunk.y[offset..offset + DISC_POINT_BATCH]);
        #[cfg(target_arch = "x86_64")]
        {
            let rays = self.rays;
            // The lanes of rays the estimate may ask for.
            let asked = (1u32 << self.ray_count.saturating_sub(first).min(DISC_POINT_BATCH as u32)) - 1;
            // SAFETY: the estimate makes this type only where the CPU has
            // AVX2 and FMA.
            match unsafe { rays.batch_avx2(&points, asked) } {
                BatchOfRays::Answered(blocked) => (self.blocked, self.answered) = (blocked, true),
                BatchOfRays::OneByOne(batch, below_horizon) => {
                    (self.batch, self.blocked, self.answered) = (batch, below_horizon, false)
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let (batch, below_horizon) = self.rays.rays_towards_one_by_one(&points);
            (self.batch, self.blocked, self.answered) = (batch, below_horizon, false);
        }
        self.batch_start = first;
        self.batch_made = true;
    }
}

impl ShadowRays for PatternShadowRays<'_, '_> {
    #[inline(always)]
    fn occluded(&mut self, index: u32) -> bool {
        let mut lane = index.wrapping_sub(self.batch_start) as usize;
        if !self.batch_made || lane >= DISC_POINT_BATCH {
            self.make_batch(index);
            lane = 0;
        }
        if self.answered || self.blocked & (1 << lane) != 0 {
            return self.blocked & (1 << lane) != 0;
        }
        let rays = self.rays;
        rays.world
            .occluded_in_bundle(rays.bundle, &self.batch[lane], self.hint)
    }

    #[inline(always)]
    fn blocked_among(&mut self, first: u32, count: u32) -> u32 {
        let (mut index, end) = (first, first + count);
        let mut blocked = 0;
        while index < end {
            let mut lane = index.wrapping_sub(self.batch_start);
            if !self.batch_made || lane >= DISC_POINT_BATCH as u32 {
                self.make_batch(index);
                lane = 0;
            }
            // The lanes of this batch in the run.
            let lanes = (DISC_POINT_BATCH as u32 - lane).min(end - index);
            if self.answered {
                let run = ((1u32 << lanes) - 1) << lane;
                blocked += (self.blocked & run).count_ones();
            } else {
                let rays = self.rays;
                for lane in lane..lane + lanes {
                    let lane_blocked = self.blocked & (1 << lane) != 0
                        || rays
                            .world
                            .occluded_in_bundle(rays.bundle, &self.batch[lane as usize], self.hint);
                    blocked += u32::from(lane_blocked);
                }
            }
            index += lanes;
        }
        blocked
    }
}

/// At a false interface (leaving a dielectric that is not the innermost
/// medium the ray is in) the ray goes on unbent and unshaded, without that
/// medium; see [`super::media`].
#[inline(always)]
fn past_false_interface(
    world: &World,
    hit: &SurfaceHit,
    current: &PendingRay,
    weight: Color,
) -> Option<PendingRay> {
    // A ray in air (every camera ray) is inside no medium to leave.
    if current.media.is_air() {
        return None;
    }
    let primitive = &world.primitives[hit.primitive];
    let material = world.material_index(hit);
    let leaving = current.ray.direction.dot(hit.point.normal) >= 0.0;
    let false_interface = primitive.encloses_volume
        && world.materials[material].is_dielectric()
        && leaving
        && current.media.current() != Some(material)
        && current.media.contains(material);
    if !false_interface {
        return None;
    }
    let media = current.media.left(material);
    Some(PendingRay {
        ray: hit.point.spawn_ray(current.ray.direction),
        weight,
        extinction: medium_absorption(world, &media),
        media,
        ..*current
    })
}

/// The differential of a ray that goes straight on past a surface.
fn passed_through(
    differential: Option<&RayDifferential>,
    offsets: Option<&OffsetHits>,
) -> Option<RayDifferential> {
    Some(differentials::passed_through(differential?, offsets?))
}

/// Absorption per unit length inside the innermost medium (0 in air).
fn medium_absorption(world: &World, media: &MediumStack) -> Color {
    media
        .current()
        .map_or(Color::ZERO, |material| world.materials[material].absorption)
}

/// Refractive index of a medium (1 for air).
fn medium_index(world: &World, medium: Option<usize>) -> f64 {
    medium
        .and_then(|material| world.materials[material].refractive_index)
        .unwrap_or(1.0)
}

/// How a secondary ray's differential follows from its parent's.
#[derive(Clone, Copy, Debug)]
enum Bend {
    Reflected,
    Refracted(f64),
    Straight,
}

/// What the secondary rays of one hit share, and the work list they go on.
struct SecondaryRays<'a, O: TraceObserver> {
    world: &'a World,
    hit: &'a SurfaceHit,
    parent: &'a PendingRay,
    parent_differential: Option<&'a RayDifferential>,
    /// The parent's weight at the hit (with the segment's attenuation).
    weight: Color,
    offsets: Option<&'a OffsetHits>,
    facing_at_hit: DVec3,
    pending: &'a mut WorkList,
    observer: &'a mut O,
}

impl<O: TraceObserver> SecondaryRays<'_, O> {
    /// Queues the ray leaving the hit in `new_direction` with `share` of
    /// the parent's weight, unless that weight falls below
    /// [`MIN_RAY_WEIGHT`]. (A method rather than a closure so that it is
    /// inlined into the pixel loop's CPU-specific build, see `render::cpu`.)
    #[inline(always)]
    fn push(
        &mut self,
        new_direction: DVec3,
        share: Color,
        kind: RayKind,
        media: MediumStack,
        falloff: f64,
        bend: Bend,
    ) {
        let weight = self.weight * share;
        let queued = weight.max_element() >= MIN_RAY_WEIGHT;
        if O::ACTIVE {
            self.observer.ray_queued(kind, share, weight, queued);
        }
        if queued {
            let facing_at_hit = self.facing_at_hit;
            let differential = match (self.parent_differential, self.offsets) {
                (Some(d), Some(o)) => match bend {
                    Bend::Reflected => Some(differentials::reflected(d, o, facing_at_hit)),
                    Bend::Refracted(eta) => differentials::refracted(d, o, facing_at_hit, eta),
                    Bend::Straight => Some(differentials::passed_through(d, o)),
                },
                _ => None,
            };
            self.pending.push(
                PendingRay {
                    ray: self.hit.point.spawn_ray(new_direction),
                    weight,
                    depth: self.parent.depth + 1,
                    kind,
                    extinction: medium_absorption(self.world, &media) + Color::splat(falloff),
                    media,
                },
                differential,
            );
        }
    }
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn spawn_secondary_rays<O: TraceObserver>(
    world: &World,
    settings: &RenderSettings,
    hit: &SurfaceHit,
    parent: &PendingRay,
    parent_differential: Option<&RayDifferential>,
    weight: Color,
    material: &Material,
    offsets: Option<&OffsetHits>,
    pending: &mut WorkList,
    observer: &mut O,
) {
    // Most surfaces of most scenes spawn nothing: answer that before any
    // of the set-up below (which the optimiser would otherwise hoist).
    if !material.spawns_rays(settings.mode.reflection, settings.mode.refraction) {
        return;
    }
    let direction = parent.ray.direction;
    let facing_at_hit = facing_normal(hit.point.normal, direction);
    let mut spawner = SecondaryRays {
        world,
        hit,
        parent,
        parent_differential,
        weight,
        offsets,
        facing_at_hit,
        pending,
        observer,
    };
    let primitive = &world.primitives[hit.primitive];
    match material.refractive_index {
        Some(index) if settings.mode.reflection || settings.mode.refraction => {
            let entering = direction.dot(hit.point.normal) < 0.0;
            let side = facing_normal(hit.point.normal, direction);
            let normal = shading_normal_on_side(&hit.point, side);
            if !primitive.encloses_volume {
                // An open surface has no inside: it is a thin sheet whose
                // two faces reflect the Fresnel share with every internal
                // bounce, 2R / (1 + R), and pass the rest undeviated.
                let cos_incident = (-direction.dot(normal)).clamp(0.0, 1.0);
                let single = fresnel_dielectric(cos_incident, 1.0 / index);
                let reflectance = 2.0 * single / (1.0 + single);
                if settings.mode.reflection {
                    let share = Color::splat(reflectance);
                    spawner.push(
                        reflect_on_side(direction, normal, side),
                        share,
                        RayKind::Reflection,
                        parent.media,
                        0.0,
                        Bend::Reflected,
                    );
                }
                if settings.mode.refraction {
                    let share = Color::splat(1.0 - reflectance);
                    spawner.push(
                        direction,
                        share,
                        RayKind::Refraction,
                        parent.media,
                        0.0,
                        Bend::Straight,
                    );
                }
                return;
            }
            let this = world.material_index(hit);
            // Indices on the incident and the transmitted side, and the
            // media the transmitted ray is in.
            let (incident_index, transmitted_index, transmitted_media) = if entering {
                (
                    medium_index(world, parent.media.current()),
                    index,
                    parent.media.entered(this),
                )
            } else if parent.media.current() == Some(this) {
                (
                    index,
                    medium_index(world, parent.media.outside_current()),
                    parent.media.left(this),
                )
            } else {
                // Leaving a solid the ray was not known to be in (the camera
                // starts inside it): the far side is the current medium.
                (index, medium_index(world, parent.media.current()), parent.media)
            };
            let eta_ratio = incident_index / transmitted_index;
            let cos_incident = (-direction.dot(normal)).clamp(0.0, 1.0);
            let reflectance = fresnel_dielectric(cos_incident, eta_ratio);
            if settings.mode.reflection {
                spawner.push(
                    reflect_on_side(direction, normal, side),
                    Color::splat(reflectance),
                    RayKind::Reflection,
                    parent.media,
                    0.0,
                    Bend::Reflected,
                );
            }
            if settings.mode.refraction
                && let Some(cos_refracted) = refracted_cosine(cos_incident, eta_ratio)
            {
                let mut refracted =
                    (direction * eta_ratio + normal * (eta_ratio * cos_incident - cos_refracted)).normalize();
                // A smooth normal must not send the refracted ray back out
                // of the side it came from; the geometric normal decides.
                if normal != side && refracted.dot(side) >= 0.0 {
                    let cos_geometric = (-direction.dot(side)).clamp(0.0, 1.0);
                    if let Some(cos_t) = refracted_cosine(cos_geometric, eta_ratio) {
                        refracted =
                            (direction * eta_ratio + side * (eta_ratio * cos_geometric - cos_t)).normalize();
                    }
                }
                spawner.push(
                    refracted,
                    Color::splat(1.0 - reflectance),
                    RayKind::Refraction,
                    transmitted_media,
                    0.0,
                    Bend::Refracted(eta_ratio),
                );
            }
        }
        Some(_) => {}
        None if settings.mode.reflection && material.reflectivity > 0.0 => {
            let falloff = if material.perfect_mirror {
                0.0
            } else {
                material.reflection_falloff
            };
            let side = facing_normal(hit.point.normal, direction);
            let normal = shading_normal_on_side(&hit.point, side);
            spawner.push(
                reflect_on_side(direction, normal, side),
                Color::splat(material.reflectivity),
                RayKind::Reflection,
                parent.media,
                falloff,
                Bend::Reflected,
            );
        }
        None => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shading::light::LightKind;

    /// The rays of a soft shadow aimed four at a time (the AVX2 batch) are
    /// the rays [`DiscShadowRays::occluded_towards`] aims one by one, bit
    /// for bit, with the same points below the horizon: at scales from
    /// 1e-6 to 1e6, with lights whose disc straddles the horizon.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn disc_rays_side_by_side_are_the_lone_rays() {
        if !crate::cpu_features::has_avx2_and_fma() {
            eprintln!("this CPU has no AVX2 and FMA: the batch is not used here");
            return;
        }
        let world = World {
            background: Color::ZERO,
            ambient: Color::ZERO,
            materials: Vec::new(),
            lights: Vec::new(),
            primitives: Vec::new(),
            shared: Default::default(),
            elements: Vec::new(),
            images: Vec::new(),
            accelerator: Default::default(),
            accelerator_summary: Default::default(),
            needs_footprints: false,
        };
        let bundle = ShadowBundle::default();
        let mut uniform = crate::geometry::shapes::test_support::signed_uniforms(0x7d3a_91c4_0be2_5f18u64);
        let (mut lanes, mut below) = (0, 0);
        for scale in [1e-6, 1e-3, 1.0, 1e3, 1e6] {
            for _ in 0..2000 {
                let normal = DVec3::new(uniform(), uniform(), uniform()).normalize_or(DVec3::Y);
                let position = DVec3::new(uniform(), uniform(), uniform()) * scale;
                let point = SurfacePoint {
                    position,
                    normal,
                    shading_normal: normal,
                    error_bound: crate::geometry::ray::position_error_bound(position.abs().max_element()),
                };
                // A light above the point, some of them so low and wide
                // that part of the disc lies below the horizon.
                let height = if uniform() > 0.0 { 2.0 } else { 0.05 };
                let light = Light {
                    position: position
                        + (normal * height + DVec3::new(uniform(), uniform(), uniform())) * scale,
                    radiance: Color::ONE,
                    radius: (0.3 + uniform().abs()) * scale,
                    kind: LightKind::Point,
                };
                let side = if uniform() > -0.8 { normal } else { -normal };
                let light_direction = (light.position - position).normalize_or(normal);
                let (disc_u, disc_v) = orthonormal_basis(light_direction);
                let rays = DiscShadowRays {
                    world: &world,
                    bundle: &bundle,
                    point: &point,
                    side,
                    side_against_normal: side != point.normal,
                    origin: point.offset_origin_on_side(side),
                    light: &light,
                    disc_u,
                    disc_v,
                };
                let pattern = DiscPoints::new(uniform().to_bits() as u32);
                let first = (uniform().abs() * 100.0) as u32;
                let discs = pattern.point_batch(first);
                let points = DiscPointLanes {
                    x: discs.map(|disc| disc.x),
                    y: discs.map(|disc| disc.y),
                };
                // SAFETY: the CPU has AVX2 and FMA (checked above).
                let (batch, below_bits) = unsafe { rays.rays_towards_avx2(&points) };
                for lane in 0..DISC_POINT_BATCH {
                    let offset = discs[lane] * light.radius;
                    let target = light.position + disc_u * offset.x + disc_v * offset.y;
                    let lone_below = !point.points_to_side(target - position, rays.side_against_normal);
                    assert_eq!(below_bits & (1 << lane) != 0, lone_below, "scale {scale}");
                    if lone_below {
                        below += 1;
                        continue;
                    }
                    let lone = crate::geometry::ray::shadow_ray_from_offset_origin(rays.origin, target, side);
                    assert_eq!(
                        batch[lane].origin.to_array().map(f64::to_bits),
                        lone.origin.to_array().map(f64::to_bits)
                    );
                    assert_eq!(
                        batch[lane].direction.to_array().map(f64::to_bits),
                        lone.direction.to_array().map(f64::to_bits),
                        "scale {scale}"
                    );
                    // Equal, and the same bits but where both are zeros.
                    assert_eq!(batch[lane].t_max, lone.t_max, "scale {scale}");
                    assert!(batch[lane].t_max == 0.0 || batch[lane].t_max.to_bits() == lone.t_max.to_bits());
                    lanes += 1;
                }
            }
        }
        assert!(below > 500 && lanes > 20_000, "{below} below, {lanes} compared");
    }
}
