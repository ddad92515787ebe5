//! Renders whose pixel values can be computed by hand.

mod common;

use common::{load, render_with_threads};
use rtx::color::encode_srgb8;

/// A diffuse plane seen straight down from height 10 with a 60 degree field
/// of view, lit by a point light 4 above the origin. At the plane point p,
/// the Lambert value is `albedo * intensity * cos θ = 0.5 * 4 / |L - p|`.
const LAMBERT_PLANE: &str = r#"(
    camera: (eye: (0, 10, 0), look_at: (0, 0, 0), up: (0, 0, -1), fov: 60, width: 101, height: 101),
    render: (mode: [FullPhong, Shadow], ambient: (0, 0, 0)),
    materials: {"matte": (diffuse: (0.5, 0.5, 0.5), specular: (0, 0, 0))},
    lights: [Point(position: (0, 4, 0), intensity: 1)],
    objects: [Plane(material: "matte")],
)"#;

fn expected_lambert(pixel_x: u32) -> f64 {
    // Centre row: the ray through pixel x meets the plane at
    // (10 * ndc_x * tan(30 deg), 0, 0), right of the image being +x.
    let ndc_x = 2.0 * (pixel_x as f64 + 0.5) / 101.0 - 1.0;
    let plane_x = 10.0 * ndc_x * 30f64.to_radians().tan();
    0.5 * 4.0 / (plane_x * plane_x + 16.0).sqrt()
}

#[test]
fn lit_diffuse_plane_matches_lambert_at_chosen_pixels() {
    let scene = load(LAMBERT_PLANE);
    let (image, _) = render_with_threads(&scene, 1);
    for x in [50, 0, 20, 75, 100] {
        let got = image.pixel(x, 50);
        let want = expected_lambert(x);
        for channel in [got.x, got.y, got.z] {
            assert!(
                (channel - want).abs() < 1e-12,
                "pixel ({x}, 50): {channel} != {want}"
            );
        }
    }
    // Directly below the light, cos θ = 1: exactly half the light.
    assert_eq!(image.pixel(50, 50).x, 0.5);
    // 0.5 linear is 188 in 8-bit sRGB.
    assert_eq!(encode_srgb8(image.pixel(50, 50).x), 188);
}

#[test]
fn occluder_leaves_only_ambient_in_its_hard_shadow() {
    let text = LAMBERT_PLANE
        .replace("ambient: (0, 0, 0)", "ambient: (0.2, 0.2, 0.2)")
        .replace(
            "objects: [Plane(material: \"matte\")]",
            "objects: [Plane(material: \"matte\"), Disc(center: (0, 2, 0), radius: 0.5, material: \"matte\")]",
        );
    let scene = load(&text);
    let (image, _) = render_with_threads(&scene, 1);
    // The disc hides the plane's centre from the camera; look beside it, at
    // a pixel whose plane point is in the disc's shadow: |x| < 1 (shadow
    // radius 0.5 * 4 / 2), outside the disc's image |x| > 0.5 * 10 / 8.
    let x = 58; // plane x ~ 0.97 (inside the shadow), disc image ends near x ~ 0.625
    let ndc_x = 2.0 * (x as f64 + 0.5) / 101.0 - 1.0;
    let plane_x = 10.0 * ndc_x * 30f64.to_radians().tan();
    assert!(plane_x < 1.0 && plane_x > 0.625, "{plane_x}");
    let ambient_only = 0.5 * 0.2;
    assert!(
        (image.pixel(x, 50).x - ambient_only).abs() < 1e-12,
        "{}",
        image.pixel(x, 50).x
    );
    // Outside the shadow: ambient plus Lambert.
    let lit = image.pixel(80, 50).x;
    assert!((lit - (ambient_only + expected_lambert(80))).abs() < 1e-12);
}

#[test]
fn phong_highlight_peaks_where_the_mirror_direction_meets_the_eye() {
    // Light and eye coincide above the plane: the highlight (r.v)^n is 1 at
    // the centre pixel, adding the full specular coefficient there.
    let text = LAMBERT_PLANE
        .replace(
            "specular: (0, 0, 0)",
            "specular: (0.25, 0.25, 0.25), shininess: 10",
        )
        .replace("position: (0, 4, 0)", "position: (0, 10, 0)");
    let scene = load(&text);
    let (image, _) = render_with_threads(&scene, 1);
    assert!(
        (image.pixel(50, 50).x - (0.5 + 0.25)).abs() < 1e-12,
        "{}",
        image.pixel(50, 50).x
    );
}

/// Beer's law inside a dielectric: an index-1 sphere (no bending, no
/// reflection) of absorption sigma in front of a white background. The
/// central ray crosses the diameter 2r, so the centre pixel is exactly
/// `exp(-sigma * 2r)` of the background.
#[test]
fn absorption_inside_a_dielectric_follows_beers_law() {
    let scene = load(
        r#"(
        camera: (eye: (0, 0, 5), look_at: (0, 0, 0), fov: 30, width: 3, height: 3),
        render: (mode: [Refraction], background: (1, 1, 1)),
        materials: {"ink": (refractive_index: 1, diffuse: (0, 0, 0), ambient: (0, 0, 0), specular: (0, 0, 0),
                            absorption: (0.5, 0.25, 0))},
        objects: [Sphere(radius: 1, material: "ink")],
    )"#,
    );
    let (image, _) = render_with_threads(&scene, 1);
    let centre = image.pixel(1, 1);
    let expected = [(-0.5f64 * 2.0).exp(), (-0.25f64 * 2.0).exp(), 1.0];
    for (got, want) in [centre.x, centre.y, centre.z].into_iter().zip(expected) {
        assert!((got - want).abs() < 1e-12, "{centre} != {expected:?}");
    }
}

/// The report's distance attenuation of non-mirror reflections: a floor of
/// reflectivity 1 and falloff k seen straight down reflects the ambient-lit
/// ceiling 2 units above it: `ceiling * exp(-k * 2)`.
#[test]
fn reflection_fades_with_the_reflected_rays_length() {
    let scene = load(
        r#"(
        camera: (eye: (0, 1, 0), look_at: (0, 0, 0), up: (0, 0, -1), fov: 10, width: 1, height: 1),
        render: (mode: [Reflection], ambient: (1, 1, 1)),
        materials: {
            "floor": (diffuse: (0, 0, 0), ambient: (0, 0, 0), specular: (0, 0, 0), reflectivity: 1, reflection_falloff: 0.3),
            "ceiling": (diffuse: (0, 0, 0), ambient: (0.6, 0.6, 0.6), specular: (0, 0, 0)),
        },
        objects: [Plane(material: "floor"), Plane(point: (0, 2, 0), normal: (0, -1, 0), material: "ceiling")],
    )"#,
    );
    // The camera ray starts at y = 1, so it hits the ceiling only after the
    // floor: floor (0) + 1 * exp(-0.3 * 2) * ceiling (0.6).
    let (image, stats) = render_with_threads(&scene, 1);
    assert_eq!(stats.counts.reflection, 1);
    let expected = 0.6 * (-0.3f64 * 2.0).exp();
    assert!(
        (image.pixel(0, 0).x - expected).abs() < 1e-12,
        "{} != {expected}",
        image.pixel(0, 0).x
    );
}
