//! `materials`: Phong coefficients, reflection and refraction, presets, and
//! the table that builds each material on its first use by an object.

use std::collections::BTreeMap;

use super::{PathText, Validator, field};
use crate::scene::assets::AssetRequests;
use crate::scene::description::{MaterialDescription, SceneDescription, TextureDescription};
use crate::scene::diagnostics::closest_name;
use crate::shading::material::{DEFAULT_MATERIAL_NAME, Material, PRESET_NAMES};

/// Materials as objects reach them: built on first use, in first-use order.
pub(super) struct MaterialTable<'d> {
    defined: &'d BTreeMap<String, MaterialDescription>,
    built: Vec<Material>,
    index_by_name: BTreeMap<String, usize>,
    /// How many more unknown names get a "did you mean" search.
    suggestions_left: usize,
}

/// Unknown material names that get a "did you mean" search; the rest are
/// told to define the name. Past a thousand distinct unknown names the
/// scene is machine-written, nobody reads the suggestions, and the search
/// (a bounded edit distance against every defined name) would dominate
/// the load.
const SUGGESTED_UNKNOWN_NAMES: usize = 1000;

impl<'d> MaterialTable<'d> {
    pub(super) fn new(defined: &'d BTreeMap<String, MaterialDescription>) -> Self {
        MaterialTable {
            defined,
            built: Vec::new(),
            index_by_name: BTreeMap::new(),
            suggestions_left: SUGGESTED_UNKNOWN_NAMES,
        }
    }

    /// Whether an object reached the material `name`.
    pub(super) fn is_used(&self, name: &str) -> bool {
        self.index_by_name.contains_key(name)
    }

    pub(super) fn into_built(self) -> Vec<Material> {
        self.built
    }
}

impl Validator<'_> {
    /// Every `preset` a material starts from must exist, and no name may be
    /// defined twice.
    pub(super) fn presets(&mut self, description: &SceneDescription) {
        let mut repeats: BTreeMap<&str, usize> = BTreeMap::new();
        for name in &description.materials.duplicates {
            let repeat = repeats.entry(name.as_str()).or_insert(1);
            *repeat += 1;
            let first = format!("materials.{name}");
            let again = format!("{first}#{repeat}");
            let first_at = self.source_map.locate(&first);
            let message = match first_at {
                Some(at) => format!(
                    "material \"{name}\" is defined again here; the first definition is at line {}, column {}; rename or remove one",
                    at.line, at.column
                ),
                None => format!("material \"{name}\" is defined more than once; rename or remove one"),
            };
            self.diagnostics.push(crate::scene::diagnostics::Diagnostic {
                severity: crate::scene::diagnostics::Severity::Error,
                file: self.file.to_string(),
                path: first.clone(),
                location: self.source_map.locate(&again).or(first_at),
                end: None,
                message,
            });
        }
        for (name, material) in description.materials.iter() {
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
    }

    /// Warns about materials no object uses, and notes their image files
    /// for the asset pass to check (they are not loaded). Their values are
    /// checked as a used material's are: a mistake in one is an error
    /// before an object starts to use it, not after.
    pub(super) fn unused_materials(
        &mut self,
        description: &SceneDescription,
        table: &MaterialTable,
        assets: &mut AssetRequests,
    ) {
        for (name, material) in description.materials.iter() {
            if !table.is_used(name) {
                self.warning(
                    &format!("materials.{name}"),
                    format!("material \"{name}\" is defined but no object uses it"),
                );
                // Built only for its diagnostics, with requests of its own
                // that are dropped: nothing of it is kept or loaded.
                self.build_material(name, material, &mut AssetRequests::default());
                if let Some(TextureDescription::Image(image)) = &material.texture {
                    assets.note_unused_image(&image.path, &format!("materials.{name}.texture.path"), name);
                }
            }
        }
    }

    /// Resolves a material name to its index, building it on first use.
    pub(super) fn material(
        &mut self,
        name: &str,
        path: impl PathText,
        table: &mut MaterialTable,
        assets: &mut AssetRequests,
    ) -> usize {
        if let Some(index) = table.index_by_name.get(name) {
            return *index;
        }
        let material = if let Some(description) = table.defined.get(name) {
            self.build_material(name, description, assets)
        } else if let Some(preset) = Material::preset(name) {
            preset
        } else if name == DEFAULT_MATERIAL_NAME {
            Material::plain(name)
        } else {
            let suggestion = if table.suggestions_left > 0 {
                table.suggestions_left -= 1;
                closest_name(name, table.defined.keys().map(String::as_str).chain(PRESET_NAMES))
            } else {
                None
            };
            let hint = match suggestion {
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

    fn build_material(
        &mut self,
        name: &str,
        d: &MaterialDescription,
        assets: &mut AssetRequests,
    ) -> Material {
        let path = format!("materials.{name}");
        let mut m = d
            .preset
            .as_deref()
            .and_then(Material::preset)
            .unwrap_or_else(|| Material::plain(name));
        m.name = name.to_string();
        if let Some(diffuse) = d.diffuse {
            m.diffuse = self.color(field(&path, "diffuse"), diffuse);
            if d.preset.is_none() && d.ambient.is_none() {
                m.ambient = m.diffuse;
            }
        }
        if let Some(ambient) = d.ambient {
            m.ambient = self.color(field(&path, "ambient"), ambient);
        }
        if let Some(specular) = d.specular {
            m.specular = self.color(field(&path, "specular"), specular);
        }
        if let Some(shininess) = d.shininess {
            m.shininess = self.non_negative(field(&path, "shininess"), shininess, "shininess");
        }
        if let Some(reflectivity) = d.reflectivity {
            let field = field(&path, "reflectivity");
            if self.finite(field, reflectivity) && !(0.0..=1.0).contains(&reflectivity) {
                self.error(
                    field,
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
            let field = field(&path, "refractive_index");
            if self.finite(field, index) && index < 1.0 {
                self.error(field, format!("refractive index must be >= 1, got {index}"));
            }
            m.refractive_index = Some(index);
        }
        if let Some(absorption) = d.absorption {
            m.absorption = self.color(field(&path, "absorption"), absorption);
        }
        if let Some(falloff) = d.reflection_falloff {
            m.reflection_falloff =
                self.non_negative(field(&path, "reflection_falloff"), falloff, "reflection_falloff");
        }
        if let Some(texture) = &d.texture {
            m.texture = self.texture(texture, field(&path, "texture"), assets);
        }
        m
    }
}
