//! Reading Wavefront OBJ meshes (through `tobj`) into [`TriangleMesh`]es.
//!
//! Polygons are triangulated as fans; every object or group of the file
//! keeps its name, so a scene can give each its own material. Positions,
//! normals and texture coordinates are read as written and widened to
//! `f64`. Triangles that cannot be rendered are dropped and counted, never
//! silently: an index outside the vertex list, a non-finite coordinate, or a
//! zero area. Missing normals of a smooth mesh are computed, area-weighted,
//! from the triangles around each vertex position. Whether the mesh is
//! closed (every edge shared by exactly two triangles) decides whether a
//! refractive material fills it.
//!
//! PLY is not read: no well-kept PLY crate was at hand that met this
//! project's bar, so OBJ is the one mesh format.

use std::collections::HashMap;
use std::io::BufReader;
use std::path::Path;

use glam::{DVec2, DVec3};

use crate::accel::TriangleMesh;

/// Largest mesh file read, in bytes.
pub const MAX_MESH_FILE_BYTES: u64 = 2 * 1024 * 1024 * 1024;

/// Why a mesh file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    #[error("file not found")]
    Missing,
    #[error("cannot read the file: {0}")]
    Unreadable(std::io::Error),
    #[error("the file is {0} bytes, over the limit of {MAX_MESH_FILE_BYTES}")]
    TooLarge(u64),
    #[error("not a valid OBJ file: {0}")]
    Invalid(String),
    #[error("the file has no usable triangles")]
    Empty,
}

/// What reading a mesh dropped, for a warning.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DroppedTriangles {
    pub out_of_range: usize,
    pub non_finite: usize,
    pub zero_area: usize,
}

impl DroppedTriangles {
    pub fn total(&self) -> usize {
        self.out_of_range + self.non_finite + self.zero_area
    }
}

/// A mesh read from a file, with whether it is closed.
pub struct ReadMesh {
    pub mesh: TriangleMesh,
    pub closed: bool,
    pub dropped: DroppedTriangles,
}

/// Reads the OBJ file at `path`.
pub fn read_obj(path: &Path, smooth: bool) -> Result<ReadMesh, MeshError> {
    let metadata = std::fs::metadata(path).map_err(|error| match error.kind() {
        std::io::ErrorKind::NotFound => MeshError::Missing,
        _ => MeshError::Unreadable(error),
    })?;
    if !metadata.is_file() {
        return Err(MeshError::Unreadable(std::io::Error::other("not a regular file")));
    }
    if metadata.len() > MAX_MESH_FILE_BYTES {
        return Err(MeshError::TooLarge(metadata.len()));
    }
    let file = std::fs::File::open(path).map_err(MeshError::Unreadable)?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    // Materials come from the scene, not from MTL files.
    let (models, _) = tobj::load_obj_buf(&mut BufReader::new(file), &options, |_| {
        Ok((Vec::new(), HashMap::new()))
    })
    .map_err(|error| match first_bad_face(path) {
        Some(line) => MeshError::Invalid(format!(
            "{error} (line {line}: a face names a vertex that does not exist)"
        )),
        None => MeshError::Invalid(error.to_string()),
    })?;
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let mut triangles = Vec::new();
    let mut groups = Vec::new();
    let mut group_names: Vec<String> = Vec::new();
    let mut dropped = DroppedTriangles::default();
    let mut every_model_has_normals = true;
    let mut every_model_has_uvs = true;
    for model in &models {
        let mesh = &model.mesh;
        let vertex_count = mesh.positions.len() / 3;
        every_model_has_normals &= mesh.normals.len() == mesh.positions.len();
        every_model_has_uvs &= mesh.texcoords.len() / 2 == vertex_count;
    }
    for model in models {
        let mesh = model.mesh;
        let base = positions.len() as u64;
        let vertex_count = mesh.positions.len() / 3;
        let group = match group_names.iter().position(|name| *name == model.name) {
            Some(index) => index,
            None => {
                group_names.push(model.name.clone());
                group_names.len() - 1
            }
        };
        for v in 0..vertex_count {
            positions.push(DVec3::new(
                f64::from(mesh.positions[3 * v]),
                f64::from(mesh.positions[3 * v + 1]),
                f64::from(mesh.positions[3 * v + 2]),
            ));
            if every_model_has_normals && smooth {
                normals.push(
                    DVec3::new(
                        f64::from(mesh.normals[3 * v]),
                        f64::from(mesh.normals[3 * v + 1]),
                        f64::from(mesh.normals[3 * v + 2]),
                    )
                    .normalize_or_zero(),
                );
            }
            if every_model_has_uvs {
                // OBJ's v runs up; rtx's image v runs down.
                uvs.push(DVec2::new(
                    f64::from(mesh.texcoords[2 * v]),
                    1.0 - f64::from(mesh.texcoords[2 * v + 1]),
                ));
            }
        }
        for corner in mesh.indices.chunks_exact(3) {
            let indices = [corner[0], corner[1], corner[2]];
            if indices.iter().any(|&i| i as usize >= vertex_count) {
                dropped.out_of_range += 1;
                continue;
            }
            let global = indices.map(|i| (base + u64::from(i)) as u32);
            let [a, b, c] = global.map(|i| positions[i as usize]);
            if !(a.is_finite() && b.is_finite() && c.is_finite()) {
                dropped.non_finite += 1;
                continue;
            }
            if (b - a).cross(c - a).length_squared() == 0.0 {
                dropped.zero_area += 1;
                continue;
            }
            triangles.push(global);
            groups.push(group.min(usize::from(u16::MAX)) as u16);
        }
    }
    if triangles.is_empty() {
        return Err(MeshError::Empty);
    }
    if smooth && normals.is_empty() {
        normals = area_weighted_normals(&positions, &triangles);
    }
    let closed = is_closed(&positions, &triangles);
    let mesh = TriangleMesh::new(
        path.display().to_string(),
        positions,
        normals,
        uvs,
        triangles,
        groups,
        group_names,
    );
    Ok(ReadMesh {
        mesh,
        closed,
        dropped,
    })
}

/// The line of the first face that names a vertex not defined before it
/// (OBJ indices are 1-based, negative ones count back from the last vertex),
/// to point an error at it.
fn first_bad_face(path: &Path) -> Option<usize> {
    use std::io::BufRead as _;
    let file = std::fs::File::open(path).ok()?;
    let mut vertices: i64 = 0;
    for (number, line) in BufReader::new(file).lines().enumerate() {
        let line = line.ok()?;
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => vertices += 1,
            Some("f") => {
                for corner in words {
                    let index: i64 = corner.split('/').next()?.parse().ok()?;
                    let resolved = if index < 0 { vertices + index + 1 } else { index };
                    if resolved < 1 || resolved > vertices {
                        return Some(number + 1);
                    }
                }
            }
            _ => {}
        }
    }
    None
}

/// The bits of a position, to find vertices that coincide.
fn position_key(p: DVec3) -> [u64; 3] {
    [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]
}

/// Per-vertex normals: the sum of the (area-weighted) normals of the
/// triangles around each position, so vertices duplicated for their
/// texture coordinates still share one normal.
fn area_weighted_normals(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<DVec3> {
    let mut by_position: HashMap<[u64; 3], DVec3> = HashMap::new();
    for triangle in triangles {
        let [a, b, c] = triangle.map(|i| positions[i as usize]);
        let weighted = (b - a).cross(c - a);
        for p in [a, b, c] {
            *by_position.entry(position_key(p)).or_insert(DVec3::ZERO) += weighted;
        }
    }
    positions
        .iter()
        .map(|p| {
            by_position
                .get(&position_key(*p))
                .map_or(DVec3::ZERO, |n| n.normalize_or_zero())
        })
        .collect()
}

/// Whether every edge (by vertex positions) is shared by exactly two
/// triangles traversing it in opposite directions.
fn is_closed(positions: &[DVec3], triangles: &[[u32; 3]]) -> bool {
    let mut edges: HashMap<([u64; 3], [u64; 3]), i32> = HashMap::new();
    for triangle in triangles {
        let keys = triangle.map(|i| position_key(positions[i as usize]));
        for (from, to) in [(keys[0], keys[1]), (keys[1], keys[2]), (keys[2], keys[0])] {
            if from <= to {
                *edges.entry((from, to)).or_insert(0) += 1;
            } else {
                *edges.entry((to, from)).or_insert(0) -= 1;
            }
        }
    }
    edges.values().all(|balance| *balance == 0)
}
