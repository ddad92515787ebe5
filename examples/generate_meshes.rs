//! Writes the OBJ models the scenes and tests use, so the project makes its
//! own assets (like `generate_textures`).
//!
//! `cargo run --release --example generate_meshes -- [OUTDIR] [--big]`
//!
//! Writes to `scenes/models/` by default: `icosphere.obj` (a subdivided
//! icosahedron on the unit sphere, closed, with normals), `cube.obj` (a
//! closed unit cube, flat, 12 triangles), `torus_knot.obj` (a (2,3) torus
//! knot tube with texture coordinates). With `--big`, also
//! `displaced_sphere.obj`: an icosphere subdivided to about a million
//! triangles with a rippled surface, for the mesh benchmark (not
//! committed).

use std::f64::consts::TAU;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glam::DVec3;

struct Obj {
    positions: Vec<DVec3>,
    normals: Vec<DVec3>,
    uvs: Vec<(f64, f64)>,
    faces: Vec<[usize; 3]>,
}

impl Obj {
    fn write(&self, path: &Path, comment: &str) {
        let mut text = String::new();
        let _ = writeln!(text, "# {comment}\n# Written by examples/generate_meshes.rs.");
        for p in &self.positions {
            let _ = writeln!(text, "v {} {} {}", p.x, p.y, p.z);
        }
        for n in &self.normals {
            let _ = writeln!(text, "vn {} {} {}", n.x, n.y, n.z);
        }
        for (u, v) in &self.uvs {
            let _ = writeln!(text, "vt {u} {v}");
        }
        let (has_n, has_t) = (!self.normals.is_empty(), !self.uvs.is_empty());
        for face in &self.faces {
            let corner = |i: usize| match (has_t, has_n) {
                (true, true) => format!("{0}/{0}/{0}", i + 1),
                (true, false) => format!("{0}/{0}", i + 1),
                (false, true) => format!("{0}//{0}", i + 1),
                (false, false) => format!("{}", i + 1),
            };
            let _ = writeln!(
                text,
                "f {} {} {}",
                corner(face[0]),
                corner(face[1]),
                corner(face[2])
            );
        }
        if let Err(error) = std::fs::write(path, text) {
            eprintln!("cannot write {}: {error}", path.display());
            std::process::exit(1);
        }
        println!("{}: {} triangles", path.display(), self.faces.len());
    }
}

/// An icosphere of `subdivisions` levels, optionally displaced along the
/// normal by `ripple(direction)`.
fn icosphere(subdivisions: u32, ripple: impl Fn(DVec3) -> f64) -> Obj {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut positions: Vec<DVec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoints = std::collections::HashMap::new();
        let mut midpoint = |a: usize, b: usize, positions: &mut Vec<DVec3>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push(((positions[a] + positions[b]) * 0.5).normalize());
                positions.len() - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    let normals = positions.clone();
    let positions = positions.iter().map(|&d| d * (1.0 + ripple(d))).collect();
    Obj {
        positions,
        normals,
        uvs: Vec::new(),
        faces,
    }
}

fn cube() -> Obj {
    let positions = (0..8)
        .map(|i| {
            DVec3::new(
                (i & 1) as f64 - 0.5,
                ((i >> 1) & 1) as f64 - 0.5,
                ((i >> 2) & 1) as f64 - 0.5,
            )
        })
        .collect();
    // Counter-clockwise seen from outside.
    let quads = [
        [0, 2, 3, 1], // z-
        [4, 5, 7, 6], // z+
        [0, 1, 5, 4], // y-
        [2, 6, 7, 3], // y+
        [0, 4, 6, 2], // x-
        [1, 3, 7, 5], // x+
    ];
    let faces = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    Obj {
        positions,
        normals: Vec::new(),
        uvs: Vec::new(),
        faces,
    }
}

/// A tube of radius `tube` around the (p, q) torus knot.
fn torus_knot(p: f64, q: f64, segments: usize, sides: usize, tube: f64) -> Obj {
    let curve = |s: f64| {
        let phi = s * TAU;
        let r = 2.0 + (q * phi).cos();
        DVec3::new(r * (p * phi).cos(), -(q * phi).sin(), r * (p * phi).sin()) * 0.35
    };
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    for i in 0..=segments {
        let s = i as f64 / segments as f64;
        let center = curve(s);
        let tangent = (curve(s + 1e-4) - curve(s - 1e-4)).normalize();
        let reference = if tangent.y.abs() < 0.9 { DVec3::Y } else { DVec3::X };
        let binormal = tangent.cross(reference).normalize();
        let normal = binormal.cross(tangent);
        for j in 0..=sides {
            let a = j as f64 / sides as f64 * TAU;
            let n = normal * a.cos() + binormal * a.sin();
            // The seams repeat the first ring's and column's positions bit
            // for bit (with their own texture coordinates), so the tube is
            // closed and watertight.
            let (position, n) = if i == segments {
                (positions[j], normals[j])
            } else if j == sides {
                (positions[positions.len() - sides], normals[normals.len() - sides])
            } else {
                (center + n * tube, n)
            };
            positions.push(position);
            normals.push(n);
            uvs.push((s * 8.0, j as f64 / sides as f64));
        }
    }
    let mut faces = Vec::new();
    let ring = sides + 1;
    for i in 0..segments {
        for j in 0..sides {
            let a = i * ring + j;
            let b = a + ring;
            faces.push([a, b, a + 1]);
            faces.push([a + 1, b, b + 1]);
        }
    }
    Obj {
        positions,
        normals,
        uvs,
        faces,
    }
}

fn main() {
    let arguments: Vec<String> = std::env::args().skip(1).collect();
    let big = arguments.iter().any(|a| a == "--big");
    let out = arguments
        .iter()
        .find(|a| !a.starts_with("--"))
        .map_or_else(|| PathBuf::from("scenes/models"), PathBuf::from);
    if let Err(error) = std::fs::create_dir_all(&out) {
        eprintln!("cannot create {}: {error}", out.display());
        std::process::exit(1);
    }
    icosphere(3, |_| 0.0).write(
        &out.join("icosphere.obj"),
        "Icosphere, 3 subdivisions, unit radius",
    );
    cube().write(&out.join("cube.obj"), "Unit cube centred on the origin");
    torus_knot(2.0, 3.0, 240, 16, 0.14).write(&out.join("torus_knot.obj"), "(2,3) torus knot tube");
    if big {
        icosphere(8, |d| {
            0.04 * (9.0 * d.x).sin() * (7.0 * d.y).cos() * (5.0 * d.z).sin()
        })
        .write(
            &out.join("displaced_sphere.obj"),
            "Rippled icosphere, 8 subdivisions",
        );
    }
}
