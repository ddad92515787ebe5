//! Assets: the files a scene refers to besides its own text, read in one
//! pass after validation.
//!
//! Validation only *requests* an asset (an image texture today, meshes
//! later), by the path the file writes and the element path that asked for
//! it. This pass reads each requested file once (two paths naming the same
//! file share one decoded copy), reports unreadable files at the element
//! that named them, and warns about missing files of unused materials
//! without loading them.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::diagnostics::{Diagnostic, Severity};
use super::obj::read_obj;
use super::source_map::SourceMap;
use crate::accel::PrimitiveShape;
use crate::shading::texture::{ImageTexture, Pattern};
use crate::world::World;

/// An image some used material needs.
#[derive(Clone, Debug, PartialEq)]
struct ImageRequest {
    /// The file, relative paths joined to the scene's folder.
    file: PathBuf,
    /// The element path of the first `path` field that named it.
    element_path: String,
}

/// An image of a material no object uses: checked, never loaded.
#[derive(Clone, Debug, PartialEq)]
struct UnusedImage {
    file: PathBuf,
    element_path: String,
    material: String,
}

/// A mesh some object needs: one per `Mesh` object (instances of one file
/// share the mesh the asset pass reads).
#[derive(Clone, Debug, PartialEq)]
struct MeshRequest {
    file: PathBuf,
    /// The element path of the object's `path` field.
    element_path: String,
    smooth: bool,
    /// The primitive the object became, to receive the mesh.
    primitive: u32,
    /// Group names of the file mapped to materials, with the element path
    /// of each entry.
    group_materials: Vec<(String, u32, String)>,
}

/// The files validation found the scene needs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AssetRequests {
    /// Folder that relative paths start from.
    base_directory: PathBuf,
    images: Vec<ImageRequest>,
    image_by_file: BTreeMap<PathBuf, usize>,
    unused_images: Vec<UnusedImage>,
    meshes: Vec<MeshRequest>,
}

impl AssetRequests {
    /// Requests for the scene file `scene_file` (its folder resolves
    /// relative paths).
    pub fn new(scene_file: &str) -> AssetRequests {
        AssetRequests {
            base_directory: Path::new(scene_file)
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default(),
            ..AssetRequests::default()
        }
    }

    /// The index the image at `path` (as the file writes it) will have.
    pub fn request_image(&mut self, path: &str, element_path: &str) -> usize {
        let file = self.base_directory.join(path);
        if let Some(index) = self.image_by_file.get(&file) {
            return *index;
        }
        self.images.push(ImageRequest {
            file: file.clone(),
            element_path: element_path.to_string(),
        });
        self.image_by_file.insert(file, self.images.len() - 1);
        self.images.len() - 1
    }

    /// Notes the image of the unused material `material`, to warn if it is
    /// missing.
    pub fn note_unused_image(&mut self, path: &str, element_path: &str, material: &str) {
        self.unused_images.push(UnusedImage {
            file: self.base_directory.join(path),
            element_path: element_path.to_string(),
            material: material.to_string(),
        });
    }

    /// Requests the mesh at `path` for the primitive `primitive`; returns
    /// the request's index (a placeholder mesh index until the asset pass).
    pub fn request_mesh(
        &mut self,
        path: &str,
        element_path: &str,
        smooth: bool,
        primitive: u32,
        group_materials: Vec<(String, u32, String)>,
    ) -> u32 {
        self.meshes.push(MeshRequest {
            file: self.base_directory.join(path),
            element_path: element_path.to_string(),
            smooth,
            primitive,
            group_materials,
        });
        self.meshes.len() as u32 - 1
    }

    /// Whether the scene needs no files.
    /// Every file the scene uses (textures, meshes), once each, in the
    /// order requested: what a watch must watch besides the scene.
    pub fn files(&self) -> Vec<PathBuf> {
        let mut files: Vec<PathBuf> = Vec::new();
        for file in self
            .images
            .iter()
            .map(|r| &r.file)
            .chain(self.meshes.iter().map(|r| &r.file))
        {
            if !files.contains(file) {
                files.push(file.clone());
            }
        }
        files
    }

    pub fn is_empty(&self) -> bool {
        self.images.is_empty() && self.meshes.is_empty()
    }
}

/// Reads every requested asset into `world`, appending a located finding
/// for each file that cannot be used. Returns a hash of every asset file's
/// bytes, for provenance.
pub fn load_assets(
    requests: &AssetRequests,
    world: &mut World,
    file: &str,
    source_map: &SourceMap,
    diagnostics: &mut Vec<Diagnostic>,
) -> u64 {
    let mut hash_input: Vec<u8> = Vec::new();
    let mut hash_file = |path: &Path| {
        // Content, not name: a changed texture changes the hash. Only
        // regular files within the size limits (others fail to load with
        // their own error).
        let regular = std::fs::metadata(path)
            .is_ok_and(|m| m.is_file() && m.len() <= crate::scene::obj::MAX_MESH_FILE_BYTES);
        if regular && let Ok(bytes) = std::fs::read(path) {
            hash_input.extend_from_slice(&crate::provenance::fnv1a_64(&bytes).to_le_bytes());
        }
    };
    for request in &requests.images {
        hash_file(&request.file);
    }
    for request in &requests.meshes {
        hash_file(&request.file);
    }
    let assets_hash = crate::provenance::fnv1a_64(&hash_input);
    let mut report = |severity, element_path: &str, message: String| {
        diagnostics.push(Diagnostic {
            severity,
            file: file.to_string(),
            path: element_path.to_string(),
            location: source_map.locate(element_path),
            end: source_map
                .span(element_path)
                .map(|s| source_map.location_of(s.end)),
            message,
        });
    };
    // Requests naming one file through different paths share one copy.
    let mut image_by_canonical: BTreeMap<PathBuf, usize> = BTreeMap::new();
    let mut image_of_request = Vec::with_capacity(requests.images.len());
    for request in &requests.images {
        let key = std::fs::canonicalize(&request.file).unwrap_or_else(|_| request.file.clone());
        if let Some(index) = image_by_canonical.get(&key) {
            image_of_request.push(*index);
            continue;
        }
        match decode_image(&request.file) {
            Ok(decoded)
                if world.texture_memory_bytes() + decoded.memory_bytes() > MAX_TEXTURE_MEMORY_BYTES =>
            {
                report(
                    Severity::Error,
                    &request.element_path,
                    format!(
                        "cannot use texture {}: all textures together would take more than {MAX_TEXTURE_MEMORY_BYTES} bytes",
                        request.file.display()
                    ),
                );
                image_of_request.push(0);
            }
            Ok(decoded) => {
                world.images.push(decoded);
                image_by_canonical.insert(key, world.images.len() - 1);
                image_of_request.push(world.images.len() - 1);
            }
            Err(reason) => {
                report(
                    Severity::Error,
                    &request.element_path,
                    format!("cannot use texture {}: {reason}", request.file.display()),
                );
                // The scene is rejected; the index only keeps the list aligned.
                image_of_request.push(0);
            }
        }
    }
    for material in &mut world.materials {
        if let Some(texture) = &mut material.texture
            && let Pattern::Image { image, .. } = &mut texture.pattern
        {
            *image = image_of_request[*image];
        }
    }
    load_meshes(requests, world, &mut report);
    for unused in &requests.unused_images {
        if !unused.file.is_file() {
            report(
                Severity::Warning,
                &unused.element_path,
                format!(
                    "texture {} of the unused material \"{}\" does not exist (not loaded)",
                    unused.file.display(),
                    unused.material
                ),
            );
        }
    }
    assets_hash
}

/// Reads each requested mesh file once (per smoothing choice) and gives
/// every instance its mesh, closedness and group materials.
fn load_meshes(requests: &AssetRequests, world: &mut World, report: &mut impl FnMut(Severity, &str, String)) {
    let mut mesh_by_file: BTreeMap<(PathBuf, bool), Option<(u32, bool)>> = BTreeMap::new();
    for request in &requests.meshes {
        let key = (
            std::fs::canonicalize(&request.file).unwrap_or_else(|_| request.file.clone()),
            request.smooth,
        );
        let loaded = match mesh_by_file.get(&key) {
            Some(loaded) => *loaded,
            None => {
                let loaded = match read_obj(&request.file, request.smooth) {
                    Ok(read) => {
                        if read.dropped.total() > 0 {
                            let d = read.dropped;
                            report(
                                Severity::Warning,
                                &request.element_path,
                                format!(
                                    "mesh {}: dropped {} unusable triangles ({} with a vertex index out of range, {} with a non-finite coordinate, {} of zero area)",
                                    request.file.display(),
                                    d.total(),
                                    d.out_of_range,
                                    d.non_finite,
                                    d.zero_area
                                ),
                            );
                        }
                        world.shared.meshes.push(read.mesh);
                        Some((world.shared.meshes.len() as u32 - 1, read.closed))
                    }
                    Err(reason) => {
                        report(
                            Severity::Error,
                            &request.element_path,
                            format!("cannot use mesh {}: {reason}", request.file.display()),
                        );
                        None
                    }
                };
                mesh_by_file.insert(key, loaded);
                loaded
            }
        };
        let Some((mesh, closed)) = loaded else {
            continue;
        };
        let table = if request.group_materials.is_empty() {
            u32::MAX
        } else {
            let names = &world.shared.meshes[mesh as usize].group_names;
            let mut table = vec![None; names.len()];
            for (group, material, entry) in &request.group_materials {
                match names.iter().position(|name| name == group) {
                    Some(index) => table[index] = Some(*material),
                    None => report(
                        Severity::Warning,
                        entry,
                        format!(
                            "mesh {} has no object or group \"{group}\" (it has {}); the entry does nothing",
                            request.file.display(),
                            names.join(", ")
                        ),
                    ),
                }
            }
            world.shared.group_materials.push(table);
            world.shared.group_materials.len() as u32 - 1
        };
        let primitive = &mut world.primitives[request.primitive as usize];
        primitive.shape = PrimitiveShape::Mesh(mesh);
        primitive.encloses_volume = closed;
        primitive.cap_material = table;
    }
}

/// Largest texture file read, in bytes.
pub const MAX_TEXTURE_FILE_BYTES: u64 = 256 * 1024 * 1024;
/// Largest texture side, in pixels.
pub const MAX_TEXTURE_SIDE: u32 = 16_384;
/// Most bytes one image may take while decoding.
pub const MAX_TEXTURE_DECODE_BYTES: u64 = 512 * 1024 * 1024;
/// Most bytes all decoded textures (with their mip-maps) may take.
pub const MAX_TEXTURE_MEMORY_BYTES: usize = 2 * 1024 * 1024 * 1024;

/// Why an image could not be used as a texture.
#[derive(Debug, thiserror::Error)]
pub enum TextureError {
    #[error("file not found")]
    Missing,
    #[error("cannot read the file: {0}")]
    Unreadable(std::io::Error),
    #[error("the file is empty")]
    Empty,
    #[error("unsupported image format ({0}); use PNG, BMP, JPEG, TGA or PNM")]
    Unsupported(String),
    #[error("the image is corrupt: {0}")]
    Corrupt(String),
    #[error("the image is too large: {0}")]
    TooLarge(String),
}

/// Decodes an image file from sRGB into linear texels.
pub fn decode_image(path: &Path) -> Result<ImageTexture, TextureError> {
    let file = std::fs::File::open(path).map_err(|error| match error.kind() {
        std::io::ErrorKind::NotFound => TextureError::Missing,
        _ => TextureError::Unreadable(error),
    })?;
    if !file.metadata().is_ok_and(|m| m.is_file()) {
        return Err(TextureError::Unreadable(std::io::Error::other(
            "not a regular file",
        )));
    }
    let bytes = crate::bounded_read::read_at_most(file, MAX_TEXTURE_FILE_BYTES)
        .map_err(TextureError::Unreadable)?
        .ok_or_else(|| {
            TextureError::TooLarge(format!(
                "the file is larger than {MAX_TEXTURE_FILE_BYTES} bytes (or endless)"
            ))
        })?;
    if bytes.is_empty() {
        return Err(TextureError::Empty);
    }
    let format = image::guess_format(&bytes)
        .or_else(|_| image::ImageFormat::from_path(path))
        .map_err(|error| TextureError::Unsupported(error.to_string()))?;
    // Dimensions are checked from the header before any pixel is decoded,
    // so a small file that would decode to gigabytes is refused cheaply.
    let mut reader = image::ImageReader::with_format(std::io::Cursor::new(&bytes), format);
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_TEXTURE_SIDE);
    limits.max_image_height = Some(MAX_TEXTURE_SIDE);
    limits.max_alloc = Some(MAX_TEXTURE_DECODE_BYTES);
    reader.limits(limits);
    let decoded = reader.decode().map_err(|error| match error {
        image::ImageError::Unsupported(e) => TextureError::Unsupported(e.to_string()),
        image::ImageError::Limits(_) => TextureError::TooLarge(format!(
            "its size exceeds the texture limits ({MAX_TEXTURE_SIDE} pixels a side, {MAX_TEXTURE_DECODE_BYTES} bytes decoded)"
        )),
        other => TextureError::Corrupt(other.to_string()),
    })?;
    let rgb = decoded.to_rgb8();
    if rgb.width() == 0 || rgb.height() == 0 {
        return Err(TextureError::Empty);
    }
    let texels: Vec<[u8; 3]> = rgb.pixels().map(|p| p.0).collect();
    let mut texture =
        ImageTexture::from_srgb8_texels(rgb.width(), rgb.height(), texels).ok_or(TextureError::Empty)?;
    texture.path = path.to_path_buf();
    Ok(texture)
}
