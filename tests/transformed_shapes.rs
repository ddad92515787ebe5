//! Shapes placed by transforms hit where the transform puts them, with
//! normals that stay perpendicular to the transformed surface.

mod common;

use common::{load, render_with_threads};
use glam::DVec3;
use rtx::geometry::ray::Ray;

fn scene_with(object: &str) -> rtx::scene::LoadedScene {
    load(&format!("(objects: [{object}])"))
}

fn assert_close(a: DVec3, b: DVec3) {
    assert!((a - b).length() < 1e-9, "{a} != {b}");
}

#[test]
fn non_uniformly_scaled_sphere_is_an_ellipsoid_with_correct_normals() {
    let scene = scene_with("Sphere(transform: (scale: (2, 1, 1), translate: (0, 0, -5)))");
    let from_side = scene
        .world
        .intersect(&Ray::new(DVec3::new(10.0, 0.0, -5.0), -DVec3::X))
        .expect("hit");
    assert_close(from_side.point.position, DVec3::new(2.0, 0.0, -5.0));
    assert_close(from_side.point.normal, DVec3::X);
    // On the ellipsoid x^2/4 + y^2 = 1 at 45 degrees of the parameter, the
    // normal is proportional to the gradient (x/4, y, 0).
    let target = DVec3::new(2.0 * 0.5f64.sqrt(), 0.5f64.sqrt(), -5.0);
    let origin = DVec3::new(0.0, 0.0, -5.0);
    let hit = scene
        .world
        .intersect(&Ray::new(origin, (target - origin).normalize()))
        .expect("hit");
    assert_close(hit.point.position, target);
    let gradient = DVec3::new(target.x / 4.0, target.y, 0.0).normalize();
    assert_close(hit.point.normal, gradient);
}

#[test]
fn rotated_rectangle_faces_where_it_was_turned() {
    let scene = scene_with("Rectangle(transform: (rotate: (90, 0, 0), translate: (0, 0, -3)))");
    // The unit square faces +y; rotating 90 degrees about x turns +y to +z.
    let hit = scene
        .world
        .intersect(&Ray::new(DVec3::ZERO, -DVec3::Z))
        .expect("hit");
    assert_close(hit.point.position, DVec3::new(0.0, 0.0, -3.0));
    assert_close(hit.point.normal, DVec3::Z);
    assert!(
        scene
            .world
            .intersect(&Ray::new(DVec3::new(0.6, 0.0, 0.0), -DVec3::Z))
            .is_none()
    );
}

#[test]
fn translated_hyperboloid_hits_its_waist_and_caps() {
    let scene = scene_with("Hyperboloid(waist_radius: 0.5, slope: 1, transform: (translate: (0, 2, 0)))");
    let waist = scene
        .world
        .intersect(&Ray::new(DVec3::new(5.0, 2.0, 0.0), -DVec3::X))
        .expect("hit");
    assert_close(waist.point.position, DVec3::new(0.5, 2.0, 0.0));
    let top = scene
        .world
        .intersect(&Ray::new(DVec3::new(0.1, 9.0, 0.0), -DVec3::Y))
        .expect("hit");
    assert_close(top.point.position, DVec3::new(0.1, 3.0, 0.0));
    assert_close(top.point.normal, DVec3::Y);
}

#[test]
fn group_rotation_applies_after_member_translation() {
    let scene = scene_with(
        "Group(transform: (rotate: (0, 90, 0)), objects: [Sphere(radius: 0.5, transform: (translate: (3, 0, 0)))])",
    );
    // (3, 0, 0) rotated 90 degrees about y goes to (0, 0, -3).
    let hit = scene
        .world
        .intersect(&Ray::new(DVec3::new(0.0, 0.0, 5.0), -DVec3::Z))
        .expect("hit");
    assert_close(hit.point.position, DVec3::new(0.0, 0.0, -2.5));
}

#[test]
fn index_one_dielectric_is_invisible() {
    let backdrop = r#"
        camera: (width: 48, height: 36),
        render: (mode: [FullPhong, Reflection, Refraction], ambient: (1, 1, 1)),
        materials: {
            "air": (refractive_index: 1, diffuse: (0, 0, 0), ambient: (0, 0, 0), specular: (0, 0, 0)),
            "red": (diffuse: (0.8, 0.1, 0.1)), "blue": (diffuse: (0.1, 0.1, 0.8)),
        },
    "#;
    let walls = r#"Rectangle(center: (-1, 0, -3), edge_u: (2, 0, 0), edge_v: (0, 4, 0), material: "red"),
                   Rectangle(center: (1, 0, -3), edge_u: (2, 0, 0), edge_v: (0, 4, 0), material: "blue")"#;
    let without = load(&format!("({backdrop} objects: [{walls}])"));
    let with = load(&format!(
        "({backdrop} objects: [{walls}, Sphere(radius: 1, material: \"air\"), Hyperboloid(material: \"air\", transform: (translate: (1.2, 0, 0)))])"
    ));
    let (reference, _) = render_with_threads(&without, 1);
    let (image, stats) = render_with_threads(&with, 1);
    assert!(stats.counts.refraction > 0, "the sphere was traced through");
    assert_eq!(reference.to_srgb8(), image.to_srgb8());
}
