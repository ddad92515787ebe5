//! Scene files: from text to a validated world, in stages.
//!
//! ```text
//! text ──parse──▶ description ──validate──▶ World + RenderSettings ──assets──▶ ready to render
//!        (ron)    (what the file says)      (what the tracer needs)   (files read once)
//! ```
//!
//! - [`description`]: the serde layer, one type per syntax element.
//! - [`source_map`]: element paths (`objects[3].material`) to file lines.
//! - [`validate`]: every semantic check, one file per element kind.
//! - [`assets`]: the one pass that reads files other than the scene text.
//! - [`diagnostics`]: located errors and warnings.
//!
//! This folder depends on the runtime types it builds (`world`, `render`
//! settings, `shading`, `geometry`, `accel`), never on the integrator or the
//! render loop.

pub mod assets;
pub mod description;
pub mod diagnostics;
pub mod obj;
pub mod source_map;
pub mod validate;

use std::path::Path;

use crate::render::RenderSettings;
use crate::world::World;
use source_map::{Location, SourceMap};

pub use diagnostics::{Diagnostic, SceneError, Severity};
pub use validate::SceneOverrides;

/// A scene that passed validation and whose assets are loaded, with the
/// warnings found on the way.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub world: World,
    pub settings: RenderSettings,
    pub warnings: Vec<Diagnostic>,
    /// FNV-1a hash of the scene text, for provenance.
    pub source_hash: u64,
    /// FNV-1a hash of every asset file the scene uses, in the order read.
    pub assets_hash: u64,
    /// The asset files (textures, meshes) the scene uses.
    pub asset_files: Vec<std::path::PathBuf>,
}

/// Whether the text at a 1-based line and column is the fraction of a
/// number (`64.5` where an integer was parsed): RON then reports a
/// missing comma, which says nothing useful.
fn fraction_at(text: &str, line: usize, column: usize) -> bool {
    let Some(line_text) = text.lines().nth(line.saturating_sub(1)) else {
        return false;
    };
    let chars: Vec<char> = line_text.chars().collect();
    let at = column.saturating_sub(1);
    chars.get(at) == Some(&'.')
        && at > 0
        && chars[at - 1].is_ascii_digit()
        && chars.get(at + 1).is_some_and(char::is_ascii_digit)
}

/// Largest scene file read, in bytes; a longer (or endless) file is an
/// error before it fills memory.
pub const MAX_SCENE_FILE_BYTES: u64 = 512 * 1024 * 1024;

/// Reads, validates and loads a scene file.
pub fn load_scene_file(path: &Path, overrides: &SceneOverrides) -> Result<LoadedScene, SceneError> {
    let text = read_scene_file(path)?;
    load_scene_text(&text, &path.display().to_string(), overrides)
}

/// The text of a scene file: at most [`MAX_SCENE_FILE_BYTES`], UTF-8 (a
/// byte-order mark is skipped), or a located error.
pub fn read_scene_file(path: &Path) -> Result<String, SceneError> {
    let error = |reason: String| SceneError::Read {
        path: path.to_path_buf(),
        reason,
    };
    let file = std::fs::File::open(path).map_err(|e| error(e.to_string()))?;
    let bytes = crate::bounded_read::read_at_most(file, MAX_SCENE_FILE_BYTES)
        .map_err(|e| error(e.to_string()))?
        .ok_or_else(|| {
            error(format!(
                "the file is larger than the limit of {MAX_SCENE_FILE_BYTES} bytes (or endless)"
            ))
        })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let prefix = &e.as_bytes()[..offset];
        let line = prefix.iter().filter(|b| **b == b'\n').count() + 1;
        error(format!(
            "the file is not UTF-8 text: invalid byte at offset {offset} (line {line}); save it as UTF-8"
        ))
    })?;
    Ok(match text.strip_prefix('\u{feff}') {
        Some(rest) => rest.to_string(),
        None => text,
    })
}

/// Validates and loads scene text; `file` names it in messages, and its
/// folder is where relative asset paths start.
pub fn load_scene_text(
    text: &str,
    file: &str,
    overrides: &SceneOverrides,
) -> Result<LoadedScene, SceneError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let description = description::parse_scene_text(text).map_err(|error| SceneError::Syntax {
        file: file.to_string(),
        location: Location {
            line: error.span.start.line as u32,
            column: error.span.start.col as u32,
        },
        message: match error.code {
            ron::error::Error::ExceededRecursionLimit => format!(
                "the file nests deeper than rtx reads ({} levels of brackets); groups may nest at most {} deep",
                description::PARSE_NESTING_LIMIT,
                validate::MAX_GROUP_DEPTH
            ),
            other if fraction_at(text, error.span.start.line, error.span.start.col) => format!(
                "{other}: a whole number is expected here (widths, heights, depths and seeds are integers); drop the fraction"
            ),
            other => other.to_string(),
        },
    })?;
    let source_map = SourceMap::scan(text);
    let (mut scene, mut diagnostics) = validate::validate(description, file, &source_map, overrides);
    // Assets are read even when validation found errors, so that one run
    // reports every problem, unreadable textures included.
    let assets_hash = assets::load_assets(
        &scene.assets,
        &mut scene.world,
        file,
        &source_map,
        &mut diagnostics,
    );
    let has_errors = diagnostics.iter().any(|d| d.severity == Severity::Error);
    let asset_files = scene.assets.files();
    match scene.settings {
        Some(settings) if !has_errors => Ok(LoadedScene {
            world: {
                let mut world = scene.world;
                world.build_accelerator(overrides.accelerator);
                world
            },
            settings,
            warnings: diagnostics,
            source_hash: crate::provenance::fnv1a_64(text.as_bytes()),
            assets_hash,
            asset_files,
        }),
        _ => Err(SceneError::Invalid { diagnostics }),
    }
}
