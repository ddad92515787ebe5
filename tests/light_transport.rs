//! Transport rules checked by renders against closed forms: reflection
//! falloff per reflector, nested media, refraction through slabs and
//! spheres, Fresnel transmittance with internal bounces, Beer's law, spot
//! cones, soft shadows at the horizon, and lights on or inside surfaces.
//!
//! Each render is a few pixels; every expected value is computed here from
//! the documented formula, not from a previous render.

mod common;

use common::{load, render_with_threads};
use glam::DVec3;
use rtx::color::Color;
use rtx::geometry::transform::Transform;
use rtx::integrator::MIN_RAY_WEIGHT;

/// The linear colour of a one-pixel render whose ray goes from `eye`
/// towards `look_at`.
fn one_pixel(eye: DVec3, look_at: DVec3, rest: &str) -> Color {
    let text = format!(
        "(camera: (eye: ({}, {}, {}), look_at: ({}, {}, {}), up: (0.3, 0.2, 1), fov: 0.001, width: 1, height: 1), {rest})",
        eye.x, eye.y, eye.z, look_at.x, look_at.y, look_at.z
    );
    render_with_threads(&load(&text), 1).0.pixel(0, 0)
}

fn assert_close(got: f64, want: f64, tolerance: f64, what: &str) {
    assert!(
        (got - want).abs() <= tolerance,
        "{what}: got {got}, want {want} (tolerance {tolerance})"
    );
}

/// Three tilted reflectors, A at z = -1, B at y = 2, C at z = 3, fold the
/// camera ray -z, +y, +z, +x onto an emitting wall at x = 5 (ambient only,
/// value 1). Segment lengths after A, B and C: 2, 4 and 5.
fn periscope(reflectors: usize) -> String {
    let wall = if reflectors == 2 {
        r#"Plane(point: (0, 0, 3), normal: (0, 0, -1), material: "wall")"#
    } else {
        r#"Plane(point: (0, 2, 3), normal: (1, 0, -1), material: "c"),
           Plane(point: (5, 0, 0), normal: (-1, 0, 0), material: "wall")"#
    };
    format!(
        r#"render: (mode: [Reflection], reflection_depth: {reflectors}, ambient: (1, 1, 1)),
        materials: {{
            "a": (diffuse: (0, 0, 0), specular: (0, 0, 0), ambient: (0, 0, 0), reflectivity: 0.8, reflection_falloff: 0.3),
            "b": (diffuse: (0, 0, 0), specular: (0, 0, 0), ambient: (0, 0, 0), reflectivity: 0.5, reflection_falloff: 0.1),
            "c": (diffuse: (0, 0, 0), specular: (0, 0, 0), ambient: (0, 0, 0), reflectivity: 0.6, reflection_falloff: 0.2),
            "wall": (diffuse: (0, 0, 0), specular: (0, 0, 0), ambient: (1, 1, 1)),
        }},
        objects: [
            Plane(point: (0, 0, -1), normal: (0, 1, 1), material: "a"),
            Plane(point: (0, 2, -1), normal: (0, -1, 1), material: "b"),
            {wall}
        ]"#
    )
}

#[test]
fn reflection_falloff_applies_per_reflector_over_two_bounces() {
    // Regression: the falloff of A was added to B's, so the segment after B
    // was attenuated by exp(-(kA + kB) t).
    let got = one_pixel(DVec3::ZERO, DVec3::new(0.0, 0.0, -1.0), &periscope(2));
    let want = 0.8 * (-0.3f64 * 2.0).exp() * 0.5 * (-0.1f64 * 4.0).exp();
    assert_close(got.x, want, 1e-12, "two reflectors");
}

#[test]
fn reflection_falloff_applies_per_reflector_over_three_bounces() {
    let got = one_pixel(DVec3::ZERO, DVec3::new(0.0, 0.0, -1.0), &periscope(3));
    let want = 0.8 * (-0.6f64).exp() * 0.5 * (-0.4f64).exp() * 0.6 * (-1.0f64).exp();
    assert_close(got.x, want, 1e-12, "three reflectors");
}

/// Normal-incidence Fresnel reflectance between indices `a` and `b`.
fn normal_reflectance(a: f64, b: f64) -> f64 {
    ((a - b) / (a + b)).powi(2)
}

#[test]
fn glass_sphere_in_water_bends_and_absorbs_by_the_medium_it_is_in() {
    // Concentric water (radius 2) and glass (radius 1) spheres, seen along
    // a diameter onto an emitting wall: four interfaces at normal incidence
    // (air-water, water-glass, glass-water, water-air) and absorption by
    // water on 2 units of path and by glass on 2. Reflection is off, so
    // only the transmitted shares reach the pixel.
    // Regression: the index beyond every interface was 1, and absorption
    // stopped on leaving the glass although the ray was still in water.
    let rest = r#"render: (mode: [Refraction], reflection_depth: 8, ambient: (1, 1, 1)),
        materials: {
            "water": (preset: "water", absorption: (0.1, 0.2, 0.3)),
            "glass": (preset: "glass", absorption: (0.05, 0.05, 0.05)),
            "wall": (diffuse: (0, 0, 0), specular: (0, 0, 0), ambient: (1, 1, 1)),
        },
        objects: [
            Sphere(radius: 2, material: "water"),
            Sphere(radius: 1, material: "glass"),
            Plane(point: (0, 0, -10), normal: (0, 0, 1), material: "wall"),
        ]"#;
    let got = one_pixel(DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO, rest);
    let outer = 1.0 - normal_reflectance(1.0, 1.33);
    let inner = 1.0 - normal_reflectance(1.33, 1.6);
    let interfaces = outer * outer * inner * inner;
    for (channel, water) in [(got.x, 0.1), (got.y, 0.2), (got.z, 0.3)] {
        let want = interfaces * (-water * 2.0f64).exp() * (-0.05f64 * 2.0).exp();
        assert_close(channel, want, 1e-12, "glass in water");
    }
}

/// A glass slab of thickness `t` between y = -t and y = 0: a capped
/// cylinder (a hyperboloid of slope 0) wide enough to act as infinite.
fn slab(t: f64, material: &str) -> String {
    format!(
        r#"Hyperboloid(waist_radius: 1000, slope: 0, y_min: {}, y_max: 0, material: "{material}")"#,
        -t
    )
}

#[test]
fn slab_shifts_a_refracted_view_by_the_closed_form_offset() {
    // Lateral offset of a ray through a slab: t sin(θi - θt) / cos θt; on a
    // floor a distance g below the slab the landing point moves by
    // t (tan θi - tan θt) towards the slab's normal.
    let (t, h, g) = (0.5, 2.0, 1.0);
    let incidence = 35f64.to_radians();
    let transmitted = (incidence.sin() / 1.6).asin();
    let eye = DVec3::new(0.0, h, 0.0);
    let look = eye + DVec3::new(incidence.sin(), -incidence.cos(), 0.0);
    let landing = (h + g) * incidence.tan() + t * transmitted.tan();
    let straight = (h + t + g) * incidence.tan();
    let lateral = (straight - landing) * incidence.cos();
    assert_close(
        lateral,
        t * (incidence - transmitted).sin() / transmitted.cos(),
        1e-12,
        "geometry of the prediction",
    );
    let colour_at = |edge: f64| {
        let rest = format!(
            r#"render: (mode: [Refraction], reflection_depth: 8, ambient: (1, 1, 1)),
            materials: {{"floor": (diffuse: (0, 0, 0), specular: (0, 0, 0), ambient: (1, 1, 1),
                texture: Checker(colors: ((1, 1, 1), (0, 0, 0)), scale: 0.01, uv_offset: ({}, 50), filter: Nearest))}},
            objects: [{}, Plane(point: (0, {}, 0), material: "floor")]"#,
            -edge,
            slab(t, "glass"),
            -(t + g)
        );
        one_pixel(eye, look, &rest).x
    };
    assert!(
        colour_at(landing - 1e-6) > 0.5,
        "lands right of the predicted point"
    );
    assert!(
        colour_at(landing + 1e-6) < 1e-9,
        "lands left of the predicted point"
    );
}

#[test]
fn glass_slab_inside_a_water_slab_bends_by_the_relative_index() {
    // A glass slab (y in [-2, -1]) inside a water slab (y in [-3, 0]), both
    // capped cylinders; a ray at 35 degrees from air. Snell's invariant
    // n sin θ gives the angle in each layer: water sin θ / 1.33, glass
    // sin θ / 1.6 (from 1.33 sin θw = 1.6 sin θg), and back. The floor a
    // unit below the water shows where the ray lands.
    // Regression: the glass was entered as if from air (1 / 1.6).
    let incidence = 35f64.to_radians();
    let in_water = (incidence.sin() / 1.33).asin();
    let in_glass = (incidence.sin() / 1.6).asin();
    let h = 2.0;
    let eye = DVec3::new(0.0, h, 0.0);
    let look = eye + DVec3::new(incidence.sin(), -incidence.cos(), 0.0);
    let landing = (h + 1.0) * incidence.tan() + 2.0 * in_water.tan() + in_glass.tan();
    let colour_at = |edge: f64| {
        let rest = format!(
            r#"render: (mode: [Refraction], reflection_depth: 8, ambient: (1, 1, 1)),
            materials: {{"floor": (diffuse: (0, 0, 0), specular: (0, 0, 0), ambient: (1, 1, 1),
                texture: Checker(colors: ((1, 1, 1), (0, 0, 0)), scale: 0.01, uv_offset: ({}, 50), filter: Nearest))}},
            objects: [
                Hyperboloid(waist_radius: 1000, slope: 0, y_min: -3, y_max: 0, material: "water"),
                Hyperboloid(waist_radius: 500, slope: 0, y_min: -2, y_max: -1, material: "glass"),
                Plane(point: (0, -4, 0), material: "floor"),
            ]"#,
            -edge
        );
        one_pixel(eye, look, &rest).x
    };
    assert!(
        colour_at(landing - 1e-6) > 0.5,
        "lands right of the predicted point"
    );
    assert!(
        colour_at(landing + 1e-6) < 1e-9,
        "lands left of the predicted point"
    );
}

#[test]
fn slab_transmits_the_fresnel_series_of_internal_bounces() {
    // At normal incidence each face reflects R; with every internal bounce
    // the slab transmits (1 - R)^2 / (1 - R^2). Branches below
    // MIN_RAY_WEIGHT are cut, which bounds the difference.
    let r = normal_reflectance(1.0, 1.6);
    let want = (1.0 - r) * (1.0 - r) / (1.0 - r * r);
    let rest = format!(
        r#"render: (mode: [Reflection, Refraction], reflection_depth: 40, ambient: (1, 1, 1)),
        materials: {{"floor": (diffuse: (0, 0, 0), specular: (0, 0, 0), ambient: (1, 1, 1))}},
        objects: [{}, Plane(point: (0, -3, 0), material: "floor")]"#,
        slab(0.5, "glass")
    );
    let got = one_pixel(DVec3::new(0.0, 2.0, 0.0), DVec3::ZERO, &rest).x;
    assert_close(got, want, 2.0 * MIN_RAY_WEIGHT, "slab transmittance");
    // Without the internal bounces it would be (1 - R)^2, off by R^2 (1 - R)^2.
    assert!((got - (1.0 - r) * (1.0 - r)).abs() > 1e-3);
}

#[test]
fn ball_lens_focuses_paraxial_rays_at_the_closed_form_distance() {
    // A ray parallel to the axis of a glass ball (n = 1.6, R = 1) at a
    // small height h crosses the axis at the paraxial focal distance
    // n R / (2 (n - 1)) = 4/3 from the centre (spherical aberration moves it
    // by O(h^2), far less than the 0.01 bracket here). A floor across the
    // axis, white above it and black below, shows which side the ray lands
    // on: white before the focus, black after it.
    let focus = 1.6 * 1.0 / (2.0 * (1.6 - 1.0));
    let height = 0.01;
    let colour_with_screen_at = |z: f64| {
        let rest = format!(
            r#"render: (mode: [Refraction], reflection_depth: 8, ambient: (1, 1, 1)),
            materials: {{"screen": (diffuse: (0, 0, 0), specular: (0, 0, 0), ambient: (1, 1, 1),
                texture: Checker(colors: ((1, 1, 1), (0, 0, 0)), scale: 0.01, uv_offset: (50, 0), filter: Nearest))}},
            objects: [Sphere(radius: 1, material: "glass"),
                      Plane(point: (0, 0, {}), normal: (0, 0, 1), material: "screen")]"#,
            -z
        );
        one_pixel(
            DVec3::new(0.0, height, 100.0),
            DVec3::new(0.0, height, 0.0),
            &rest,
        )
        .x
    };
    assert!(
        colour_with_screen_at(focus - 0.01) > 0.5,
        "crossed the axis before the focus"
    );
    assert!(
        colour_with_screen_at(focus + 0.01) < 1e-9,
        "not crossed the axis after the focus"
    );
}

#[test]
fn beer_law_dims_by_the_chord_length_through_an_absorbing_sphere() {
    // Index 1: the ray goes straight through, Fresnel reflects nothing, and
    // only absorption along the chord 2 sqrt(R^2 - b^2) remains.
    let (radius, offset, absorption) = (1.5, 0.9, 0.7);
    let rest = format!(
        r#"render: (mode: [Reflection, Refraction], reflection_depth: 8, ambient: (1, 1, 1)),
        materials: {{
            "tinted": (refractive_index: 1, absorption: ({absorption}, {absorption}, {absorption}),
                       diffuse: (0, 0, 0), specular: (0, 0, 0), ambient: (0, 0, 0)),
            "wall": (diffuse: (0, 0, 0), specular: (0, 0, 0), ambient: (1, 1, 1)),
        }},
        objects: [Sphere(radius: {radius}, material: "tinted"), Plane(point: (0, 0, -10), normal: (0, 0, 1), material: "wall")]"#
    );
    let got = one_pixel(DVec3::new(offset, 0.0, 5.0), DVec3::new(offset, 0.0, 0.0), &rest).x;
    let chord = 2.0 * (radius * radius - offset * offset).sqrt();
    assert_close(got, (-absorption * chord).exp(), 1e-12, "Beer's law");
}

#[test]
fn spot_light_cone_edge_and_falloff_match_the_formula() {
    // A spot 4 above a matte floor, looking down, 30 degree cone, falloff 2.
    // At a floor point at horizontal distance d the angle from the axis is
    // atan(d / 4); the value is 0.5 cos θ ((cos θ - cos 30) / (1 - cos 30))^2.
    let rest = r#"render: (mode: [FullPhong, Shadow], ambient: (0, 0, 0)),
        materials: {"matte": (diffuse: (0.5, 0.5, 0.5), specular: (0, 0, 0))},
        lights: [Spot(position: (0, 4, 0), direction: (0, -1, 0), cone_angle: 30, falloff: 2, radius: 0)],
        objects: [Plane(material: "matte")]"#;
    let cos_cone = 30f64.to_radians().cos();
    for d in [0.0, 0.8, 1.5, 2.2, 2.4, 3.0] {
        let point = DVec3::new(d, 0.0, 0.0);
        let got = one_pixel(DVec3::new(d, 10.0, 0.0), point, rest).x;
        let to_light = DVec3::new(0.0, 4.0, 0.0) - point;
        let cos_axis = to_light.normalize().y; // angle from the downward axis
        let cos_surface = cos_axis; // the floor's normal is +y
        let want = if cos_axis < cos_cone {
            0.0
        } else {
            0.5 * cos_surface * ((cos_axis - cos_cone) / (1.0 - cos_cone)).powi(2)
        };
        assert_close(got, want, 1e-12, &format!("spot at distance {d}"));
    }
}

#[test]
fn soft_shadow_disc_points_below_the_horizon_do_not_light_an_open_surface() {
    // A light of radius 0.3 only 0.1 above a floor, seen from a floor point
    // 20 away: the disc stands almost upright and its part below y = 0
    // (a segment at 0.1 below the centre) is under the floor. The visible
    // fraction is that of the disc above the chord.
    // Regression: those disc points were tested from under the open floor,
    // unoccluded, so the floor saw the whole disc.
    let rest = r#"render: (mode: [Shadow, SoftShadowExtreme], early_exit: false, ambient: (0, 0, 0)),
        materials: {"matte": (diffuse: (1, 1, 1), specular: (0, 0, 0))},
        lights: [Point(position: (0, 0.1, 0), radius: 0.3)],
        objects: [Plane(material: "matte")]"#;
    let point = DVec3::new(20.0, 0.0, 0.0);
    let got = one_pixel(DVec3::new(20.0, 5.0, 0.0), point, rest).x;
    let cos = 0.1 / (20.0f64 * 20.0 + 0.01).sqrt();
    let (r, d) = (0.3f64, 0.1f64);
    let below = (r * r * (d / r).acos() - d * (r * r - d * d).sqrt()) / (std::f64::consts::PI * r * r);
    let visible = got / cos;
    assert_close(visible, 1.0 - below, 0.01, "visible fraction of the light");
}

/// World position of an object-space point under the transform the test
/// scenes give their solids.
fn solid_transform() -> Transform {
    Transform::from_scale_rotation_translation(
        DVec3::splat(1.3),
        DVec3::new(20.0, 35.0, 10.0),
        DVec3::new(0.3, 1.0, -0.2),
    )
    .expect("non-singular")
}

fn solid_scene(light: DVec3, eye: DVec3, look_at: DVec3) -> String {
    format!(
        r#"(
        camera: (eye: ({}, {}, {}), look_at: ({}, {}, {}), fov: 30, width: 48, height: 36),
        render: (mode: [FullPhong, Shadow, SSAA4], background: (0.1, 0.1, 0.15), ambient: (0.05, 0.05, 0.05)),
        materials: {{"red": (diffuse: (0.8, 0.2, 0.2), specular: (0.9, 0.9, 0.9), shininess: 1)}},
        lights: [Point(position: ({:?}, {:?}, {:?}), radius: 0)],
        objects: [Hyperboloid(waist_radius: 0.5, slope: 0.8, y_min: -0.8, y_max: 0.8, material: "red",
                              transform: (scale: 1.3, rotate: (20, 35, 10), translate: (0.3, 1, -0.2)))],
        )"#,
        eye.x, eye.y, eye.z, look_at.x, look_at.y, look_at.z, light.x, light.y, light.z
    )
}

#[test]
fn light_in_the_plane_of_a_transformed_cap_lights_it_as_a_light_just_off_it() {
    // A light in the plane of a closed, opaque, transformed hyperboloid's
    // top cap, outside its rim. Whether rounding puts it a hair above or
    // below that plane must not matter: the cap is lit continuously as the
    // light crosses its plane.
    // Regression: with the light within rounding of the plane, the cap
    // showed speckles of a full highlight, where a light 1e-9 off the plane
    // on either side gave none.
    let transform = solid_transform();
    let eye = transform.point_to_world(DVec3::new(-4.0, 2.0, 0.0));
    let look_at = transform.point_to_world(DVec3::new(0.0, 0.8, 0.0));
    let render = |offset: f64| {
        let light = transform.point_to_world(DVec3::new(3.0, 0.8 + offset, 0.0));
        let (image, _) = render_with_threads(&load(&solid_scene(light, eye, look_at)), 2);
        image.to_srgb8()
    };
    let exact = render(0.0);
    for offset in [-1e-9, 1e-9] {
        let off = render(offset);
        let largest = exact
            .iter()
            .zip(&off)
            .map(|(a, b)| a.abs_diff(*b))
            .max()
            .unwrap_or(0);
        assert!(
            largest <= 1,
            "light {offset} off the cap's plane changes a pixel by {largest} steps"
        );
    }
}

#[test]
fn light_just_inside_an_opaque_wall_is_warned_about_and_lights_nothing_outside() {
    // A light 1e-9 inside an opaque sphere, above a floor: the loader says
    // it lights nothing outside, and the render agrees (the floor below gets
    // only ambient light).
    // Regression: shadow rays stopped at (1 - 1e-9) of the distance to the
    // light, 9e-9 short here, before reaching the wall 1e-9 short of it.
    let text = r#"(
        camera: (eye: (0.5, -5, 3), look_at: (0, -10, 0), fov: 0.001, width: 1, height: 1),
        render: (mode: [FullPhong, Shadow], ambient: (0.1, 0.1, 0.1)),
        materials: {"matte": (diffuse: (0.8, 0.8, 0.8), specular: (0, 0, 0), ambient: (1, 1, 1))},
        lights: [Point(position: (0, -0.999999999, 0), radius: 0)],
        objects: [Sphere(radius: 1, material: "matte"), Plane(point: (0, -10, 0), material: "matte")],
    )"#;
    let loaded = load(text);
    assert!(
        loaded
            .warnings
            .iter()
            .any(|w| w.path == "lights[0].position" && w.message.contains("inside")),
        "{:?}",
        loaded.warnings
    );
    let (image, _) = render_with_threads(&loaded, 1);
    assert_close(image.pixel(0, 0).x, 0.1, 1e-15, "only ambient below the wall");
}

#[test]
fn light_on_a_cap_inside_its_rim_gets_a_warning() {
    let text = r#"(
        lights: [Point(position: (0.1, 0.8, 0), radius: 0)],
        objects: [Hyperboloid(waist_radius: 0.5, slope: 0.8, y_min: -0.8, y_max: 0.8)],
    )"#;
    let loaded = load(text);
    assert!(
        loaded
            .warnings
            .iter()
            .any(|w| w.path == "lights[0].position" && w.message.contains("on the surface")),
        "{:?}",
        loaded.warnings
    );
}

/// The camera ray meets a mirror plane at (0, 1, 0) that sends it straight
/// down onto a grey floor at the origin, lit by a point light at (1, 2, 3)
/// in front of the mirror: `mirror` is the mirror's material, `mode` the
/// render's flags.
fn floor_in_a_mirror(mirror: &str, mode: &str) -> (Color, rtx::integrator::RayCounts) {
    let text = format!(
        r#"(
        camera: (eye: (0, 1, 5), look_at: (0, 1, 0), up: (0.3, 0.2, 1), fov: 0.001, width: 1, height: 1),
        render: (mode: [{mode}], ambient: (0.1, 0.1, 0.1)),
        materials: {{
            "floor": (diffuse: (0.5, 0.5, 0.5), ambient: (0, 0, 0), specular: (0, 0, 0)),
            "mirror": {mirror},
        }},
        lights: [Point(position: (1, 2, 3), radius: 0)],
        objects: [
            Plane(material: "floor"),
            Plane(point: (0, 1, 0), normal: (0, -1, 1), material: "mirror"),
        ],
    )"#
    );
    let (image, stats) = render_with_threads(&load(&text), 1);
    (image.pixel(0, 0), stats.counts)
}

#[test]
fn black_materials_cast_no_shadow_rays() {
    // The floor's term, the pixel's whole colour through a perfect mirror:
    // diffuse 0.5 times n.l = 2 / sqrt(14).
    let floor = 0.5 * 2.0 / 14f64.sqrt();
    let reflector =
        |colors: &str| format!("({colors}, reflectivity: 1, perfect_mirror: true, reflection_falloff: 0)");
    let black = reflector("ambient: (0, 0, 0), diffuse: (0, 0, 0), specular: (0, 0, 0)");
    let highlight_only = reflector("ambient: (0, 0, 0), diffuse: (0, 0, 0), specular: (0.5, 0.5, 0.5)");
    // Black, and a highlight without FullPhong: only the floor's shadow ray.
    for (mirror, mode) in [
        (black.as_str(), "FullPhong, Shadow, Reflection"),
        (highlight_only.as_str(), "Shadow, Reflection"),
    ] {
        let (color, counts) = floor_in_a_mirror(mirror, mode);
        assert_eq!(
            (counts.camera, counts.reflection, counts.shadow),
            (1, 1, 1),
            "{mirror} {mode}"
        );
        assert_close(color.x, floor, 1e-12, "the floor seen in the mirror");
    }
    // Any colour that light shades (ambient, diffuse, or a highlight under
    // FullPhong) takes its own shadow ray at the mirror too.
    for (mirror, mode) in [
        (highlight_only.as_str(), "FullPhong, Shadow, Reflection"),
        (
            &*reflector("ambient: (0, 0, 0), diffuse: (0.2, 0.2, 0.2), specular: (0, 0, 0)"),
            "Shadow, Reflection",
        ),
        (
            &*reflector("ambient: (0.2, 0.2, 0.2), diffuse: (0, 0, 0), specular: (0, 0, 0)"),
            "Shadow, Reflection",
        ),
    ] {
        let (_, counts) = floor_in_a_mirror(mirror, mode);
        assert_eq!(
            (counts.camera, counts.reflection, counts.shadow),
            (1, 1, 2),
            "{mirror} {mode}"
        );
    }
}
