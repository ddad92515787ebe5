//! Texture coordinates per shape, seams, textured renders, and every way a
//! texture file can be wrong.

mod common;

use common::{load, render_with_threads, scratch_dir};
use glam::{DVec2, DVec3};
use rtx::color::Color;
use rtx::geometry::ray::Ray;
use rtx::scene::{SceneError, SceneOverrides, Severity, load_scene_text};

fn textures_dir() -> String {
    format!("{}/textures", env!("CARGO_MANIFEST_DIR"))
}

/// The (u, v) where a ray first hits the scene.
fn uv_at(scene: &rtx::scene::LoadedScene, origin: [f64; 3], direction: [f64; 3]) -> DVec2 {
    let ray = Ray::new(DVec3::from(origin), DVec3::from(direction).normalize());
    let hit = scene.world.intersect(&ray).expect("hit");
    scene.world.primitives[hit.primitive]
        .shape
        .part(hit.part)
        .texture_coordinates(hit.object_position)
}

fn assert_uv(actual: DVec2, expected: [f64; 2]) {
    assert!(
        (actual - DVec2::from(expected)).length() < 1e-9,
        "uv {actual} != {expected:?}"
    );
}

#[test]
fn sphere_maps_angles_from_plus_x_and_from_the_north_pole() {
    let scene = load("(objects: [Sphere()])");
    assert_uv(uv_at(&scene, [5.0, 0.0, 0.0], [-1.0, 0.0, 0.0]), [0.0, 0.5]);
    assert_uv(uv_at(&scene, [0.0, 0.0, 5.0], [0.0, 0.0, -1.0]), [0.75, 0.5]);
    assert_uv(uv_at(&scene, [-5.0, 0.0, 0.0], [1.0, 0.0, 0.0]), [0.5, 0.5]);
    assert_uv(uv_at(&scene, [0.0, 0.0, -5.0], [0.0, 0.0, 1.0]), [0.25, 0.5]);
    let north = uv_at(&scene, [0.0, 5.0, 0.0], [0.0, -1.0, 0.0]);
    assert!(north.y.abs() < 1e-9 && north.is_finite(), "{north}");
    let south = uv_at(&scene, [0.0, -5.0, 0.0], [0.0, 1.0, 0.0]);
    assert!((south.y - 1.0).abs() < 1e-9 && south.is_finite(), "{south}");
}

#[test]
fn transformed_sphere_carries_its_mapping_along() {
    // Rotating 90 degrees about y takes object -x to world +z.
    let scene = load("(objects: [Sphere(transform: (scale: 2, rotate: (0, 90, 0), translate: (5, 0, 0)))])");
    assert_uv(uv_at(&scene, [5.0, 0.0, 10.0], [0.0, 0.0, -1.0]), [0.5, 0.5]);
}

#[test]
fn plane_rectangle_disc_and_hyperboloid_map_known_points() {
    let plane = load("(objects: [Plane()])");
    assert_uv(uv_at(&plane, [2.0, 5.0, -3.0], [0.0, -1.0, 0.0]), [2.0, 3.0]);

    let rectangle = load("(objects: [Rectangle(edge_u: (4, 0, 0), edge_v: (0, 2, 0))])");
    assert_uv(uv_at(&rectangle, [1.0, 1.0, 5.0], [0.0, 0.0, -1.0]), [0.75, 0.0]);
    assert_uv(uv_at(&rectangle, [-2.0, -1.0, 5.0], [0.0, 0.0, -1.0]), [0.0, 1.0]);

    let disc = load("(objects: [Disc(radius: 2)])");
    assert_uv(uv_at(&disc, [1.0, 5.0, 0.0], [0.0, -1.0, 0.0]), [0.0, 0.5]);
    assert_uv(uv_at(&disc, [0.0, 5.0, -2.0], [0.0, -1.0, 0.0]), [0.25, 1.0]);

    let hyperboloid = load("(objects: [Hyperboloid(transform: (translate: (0, 3, 0)))])");
    assert_uv(uv_at(&hyperboloid, [5.0, 3.0, 0.0], [-1.0, 0.0, 0.0]), [0.0, 0.5]);
    // The top cap (a disc of radius sqrt(0.5^2 + 1)) maps polar too.
    let cap = uv_at(&hyperboloid, [0.0, 9.0, 0.0], [0.0, -1.0, 0.0]);
    assert_uv(cap, [0.0, 0.0]);
}

#[test]
fn sphere_texture_is_continuous_across_the_wrap_seam() {
    let text = format!(
        "(materials: {{\"planet\": (texture: Image(path: \"{}/planet.png\", wrap_v: Clamp))}}, objects: [Sphere(material: \"planet\")])",
        textures_dir()
    );
    let scene = load(&text);
    let texture = scene.world.materials[0].texture.as_ref().expect("textured");
    let shape = scene.world.primitives[0].shape.part(0);
    for height in [-0.6, 0.0, 0.3, 0.9] {
        let ring = (1.0f64 - height * height).sqrt();
        let side = |angle: f64| DVec3::new(ring * angle.cos(), height, -ring * angle.sin());
        let before = texture.evaluate(shape.texture_coordinates(side(-1e-7)), None, &scene.world.images);
        let after = texture.evaluate(shape.texture_coordinates(side(1e-7)), None, &scene.world.images);
        assert!(
            (before - after).abs().max_element() < 1e-4,
            "seam at y={height}: {before} vs {after}"
        );
    }
}

#[test]
fn textured_plane_shows_the_checker_colours_where_they_must_be() {
    // Seen straight down, lit by ambient only, point-sampled: each pixel is
    // its checker colour.
    let scene = load(
        r#"(
        camera: (eye: (0, 10, 0), look_at: (0, 0, 0), up: (0, 0, -1), fov: 60, width: 101, height: 101),
        render: (mode: [FullPhong], ambient: (1, 1, 1)),
        materials: {"board": (ambient: (1, 1, 1), diffuse: (0, 0, 0), specular: (0, 0, 0),
                              texture: Checker(colors: ((1, 0, 0), (0, 0, 1)), scale: 1, filter: Nearest))},
        objects: [Plane(material: "board")],
    )"#,
    );
    let (image, _) = render_with_threads(&scene, 1);
    let half_width = 10.0 * 30f64.to_radians().tan();
    let mut seen = [0, 0];
    for (px, py) in (0..101)
        .step_by(3)
        .flat_map(|x| (0..101).step_by(5).map(move |y| (x, y)))
    {
        let ndc_x = 2.0 * (f64::from(px) + 0.5) / 101.0 - 1.0;
        let ndc_y = 1.0 - 2.0 * (f64::from(py) + 0.5) / 101.0;
        // Screen right is +x, screen up is -z; the plane maps u = x, v = -z.
        let (u, v) = (ndc_x * half_width, ndc_y * half_width);
        let near_edge = |t: f64| (t - t.round()).abs() < 1e-6;
        if near_edge(u) || near_edge(v) {
            continue;
        }
        let parity = ((u.floor() + v.floor()).rem_euclid(2.0)) as usize;
        let expected = [Color::new(1.0, 0.0, 0.0), Color::new(0.0, 0.0, 1.0)][parity];
        assert_eq!(
            image.pixel(px, py),
            expected,
            "pixel ({px}, {py}) at uv ({u:.3}, {v:.3})"
        );
        seen[parity] += 1;
    }
    assert!(seen[0] > 0 && seen[1] > 0, "both colours tested");
}

#[test]
fn shared_texture_is_decoded_once_and_unused_ones_not_at_all() {
    let dir = textures_dir();
    let text = format!(
        r#"(materials: {{
            "a": (texture: Image(path: "{dir}/checker.png")),
            "b": (diffuse: (1, 0, 0), texture: Image(path: "{dir}/checker.png")),
            "unused": (texture: Image(path: "{dir}/galaxy.png")),
        }}, objects: [Sphere(material: "a"), Sphere(material: "b", center: (3, 0, 0))])"#
    );
    let loaded = load_scene_text(&text, "t.ron", &SceneOverrides::default()).expect("loads");
    assert_eq!(loaded.world.images.len(), 1);
    assert_eq!(loaded.world.images[0].width, 64);
    // Level 0 as 8-bit sRGB (3 bytes a texel), the mip-map pyramid below it
    // in linear f32 (12 bytes a texel).
    let filtered: usize = [32, 16, 8, 4, 2, 1].iter().map(|side| side * side).sum();
    assert_eq!(loaded.world.texture_memory_bytes(), 64 * 64 * 3 + filtered * 12);
}

fn texture_error(path: &str) -> String {
    let text = format!(
        "(materials: {{\"m\": (texture: Image(path: \"{path}\"))}}, objects: [Sphere(material: \"m\")])"
    );
    match load_scene_text(&text, "t.ron", &SceneOverrides::default()) {
        Err(SceneError::Invalid { diagnostics }) => {
            let error = diagnostics
                .iter()
                .find(|d| d.severity == Severity::Error)
                .expect("an error");
            assert_eq!(error.path, "materials.m.texture.path");
            assert!(error.message.contains(path), "names the file: {}", error.message);
            error.message.clone()
        }
        other => panic!("expected a texture error, got {other:?}"),
    }
}

#[test]
fn every_kind_of_bad_texture_file_is_a_clear_error() {
    let dir = scratch_dir("bad-textures");
    let empty = dir.join("empty.png");
    std::fs::write(&empty, b"").expect("write");
    let corrupt = dir.join("corrupt.png");
    std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\nthis is not the rest of a png").expect("write");
    let unsupported = dir.join("notes.xyz");
    std::fs::write(&unsupported, b"plain text, not an image").expect("write");
    let cases = [
        (dir.join("missing.png"), "file not found"),
        (dir.clone(), "cannot read"),
        (empty, "empty"),
        (corrupt, "corrupt"),
        (unsupported, "unsupported image format"),
    ];
    for (path, reason) in cases {
        let message = texture_error(path.to_str().expect("utf-8"));
        assert!(message.contains(reason), "{}: {message}", path.display());
    }
}

#[test]
fn missing_texture_of_an_unused_material_is_only_a_warning() {
    let text = "(materials: {\"spare\": (texture: Image(path: \"/no/such/file.png\"))}, objects: [Sphere()])";
    let loaded = load_scene_text(text, "t.ron", &SceneOverrides::default()).expect("loads");
    assert!(
        loaded
            .warnings
            .iter()
            .any(|w| w.path == "materials.spare.texture.path" && w.message.contains("does not exist"))
    );
    assert!(loaded.world.images.is_empty());
}

#[test]
fn relative_texture_paths_start_from_the_scene_folder() {
    let scenes = format!("{}/scenes/texture_galaxy.ron", env!("CARGO_MANIFEST_DIR"));
    let loaded = rtx::scene::load_scene_file(std::path::Path::new(&scenes), &SceneOverrides::default())
        .expect("the gallery scene loads from any working directory");
    assert_eq!(loaded.world.images.len(), 3);
    assert_eq!(loaded.world.lights.len(), 9);
    assert!(
        !loaded.settings.mode.shadow,
        "basic shadows are off in Texture.galaxy"
    );
}

/// Mean absolute difference between horizontally adjacent 8-bit values in
/// rows `rows` and columns `columns` of a render of `text`.
fn horizontal_roughness(text: &str, rows: std::ops::Range<u32>, columns: std::ops::Range<u32>) -> f64 {
    let (image, _) = common::render_with_threads(&load(text), 2);
    let bytes = image.to_srgb8();
    let at = |x: u32, y: u32| i32::from(bytes[((y * image.width + x) * 3) as usize]);
    let mut sum = 0i64;
    let mut count = 0i64;
    for y in rows {
        for x in columns.start..columns.end - 1 {
            sum += i64::from((at(x + 1, y) - at(x, y)).abs());
            count += 1;
        }
    }
    sum as f64 / count as f64
}

#[test]
fn filtered_checker_has_no_moire_at_the_horizon_and_stays_sharp_up_close() {
    // aa_00 at one sample per pixel. Just below the horizon (rows 114-121,
    // floor only on the left) the point-sampled checker flickers from pixel
    // to pixel; the footprint-filtered one is nearly flat grey. Near the
    // camera (the bottom rows) both show the same crisp squares.
    let filtered = std::fs::read_to_string(common::scenes_dir().join("aa_00.ron")).expect("aa_00");
    let nearest = filtered.replace("Checker(", "Checker(filter: Nearest, ");
    let far_filtered = horizontal_roughness(&filtered, 114..122, 0..100);
    let far_nearest = horizontal_roughness(&nearest, 114..122, 0..100);
    assert!(
        far_nearest > 15.0,
        "point-sampled horizon should flicker: {far_nearest}"
    );
    assert!(
        far_filtered < far_nearest / 50.0,
        "filtered {far_filtered} vs point-sampled {far_nearest}"
    );
    let near_filtered = horizontal_roughness(&filtered, 290..320, 0..480);
    let near_nearest = horizontal_roughness(&nearest, 290..320, 0..480);
    assert!(
        (near_filtered - near_nearest).abs() < 0.2 * near_nearest,
        "close squares: filtered {near_filtered} vs point-sampled {near_nearest}"
    );
}

#[test]
fn filtered_checker_stays_sharp_seen_through_a_glass_ball() {
    // The floor seen upside down through a glass ball (the upper half of
    // the ball, rows 50-90 at this size) is a sharp checker, as a
    // point-sampled render shows. The footprint's offset rays refract about
    // the normals of the points they meet on each tangent plane; taking those
    // normals from a second intersection with the ball found the ball's near
    // side for rays leaving it, bent the footprint wide open and blurred the
    // squares to flat grey.
    let filtered = "(
        camera: (eye: (0.0, 1.6, 5.0), look_at: (0.0, 0.9, 0.0), fov: 38.55, width: 320, height: 240),
        render: (mode: [Reflection, Refraction], reflection_depth: 8),
        materials: {
            \"checker\": (diffuse: (1.0, 1.0, 1.0), texture: Checker(colors: ((0.15, 0.15, 0.15), (0.9, 0.9, 0.9)), scale: 1.0)),
            \"glass\": (preset: \"glass\", diffuse: (0.0, 0.0, 0.0), ambient: (0.0, 0.0, 0.0)),
        },
        lights: [Point(position: (-3.0, 6.0, 4.0))],
        objects: [
            Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0), material: \"checker\"),
            Sphere(center: (0.0, 1.0, 0.0), radius: 1.0, material: \"glass\"),
        ],
    )";
    let nearest = filtered.replace("Checker(", "Checker(filter: Nearest, ");
    let through_ball_filtered = horizontal_roughness(filtered, 50..90, 130..190);
    let through_ball_nearest = horizontal_roughness(&nearest, 50..90, 130..190);
    assert!(
        through_ball_nearest > 2.0,
        "the point-sampled checker should show through the ball: {through_ball_nearest}"
    );
    assert!(
        through_ball_filtered > 0.6 * through_ball_nearest,
        "filtered {through_ball_filtered} vs point-sampled {through_ball_nearest}"
    );
}
