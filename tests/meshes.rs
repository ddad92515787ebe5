//! Triangle meshes: watertight intersection, loading and its diagnostics,
//! instancing, group materials, smooth normals on the geometric side, mesh
//! solids as dielectrics, and no acne from 1e-6 to 1e6.

mod common;

use std::path::{Path, PathBuf};

use common::{load, render_with_threads, scenes_dir, scratch_dir};
use glam::DVec3;
use rtx::accel::PrimitiveShape;
use rtx::geometry::ray::Ray;
use rtx::geometry::triangle::{ShearedRay, intersect};
use rtx::scene::obj::read_obj;
use rtx::scene::{SceneError, SceneOverrides, load_scene_text};

fn models() -> PathBuf {
    scenes_dir().join("models")
}

/// How many triangles of the mesh `ray` passes through (all of them, not
/// only the nearest).
fn crossings(mesh: &rtx::accel::TriangleMesh, ray: &Ray) -> usize {
    let sheared = ShearedRay::new(ray);
    mesh.triangles
        .iter()
        .filter(|t| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
            intersect(&sheared, a, b, c).is_some()
        })
        .count()
}

#[test]
fn rays_through_edges_and_vertices_of_closed_meshes_cross_exactly_twice() {
    for name in ["icosphere.obj", "cube.obj"] {
        let read = read_obj(&models().join(name), false).expect("model loads");
        assert!(read.closed, "{name} is closed");
        let mesh = &read.mesh;
        let mut targets = Vec::new();
        for triangle in &mesh.triangles {
            let [a, b, c] = triangle.map(|i| mesh.positions[i as usize]);
            targets.extend([a, b, c, (a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5]);
        }
        for target in targets {
            // From outside, through the target and on through the centre.
            let direction = -target.normalize();
            let ray = Ray::new(target - direction * 3.0, direction);
            assert_eq!(crossings(mesh, &ray), 2, "{name}: ray through {target}");
        }
    }
}

#[test]
fn rays_along_the_cube_face_diagonals_cross_exactly_twice() {
    // The cube's z faces are split along x = y: rays along z at x = y lie
    // exactly on those shared edges, front and back.
    let read = read_obj(&models().join("cube.obj"), false).expect("cube loads");
    for k in -15..=15 {
        let s = f64::from(k) / 32.0;
        for dz in [-1.0, 1.0] {
            let ray = Ray::new(DVec3::new(s, s, -3.0 * dz), DVec3::new(0.0, 0.0, dz));
            assert_eq!(crossings(&read.mesh, &ray), 2, "diagonal at {s}, direction {dz}");
        }
    }
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write");
    path
}

#[test]
fn unusable_triangles_are_dropped_with_a_count_and_none_left_is_an_error() {
    let dir = scratch_dir("unusable_triangles");
    write(
        &dir,
        "mixed.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 2 2\nv nan 0 0\nf 1 2 3\nf 1 1 2\nf 1 2 5\nf 1 2 4\n",
    );
    let scene = format!("(objects: [Mesh(path: \"{}\")])", dir.join("mixed.obj").display());
    let loaded = load(&scene);
    let warning = loaded
        .warnings
        .iter()
        .find(|w| w.path == "objects[0].path")
        .expect("a warning about the dropped triangles");
    assert!(
        warning.message.contains("dropped 2")
            && warning.message.contains("1 with a non-finite coordinate")
            && warning.message.contains("1 of zero area"),
        "{}",
        warning.message
    );
    assert_eq!(loaded.world.shared.meshes[0].triangles.len(), 2);

    write(&dir, "flat.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    // An index beyond the vertices makes the file invalid (the OBJ reader
    // rejects it whole), named with the file.
    write(&dir, "beyond.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    for (file, reason) in [
        ("flat.obj", "no usable triangles"),
        ("missing.obj", "file not found"),
        ("beyond.obj", "line 4: a face names a vertex that does not exist"),
    ] {
        let text = format!("(objects: [Mesh(path: \"{}\")])", dir.join(file).display());
        match load_scene_text(&text, "t.ron", &SceneOverrides::default()) {
            Err(SceneError::Invalid { diagnostics }) => {
                let d = diagnostics
                    .iter()
                    .find(|d| d.path == "objects[0].path")
                    .expect("located");
                assert!(
                    d.message.contains(reason) && d.message.contains(file),
                    "{}",
                    d.message
                );
            }
            _ => panic!("{file} should be rejected"),
        }
    }
}

#[test]
fn instances_share_one_mesh() {
    let path = scenes_dir().join("mesh_instances.ron");
    let loaded = rtx::scene::load_scene_file(&path, &SceneOverrides::default()).expect("loads");
    let instances = loaded
        .world
        .primitives
        .iter()
        .filter(|p| matches!(p.shape, PrimitiveShape::Mesh(_)))
        .count();
    assert_eq!(instances, 100);
    assert_eq!(loaded.world.shared.meshes.len(), 1, "one file, read once");
    let (_, stats) = render_with_threads(&loaded, 2);
    assert_eq!((stats.meshes.meshes, stats.meshes.instances), (1, 100));
}

#[test]
fn groups_take_the_materials_the_scene_maps_them_to() {
    let dir = scratch_dir("group_materials");
    // Two quads facing +z, group "left" at x < 0 and "right" at x > 0.
    write(
        &dir,
        "two.obj",
        "o left\nv -2 -1 0\nv 0 -1 0\nv 0 1 0\nv -2 1 0\nf 1 2 3 4\no right\nv 0 -1 0\nv 2 -1 0\nv 2 1 0\nv 0 1 0\nf 5 6 7 8\n",
    );
    let text = format!(
        r#"(
        camera: (eye: (0, 0, 5), look_at: (0, 0, 0), fov: 40, width: 40, height: 20),
        render: (mode: [FullPhong], ambient: (1, 1, 1)),
        materials: {{
            "red": (ambient: (1, 0, 0), diffuse: (0, 0, 0), specular: (0, 0, 0)),
            "blue": (ambient: (0, 0, 1), diffuse: (0, 0, 0), specular: (0, 0, 0)),
        }},
        objects: [Mesh(path: "{}", material: "blue", materials: {{"left": "red", "nowhere": "red"}})],
        )"#,
        dir.join("two.obj").display()
    );
    let loaded = load(&text);
    assert!(
        loaded
            .warnings
            .iter()
            .any(|w| w.path.ends_with("materials.nowhere") && w.message.contains("no object or group")),
        "{:?}",
        loaded.warnings
    );
    let (image, _) = render_with_threads(&loaded, 1);
    assert_eq!(
        image.pixel(10, 10),
        rtx::color::Color::new(1.0, 0.0, 0.0),
        "left group is red"
    );
    assert_eq!(
        image.pixel(30, 10),
        rtx::color::Color::new(0.0, 0.0, 1.0),
        "right group keeps the object's material"
    );
}

#[test]
fn inward_vertex_normals_shade_as_outward_ones() {
    // Shading normals are turned to the geometric side: a mesh whose file
    // normals all point inwards shades exactly like one with outward normals,
    // and no light leaks through to the inside.
    let source = std::fs::read_to_string(models().join("icosphere.obj")).expect("icosphere");
    let inverted: String = source
        .lines()
        .map(|line| match line.strip_prefix("vn ") {
            Some(rest) => {
                let n: Vec<f64> = rest
                    .split_whitespace()
                    .map(|v| v.parse().expect("number"))
                    .collect();
                format!("vn {} {} {}\n", -n[0], -n[1], -n[2])
            }
            None => format!("{line}\n"),
        })
        .collect();
    let dir = scratch_dir("inward_normals");
    write(&dir, "inward.obj", &inverted);
    let scene = |path: &Path| {
        format!(
            r#"(camera: (eye: (0, 0.5, 4), look_at: (0, 0, 0), width: 48, height: 36),
            render: (mode: [FullPhong, Shadow]),
            materials: {{"m": (diffuse: (0.7, 0.5, 0.3), specular: (0.5, 0.5, 0.5))}},
            lights: [Point(position: (3, 4, 5))],
            objects: [Mesh(path: "{}", material: "m")])"#,
            path.display()
        )
    };
    let (outward, _) = render_with_threads(&load(&scene(&models().join("icosphere.obj"))), 2);
    let (inward, _) = render_with_threads(&load(&scene(&dir.join("inward.obj"))), 2);
    assert!(outward.pixels == inward.pixels);
}

#[test]
fn a_closed_mesh_is_a_solid_for_refraction() {
    // Index 1 and absorption: the ray along the axis through the icosphere
    // is dimmed by exp(-a chord); the chord is the sphere's diameter up to
    // the tessellation (vertices on the unit sphere, faces inside it).
    let text = format!(
        r#"(camera: (eye: (0, 0, 5), look_at: (0, 0, 0), fov: 0.001, width: 1, height: 1),
        render: (mode: [Refraction], ambient: (1, 1, 1)),
        materials: {{
            "tinted": (refractive_index: 1, absorption: (0.5, 0.5, 0.5), diffuse: (0, 0, 0), specular: (0, 0, 0), ambient: (0, 0, 0)),
            "wall": (diffuse: (0, 0, 0), specular: (0, 0, 0), ambient: (1, 1, 1)),
        }},
        objects: [Mesh(path: "{}", material: "tinted"), Plane(point: (0, 0, -10), normal: (0, 0, 1), material: "wall")])"#,
        models().join("icosphere.obj").display()
    );
    let loaded = load(&text);
    assert!(loaded.world.primitives[0].encloses_volume || loaded.world.primitives[1].encloses_volume);
    let value = render_with_threads(&loaded, 1).0.pixel(0, 0).x;
    let chord = -value.ln() / 0.5;
    assert!(chord > 1.95 && chord <= 2.0, "chord {chord}");
}

#[test]
fn mesh_surfaces_do_not_shadow_themselves_at_any_scale() {
    // The offset rule holds on triangles: from every visible hit on a
    // transformed icosphere, a shadow ray to a light on the outside along
    // the normal is never blocked by the mesh itself.
    for scale in [1e-6, 1e-3, 1.0, 1e3, 1e6] {
        let text = format!(
            r#"(objects: [Mesh(path: "{}", transform: (scale: {scale:?}, rotate: (20, 30, 40), translate: ({:?}, 0, 0)))])"#,
            models().join("icosphere.obj").display(),
            3.0 * scale
        );
        let loaded = load(&text);
        let center = DVec3::new(3.0 * scale, 0.0, 0.0);
        let mut tested = 0;
        for i in 0..40 {
            for j in 0..40 {
                let target = center
                    + DVec3::new(f64::from(i) / 20.0 - 0.975, f64::from(j) / 20.0 - 0.975, 0.0) * scale;
                let origin = target + DVec3::new(0.0, 0.0, 10.0 * scale);
                let Some(hit) = loaded
                    .world
                    .intersect(&Ray::new(origin, (target - origin).normalize()))
                else {
                    continue;
                };
                let outward = if hit.point.normal.z > 0.0 {
                    hit.point.normal
                } else {
                    -hit.point.normal
                };
                let light = hit.point.position + outward * (5.0 * scale);
                let shadow = hit.point.spawn_ray_towards(light);
                assert!(
                    !loaded.world.occluded(&shadow),
                    "scale {scale}: acne at {}",
                    hit.point.position
                );
                tested += 1;
            }
        }
        assert!(tested > 500, "scale {scale}: {tested} hits");
    }
}
