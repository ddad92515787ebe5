//! A camera packet's four first hits shaded side by side in AVX2 lanes.
//!
//! The scalar tracer shades one camera sample after another, and each
//! sample is a long chain of dependent operations (the hit's surface point,
//! the light's direction with its square root and division, the shadow ray,
//! the Phong terms) that one sample runs alone: about 950 instructions, too
//! many for the processor to overlap one sample's chain with the next
//! one's (docs/performance.md, nineteenth and twenty-first rounds). Here the
//! four samples of a camera packet whose hits the linear scan found side by
//! side go through those steps together, one sample per lane, from the
//! surface points to the colours, with the values kept in registers.
//!
//! It covers the common case and leaves the rest to the tracer: hits on
//! world-space planes and spheres and on capped hyperboloids in place or
//! moved by a translation (or misses), materials that spawn no secondary
//! rays (textured or not: a render that follows no footprints looks its
//! textures up at the hit, one lane at a time), point lights, hard
//! shadows or none, and no observer. A packet with any other lane
//! returns `None`, and the caller traces its samples one by one.
//!
//! Every lane gets the scalar tracer's operations in its order, so the
//! colours and the rays counted are the tracer's, bit for bit
//! (`packet_shading_gives_the_tracers_bits`). Only the order in which the
//! scan tests a shadow ray's primitives differs, which never changes an
//! any-hit answer.

#[cfg(target_arch = "x86_64")]
pub use avx2::shade_camera_packet_avx2;

/// Whether a render's packets may be shaded side by side: it follows no
/// footprints, casts hard shadows or none, its lights are points, and
/// some material can be shaded in the lanes (so that a scene of textures
/// and glass does not try every packet in vain).
#[inline(always)]
pub fn packet_shading_applies(world: &crate::world::World, settings: &crate::render::RenderSettings) -> bool {
    !world.needs_footprints
        && settings.sampling.soft_shadow_rays.is_none()
        && world
            .lights
            .iter()
            .all(|light| matches!(light.kind, crate::shading::light::LightKind::Point))
        && world
            .materials
            .iter()
            .any(|material| shades_in_lanes(material, settings))
}

/// Whether a hit on `material` can be shaded in the lanes: it spawns no
/// reflected or refracted ray in this render. (A texture is looked up at
/// the hit, which is all a render that follows no footprints does.)
#[inline(always)]
fn shades_in_lanes(
    material: &crate::shading::material::Material,
    settings: &crate::render::RenderSettings,
) -> bool {
    let spawns_rays = material.spawns_rays(settings.mode.reflection, settings.mode.refraction);
    !(spawns_rays && settings.reflection_depth > 0)
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use crate::accel::linear::ShadowRayLanes;
    use crate::accel::primitive::{PrimitiveShape, SURFACE_PART};
    use crate::accel::{Accelerator, PACKET_RAYS};
    use crate::color::Color;
    use crate::geometry::lanes::avx::{F64x4Avx, MaskAvx};
    use crate::geometry::lanes::{LANES, Lane};
    use crate::geometry::ray::{POSITION_ERROR_ULPS, Ray};
    use crate::geometry::shapes::Shape;
    use crate::integrator::RayCounts;
    use crate::render::RenderSettings;
    use crate::world::World;

    /// Three numbers per lane: a position, a direction or a colour.
    #[derive(Clone, Copy)]
    struct Triple {
        x: F64x4Avx,
        y: F64x4Avx,
        z: F64x4Avx,
    }

    impl Triple {
        #[inline(always)]
        fn add(self, other: Triple) -> Triple {
            Triple {
                x: self.x + other.x,
                y: self.y + other.y,
                z: self.z + other.z,
            }
        }
        #[inline(always)]
        fn sub(self, other: Triple) -> Triple {
            Triple {
                x: self.x - other.x,
                y: self.y - other.y,
                z: self.z - other.z,
            }
        }
        /// Lane-wise products, component by component.
        #[inline(always)]
        fn mul(self, other: Triple) -> Triple {
            Triple {
                x: self.x * other.x,
                y: self.y * other.y,
                z: self.z * other.z,
            }
        }
        #[inline(always)]
        fn scale(self, factor: F64x4Avx) -> Triple {
            Triple {
                x: self.x * factor,
                y: self.y * factor,
                z: self.z * factor,
            }
        }
        #[inline(always)]
        fn divide(self, divisor: F64x4Avx) -> Triple {
            Triple {
                x: self.x / divisor,
                y: self.y / divisor,
                z: self.z / divisor,
            }
        }
        #[inline(always)]
        fn negate(self) -> Triple {
            Triple {
                x: -self.x,
                y: -self.y,
                z: -self.z,
            }
        }
        /// glam's `dot`: `(x x') + (y y') + (z z')`.
        #[inline(always)]
        fn dot(self, other: Triple) -> F64x4Avx {
            self.x * other.x + self.y * other.y + self.z * other.z
        }
        /// glam's `abs().max_element()`: `max(max(|x|, |y|), |z|)` with
        /// `max(a, b) = if a > b { a } else { b }`.
        #[inline(always)]
        fn max_abs_component(self) -> F64x4Avx {
            let (x, y, z) = (self.x.abs(), self.y.abs(), self.z.abs());
            let larger = F64x4Avx::select(x.greater_than(y), x, y);
            F64x4Avx::select(larger.greater_than(z), larger, z)
        }
        #[inline(always)]
        fn select(mask: MaskAvx, when_true: Triple, when_false: Triple) -> Triple {
            Triple {
                x: F64x4Avx::select(mask, when_true.x, when_false.x),
                y: F64x4Avx::select(mask, when_true.y, when_false.y),
                z: F64x4Avx::select(mask, when_true.z, when_false.z),
            }
        }
        /// Per lane, whether any component differs (`DVec3`'s `!=`).
        #[inline(always)]
        fn differs(self, other: Triple) -> MaskAvx {
            F64x4Avx::either(
                F64x4Avx::not(self.x.equal(other.x)),
                F64x4Avx::either(
                    F64x4Avx::not(self.y.equal(other.y)),
                    F64x4Avx::not(self.z.equal(other.z)),
                ),
            )
        }
        /// `HyperboloidSurface::gradient` at this point: `(2 x, g y, 2 z)`
        /// with `g = -2 slope slope` per lane.
        #[inline(always)]
        fn hyperboloid_gradient(self, two: F64x4Avx, gradient_y: F64x4Avx) -> Triple {
            Triple {
                x: two * self.x,
                y: gradient_y * self.y,
                z: two * self.z,
            }
        }
        #[inline(always)]
        fn to_arrays(self) -> [[f64; LANES]; 3] {
            [self.x.to_array(), self.y.to_array(), self.z.to_array()]
        }
    }

    /// Four numbers, one per lane.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[inline(always)]
    unsafe fn load(numbers: [f64; LANES]) -> F64x4Avx {
        // SAFETY: the caller's contract.
        unsafe { F64x4Avx::load(numbers) }
    }

    /// The same vector in every lane.
    #[inline(always)]
    fn splat(zero: F64x4Avx, v: glam::DVec3) -> Triple {
        Triple {
            x: zero.constant(v.x),
            y: zero.constant(v.y),
            z: zero.constant(v.z),
        }
    }

    /// Four vectors, one per lane.
    #[inline(always)]
    unsafe fn lanes_of(vectors: &[glam::DVec3; LANES]) -> Triple {
        // SAFETY: the caller runs where the CPU has AVX2 and FMA.
        unsafe {
            Triple {
                x: F64x4Avx::load(vectors.map(|v| v.x)),
                y: F64x4Avx::load(vectors.map(|v| v.y)),
                z: F64x4Avx::load(vectors.map(|v| v.z)),
            }
        }
    }

    /// A lane mask from bits (lane `i` in bit `i`).
    #[inline(always)]
    fn mask_of(zero: F64x4Avx, bits: u32) -> MaskAvx {
        let mut numbers = [0.0; LANES];
        for (lane, number) in numbers.iter_mut().enumerate() {
            *number = if bits & (1 << lane) != 0 { 1.0 } else { 0.0 };
        }
        // SAFETY: a lane value exists only where the CPU has AVX2.
        unsafe { F64x4Avx::load(numbers) }.greater_than(zero)
    }

    /// What the lanes need of one lane's hit, gathered one lane at a time.
    #[derive(Clone, Copy, Default)]
    struct LaneHit {
        t: f64,
        /// The plane's point, the sphere's centre or the cap's centre (in
        /// object space for a cap).
        point: glam::DVec3,
        /// The plane's or the cap's normal (zero for a sphere).
        plane_normal: glam::DVec3,
        /// The sphere's radius, or the hyperboloid's waist radius.
        radius: f64,
        /// A hyperboloid's `slope * slope`, `-2 slope slope` (the
        /// gradient's y factor, in the order the scalar code rounds it)
        /// and `waist_radius * waist_radius`.
        slope_squared: f64,
        gradient_y: f64,
        waist_squared: f64,
        /// A placement by translation: into object space, back to world
        /// space, and its error magnification (see
        /// [`crate::geometry::transform::Transform::translations`]).
        to_object: glam::DVec3,
        to_world: glam::DVec3,
        magnification: f64,
        primitive: u32,
        part: u32,
        /// The material's index in the world.
        material: usize,
        ambient: Color,
        diffuse: Color,
        specular: Color,
        shininess: f64,
    }

    /// Lane `lane`'s hit gathered into `hit`, as the bits of `kinds`
    /// record it: `None` where the lane needs the scalar tracer (a shape
    /// the lanes do not make, a placement other than a translation).
    #[inline(always)]
    fn gather_shape(
        world: &World,
        (index, part): (u32, u32),
        lane: usize,
        hit: &mut LaneHit,
        kinds: &mut LaneKinds,
    ) -> Option<()> {
        let primitive = &world.primitives[index as usize];
        match &primitive.shape {
            PrimitiveShape::Single(Shape::Plane(plane)) if primitive.transform.is_none() => {
                (hit.point, hit.plane_normal) = (plane.point, plane.normal);
            }
            PrimitiveShape::Single(Shape::Sphere(sphere)) if primitive.transform.is_none() => {
                (hit.point, hit.radius) = (sphere.center, sphere.radius);
                kinds.sphere |= 1 << lane;
            }
            PrimitiveShape::CappedHyperboloid(capped) => {
                if let Some(transform) = primitive.transform(&world.shared) {
                    (hit.to_object, hit.to_world, hit.magnification) = transform.translations()?;
                    kinds.placed |= 1 << lane;
                }
                if part == SURFACE_PART {
                    let surface = &capped.surface;
                    hit.radius = surface.waist_radius;
                    hit.slope_squared = surface.slope * surface.slope;
                    hit.gradient_y = -2.0 * surface.slope * surface.slope;
                    hit.waist_squared = surface.waist_radius * surface.waist_radius;
                    kinds.hyperboloid |= 1 << lane;
                } else {
                    let cap = capped.cap(part);
                    (hit.point, hit.plane_normal) = (cap.center, cap.normal);
                }
            }
            _ => return None,
        }
        Some(())
    }

    /// Which lanes hold which kind of hit, lane `i` in bit `i` (a lane in
    /// none of them is a plane or a cap, or a miss).
    #[derive(Clone, Copy, Default)]
    struct LaneKinds {
        sphere: u32,
        hyperboloid: u32,
        /// Placed by a translation (their points made in object space).
        placed: u32,
        /// On a textured material.
        textured: u32,
    }

    /// The colours of the four camera samples whose rays are `rays` and
    /// whose nearest hits (as the linear scan found them side by side) are
    /// `first_hits`, the rays they cast counted in `counts`; `None` (and
    /// nothing counted) where some lane needs the scalar tracer. The
    /// render must satisfy [`super::packet_shading_applies`].
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub unsafe fn shade_camera_packet_avx2(
        world: &World,
        settings: &RenderSettings,
        rays: &[Ray; PACKET_RAYS],
        first_hits: &[Option<(f64, u32, u32)>; PACKET_RAYS],
        counts: &mut RayCounts,
    ) -> Option<[Color; PACKET_RAYS]> {
        let Accelerator::Linear(scan) = &world.accelerator else {
            return None;
        };
        let mode = &settings.mode;
        let mut hits = [LaneHit::default(); LANES];
        let mut kinds = LaneKinds::default();
        let (mut hit_bits, mut reflects_bits, mut specular_bits) = (0u32, 0u32, 0u32);
        for lane in 0..LANES {
            let Some((t, part, index)) = first_hits[lane] else {
                continue;
            };
            let material_index = world.primitives[index as usize].material_of_part(part, &world.shared);
            let material = &world.materials[material_index];
            if !super::shades_in_lanes(material, settings) {
                return None;
            }
            let hit = &mut hits[lane];
            (hit.t, hit.primitive, hit.part, hit.material) = (t, index, part, material_index);
            if material.texture.is_some() {
                kinds.textured |= 1 << lane;
            }
            gather_shape(world, (index, part), lane, hit, &mut kinds)?;
            (hit.ambient, hit.diffuse, hit.specular, hit.shininess) = (
                material.ambient,
                material.diffuse,
                material.specular,
                material.shininess,
            );
            hit_bits |= 1 << lane;
            if material.reflects_direct_light(mode.full_phong) {
                reflects_bits |= 1 << lane;
            }
            if mode.full_phong && material.specular != Color::ZERO {
                specular_bits |= 1 << lane;
            }
        }
        counts.camera += PACKET_RAYS as u64;
        // SAFETY (every `load` and `lanes_of`): the CPU has AVX2 and FMA.
        let zero = unsafe { load([0.0; LANES]) };
        let one = zero.constant(1.0);
        let error_ulps = zero.constant(POSITION_ERROR_ULPS * f64::EPSILON);
        let origin = unsafe { lanes_of(&rays.map(|ray| ray.origin)) };
        let direction = unsafe { lanes_of(&rays.map(|ray| ray.direction)) };
        let t = unsafe { load(hits.map(|hit| hit.t)) };
        let point = unsafe { lanes_of(&hits.map(|hit| hit.point)) };
        let is_sphere = mask_of(zero, kinds.sphere);

        // `Ray::at` of the ray in the hit's object space (the world ray
        // moved by a placement's translation), then each shape's
        // `surface_point` there.
        let placed = mask_of(zero, kinds.placed);
        let object_origin = if kinds.placed != 0 {
            let to_object = unsafe { lanes_of(&hits.map(|hit| hit.to_object)) };
            Triple::select(placed, origin.add(to_object), origin)
        } else {
            origin
        };
        let raw = object_origin.add(direction.scale(t));
        let plane_normal = unsafe { lanes_of(&hits.map(|hit| hit.plane_normal)) };
        // `point_on_plane` (planes and caps): the point projected back
        // onto the plane.
        let plane_position = raw.sub(plane_normal.scale(plane_normal.dot(raw.sub(point))));
        let plane_error = error_ulps * (plane_position.max_abs_component() + point.max_abs_component());
        // `Sphere::surface_point`: the point reprojected onto the sphere.
        let radius = unsafe { load(hits.map(|hit| hit.radius)) };
        let outward = raw.sub(point);
        let length = outward.dot(outward).sqrt();
        let sphere_normal = Triple::select(
            length.greater_than(zero),
            outward.divide(length),
            splat(zero, glam::DVec3::Y),
        );
        let sphere_position = point.add(sphere_normal.scale(radius));
        let sphere_error = error_ulps * (point.max_abs_component() + radius);
        let mut position = Triple::select(is_sphere, sphere_position, plane_position);
        let mut normal = Triple::select(is_sphere, sphere_normal, plane_normal);
        let mut error_bound = F64x4Avx::select(is_sphere, sphere_error, plane_error);
        if kinds.hyperboloid != 0 {
            // `HyperboloidSurface::surface_point`: one Newton step along
            // the gradient onto the surface, the gradient there normalised.
            let is_hyperboloid = mask_of(zero, kinds.hyperboloid);
            let slope_squared = unsafe { load(hits.map(|hit| hit.slope_squared)) };
            let gradient_y = unsafe { load(hits.map(|hit| hit.gradient_y)) };
            let waist_squared = unsafe { load(hits.map(|hit| hit.waist_squared)) };
            let two = zero.constant(2.0);
            let raw_gradient = raw.hyperboloid_gradient(two, gradient_y);
            let gradient_squared = raw_gradient.dot(raw_gradient);
            let implicit = raw.x * raw.x + raw.z * raw.z - slope_squared * raw.y * raw.y - waist_squared;
            let stepped = raw.sub(raw_gradient.scale(implicit / gradient_squared));
            let surface_position = Triple::select(gradient_squared.greater_than(zero), stepped, raw);
            let direction_of_normal = surface_position.hyperboloid_gradient(two, gradient_y);
            let normal_length_squared = direction_of_normal.dot(direction_of_normal);
            let surface_normal = Triple::select(
                normal_length_squared.greater_than(zero),
                direction_of_normal.scale(one / normal_length_squared.sqrt()),
                splat(zero, glam::DVec3::X),
            );
            let surface_error = error_ulps * (surface_position.max_abs_component() + radius);
            position = Triple::select(is_hyperboloid, surface_position, position);
            normal = Triple::select(is_hyperboloid, surface_normal, normal);
            error_bound = F64x4Avx::select(is_hyperboloid, surface_error, error_bound);
        }
        // Where a texture is looked up: the point in object space.
        let object_position = position;
        if kinds.placed != 0 {
            // `Primitive::surface_point` back in world space:
            // `point_to_world`, `normal_to_world` (renormalised) and
            // `error_bound_to_world`.
            let to_world = unsafe { lanes_of(&hits.map(|hit| hit.to_world)) };
            let magnification = unsafe { load(hits.map(|hit| hit.magnification)) };
            let world_position = position.add(to_world);
            let world_normal = normal.scale(one / normal.dot(normal).sqrt());
            let world_error = error_bound * magnification + error_ulps * world_position.max_abs_component();
            position = Triple::select(placed, world_position, position);
            normal = Triple::select(placed, world_normal, normal);
            error_bound = F64x4Avx::select(placed, world_error, error_bound);
        }

        // `shade_direct`: sides, the ambient term, then each light.
        // `facing_normal` (the geometric normal on the ray's side) and
        // `shading_normal_on_side` (the shading normal, here the same,
        // turned to that side).
        let facing = Triple::select(zero.greater_than(normal.dot(direction)), normal, normal.negate());
        let shading = Triple::select(zero.greater_than(normal.dot(facing)), normal.negate(), normal);
        let against_normal = facing.differs(normal);
        let to_viewer = direction.negate();
        let ambient = unsafe { lanes_of(&hits.map(|hit| hit.ambient)) };
        let mut color = ambient.mul(splat(zero, world.ambient));
        let lit_lanes = hit_bits & reflects_bits;
        if lit_lanes != 0 {
            let diffuse = unsafe { lanes_of(&hits.map(|hit| hit.diffuse)) };
            let specular = unsafe { lanes_of(&hits.map(|hit| hit.specular)) };
            // `SurfacePoint::offset_distance`.
            let offset_distance = error_bound * (normal.x.abs() + normal.y.abs() + normal.z.abs());
            let shadow_origin = position.add(facing.scale(offset_distance));
            let casts_shadow_rays = mode.shadow;
            for light in &world.lights {
                // `light_towards_side`.
                let to_light = splat(zero, light.position).sub(position);
                let below_normal = zero.greater_than(normal.dot(to_light));
                // `(n.l < 0) == against_normal`.
                let on_side = F64x4Avx::not(F64x4Avx::either(
                    F64x4Avx::both(below_normal, F64x4Avx::not(against_normal)),
                    F64x4Avx::both(F64x4Avx::not(below_normal), against_normal),
                ));
                let distance = to_light.dot(to_light).sqrt();
                let apart = F64x4Avx::not(distance.equal(zero));
                let light_direction = to_light.divide(distance);
                let active = lit_lanes & F64x4Avx::both(on_side, apart).bits();
                if active == 0 {
                    continue;
                }
                let mut seen = active;
                if casts_shadow_rays {
                    counts.light_queries += u64::from(active.count_ones());
                    counts.shadow += u64::from(active.count_ones());
                    // `spawn_ray_along_from_side` with `shadow_stop_short`.
                    let light_magnitude = light.position.abs().max_element();
                    let stop_short = error_ulps * (zero.constant(light_magnitude) + distance);
                    let reach = distance - stop_short - offset_distance;
                    let t_max = F64x4Avx::select(reach.greater_than(zero), reach, zero);
                    let shadow_rays = ShadowRayLanes {
                        origin: shadow_origin.to_arrays(),
                        direction: light_direction.to_arrays(),
                        t_max: t_max.to_array(),
                        leaving: hits.map(|hit| hit.primitive),
                    };
                    // SAFETY: the CPU has AVX2 and FMA.
                    let blocked = unsafe {
                        scan.occluded_rays_side_by_side_avx2(
                            &world.primitives,
                            &world.shared,
                            &shadow_rays,
                            active,
                        )
                    };
                    seen &= !blocked;
                    if seen == 0 {
                        continue;
                    }
                }
                // The light's response: diffuse, then the highlight.
                let cos_light = shading.dot(light_direction);
                let cos_light = F64x4Avx::select(cos_light.greater_than(zero), cos_light, zero);
                let mut response = diffuse.scale(cos_light);
                let highlighted = seen & specular_bits;
                if highlighted != 0 {
                    let mirrored = shading.scale(zero.constant(2.0) * cos_light).sub(light_direction);
                    let cos_highlight = mirrored.dot(to_viewer);
                    let shows = highlighted & cos_highlight.greater_than(zero).bits();
                    if shows != 0 {
                        let (cosines, lights) = (cos_highlight.to_array(), cos_light.to_array());
                        let mut factors = [0.0; LANES];
                        for lane in 0..LANES {
                            if shows & (1 << lane) != 0 {
                                factors[lane] = cosines[lane].powf(hits[lane].shininess) * lights[lane];
                            }
                        }
                        let highlight = response.add(specular.scale(unsafe { load(factors) }));
                        response = Triple::select(mask_of(zero, shows), highlight, response);
                    }
                }
                // `radiance * emission * response` times the visibility,
                // the point light's emission and the seen light's
                // visibility being 1 (a product with 1 is its factor, bit
                // for bit).
                let contribution = splat(zero, light.radiance).mul(response);
                color = Triple::select(mask_of(zero, seen), color.add(contribution), color);
            }
        }
        // `total += weight * base_color * local` from zero, or the
        // background times the weight: the weight and an untextured base
        // colour are white, and a product with 1 is its factor.
        if kinds.textured != 0 {
            // `World::base_color` without a footprint, one lane at a time.
            let positions = object_position.to_arrays();
            let mut base_colors = [Color::ONE; LANES];
            for (lane, (hit, base_color)) in hits.iter().zip(&mut base_colors).enumerate() {
                if kinds.textured & (1 << lane) == 0 {
                    continue;
                }
                let at = glam::DVec3::new(positions[0][lane], positions[1][lane], positions[2][lane]);
                *base_color = world.base_color_at(
                    &world.materials[hit.material],
                    (hit.primitive as usize, hit.part),
                    at,
                    None,
                    None,
                );
            }
            color = Triple::select(
                mask_of(zero, kinds.textured),
                unsafe { lanes_of(&base_colors) }.mul(color),
                color,
            );
        }
        let local = Triple::select(mask_of(zero, hit_bits), color, splat(zero, world.background));
        let total = splat(zero, Color::ZERO).add(local).to_arrays();
        let mut colors = [Color::ZERO; PACKET_RAYS];
        for (lane, color) in colors.iter_mut().enumerate() {
            *color = Color::new(total[0][lane], total[1][lane], total[2][lane]);
        }
        Some(colors)
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::*;
    use crate::accel::PACKET_RAYS;
    use crate::color::Color;
    use crate::integrator::{NoObserver, RayCounts, TraceScratch, trace_camera_ray_with_first_hit};
    use crate::sampling::SampleKey;
    use crate::scene::{LoadedScene, SceneOverrides, load_scene_text};

    /// Packets of four camera rays through each pixel of `loaded`: where
    /// [`shade_camera_packet_avx2`] shades one, each lane's colour and the
    /// rays counted must be the tracer's, bit for bit. Returns how many
    /// packets it shaded, how many it was asked, and how many of the
    /// lanes it shaded met a capped hyperboloid.
    fn compare_with_the_tracer(name: &str, loaded: &LoadedScene) -> (usize, usize, usize) {
        let (world, settings) = (&loaded.world, &loaded.settings);
        if !packet_shading_applies(world, settings) || !world.intersects_side_by_side() {
            return (0, 0, 0);
        }
        let camera = &settings.camera;
        let mut scratch = TraceScratch::default();
        let (mut shaded, mut asked, mut on_hyperboloids) = (0, 0, 0);
        for y in 0..camera.height {
            for x in 0..camera.width {
                let film = [(0.2, 0.3), (0.7, 0.1), (0.4, 0.8), (0.9, 0.6)]
                    .map(|(dx, dy)| (f64::from(x) + dx, f64::from(y) + dy));
                let rays = film.map(|(fx, fy)| camera.primary_ray(fx, fy));
                let mut first_hits = [None; PACKET_RAYS];
                assert!(world.nearest_from_one_origin(&rays, &mut first_hits));
                let mut packet_counts = RayCounts::default();
                asked += 1;
                // SAFETY: the caller checked the CPU.
                let Some(colors) = (unsafe {
                    shade_camera_packet_avx2(world, settings, &rays, &first_hits, &mut packet_counts)
                }) else {
                    assert_eq!(
                        packet_counts,
                        RayCounts::default(),
                        "{name}: counted a packet it did not shade"
                    );
                    continue;
                };
                shaded += 1;
                on_hyperboloids += first_hits
                    .iter()
                    .flatten()
                    .filter(|(_, _, index)| {
                        matches!(
                            world.primitives[*index as usize].shape,
                            crate::accel::primitive::PrimitiveShape::CappedHyperboloid(_)
                        )
                    })
                    .count();
                let mut counts = RayCounts::default();
                for lane in 0..PACKET_RAYS {
                    let key = SampleKey::new(settings.seed, x, y, lane as u32);
                    let want = trace_camera_ray_with_first_hit(
                        world,
                        settings,
                        rays[lane],
                        Some(first_hits[lane]),
                        None,
                        &key,
                        &mut scratch,
                        &mut counts,
                        &mut NoObserver,
                    );
                    let bits = |c: Color| c.to_array().map(f64::to_bits);
                    assert_eq!(
                        bits(colors[lane]),
                        bits(want),
                        "{name}: pixel ({x}, {y}) lane {lane}: {} against {want}",
                        colors[lane]
                    );
                }
                assert_eq!(packet_counts, counts, "{name}: pixel ({x}, {y}): rays counted");
            }
        }
        (shaded, asked, on_hyperboloids)
    }

    fn small() -> SceneOverrides {
        SceneOverrides {
            width: Some(40),
            height: Some(30),
            ..SceneOverrides::default()
        }
    }

    /// A room of planes, spheres and capped hyperboloids that exercises
    /// every branch: misses, two point lights (one under the floor, below
    /// the horizon of most points), Phong highlights, a black material
    /// that light does not shade, a mirror and a rotated hyperboloid the
    /// packets must leave to the tracer, a hyperboloid in place and one
    /// moved by a translation (caps of their own material), spheres cut
    /// by planes and shadows between them all; with each render mode.
    const ROOM: &str = r#"(
        camera: (eye: (0.5, 2.0, 6.5), look_at: (0, 0.8, 0), fov: 60, width: 40, height: 30),
        render: (mode: MODE, reflection_depth: 2, background: (0.2, 0.1, 0.05), ambient: (0.1, 0.12, 0.14)),
        materials: {
            "floor": (diffuse: (0.6, 0.6, 0.55), specular: (0, 0, 0)),
            "glossy": (diffuse: (0.6, 0.5, 0.1), specular: (0.5, 0.5, 0.5), shininess: 50),
            "soft": (diffuse: (0.2, 0.3, 0.7), specular: (0.3, 0.3, 0.3), shininess: 7.5),
            "black": (ambient: (0, 0, 0), diffuse: (0, 0, 0), specular: (0, 0, 0)),
            "mirror": (diffuse: (0, 0, 0), ambient: (0, 0, 0), specular: (0, 0, 0), reflectivity: 0.9),
        },
        lights: [
            Point(position: (2, 4, 3), radius: 0),
            Point(position: (-1, -2, 1), radius: 0, color: (0.4, 0.5, 0.6), intensity: 0.85),
        ],
        objects: [
            Plane(material: "floor"),
            Plane(point: (0, 0, -3), normal: (0, 0, 1), material: "soft"),
            Plane(point: (-4, 0, 0), normal: (1, 0, 0), material: "black"),
            Sphere(center: (0.9, 0.7, -0.7), radius: 0.7, material: "glossy"),
            Hyperboloid(waist_radius: 0.25, slope: 0.6, y_min: 0, y_max: 0.9, material: "soft", cap_material: "glossy"),
            Hyperboloid(waist_radius: 0.3, slope: 1, y_min: -0.5, y_max: 0.5, material: "glossy",
                        transform: (translate: (-0.6, 0.5, 1.9))),
            Hyperboloid(waist_radius: 0.2, slope: 0.5, y_min: -0.3, y_max: 0.3, material: "soft",
                        transform: (rotate: (0, 0, 30), translate: (2.4, 1.2, 0.8))),
            Sphere(center: (1.4, 0.2, 1), radius: 0.5, material: "soft"),
            Sphere(center: (-1.5, 1.6, -0.5), radius: 0.4, material: "black"),
            Sphere(center: (-1.6, 0.5, 1.2), radius: 0.45, material: "mirror"),
            Sphere(center: (2.2, 2.5, -1), radius: 0.6, material: "glossy"),
        ],
    )"#;

    #[test]
    fn packet_shading_gives_the_tracers_bits() {
        if !crate::cpu_features::has_avx2_and_fma() {
            eprintln!("this CPU has no AVX2 and FMA: packets are shaded one sample at a time");
            return;
        }
        let mut shaded_in_all = 0;
        for mode in [
            "[FullPhong, Shadow]",
            "[FullPhong]",
            "[Shadow]",
            "[FullPhong, Shadow, Reflection]",
            "[FullPhong, Shadow, SSAA16]",
        ] {
            let text = ROOM.replace("MODE", mode);
            let loaded =
                load_scene_text(&text, "room.ron", &small()).unwrap_or_else(|e| panic!("{mode}: {e}"));
            let (shaded, asked, on_hyperboloids) = compare_with_the_tracer(mode, &loaded);
            assert!(on_hyperboloids > 0, "{mode}: no lane on a hyperboloid");
            // Most packets qualify; those meeting the rotated hyperboloid
            // or (with reflections on) the mirror go to the tracer.
            assert!(
                shaded * 10 > asked * 8,
                "{mode}: {shaded} of {asked} packets shaded side by side"
            );
            shaded_in_all += shaded;
        }
        assert!(shaded_in_all > 0);
        // Textures looked up at the hit: a checker on the floor, a
        // rotated one on the wall and the hyperboloid in place, an image
        // (bilinear) on the spheres and on the hyperboloid moved by a
        // translation (its points in object space).
        let checker = "texture: Checker(scale: 2, filter: Nearest)";
        let image = r#"texture: Image(path: "textures/marble.png", filter: Bilinear, uv_scale: (3, 2))"#;
        let textured = ROOM
            .replace("MODE", "[FullPhong, Shadow]")
            .replace(r#""floor": ("#, &format!(r#""floor": ({checker}, "#))
            .replace(
                r#""soft": ("#,
                r#""soft": (texture: Checker(colors: ((0.9, 0.2, 0.1), (0.1, 0.3, 0.9)), filter: Nearest, uv_rotation: 30), "#,
            )
            .replace(r#""glossy": ("#, &format!(r#""glossy": ({image}, "#));
        let loaded = load_scene_text(&textured, "room.ron", &small()).expect("textured room");
        assert!(!loaded.world.needs_footprints);
        let (shaded, asked, on_hyperboloids) = compare_with_the_tracer("textured", &loaded);
        assert!(on_hyperboloids > 0, "textured: no lane on a hyperboloid");
        assert!(
            shaded * 10 > asked * 8,
            "textured: {shaded} of {asked} packets shaded side by side"
        );
        // The gallery's scenes, where packets apply.
        let scenes = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes");
        for entry in std::fs::read_dir(&scenes).expect("scenes") {
            let path = entry.expect("entry").path();
            if path.extension().is_none_or(|e| e != "ron") {
                continue;
            }
            let loaded = crate::scene::load_scene_file(&path, &small()).unwrap_or_else(|e| panic!("{e}"));
            compare_with_the_tracer(&path.display().to_string(), &loaded);
        }
    }

    /// A soft shadow, a spot light, a texture filtered over footprints, or
    /// materials that all spawn rays keep a render's packets with the
    /// tracer; textures looked up at the hit do not.
    #[test]
    fn packet_shading_leaves_what_it_does_not_cover_to_the_tracer() {
        let room = ROOM.replace("MODE", "[FullPhong, Shadow]");
        let load = |text: &str| load_scene_text(text, "room.ron", &small()).expect("scene");
        assert!(packet_shading_applies(&load(&room).world, &load(&room).settings));
        // Glass, and checkers sampled at the hit (no footprints followed):
        // the textured materials are shaded in the lanes. (The floor's and
        // the black material's text end alike.)
        let checker = "texture: Checker(scale: 2, filter: Nearest)";
        let glass_and_textures = room
            .replace(
                "specular: (0, 0, 0)),",
                &format!("specular: (0, 0, 0), {checker}),"),
            )
            .replace(r#""glossy": ("#, r#""glossy": (refractive_index: 1.5, "#)
            .replace(r#""soft": ("#, &format!(r#""soft": ({checker}, "#))
            .replace("[FullPhong, Shadow]", "[FullPhong, Shadow, Reflection]");
        let glass_and_textures = load(&glass_and_textures);
        assert!(!glass_and_textures.world.needs_footprints);
        assert!(packet_shading_applies(
            &glass_and_textures.world,
            &glass_and_textures.settings
        ));
        // Every material spawning rays.
        let all_spawn_rays = room
            .replace(r#""floor": ("#, r#""floor": (reflectivity: 0.5, "#)
            .replace(r#""soft": ("#, r#""soft": (reflectivity: 0.5, "#)
            .replace(r#""black": ("#, r#""black": (reflectivity: 0.5, "#)
            .replace(r#""glossy": ("#, r#""glossy": (refractive_index: 1.5, "#)
            .replace("[FullPhong, Shadow]", "[FullPhong, Shadow, Reflection]");
        let all_spawn_rays = load(&all_spawn_rays);
        assert!(!packet_shading_applies(
            &all_spawn_rays.world,
            &all_spawn_rays.settings
        ));
        // A checker filtered over the footprint (its default filter).
        let filtered = load(&room.replace(r#""floor": ("#, r#""floor": (texture: Checker(scale: 2), "#));
        assert!(filtered.world.needs_footprints);
        assert!(!packet_shading_applies(&filtered.world, &filtered.settings));
        let soft = room.replace("[FullPhong, Shadow]", "[FullPhong, Shadow, SoftShadowLow]");
        let soft = load(&soft);
        assert!(!packet_shading_applies(&soft.world, &soft.settings));
        let spot = room.replace(
            "Point(position: (2, 4, 3), radius: 0)",
            "Spot(position: (2, 4, 3), direction: (-2, -4, -3), cone_angle: 30, falloff: 1)",
        );
        let spot = load(&spot);
        assert!(!packet_shading_applies(&spot.world, &spot.settings));
    }
}
