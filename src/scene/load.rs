//! From scene text to a validated [`Scene`]: every check in one pass, every
//! finding tied to an element path and file location.
//!
//! The loader collects all errors before giving up, so one run lists every
//! problem in a file. It builds only what objects reach: a material no object
//! names is left out (and warned about), a preset is instantiated only when
//! used.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use glam::DVec3;

use super::description::*;
use super::diagnostics::{Diagnostic, SceneError, Severity, closest_name};
use super::source_map::{Location, SourceMap};
use super::{Primitive, RenderMode, SamplingSettings, Scene, SceneElement};
use crate::camera::Camera;
use crate::color::Color;
use crate::light::{Light, LightKind, SpotCone};
use crate::material::{DEFAULT_MATERIAL_NAME, Material, PRESET_NAMES};
use crate::sampling::SamplerKind;
use crate::shapes::{Disc, HyperboloidSurface, Plane, Rectangle, Shape, Sphere};
use crate::texture::{ImageTexture, Pattern, Texture};
use crate::transform::Transform;

/// Largest accepted image side, in pixels.
pub const MAX_IMAGE_SIDE: u32 = 16_384;
/// Largest accepted image, in pixels (checked before anything is allocated).
pub const MAX_IMAGE_PIXELS: u64 = 64 * 1024 * 1024;
/// Most samples per pixel.
pub const MAX_SAMPLES_PER_PIXEL: u32 = 4096;
/// Largest accepted `reflection_depth`.
pub const MAX_REFLECTION_DEPTH: u32 = 10_000;

/// Command-line changes applied on top of the file, validated like it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneOverrides {
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub reflection_depth: Option<u32>,
    pub enable: Vec<ModeFlag>,
    pub disable: Vec<ModeFlag>,
    /// Samples per pixel, overriding any SSAA flag.
    pub samples_per_pixel: Option<u32>,
    pub sampler: Option<SamplerKind>,
    pub early_exit: Option<bool>,
    pub seed: Option<u64>,
}

/// A scene that passed validation, with the warnings found on the way.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub scene: Scene,
    pub warnings: Vec<Diagnostic>,
    /// FNV-1a hash of the scene text, for provenance.
    pub source_hash: u64,
}

/// Reads and validates a scene file.
pub fn load_scene_file(path: &Path, overrides: &SceneOverrides) -> Result<LoadedScene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|source| SceneError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    load_scene_text(&text, &path.display().to_string(), overrides)
}

/// Validates scene text; `file` names it in messages.
pub fn load_scene_text(
    text: &str,
    file: &str,
    overrides: &SceneOverrides,
) -> Result<LoadedScene, SceneError> {
    let description = parse_scene_text(text).map_err(|error| SceneError::Syntax {
        file: file.to_string(),
        location: Location {
            line: error.span.start.line,
            column: error.span.start.col,
        },
        message: error.code.to_string(),
    })?;
    let source_map = SourceMap::scan(text);
    let mut validator = Validator {
        file,
        source_map: &source_map,
        diagnostics: Vec::new(),
    };
    let scene = validator.scene(&description, overrides);
    let has_errors = validator
        .diagnostics
        .iter()
        .any(|d| d.severity == Severity::Error);
    match scene {
        Some(scene) if !has_errors => Ok(LoadedScene {
            scene,
            warnings: validator.diagnostics,
            source_hash: crate::provenance::fnv1a_64(text.as_bytes()),
        }),
        _ => Err(SceneError::Invalid {
            diagnostics: validator.diagnostics,
        }),
    }
}

struct Validator<'a> {
    file: &'a str,
    source_map: &'a SourceMap,
    diagnostics: Vec<Diagnostic>,
}

/// Materials as objects reach them: built on first use, in first-use order,
/// with the image textures they need, each file decoded once.
struct MaterialTable<'d> {
    defined: &'d BTreeMap<String, MaterialDescription>,
    built: Vec<Material>,
    index_by_name: BTreeMap<String, usize>,
    /// Folder that relative texture paths start from.
    base_directory: PathBuf,
    images: Vec<ImageTexture>,
    image_by_path: BTreeMap<PathBuf, usize>,
}

fn vector(t: Triple) -> DVec3 {
    DVec3::new(t.0, t.1, t.2)
}

fn join(path: &str, field: &str) -> String {
    format!("{path}.{field}")
}

impl Validator<'_> {
    fn report(&mut self, severity: Severity, path: &str, message: String) {
        self.diagnostics.push(Diagnostic {
            severity,
            file: self.file.to_string(),
            path: path.to_string(),
            location: self.source_map.locate(path),
            message,
        });
    }

    fn error(&mut self, path: &str, message: impl Into<String>) {
        self.report(Severity::Error, path, message.into());
    }

    fn warning(&mut self, path: &str, message: impl Into<String>) {
        self.report(Severity::Warning, path, message.into());
    }

    fn finite(&mut self, path: &str, value: f64) -> bool {
        if value.is_finite() {
            true
        } else {
            self.error(path, format!("{value} is not a finite number"));
            false
        }
    }

    fn point(&mut self, path: &str, t: Triple) -> DVec3 {
        let v = vector(t);
        if !v.is_finite() {
            self.error(
                path,
                format!("({}, {}, {}) has a non-finite component", t.0, t.1, t.2),
            );
        }
        v
    }

    fn direction(&mut self, path: &str, t: Triple) -> DVec3 {
        let v = self.point(path, t);
        if v.is_finite() && v.length_squared() == 0.0 {
            self.error(path, "direction has zero length; give a non-zero vector");
            return DVec3::Y;
        }
        if !v.is_finite() { DVec3::Y } else { v.normalize() }
    }

    fn color(&mut self, path: &str, t: Triple) -> Color {
        let c = self.point(path, t);
        if c.is_finite() && c.min_element() < 0.0 {
            self.error(path, "colour components must be >= 0 (linear RGB)");
        }
        c
    }

    fn positive(&mut self, path: &str, value: f64, what: &str) -> f64 {
        if self.finite(path, value) && value <= 0.0 {
            self.error(path, format!("{what} must be > 0, got {value}"));
        }
        value
    }

    fn non_negative(&mut self, path: &str, value: f64, what: &str) -> f64 {
        if self.finite(path, value) && value < 0.0 {
            self.error(path, format!("{what} must be >= 0, got {value}"));
        }
        value
    }

    fn scene(&mut self, description: &SceneDescription, overrides: &SceneOverrides) -> Option<Scene> {
        let camera = self.camera(&description.camera, overrides);
        let (mode, sampling, reflection_depth) = self.mode(&description.render, overrides);
        let background = self.color("render.background", description.render.background);
        let ambient = self.color("render.ambient", description.render.ambient);

        let mut materials = MaterialTable {
            defined: &description.materials,
            built: Vec::new(),
            index_by_name: BTreeMap::new(),
            base_directory: Path::new(self.file)
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default(),
            images: Vec::new(),
            image_by_path: BTreeMap::new(),
        };
        for (name, material) in &description.materials {
            if let Some(preset) = &material.preset
                && Material::preset(preset).is_none()
            {
                let path = format!("materials.{name}.preset");
                let hint = closest_name(preset, PRESET_NAMES)
                    .map(|s| format!("; did you mean \"{s}\"?"))
                    .unwrap_or_else(|| format!("; presets are {}", PRESET_NAMES.join(", ")));
                self.error(&path, format!("unknown preset \"{preset}\"{hint}"));
            }
        }

        let mut primitives = Vec::new();
        let mut elements = Vec::new();
        for (index, object) in description.objects.iter().enumerate() {
            let path = format!("objects[{index}]");
            self.object(
                object,
                &path,
                None,
                None,
                &mut materials,
                &mut primitives,
                &mut elements,
            );
        }

        let used: BTreeSet<&String> = materials.index_by_name.keys().collect();
        for (name, material) in &description.materials {
            if !used.contains(name) {
                self.warning(
                    &format!("materials.{name}"),
                    format!("material \"{name}\" is defined but no object uses it"),
                );
                if let Some(TextureDescription::Image(image)) = &material.texture {
                    let path = materials.base_directory.join(&image.path);
                    if !path.is_file() {
                        self.warning(
                            &format!("materials.{name}.texture.path"),
                            format!(
                                "texture {} of the unused material \"{name}\" does not exist (not loaded)",
                                path.display()
                            ),
                        );
                    }
                }
            }
        }

        let mut lights = Vec::new();
        for (index, light) in description.lights.iter().enumerate() {
            if let Some(light) = self.light(light, &format!("lights[{index}]")) {
                lights.push(light);
            }
        }
        if description.objects.is_empty() {
            self.warning(
                "objects",
                "the scene has no objects; the image will be the background",
            );
        }

        let scene = Scene {
            camera: camera?,
            mode,
            sampling,
            reflection_depth,
            background,
            ambient,
            seed: overrides.seed.unwrap_or(description.render.seed),
            materials: materials.built,
            images: materials.images,
            lights,
            primitives,
            elements,
        };
        self.unused_flags(&description.render, &scene);
        for (index, light) in scene.lights.iter().enumerate() {
            if let Some(primitive) = scene.inside_opaque_solid(light.position) {
                let element = scene.element_of(primitive).path.clone();
                self.warning(
                    &format!("lights[{index}].position"),
                    format!(
                        "the light is inside the opaque closed object {element} and lights nothing outside it"
                    ),
                );
            }
        }
        Some(scene)
    }

    /// Warns about mode flags the scene gives nothing to do.
    fn unused_flags(&mut self, render: &RenderDescription, scene: &Scene) {
        // Only flags the file writes; the defaults are not the author's doing.
        for (index, flag) in render.mode.iter().flatten().enumerate() {
            let unused = match flag {
                ModeFlag::Reflection => (!scene.materials.iter().any(Material::is_reflective))
                    .then_some("no material reflects (set reflectivity, mirror or a refractive index)"),
                ModeFlag::Refraction => {
                    (!scene.has_dielectrics()).then_some("no material has a refractive index")
                }
                ModeFlag::Shadow => scene.lights.is_empty().then_some("the scene has no lights"),
                ModeFlag::SoftShadowLow | ModeFlag::SoftShadowHigh | ModeFlag::SoftShadowExtreme => scene
                    .lights
                    .iter()
                    .all(|light| light.radius == 0.0)
                    .then_some("every light has radius 0, so soft shadows equal hard ones"),
                _ => None,
            };
            if let Some(reason) = unused {
                self.warning(
                    &format!("render.mode[{index}]"),
                    format!("{flag} is enabled but {reason}; remove it"),
                );
            }
        }
    }

    fn camera(&mut self, camera: &CameraDescription, overrides: &SceneOverrides) -> Option<Camera> {
        let eye = self.point("camera.eye", camera.eye);
        let look_at = self.point("camera.look_at", camera.look_at);
        let up = self.direction("camera.up", camera.up);
        let mut ok = eye.is_finite() && look_at.is_finite();
        if ok && (look_at - eye).length_squared() == 0.0 {
            self.error(
                "camera.look_at",
                "look_at coincides with eye; the camera has no viewing direction",
            );
            ok = false;
        }
        if ok {
            let forward = (look_at - eye).normalize();
            if forward.cross(up).length() < 1e-9 {
                self.error(
                    "camera.up",
                    "up is parallel to the viewing direction; choose an up vector across it",
                );
                ok = false;
            }
        }
        if !self.finite("camera.fov", camera.fov) {
            ok = false;
        } else if !(camera.fov > 0.0 && camera.fov < 180.0) {
            self.error(
                "camera.fov",
                format!(
                    "vertical field of view must be in (0, 180) degrees, got {}",
                    camera.fov
                ),
            );
            ok = false;
        }
        let width = overrides.width.unwrap_or(camera.width);
        let height = overrides.height.unwrap_or(camera.height);
        for (value, overridden, field, flag) in [
            (width, overrides.width.is_some(), "camera.width", "--width"),
            (height, overrides.height.is_some(), "camera.height", "--height"),
        ] {
            if value == 0 || value > MAX_IMAGE_SIDE {
                let origin = if overridden {
                    format!(" (from {flag})")
                } else {
                    String::new()
                };
                self.error(
                    field,
                    format!("must be between 1 and {MAX_IMAGE_SIDE} pixels, got {value}{origin}"),
                );
                ok = false;
            }
        }
        if ok && u64::from(width) * u64::from(height) > MAX_IMAGE_PIXELS {
            self.error(
                "camera",
                format!("{width}x{height} exceeds the limit of {MAX_IMAGE_PIXELS} pixels"),
            );
            ok = false;
        }
        ok.then(|| Camera::new(eye, look_at, up, camera.fov, width, height))
    }

    fn mode(
        &mut self,
        render: &RenderDescription,
        overrides: &SceneOverrides,
    ) -> (RenderMode, SamplingSettings, u32) {
        let mut flags: Vec<(ModeFlag, String)> = match &render.mode {
            Some(mode) => mode
                .iter()
                .enumerate()
                .map(|(i, f)| (*f, format!("render.mode[{i}]")))
                .collect(),
            None => DEFAULT_MODE
                .iter()
                .map(|f| (*f, "render.mode".to_string()))
                .collect(),
        };
        for flag in &overrides.enable {
            flags.push((*flag, "render.mode".to_string()));
        }
        flags.retain(|(flag, _)| !overrides.disable.contains(flag));
        let mut mode = RenderMode::default();
        let mut sampling = SamplingSettings {
            sampler: overrides.sampler.unwrap_or(render.sampler),
            early_exit: overrides.early_exit.unwrap_or(render.early_exit),
            ..SamplingSettings::default()
        };
        let mut antialiasing: Option<ModeFlag> = None;
        let mut soft_shadow: Option<ModeFlag> = None;
        for (flag, path) in &flags {
            match flag {
                ModeFlag::FullPhong => mode.full_phong = true,
                ModeFlag::Shadow => mode.shadow = true,
                ModeFlag::Reflection => mode.reflection = true,
                ModeFlag::Refraction => mode.refraction = true,
                ModeFlag::Multithread => mode.multithread = true,
                ModeFlag::SSAA4 | ModeFlag::SSAA16 | ModeFlag::SSAA36 | ModeFlag::SSAA64 => {
                    match antialiasing {
                        Some(previous) if previous != *flag => self.error(
                            path,
                            format!("{flag} conflicts with {previous}; keep one anti-aliasing flag"),
                        ),
                        _ => {
                            antialiasing = Some(*flag);
                            sampling.samples_per_pixel = flag.samples_per_pixel().unwrap_or(1);
                        }
                    }
                }
                ModeFlag::SoftShadowLow | ModeFlag::SoftShadowHigh | ModeFlag::SoftShadowExtreme => {
                    match soft_shadow {
                        Some(previous) if previous != *flag => self.error(
                            path,
                            format!("{flag} conflicts with {previous}; keep one soft-shadow flag"),
                        ),
                        _ => {
                            soft_shadow = Some(*flag);
                            sampling.soft_shadow_rays = flag.soft_shadow_rays();
                        }
                    }
                }
            }
        }
        if sampling.soft_shadow_rays.is_some() && !mode.shadow {
            let path = flags
                .iter()
                .find(|(flag, _)| flag.soft_shadow_rays().is_some())
                .map_or("render.mode".to_string(), |(_, path)| path.clone());
            self.error(
                &path,
                "soft shadows need the Shadow flag; add Shadow to render.mode",
            );
        }
        if let Some(spp) = overrides.samples_per_pixel {
            if spp == 0 || spp > MAX_SAMPLES_PER_PIXEL {
                self.error(
                    "render.mode",
                    format!("samples per pixel must be between 1 and {MAX_SAMPLES_PER_PIXEL}, got {spp} (from --spp)"),
                );
            }
            sampling.samples_per_pixel = spp;
        }
        let depth = overrides.reflection_depth.unwrap_or(render.reflection_depth);
        if depth > MAX_REFLECTION_DEPTH {
            self.error(
                "render.reflection_depth",
                format!("must be at most {MAX_REFLECTION_DEPTH}, got {depth}"),
            );
        }
        (mode, sampling, depth)
    }

    /// Resolves a material name to its index, building it on first use.
    fn material(&mut self, name: &str, path: &str, table: &mut MaterialTable) -> usize {
        if let Some(index) = table.index_by_name.get(name) {
            return *index;
        }
        let material = if let Some(description) = table.defined.get(name) {
            self.build_material(name, description, table)
        } else if let Some(preset) = Material::preset(name) {
            preset
        } else if name == DEFAULT_MATERIAL_NAME {
            Material::plain(name)
        } else {
            let candidates = table
                .defined
                .keys()
                .map(String::as_str)
                .chain(PRESET_NAMES)
                .collect::<Vec<_>>();
            let hint = match closest_name(name, candidates.iter().copied()) {
                Some(suggestion) => format!("; did you mean \"{suggestion}\"?"),
                None => format!(
                    "; define it under `materials` or use one of {}",
                    PRESET_NAMES.join(", ")
                ),
            };
            self.error(path, format!("unknown material \"{name}\"{hint}"));
            Material::plain(name)
        };
        table.built.push(material);
        table
            .index_by_name
            .insert(name.to_string(), table.built.len() - 1);
        table.built.len() - 1
    }

    fn build_material(&mut self, name: &str, d: &MaterialDescription, table: &mut MaterialTable) -> Material {
        let path = format!("materials.{name}");
        let mut m = d
            .preset
            .as_deref()
            .and_then(Material::preset)
            .unwrap_or_else(|| Material::plain(name));
        m.name = name.to_string();
        if let Some(diffuse) = d.diffuse {
            m.diffuse = self.color(&join(&path, "diffuse"), diffuse);
            if d.preset.is_none() && d.ambient.is_none() {
                m.ambient = m.diffuse;
            }
        }
        if let Some(ambient) = d.ambient {
            m.ambient = self.color(&join(&path, "ambient"), ambient);
        }
        if let Some(specular) = d.specular {
            m.specular = self.color(&join(&path, "specular"), specular);
        }
        if let Some(shininess) = d.shininess {
            m.shininess = self.non_negative(&join(&path, "shininess"), shininess, "shininess");
        }
        if let Some(reflectivity) = d.reflectivity {
            let field = join(&path, "reflectivity");
            if self.finite(&field, reflectivity) && !(0.0..=1.0).contains(&reflectivity) {
                self.error(
                    &field,
                    format!("reflectivity must be in [0, 1], got {reflectivity}"),
                );
            }
            m.reflectivity = reflectivity;
        }
        if let Some(perfect) = d.perfect_mirror {
            m.perfect_mirror = perfect;
            if perfect && d.reflectivity.is_none() {
                m.reflectivity = 1.0;
            }
        }
        if let Some(index) = d.refractive_index {
            let field = join(&path, "refractive_index");
            if self.finite(&field, index) && index < 1.0 {
                self.error(&field, format!("refractive index must be >= 1, got {index}"));
            }
            m.refractive_index = Some(index);
        }
        if let Some(absorption) = d.absorption {
            m.absorption = self.color(&join(&path, "absorption"), absorption);
        }
        if let Some(falloff) = d.reflection_falloff {
            m.reflection_falloff =
                self.non_negative(&join(&path, "reflection_falloff"), falloff, "reflection_falloff");
        }
        if let Some(texture) = &d.texture {
            m.texture = self.texture(texture, &join(&path, "texture"), table);
        }
        m
    }

    fn uv_transform(&mut self, path: &str, scale: (f64, f64), offset: (f64, f64), rotation: f64) -> Texture {
        let scale_path = join(path, "uv_scale");
        if self.finite(&scale_path, scale.0)
            && self.finite(&scale_path, scale.1)
            && (scale.0 == 0.0 || scale.1 == 0.0)
        {
            self.error(&scale_path, "uv_scale components must be non-zero");
        }
        let offset_path = join(path, "uv_offset");
        let _ = self.finite(&offset_path, offset.0) && self.finite(&offset_path, offset.1);
        let _ = self.finite(&join(path, "uv_rotation"), rotation);
        let radians = rotation.to_radians();
        Texture {
            pattern: Pattern::Solid(Color::ONE),
            scale: glam::DVec2::new(scale.0, scale.1),
            rotation: glam::DVec2::new(radians.cos(), radians.sin()),
            offset: glam::DVec2::new(offset.0, offset.1),
        }
    }

    fn texture(
        &mut self,
        texture: &TextureDescription,
        path: &str,
        table: &mut MaterialTable,
    ) -> Option<Texture> {
        match texture {
            TextureDescription::Solid(solid) => Some(Texture {
                pattern: Pattern::Solid(self.color(&join(path, "color"), solid.color)),
                ..self.uv_transform(path, (1.0, 1.0), (0.0, 0.0), 0.0)
            }),
            TextureDescription::Checker(checker) => {
                let colors = [
                    self.color(&join(path, "colors"), checker.colors.0),
                    self.color(&join(path, "colors"), checker.colors.1),
                ];
                let scale = self.positive(&join(path, "scale"), checker.scale, "checker scale");
                Some(Texture {
                    pattern: Pattern::Checker { colors, scale },
                    ..self.uv_transform(path, checker.uv_scale, checker.uv_offset, checker.uv_rotation)
                })
            }
            TextureDescription::Image(image) => {
                let file = table.base_directory.join(&image.path);
                let key = std::fs::canonicalize(&file).unwrap_or_else(|_| file.clone());
                let index = match table.image_by_path.get(&key) {
                    Some(index) => *index,
                    None => match ImageTexture::decode(&file) {
                        Ok(decoded) => {
                            table.images.push(decoded);
                            table.image_by_path.insert(key, table.images.len() - 1);
                            table.images.len() - 1
                        }
                        Err(reason) => {
                            self.error(
                                &join(path, "path"),
                                format!("cannot use texture {}: {reason}", file.display()),
                            );
                            return None;
                        }
                    },
                };
                Some(Texture {
                    pattern: Pattern::Image {
                        image: index,
                        filter: image.filter,
                        wrap_u: image.wrap,
                        wrap_v: image.wrap_v.unwrap_or(image.wrap),
                    },
                    ..self.uv_transform(path, image.uv_scale, image.uv_offset, image.uv_rotation)
                })
            }
        }
    }

    fn light(&mut self, light: &LightDescription, path: &str) -> Option<Light> {
        let (position, color, intensity, radius, kind) = match light {
            LightDescription::Point(p) => (p.position, p.color, p.intensity, p.radius, LightKind::Point),
            LightDescription::Spot(s) => {
                let axis = self.direction(&join(path, "direction"), s.direction);
                let cone_path = join(path, "cone_angle");
                if self.finite(&cone_path, s.cone_angle) && !(s.cone_angle > 0.0 && s.cone_angle <= 180.0) {
                    self.error(
                        &cone_path,
                        format!("cone_angle must be in (0, 180] degrees, got {}", s.cone_angle),
                    );
                }
                let falloff = self.non_negative(&join(path, "falloff"), s.falloff, "falloff");
                let kind = LightKind::Spot(SpotCone {
                    axis,
                    cos_cone_angle: s.cone_angle.to_radians().cos(),
                    falloff,
                });
                (s.position, s.color, s.intensity, s.radius, kind)
            }
        };
        let position = self.point(&join(path, "position"), position);
        let color = self.color(&join(path, "color"), color);
        let intensity = self.non_negative(&join(path, "intensity"), intensity, "intensity");
        let radius = self.non_negative(&join(path, "radius"), radius, "radius");
        if intensity == 0.0 || (color.is_finite() && color.max_element() == 0.0) {
            self.warning(path, "light has zero intensity and contributes nothing");
        }
        Some(Light {
            position,
            radiance: color * intensity,
            radius,
            kind,
        })
    }

    fn transform(
        &mut self,
        description: Option<&TransformDescription>,
        path: &str,
        parent: Option<&Transform>,
    ) -> Result<Option<Transform>, ()> {
        let own = match description {
            None => None,
            Some(d) => {
                let tpath = join(path, "transform");
                let scale = match d.scale {
                    None => DVec3::ONE,
                    Some(ScaleDescription::Uniform(s)) => DVec3::splat(s),
                    Some(ScaleDescription::PerAxis(t)) => vector(t),
                };
                let scale_path = join(&tpath, "scale");
                if !scale.is_finite() {
                    self.error(&scale_path, "scale has a non-finite component");
                    return Err(());
                }
                if scale.abs().min_element() == 0.0 {
                    self.error(
                        &scale_path,
                        "scale has a zero component, which flattens the object; use a non-zero scale",
                    );
                    return Err(());
                }
                let rotate = self.point(&join(&tpath, "rotate"), d.rotate.unwrap_or_default());
                let translate = self.point(&join(&tpath, "translate"), d.translate.unwrap_or_default());
                if !rotate.is_finite() || !translate.is_finite() {
                    return Err(());
                }
                match Transform::from_scale_rotation_translation(scale, rotate, translate) {
                    Some(t) => Some(t),
                    None => {
                        self.error(&tpath, "transform is singular and cannot be inverted");
                        return Err(());
                    }
                }
            }
        };
        match (own, parent) {
            (None, None) => Ok(None),
            (Some(t), None) => Ok(Some(t)),
            (None, Some(p)) => Ok(Some(*p)),
            (Some(t), Some(p)) => match t.followed_by(p) {
                Some(composed) => Ok(Some(composed)),
                None => {
                    self.error(
                        &join(path, "transform"),
                        "transform composed with its group's is singular",
                    );
                    Err(())
                }
            },
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn object(
        &mut self,
        object: &ObjectDescription,
        path: &str,
        parent_transform: Option<&Transform>,
        inherited_material: Option<&str>,
        materials: &mut MaterialTable,
        primitives: &mut Vec<Primitive>,
        elements: &mut Vec<SceneElement>,
    ) {
        let (material_name, transform_description) = match object {
            ObjectDescription::Sphere(d) => (&d.material, d.transform.as_ref()),
            ObjectDescription::Plane(d) => (&d.material, d.transform.as_ref()),
            ObjectDescription::Rectangle(d) => (&d.material, d.transform.as_ref()),
            ObjectDescription::Disc(d) => (&d.material, d.transform.as_ref()),
            ObjectDescription::Hyperboloid(d) => (&d.material, d.transform.as_ref()),
            ObjectDescription::Group(d) => (&d.material, d.transform.as_ref()),
        };
        let Ok(transform) = self.transform(transform_description, path, parent_transform) else {
            return;
        };
        let material_name = material_name
            .as_deref()
            .or(inherited_material)
            .unwrap_or(DEFAULT_MATERIAL_NAME);

        if let ObjectDescription::Group(group) = object {
            for (index, member) in group.objects.iter().enumerate() {
                let member_path = format!("{path}.objects[{index}]");
                self.object(
                    member,
                    &member_path,
                    transform.as_ref(),
                    Some(material_name),
                    materials,
                    primitives,
                    elements,
                );
            }
            if group.objects.is_empty() {
                self.warning(path, "group has no objects");
            }
            return;
        }

        let material_path = join(path, "material");
        let material = self.material(material_name, &material_path, materials);
        elements.push(SceneElement {
            path: path.to_string(),
            location: self.source_map.locate(path),
        });
        let element = elements.len() - 1;
        let mut add = |shape: Shape, material: usize| {
            primitives.push(Primitive::new(shape, transform, material, element))
        };
        match object {
            ObjectDescription::Sphere(d) => {
                let center = self.point(&join(path, "center"), d.center);
                let radius = self.positive(&join(path, "radius"), d.radius, "radius");
                add(Shape::Sphere(Sphere { center, radius }), material);
            }
            ObjectDescription::Plane(d) => {
                let point = self.point(&join(path, "point"), d.point);
                let normal = self.direction(&join(path, "normal"), d.normal);
                add(Shape::Plane(Plane { point, normal }), material);
            }
            ObjectDescription::Rectangle(d) => {
                let center = self.point(&join(path, "center"), d.center);
                let edge_u = self.point(&join(path, "edge_u"), d.edge_u);
                let edge_v = self.point(&join(path, "edge_v"), d.edge_v);
                match Rectangle::new(center, edge_u, edge_v) {
                    Some(rectangle) => add(Shape::Rectangle(rectangle), material),
                    None => self.error(
                        &join(path, "edge_u"),
                        "edge_u and edge_v must be non-zero and not parallel",
                    ),
                }
            }
            ObjectDescription::Disc(d) => {
                let center = self.point(&join(path, "center"), d.center);
                let normal = self.direction(&join(path, "normal"), d.normal);
                let radius = self.positive(&join(path, "radius"), d.radius, "radius");
                add(
                    Shape::Disc(Disc {
                        center,
                        normal,
                        radius,
                    }),
                    material,
                );
            }
            ObjectDescription::Hyperboloid(d) => {
                let waist_radius = self.positive(&join(path, "waist_radius"), d.waist_radius, "waist_radius");
                let slope = self.non_negative(&join(path, "slope"), d.slope, "slope");
                let y_ok =
                    self.finite(&join(path, "y_min"), d.y_min) & self.finite(&join(path, "y_max"), d.y_max);
                if y_ok && d.y_min >= d.y_max {
                    self.error(
                        &join(path, "y_max"),
                        format!(
                            "y_max ({}) must be greater than y_min ({}); the surface would be empty",
                            d.y_max, d.y_min
                        ),
                    );
                }
                let surface = HyperboloidSurface {
                    waist_radius,
                    slope,
                    y_min: d.y_min,
                    y_max: d.y_max,
                };
                add(Shape::HyperboloidSurface(surface), material);
                if d.caps {
                    let cap_material = match &d.cap_material {
                        Some(name) => self.material(name, &join(path, "cap_material"), materials),
                        None => material,
                    };
                    for (y, normal) in [(d.y_min, -DVec3::Y), (d.y_max, DVec3::Y)] {
                        let cap = Disc {
                            center: DVec3::new(0.0, y, 0.0),
                            normal,
                            radius: surface.radius_at(y),
                        };
                        primitives.push(Primitive::new(Shape::Disc(cap), transform, cap_material, element));
                    }
                }
            }
            ObjectDescription::Group(_) => unreachable!("groups return above"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str) -> Result<LoadedScene, SceneError> {
        load_scene_text(text, "test.ron", &SceneOverrides::default())
    }

    #[test]
    fn minimal_scene_loads_with_defaults() {
        let loaded = load("(objects: [Sphere()], lights: [Point(position: (0, 5, 5))])").expect("loads");
        assert_eq!(loaded.scene.primitives.len(), 1);
        assert_eq!(loaded.scene.materials[0].name, DEFAULT_MATERIAL_NAME);
        assert!(loaded.scene.mode.shadow && loaded.scene.mode.full_phong);
        assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    }

    #[test]
    fn hyperboloid_is_a_compound_of_surface_and_two_caps() {
        let loaded = load("(objects: [Hyperboloid(cap_material: \"mirror\")])").expect("loads");
        let shapes: Vec<_> = loaded.scene.primitives.iter().map(|p| p.shape).collect();
        assert!(matches!(shapes[0], Shape::HyperboloidSurface(_)));
        assert!(matches!(shapes[1], Shape::Disc(_)) && matches!(shapes[2], Shape::Disc(_)));
        assert_eq!(loaded.scene.materials.len(), 2);
    }

    #[test]
    fn only_used_materials_are_built() {
        let loaded = load(
            "(materials: {\"used\": (), \"spare\": (preset: \"glass\")}, objects: [Sphere(material: \"used\")])",
        )
        .expect("loads");
        assert_eq!(loaded.scene.materials.len(), 1);
        assert!(loaded.warnings.iter().any(|w| w.path == "materials.spare"));
    }

    #[test]
    fn a_material_starts_from_a_preset_and_overrides_fields() {
        let loaded = load(
            "(materials: {\"tinted\": (preset: \"glass\", absorption: (0.1, 0.0, 0.1))}, objects: [Sphere(material: \"tinted\")])",
        )
        .expect("loads");
        let material = &loaded.scene.materials[0];
        assert_eq!(material.refractive_index, Some(1.6));
        assert_eq!(material.absorption, Color::new(0.1, 0.0, 0.1));
    }

    #[test]
    fn group_transform_composes_with_member_transform() {
        let loaded = load(
            "(objects: [Group(transform: (translate: (10, 0, 0)), objects: [Sphere(transform: (translate: (0, 1, 0)))])])",
        )
        .expect("loads");
        let transform = loaded.scene.primitives[0].transform.expect("has transform");
        assert_eq!(transform.point_to_world(DVec3::ZERO), DVec3::new(10.0, 1.0, 0.0));
        assert_eq!(loaded.scene.elements[0].path, "objects[0].objects[0]");
    }
}
