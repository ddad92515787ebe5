//! The validated world: geometry, materials, lights and textures, the part
//! of a scene that does not change from one render of it to the next.
//!
//! A [`World`] is built once by [`crate::scene::validate`] and then only
//! read: a convergence sweep, a tile or a watch loop renders it many times
//! with different [`crate::render::RenderSettings`] by reference, so decoded
//! texels are never copied. Every primitive keeps the element path and file
//! location it came from, for diagnostics.

use std::fmt;

use crate::accel::{
    Accelerator, AcceleratorChoice, AcceleratorSummary, PACKET_RAYS, Primitive, ShadowBundle, SharedGeometry,
    SurfaceHit,
};
use crate::color::Color;
use crate::geometry::ray::Ray;
use crate::geometry::transform::Transform;
use crate::shading::light::Light;
use crate::shading::material::Material;
use crate::shading::texture::{ImageTexture, UvFootprint};

/// A 1-based line and column (in characters).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Location {
    pub line: u32,
    pub column: u32,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}", self.line, self.column)
    }
}

/// Where a scene element came from.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneElement {
    /// Element path such as `objects[3]` or `objects[0].objects[1]`.
    pub path: String,
    pub location: Option<Location>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct World {
    /// Colour of rays that leave the scene.
    pub background: Color,
    /// Global ambient light.
    pub ambient: Color,
    /// Only the materials that objects use, in first-use order.
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub primitives: Vec<Primitive>,
    /// Transforms, meshes and mesh material tables, stored once.
    pub shared: SharedGeometry,
    pub elements: Vec<SceneElement>,
    /// Decoded image textures, each file once, only those a used material
    /// needs.
    pub images: Vec<ImageTexture>,
    pub accelerator: Accelerator,
    /// What building the accelerator did.
    pub accelerator_summary: AcceleratorSummary,
    /// Whether some used material filters a texture over the pixel's
    /// footprint, so that rays must carry differentials.
    pub needs_footprints: bool,
}

impl World {
    /// Builds the accelerator `choice` asks for (replacing any).
    pub fn build_accelerator(&mut self, choice: AcceleratorChoice) {
        let (accelerator, summary) = Accelerator::build(choice, &mut self.primitives, &self.shared);
        self.accelerator = accelerator;
        self.accelerator_summary = summary;
    }

    /// The nearest hit along `ray` within `(0, ray.t_max)`.
    #[inline(always)]
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceHit> {
        let nearest = self.accelerator.intersect(&self.primitives, &self.shared, ray)?;
        Some(self.hit_at(ray, nearest))
    }

    /// The hit `(t, part, primitive)` an accelerator found along `ray`.
    #[inline(always)]
    pub fn hit_at(&self, ray: &Ray, (t, part, index): (f64, u32, u32)) -> SurfaceHit {
        self.primitives[index as usize].hit(index as usize, ray, t, part, &self.shared)
    }

    /// Whether [`World::nearest_from_one_origin`] is worth asking: the
    /// accelerator tests rays side by side, and pays for it (the linear
    /// scan of world-space spheres and planes; the trees answer `None`).
    #[inline(always)]
    pub fn intersects_side_by_side(&self) -> bool {
        matches!(&self.accelerator, Accelerator::Linear(scan) if scan.intersects_side_by_side())
    }

    /// The nearest `(t, part, primitive)` along each of [`PACKET_RAYS`]
    /// rays that leave one origin (a pinhole camera's rays), as
    /// [`World::intersect`] finds it, written to `nearest` when the
    /// accelerator tests such rays side by side (then `true`); `false`
    /// when it does not (then intersect each ray). [`World::hit_at`] makes
    /// the full hit. (Written in place rather than returned: the array
    /// returned was copied whole, as 32-byte loads of the numbers just
    /// stored, which wait until those stores reach the cache.)
    #[inline(always)]
    pub fn nearest_from_one_origin(
        &self,
        rays: &[Ray; PACKET_RAYS],
        nearest: &mut [Option<(f64, u32, u32)>; PACKET_RAYS],
    ) -> bool {
        self.accelerator
            .intersect_from_one_origin(&self.primitives, &self.shared, rays, nearest)
    }

    /// Whether anything lies along `ray` within `(0, ray.t_max)`.
    #[inline(always)]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.occluded_with_hint(ray, &mut None)
    }

    /// [`World::occluded`], testing the primitive `hint` names first and
    /// setting it to the blocker found: consecutive shadow rays of one soft
    /// shadow are usually blocked by the same primitive.
    #[inline(always)]
    pub fn occluded_with_hint(&self, ray: &Ray, hint: &mut Option<u32>) -> bool {
        self.accelerator
            .occluded(&self.primitives, &self.shared, ray, hint, None)
    }

    /// [`World::occluded_with_hint`] for a shadow ray that leaves the
    /// surface of primitive `leaving` from its offset origin
    /// ([`crate::geometry::ray::SurfacePoint::spawn_ray_along_from_side`]),
    /// towards a target on that side: the same answer, sooner where that
    /// primitive is a plane, which such a ray cannot cross.
    #[inline(always)]
    pub fn occluded_leaving(&self, ray: &Ray, leaving: usize, hint: &mut Option<u32>) -> bool {
        let leaving = u32::try_from(leaving).ok();
        self.accelerator
            .occluded(&self.primitives, &self.shared, ray, hint, leaving)
    }

    /// Prepares `bundle` for shadow rays from `origin` to targets within
    /// `target_radius` of `target_center` (see [`ShadowBundle`]).
    #[inline(always)]
    pub fn prepare_shadow_bundle(
        &self,
        origin: glam::DVec3,
        target_center: glam::DVec3,
        target_radius: f64,
        bundle: &mut ShadowBundle,
    ) {
        self.accelerator
            .prepare_shadow_bundle(origin, target_center, target_radius, bundle);
    }

    /// [`World::occluded_with_hint`] for a ray of `bundle`: the same
    /// answer, sooner.
    #[inline(always)]
    pub fn occluded_in_bundle(&self, bundle: &ShadowBundle, ray: &Ray, hint: &mut Option<u32>) -> bool {
        self.accelerator
            .occluded_in_bundle(bundle, &self.primitives, &self.shared, ray, hint)
    }

    /// [`World::occluded_in_bundle`] for four rays of `bundle` side by
    /// side: the bits of the lanes among `lanes` whose ray is occluded, or
    /// `None` where the accelerator answers one ray at a time
    /// ([`Accelerator::occluded_in_bundle_avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub fn occluded_in_bundle_avx2(
        &self,
        bundle: &ShadowBundle,
        rays: &crate::geometry::lanes::RaysFromOneOrigin<crate::geometry::lanes::avx::F64x4Avx>,
        lanes: u32,
    ) -> Option<u32> {
        self.accelerator
            .occluded_in_bundle_avx2(bundle, &self.primitives, &self.shared, rays, lanes)
    }

    /// The object-to-world transform of a primitive, if it has one.
    pub fn transform_of(&self, primitive: usize) -> Option<&Transform> {
        self.primitives[primitive].transform(&self.shared)
    }

    /// The texture colour at a hit, filtered over `footprint` where the
    /// texture's filter uses one, or white for an untextured material.
    #[inline(always)]
    pub fn base_color(
        &self,
        hit: &SurfaceHit,
        material: &Material,
        footprint: Option<&UvFootprint>,
    ) -> Color {
        self.base_color_at(
            material,
            (hit.primitive, hit.part),
            hit.object_position,
            hit.mesh_uv,
            footprint,
        )
    }

    /// [`World::base_color`] from the pieces of a hit: the primitive and
    /// part hit, the object-space point, and a mesh's interpolated (u, v)
    /// (which, where there is one, stands for the point's).
    #[inline(always)]
    pub fn base_color_at(
        &self,
        material: &Material,
        (primitive, part): (usize, u32),
        object_position: glam::DVec3,
        mesh_uv: Option<glam::DVec2>,
        footprint: Option<&UvFootprint>,
    ) -> Color {
        match &material.texture {
            None => Color::ONE,
            Some(texture) => {
                // A match, not `unwrap_or_else`: the optimiser left the
                // closure out of line, outside the CPU-specific build.
                let uv = match mesh_uv {
                    Some(uv) => uv,
                    None => self.primitives[primitive]
                        .shape
                        .texture_coordinates(part, object_position),
                };
                texture.evaluate(uv, footprint, &self.images)
            }
        }
    }

    /// Bytes held by decoded textures.
    pub fn texture_memory_bytes(&self) -> usize {
        self.images.iter().map(ImageTexture::memory_bytes).sum()
    }

    /// The index of the material at a hit (caps may differ from surfaces).
    #[inline(always)]
    pub fn material_index(&self, hit: &SurfaceHit) -> usize {
        self.primitives[hit.primitive].material_of_part(hit.part, &self.shared)
    }

    #[inline(always)]
    pub fn material_of(&self, hit: &SurfaceHit) -> &Material {
        &self.materials[self.material_index(hit)]
    }

    /// Whether any material the scene uses is a dielectric.
    pub fn has_dielectrics(&self) -> bool {
        self.materials.iter().any(Material::is_dielectric)
    }

    /// The element a primitive came from.
    pub fn element_of(&self, primitive: usize) -> &SceneElement {
        &self.elements[self.primitives[primitive].element as usize]
    }
}
