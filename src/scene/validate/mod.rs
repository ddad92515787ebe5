//! Validation: from what the file says ([`crate::scene::description`]) to
//! what the tracer needs ([`World`] and [`RenderSettings`]).
//!
//! Every check runs in one pass and every finding is tied to an element
//! path and, through the [`SourceMap`], a file location; all errors are
//! collected before giving up, so one run lists every problem in a file.
//! Only what objects reach is built: a material no object names is left out
//! (and warned about), a preset is instantiated only when used, an image is
//! *requested* only when a used material needs it.
//!
//! Validation does no I/O. Files the scene refers to are collected as
//! [`AssetRequests`] and read afterwards by [`crate::scene::assets`].
//!
//! One file per element kind: camera, render mode,
//! materials, textures, lights, transforms, objects, and the cross-checks
//! that need the whole world (unused materials and flags, lights inside
//! solids).

mod camera;
mod cross_checks;
mod lights;
mod materials;
mod objects;
mod render_mode;
mod textures;
mod transforms;

use glam::DVec3;

use super::assets::AssetRequests;
use super::description::{ObjectDescription, SceneDescription, Triple};
use super::diagnostics::{Diagnostic, Severity};
use super::source_map::SourceMap;
use crate::accel::{Accelerator, AcceleratorChoice, AcceleratorSummary, SharedGeometry};
use crate::color::Color;
use crate::render::RenderSettings;
use crate::sampling::SamplerKind;
use crate::world::World;
use materials::MaterialTable;

/// Largest accepted image side, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 16_384;
/// Largest accepted image, in pixels (checked before anything is allocated).
pub const MAX_IMAGE_PIXELS: u64 = 64 * 1024 * 1024;
/// Most samples per pixel.
pub const MAX_SAMPLES_PER_PIXEL: u32 = 4096;
/// Largest coordinate (and scale) accepted for the camera and transforms:
/// squares of larger ones overflow `f64`.
pub const MAX_COORDINATE: f64 = 1e100;
/// Deepest nesting of groups.
pub const MAX_GROUP_DEPTH: usize = 64;
/// Largest accepted `reflection_depth`.
pub const MAX_REFLECTION_DEPTH: u32 = 10_000;

/// Command-line changes applied on top of the file, validated like it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneOverrides {
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub reflection_depth: Option<u32>,
    pub enable: Vec<super::description::ModeFlag>,
    pub disable: Vec<super::description::ModeFlag>,
    /// Samples per pixel, overriding any SSAA flag.
    pub samples_per_pixel: Option<u32>,
    pub sampler: Option<SamplerKind>,
    pub early_exit: Option<bool>,
    /// Replicates per pixel, overriding `render.replicates`.
    pub replicates: Option<u32>,
    pub seed: Option<u64>,
    /// Which ray-query accelerator to build (default: by scene size).
    pub accelerator: AcceleratorChoice,
}

/// A scene that passed validation, before its assets are read.
#[derive(Clone, Debug)]
pub struct ValidatedScene {
    /// The world, with image textures still to be filled in from `assets`.
    pub world: World,
    /// `None` when the camera is unusable (an error says why).
    pub settings: Option<RenderSettings>,
    pub assets: AssetRequests,
}

/// Validates a parsed scene. `file` names the scene in messages and its
/// folder is where relative asset paths start. Returns what could be built
/// and every finding; the scene is usable only if no finding is an error.
pub fn validate(
    mut description: SceneDescription,
    file: &str,
    source_map: &SourceMap,
    overrides: &SceneOverrides,
) -> (ValidatedScene, Vec<Diagnostic>) {
    let mut validator = Validator {
        file,
        source_map,
        diagnostics: Vec::new(),
        repeats: std::collections::HashMap::new(),
    };
    // Objects are consumed one by one, so a large scene's description and
    // its world are not both in memory whole.
    let objects = std::mem::take(&mut description.objects);
    let scene = validator.scene(&description, objects, overrides);
    (scene, validator.finish())
}

/// Collects findings while the element validators walk the description.
struct Validator<'a> {
    file: &'a str,
    source_map: &'a SourceMap<'a>,
    diagnostics: Vec<Diagnostic>,
    /// How often each (is error, message) was reported.
    repeats: std::collections::HashMap<(bool, String), usize>,
}

/// Diagnostics kept per message; the rest are counted (see
/// [`Validator::finish`]).
const REPEATS_KEPT: usize = 3;

fn vector(t: Triple) -> DVec3 {
    DVec3::new(t.0, t.1, t.2)
}

/// An element path, turned into text only when a finding is reported:
/// validating a million objects then builds no path strings.
trait PathText: Copy {
    fn text(&self) -> String;
}

impl PathText for &str {
    fn text(&self) -> String {
        (*self).to_string()
    }
}

impl PathText for &String {
    fn text(&self) -> String {
        (*self).clone()
    }
}

/// The path of field `name` of the element at `parent`.
#[derive(Clone, Copy, Debug)]
struct Field<'a, P: PathText> {
    parent: P,
    name: &'a str,
}

impl<P: PathText> PathText for Field<'_, P> {
    fn text(&self) -> String {
        format!("{}.{}", self.parent.text(), self.name)
    }
}

/// `path.name`, the element path of a field.
fn field<P: PathText>(path: P, name: &str) -> Field<'_, P> {
    Field { parent: path, name }
}

impl Validator<'_> {
    /// The findings, with one note per message reported more than
    /// [`REPEATS_KEPT`] times counting the rest.
    fn finish(self) -> Vec<Diagnostic> {
        let mut diagnostics = self.diagnostics;
        let mut counted: Vec<_> = self
            .repeats
            .into_iter()
            .filter(|(_, n)| *n > REPEATS_KEPT)
            .collect();
        counted.sort();
        for ((is_error, message), count) in counted {
            diagnostics.push(Diagnostic {
                severity: if is_error {
                    Severity::Error
                } else {
                    Severity::Warning
                },
                file: self.file.to_string(),
                path: String::new(),
                location: None,
                end: None,
                message: format!("... and {} more like the last: {message}", count - REPEATS_KEPT),
            });
        }
        diagnostics
    }

    fn report(&mut self, severity: Severity, path: impl PathText, message: String) {
        // Past a few of one message, only count: a file of millions of
        // identical mistakes must not hold millions of diagnostics.
        let repeats = self
            .repeats
            .entry((severity == Severity::Error, message.clone()))
            .or_insert(0);
        *repeats += 1;
        if *repeats > REPEATS_KEPT {
            return;
        }
        let path = path.text();
        let span = self.source_map.span(&path);
        self.diagnostics.push(Diagnostic {
            severity,
            file: self.file.to_string(),
            location: span.map(|s| self.source_map.location_of(s.start)),
            end: span.map(|s| self.source_map.location_of(s.end)),
            path,
            message,
        });
    }

    fn error(&mut self, path: impl PathText, message: impl Into<String>) {
        self.report(Severity::Error, path, message.into());
    }

    fn warning(&mut self, path: impl PathText, message: impl Into<String>) {
        self.report(Severity::Warning, path, message.into());
    }

    fn finite(&mut self, path: impl PathText, value: f64) -> bool {
        if value.is_finite() {
            true
        } else {
            self.error(path, format!("{value} is not a finite number"));
            false
        }
    }

    fn point(&mut self, path: impl PathText, t: Triple) -> DVec3 {
        let v = vector(t);
        if !v.is_finite() {
            self.error(
                path,
                format!("({}, {}, {}) has a non-finite component", t.0, t.1, t.2),
            );
        }
        v
    }

    fn direction(&mut self, path: impl PathText, t: Triple) -> DVec3 {
        let v = self.point(path, t);
        if v.is_finite() && v.length_squared() == 0.0 {
            self.error(path, "direction has zero length; give a non-zero vector");
            return DVec3::Y;
        }
        if !v.is_finite() { DVec3::Y } else { v.normalize() }
    }

    fn color(&mut self, path: impl PathText, t: Triple) -> Color {
        let c = self.point(path, t);
        if c.is_finite() && c.min_element() < 0.0 {
            self.error(path, "colour components must be >= 0 (linear RGB)");
        }
        c
    }

    fn positive(&mut self, path: impl PathText, value: f64, what: &str) -> f64 {
        if self.finite(path, value) && value <= 0.0 {
            self.error(path, format!("{what} must be > 0, got {value}"));
        }
        value
    }

    fn non_negative(&mut self, path: impl PathText, value: f64, what: &str) -> f64 {
        if self.finite(path, value) && value < 0.0 {
            self.error(path, format!("{what} must be >= 0, got {value}"));
        }
        value
    }
    /// The whole scene, element kind by element kind, in file order.
    fn scene(
        &mut self,
        description: &SceneDescription,
        objects: Vec<ObjectDescription>,
        overrides: &SceneOverrides,
    ) -> ValidatedScene {
        let camera = self.camera(&description.camera, overrides);
        let (mode, sampling, reflection_depth) = self.mode(&description.render, overrides);
        let background = self.color("render.background", description.render.background);
        let ambient = self.color("render.ambient", description.render.ambient);

        let mut assets = AssetRequests::new(self.file);
        let mut materials = MaterialTable::new(&description.materials);
        self.presets(description);

        let mut primitives = Vec::new();
        let mut transforms = Vec::new();
        let mut elements = Vec::new();
        let no_objects = objects.is_empty();
        for (index, object) in objects.into_iter().enumerate() {
            let path = format!("objects[{index}]");
            let mut context = objects::ObjectContext {
                materials: &mut materials,
                assets: &mut assets,
                primitives: &mut primitives,
                transforms: &mut transforms,
                elements: &mut elements,
                group_depth: 0,
            };
            self.object(&object, &path, None, None, &mut context);
        }
        self.unused_materials(description, &materials, &mut assets);

        let mut lights = Vec::new();
        for (index, light) in description.lights.iter().enumerate() {
            if let Some(light) = self.light(light, &format!("lights[{index}]")) {
                lights.push(light);
            }
        }
        if no_objects {
            self.warning(
                "objects",
                "the scene has no objects; the image will be the background",
            );
        }

        let materials = materials.into_built();
        let needs_footprints = materials
            .iter()
            .any(|m| m.texture.as_ref().is_some_and(|t| t.uses_footprint()));
        let world = World {
            background,
            ambient,
            materials,
            needs_footprints,
            lights,
            primitives,
            shared: SharedGeometry {
                transforms,
                ..SharedGeometry::default()
            },
            elements,
            images: Vec::new(),
            accelerator: Accelerator::default(),
            accelerator_summary: AcceleratorSummary::default(),
        };
        self.unused_flags(&description.render, &world);
        self.lights_inside_solids(&world);
        let settings = camera.map(|camera| RenderSettings {
            camera,
            mode,
            sampling,
            reflection_depth,
            seed: overrides.seed.unwrap_or(description.render.seed),
        });
        ValidatedScene {
            world,
            settings,
            assets,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::PrimitiveShape;
    use crate::geometry::shapes::Shape;
    use crate::scene::{LoadedScene, SceneError, load_scene_text};
    use crate::shading::material::DEFAULT_MATERIAL_NAME;

    fn load(text: &str) -> Result<LoadedScene, SceneError> {
        load_scene_text(text, "test.ron", &SceneOverrides::default())
    }

    #[test]
    fn minimal_scene_loads_with_defaults() {
        let loaded = load("(objects: [Sphere()], lights: [Point(position: (0, 5, 5))])").expect("loads");
        assert_eq!(loaded.world.primitives.len(), 1);
        assert_eq!(loaded.world.materials[0].name, DEFAULT_MATERIAL_NAME);
        assert!(loaded.settings.mode.shadow && loaded.settings.mode.full_phong);
        assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    }

    #[test]
    fn hyperboloid_is_a_compound_of_surface_and_two_caps() {
        let loaded = load("(objects: [Hyperboloid(cap_material: \"mirror\")])").expect("loads");
        // One primitive (one transform, one bound) with three parts: the
        // surface and two caps, the caps with their own material.
        assert_eq!(loaded.world.primitives.len(), 1);
        let primitive = &loaded.world.primitives[0];
        assert!(matches!(primitive.shape, PrimitiveShape::CappedHyperboloid(_)));
        assert!(matches!(primitive.shape.part(0), Shape::HyperboloidSurface(_)));
        assert!(
            matches!(primitive.shape.part(1), Shape::Disc(_))
                && matches!(primitive.shape.part(2), Shape::Disc(_))
        );
        let shared = &loaded.world.shared;
        assert_ne!(
            primitive.material_of_part(0, shared),
            primitive.material_of_part(1, shared)
        );
        assert_eq!(loaded.world.materials.len(), 2);
    }

    #[test]
    fn only_used_materials_are_built() {
        let loaded = load(
            "(materials: {\"used\": (), \"spare\": (preset: \"glass\")}, objects: [Sphere(material: \"used\")])",
        )
        .expect("loads");
        assert_eq!(loaded.world.materials.len(), 1);
        assert!(loaded.warnings.iter().any(|w| w.path == "materials.spare"));
    }

    /// A mistake in a material no object uses yet is an error at its
    /// field, as it would be once an object used it (it was only warned
    /// about as unused, and its values never read).
    #[test]
    fn unused_materials_are_checked_like_used_ones() {
        let loaded = load(
            "(materials: {\"used\": (), \"spare\": (refractive_index: -1.5)}, objects: [Sphere(material: \"used\")])",
        );
        let Err(error) = loaded else {
            panic!("a negative refractive index loaded");
        };
        let crate::scene::SceneError::Invalid { diagnostics } = error else {
            panic!("not a validation error: {error}");
        };
        assert!(
            diagnostics
                .iter()
                .any(|d| d.path == "materials.spare.refractive_index"
                    && d.severity == crate::scene::diagnostics::Severity::Error),
            "{diagnostics:?}"
        );
    }

    #[test]
    fn a_material_starts_from_a_preset_and_overrides_fields() {
        let loaded = load(
            "(materials: {\"tinted\": (preset: \"glass\", absorption: (0.1, 0.0, 0.1))}, objects: [Sphere(material: \"tinted\")])",
        )
        .expect("loads");
        let material = &loaded.world.materials[0];
        assert_eq!(material.refractive_index, Some(1.6));
        assert_eq!(material.absorption, Color::new(0.1, 0.0, 0.1));
    }

    #[test]
    fn group_transform_composes_with_member_transform() {
        let loaded = load(
            "(objects: [Group(transform: (translate: (10, 0, 0)), objects: [Sphere(transform: (translate: (0, 1, 0)))])])",
        )
        .expect("loads");
        let transform = loaded.world.transform_of(0).expect("has transform");
        assert_eq!(transform.point_to_world(DVec3::ZERO), DVec3::new(10.0, 1.0, 0.0));
        assert_eq!(loaded.world.elements[0].path, "objects[0].objects[0]");
    }
}
