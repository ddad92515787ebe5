//! Stiff and extreme cases that break naive tracers. Each test is one row of
//! `docs/stability.md`, with a measurable pass criterion.

mod common;

use common::{load, render_with_threads, scenes_dir};
use glam::{DVec2, DVec3};
use rtx::geometry::ray::Ray;
use rtx::scene::{LoadedScene, SceneOverrides, load_scene_file};
use rtx::shading::fresnel::{fresnel_dielectric, refracted_cosine};

/// Deterministic points in [0, 1)^2 (R2 low-discrepancy sequence).
fn r2(i: u32) -> DVec2 {
    let g = 1.324_717_957_244_746f64;
    DVec2::new(
        (0.5 + f64::from(i) / g).fract(),
        (0.5 + f64::from(i) / (g * g)).fract(),
    )
}

fn unit_sphere_direction(i: u32) -> DVec3 {
    let p = r2(i);
    let z = 1.0 - 2.0 * p.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f64::consts::TAU * p.y;
    DVec3::new(r * phi.cos(), r * phi.sin(), z)
}

/// Case 1: a convex object never shadows itself where n.l > 0. A shadow
/// ray that meets the object again within 1e-6 of its size is acne; a
/// genuine blocker would lie much farther along the ray.
#[test]
fn convex_objects_do_not_shadow_themselves_at_any_scale() {
    for scale in [1e-6, 1.0, 1e6] {
        let text = format!(
            "(objects: [Sphere(center: ({c}, {c}, {c}), radius: {r}), Hyperboloid(waist_radius: {r}, transform: (translate: ({h}, 0, 0)))])",
            c = 0.3 * scale,
            r = scale,
            h = 5.0 * scale
        );
        let scene = load(&text);
        let mut acne = 0;
        let mut tested = 0;
        for i in 0..4000 {
            let target = if i % 2 == 0 {
                DVec3::splat(0.3 * scale)
            } else {
                DVec3::new(5.0 * scale, 0.0, 0.0)
            };
            // A camera ray aimed at the object from outside.
            let from = target + unit_sphere_direction(i) * (8.0 * scale);
            let ray = Ray::new(from, (target - from).normalize());
            let Some(hit) = scene.world.intersect(&ray) else {
                continue;
            };
            // A light on the outer side of the tangent plane.
            let normal = hit.point.normal;
            let towards = (normal + unit_sphere_direction(i + 7919) * 0.9).normalize();
            if normal.dot(towards) <= 0.0 {
                continue;
            }
            let light = hit.point.position + towards * (20.0 * scale);
            let shadow_ray = hit.point.spawn_ray_towards(light);
            tested += 1;
            if let Some(blocker) = scene.world.intersect(&shadow_ray)
                && blocker.distance < 1e-6 * scale
            {
                acne += 1;
            }
        }
        assert!(tested > 1000, "scale {scale}: only {tested} points tested");
        assert_eq!(
            acne, 0,
            "scale {scale}: {acne} of {tested} points shadowed themselves"
        );
    }
}

/// The scene of case 2, with every length multiplied by `scale` and moved
/// by `shift`. Lights have no distance falloff, so only the reflection
/// falloff (per unit length) must be divided by the scale.
fn scaled_scene(scale: f64, shift: f64) -> LoadedScene {
    let p = |x: f64, y: f64, z: f64| {
        format!(
            "({}, {}, {})",
            x * scale + shift,
            y * scale + shift,
            z * scale + shift
        )
    };
    let text = format!(
        r#"(
        camera: (eye: {eye}, look_at: {look}, fov: 40, width: 80, height: 60),
        render: (mode: [FullPhong, Shadow, Reflection, Refraction], reflection_depth: 4),
        materials: {{
            "floor": (diffuse: (0.6, 0.6, 0.6), reflectivity: 0.3, reflection_falloff: {k}),
            "copper": (diffuse: (0.8, 0.4, 0.2)),
        }},
        lights: [Point(position: {light})],
        objects: [
            Plane(point: {floor}, material: "floor"),
            Sphere(center: {ball}, radius: {r}, material: "glass"),
            Hyperboloid(waist_radius: {a}, y_min: {ymin}, y_max: {ymax}, material: "copper",
                        transform: (translate: {hyp})),
        ],
    )"#,
        eye = p(0.0, 2.0, 6.0),
        look = p(0.0, 0.8, 0.0),
        light = p(3.0, 5.0, 4.0),
        floor = p(0.0, 0.0, 0.0),
        ball = p(-1.0, 0.7, 0.5),
        r = 0.7 * scale,
        a = 0.4 * scale,
        ymin = -0.9 * scale,
        ymax = 0.9 * scale,
        hyp = p(1.0, 0.9, 0.0),
        k = 0.2 / scale,
    );
    load(&text)
}

fn fraction_differing(a: &[u8], b: &[u8]) -> f64 {
    let differing = a
        .chunks(3)
        .zip(b.chunks(3))
        .filter(|(x, y)| x.iter().zip(y.iter()).any(|(p, q)| p.abs_diff(*q) > 1))
        .count();
    differing as f64 / (a.len() / 3) as f64
}

/// Case 2: the same image at any scale and far from the origin.
#[test]
fn scaled_and_translated_scenes_render_the_same_image() {
    let (reference, _) = render_with_threads(&scaled_scene(1.0, 0.0), 2);
    let reference = reference.to_srgb8();
    for (scale, shift) in [(1e-6, 0.0), (1e-4, 0.0), (1e4, 0.0), (1e6, 0.0), (1.0, 1e6)] {
        let (image, stats) = render_with_threads(&scaled_scene(scale, shift), 2);
        assert_eq!(stats.counts.non_finite_samples, 0);
        let fraction = fraction_differing(&reference, &image.to_srgb8());
        assert!(
            fraction < 1e-4,
            "scale {scale}, shift {shift}: {fraction} of pixels differ"
        );
    }
}

/// Case 3: rays tangent to a sphere, to the hyperboloid's waist, and grazing
/// a plane. No NaN, `intersect` and `occluded` agree, and hit/miss flips
/// once as the ray crosses the tangent.
#[test]
fn tangent_and_grazing_rays_are_consistent_and_monotone() {
    let sphere = load("(objects: [Sphere(radius: 1)])");
    let waist = load("(objects: [Hyperboloid(waist_radius: 0.5, caps: false)])");
    for (scene, tangent) in [(&sphere, 1.0), (&waist, 0.5)] {
        let mut previous_hit = true;
        let mut flips = 0;
        for step in -200..=200 {
            let offset = tangent + f64::from(step) * 1e-9;
            let ray = Ray::new(DVec3::new(offset, 0.0, -5.0), DVec3::Z);
            let hit = scene.world.intersect(&ray);
            if let Some(hit) = &hit {
                assert!(hit.point.position.is_finite() && hit.point.normal.is_finite());
            }
            assert_eq!(hit.is_some(), scene.world.occluded(&ray), "offset {offset}");
            if hit.is_some() != previous_hit {
                flips += 1;
                previous_hit = hit.is_some();
            }
        }
        assert_eq!(flips, 1, "hit/miss must change exactly once across the tangent");
    }
    let plane = load("(objects: [Plane()])");
    for angle in [1e-6f64, -1e-6, 1e-9] {
        let ray = Ray::new(
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(angle.cos(), -angle.sin(), 0.0),
        );
        let hit = plane.world.intersect(&ray);
        assert_eq!(hit.is_some(), angle > 0.0);
        assert_eq!(hit.is_some(), plane.world.occluded(&ray));
        if let Some(hit) = hit {
            assert!(hit.point.position.is_finite());
            assert!(hit.point.position.y.abs() <= hit.point.error_bound);
        }
    }
}

/// F(p) = x^2 + z^2 - s^2 y^2 - a^2 along a ray, by bisection: an oracle
/// for the hyperboloid's root that does not use the quadratic formula.
fn bisect_root(origin: DVec3, direction: DVec3, a: f64, s: f64, mut low: f64, mut high: f64) -> f64 {
    let f = |t: f64| {
        let p = origin + direction * t;
        p.x * p.x + p.z * p.z - s * s * p.y * p.y - a * a
    };
    let sign_low = f(low).signum();
    for _ in 0..200 {
        let middle = 0.5 * (low + high);
        if f(middle).signum() == sign_low {
            low = middle;
        } else {
            high = middle;
        }
    }
    0.5 * (low + high)
}

/// Case 4: rays parallel to the hyperboloid's asymptotic cone (leading
/// coefficient exactly 0 and nearly 0) and along a ruling line.
#[test]
fn hyperboloid_asymptote_and_ruling_rays_are_accurate_and_finite() {
    let scene =
        load("(objects: [Hyperboloid(waist_radius: 0.5, slope: 1, y_min: -100, y_max: 100, caps: false)])");
    for tilt in [0.0, 1e-12, 1e-9, 1e-6] {
        // Direction (1, 1 + tilt, 0): a = dx^2 - s^2 dy^2 = O(tilt).
        let direction = DVec3::new(1.0, 1.0 + tilt, 0.0).normalize();
        let origin = DVec3::new(-3.0, 0.0, 0.0);
        let hit = scene
            .world
            .intersect(&Ray::new(origin, direction))
            .expect("crosses the surface");
        assert!(hit.point.position.is_finite());
        let oracle = bisect_root(origin, direction, 0.5, 1.0, 0.0, hit.distance * 2.0);
        let relative = (hit.distance - oracle).abs() / oracle;
        assert!(
            relative < 1e-5,
            "tilt {tilt}: t {} vs oracle {oracle}",
            hit.distance
        );
    }
    // On the ruling line (a, 0, 0) + u (0, 1, 1)/sqrt2 every coefficient vanishes.
    let ruling = Ray::new(DVec3::new(0.5, 0.0, 0.0), DVec3::new(0.0, 1.0, 1.0).normalize());
    let hit = scene.world.intersect(&ruling);
    assert!(hit.is_none_or(|h| h.point.position.is_finite() && h.distance.is_finite()));
    assert_eq!(hit.is_some(), scene.world.occluded(&ruling));
}

/// Case 5: a unit sphere 1e4 and 1e5 away. The closest approach of a ray
/// from the origin aimed at `center + rho * side` is exactly
/// `rho |c| / sqrt(|c|^2 + rho^2)`, an oracle without cancellation.
#[test]
fn far_small_sphere_hit_or_miss_matches_the_exact_oracle() {
    for distance in [1e4, 1e5] {
        let center = DVec3::new(0.3, -0.2, 1.0).normalize() * distance;
        let scene = load(&format!(
            "(objects: [Sphere(center: ({}, {}, {}), radius: 1)])",
            center.x, center.y, center.z
        ));
        let side = center.cross(DVec3::Y).normalize();
        let mut checked = 0;
        for i in 0..4000 {
            let rho = 2.0 * f64::from(i) / 4000.0;
            let closest = rho * distance / (distance * distance + rho * rho).sqrt();
            if (closest - 1.0).abs() < 1e-3 {
                continue;
            }
            let direction = (center + side * rho).normalize();
            let hit = scene.world.intersect(&Ray::new(DVec3::ZERO, direction)).is_some();
            assert_eq!(hit, closest < 1.0, "distance {distance}, rho {rho}");
            checked += 1;
        }
        assert!(checked > 3900);
    }
}

/// Fresnel reflectance for unpolarised light written with angles, as an
/// independent oracle: Snell by asin, then the textbook ratios.
fn fresnel_oracle(theta_incident: f64, n_from: f64, n_to: f64) -> f64 {
    let theta_t = (n_from / n_to * theta_incident.sin()).asin();
    let rs = ((n_from * theta_incident.cos() - n_to * theta_t.cos())
        / (n_from * theta_incident.cos() + n_to * theta_t.cos()))
    .powi(2);
    let rp = ((n_from * theta_t.cos() - n_to * theta_incident.cos())
        / (n_from * theta_t.cos() + n_to * theta_incident.cos()))
    .powi(2);
    0.5 * (rs + rp)
}

/// Case 6: at the critical angle +- 1e-6 and 1e-4 rad, inside the medium.
#[test]
fn total_internal_reflection_switches_cleanly_at_the_critical_angle() {
    for (index, critical_degrees) in [(1.33f64, 48.75f64), (1.6, 38.68), (2.24, 26.51)] {
        let critical = (1.0 / index).asin();
        assert!((critical.to_degrees() - critical_degrees).abs() < 0.01);
        for delta in [1e-6, 1e-4] {
            let beyond = fresnel_dielectric((critical + delta).cos(), index);
            assert_eq!(beyond, 1.0, "IOR {index}: TIR beyond the critical angle");
            assert!(refracted_cosine((critical + delta).cos(), index).is_none());
            let below = critical - delta;
            let reflectance = fresnel_dielectric(below.cos(), index);
            assert!(reflectance.is_finite() && reflectance <= 1.0);
            let exact = fresnel_oracle(below, index, 1.0);
            assert!(
                (reflectance - exact).abs() < 1e-3,
                "IOR {index}, -{delta}: {reflectance} vs {exact}"
            );
            assert!(refracted_cosine(below.cos(), index).is_some_and(f64::is_finite));
        }
    }
}

/// Case 7: index-1 objects over a textured background change no pixel.
#[test]
fn index_one_objects_over_a_texture_are_invisible() {
    let backdrop = r#"
        camera: (width: 64, height: 48),
        render: (mode: [FullPhong, Reflection, Refraction], ambient: (1, 1, 1)),
        materials: {
            "air": (refractive_index: 1, diffuse: (0, 0, 0), ambient: (0, 0, 0), specular: (0, 0, 0)),
            "board": (diffuse: (0, 0, 0), ambient: (1, 1, 1), texture: Checker(colors: ((0.9, 0.2, 0.1), (0.1, 0.2, 0.9)), scale: 3)),
        },
    "#;
    let wall = r#"Rectangle(center: (0, 0, -3), edge_u: (8, 0, 0), edge_v: (0, 6, 0), material: "board")"#;
    let without = load(&format!("({backdrop} objects: [{wall}])"));
    let with = load(&format!(
        "({backdrop} objects: [{wall}, Sphere(radius: 1, material: \"air\"), Hyperboloid(material: \"air\", transform: (translate: (1.5, 0, 0)))])"
    ));
    let (a, _) = render_with_threads(&without, 1);
    let (b, stats) = render_with_threads(&with, 1);
    assert!(stats.counts.refraction > 0);
    let fraction = fraction_differing(&a.to_srgb8(), &b.to_srgb8());
    assert!(fraction < 1e-4, "{fraction}");
}

/// Case 8: 400 bounces between two perfect mirrors keep unit directions
/// and bounded energy.
#[test]
fn four_hundred_bounces_keep_unit_directions_and_bounded_energy() {
    let scene = load(
        "(objects: [Plane(point: (0, 0, -1), normal: (0, 0, 1), material: \"mirror\"), Plane(point: (0, 0, 1), normal: (0, 0, -1), material: \"mirror\")])",
    );
    let mut ray = Ray::new(DVec3::ZERO, DVec3::new(0.3, 0.1, -1.0).normalize());
    for bounce in 0..400 {
        let hit = scene
            .world
            .intersect(&ray)
            .unwrap_or_else(|| panic!("bounce {bounce} escaped"));
        let normal = if hit.point.normal.dot(ray.direction) < 0.0 {
            hit.point.normal
        } else {
            -hit.point.normal
        };
        let direction = rtx::shading::fresnel::reflect(ray.direction, normal);
        assert!((direction.length() - 1.0).abs() < 1e-6, "bounce {bounce}");
        ray = hit.point.spawn_ray(direction);
    }
    // Energy: mirrors of reflectivity 0.5 over an ambient-lit floor; the
    // pixel can be at most the geometric series of the local terms.
    let lossy = load(
        r#"(camera: (eye: (0, 0.5, 0), look_at: (0, 0.5, -1), width: 8, height: 8, fov: 10),
            render: (mode: [Reflection], reflection_depth: 400, ambient: (1, 1, 1), background: (1, 1, 1)),
            materials: {"half": (diffuse: (0, 0, 0), ambient: (0.2, 0.2, 0.2), reflectivity: 0.5, perfect_mirror: true)},
            objects: [Plane(point: (0, 0, -1), normal: (0, 0, 1), material: "half"),
                      Plane(point: (0, 0, 1), normal: (0, 0, -1), material: "half")])"#,
    );
    let (image, _) = render_with_threads(&lossy, 1);
    let bound = 0.2 / (1.0 - 0.5) + 0.5f64.powi(400);
    assert!(
        image.pixels.iter().all(|p| p.max_element() <= bound + 1e-12),
        "{:?}",
        image.pixels[0]
    );
    // The series sums to 0.4; the tracer drops branches once their weight
    // 0.5^k falls below MIN_RAY_WEIGHT (k = 12), losing 0.2 * 2 * 0.5^12.
    let dropped_tail = 0.2 * 2.0 * 0.5f64.powi(12);
    assert!(
        (image.pixels[0].x - 0.4).abs() <= dropped_tail + 1e-12,
        "{}",
        image.pixels[0].x
    );
}

/// Case 9: a light exactly on a surface, and a shading point at a light.
#[test]
fn light_on_a_surface_and_at_a_shading_point_give_finite_pixels() {
    for light in ["(0, 0, 0)", "(0, 1, 0)", "(0.6, 0.8, 0)"] {
        let scene = load(&format!(
            "(camera: (eye: (0, 3, 4), look_at: (0, 0, 0), width: 48, height: 36),
              render: (mode: [FullPhong, Shadow, SoftShadowHigh]),
              lights: [Point(position: {light}, radius: 0.2)],
              objects: [Plane(), Sphere(center: (0, 0, 0), radius: 1)])"
        ));
        let (image, stats) = render_with_threads(&scene, 2);
        assert_eq!(stats.counts.non_finite_samples, 0, "light at {light}");
        assert!(image.pixels.iter().all(|p| p.is_finite()));
    }
}

/// Case 10: radius 0 and 1e-9 soft shadows equal the hard shadow.
#[test]
fn tiny_light_soft_shadows_equal_hard_shadows() {
    let overrides = SceneOverrides {
        width: Some(64),
        height: Some(48),
        ..SceneOverrides::default()
    };
    let mut scene = load_scene_file(&scenes_dir().join("shadow_hard.ron"), &overrides).expect("loads");
    let (hard, _) = render_with_threads(&scene, 2);
    let hard = hard.to_srgb8();
    for radius in [0.0, 1e-9] {
        scene.world.lights[0].radius = radius;
        for rays in [10, 50, 500] {
            scene.settings.sampling.soft_shadow_rays = Some(rays);
            let (soft, _) = render_with_threads(&scene, 2);
            assert_eq!(soft.to_srgb8(), hard, "radius {radius}, {rays} rays");
        }
    }
}

/// Case 12: no committed scene produces a non-finite sample.
#[test]
fn no_committed_scene_produces_a_non_finite_sample() {
    let overrides = SceneOverrides {
        width: Some(48),
        height: Some(36),
        samples_per_pixel: Some(1),
        ..SceneOverrides::default()
    };
    let mut scenes = 0;
    for entry in std::fs::read_dir(scenes_dir()).expect("scenes/") {
        let path = entry.expect("entry").path();
        if path.extension().is_some_and(|e| e == "ron") {
            let scene = load_scene_file(&path, &overrides).expect("loads");
            let (image, stats) = render_with_threads(&scene, 2);
            assert_eq!(stats.counts.non_finite_samples, 0, "{}", path.display());
            assert!(image.pixels.iter().all(|p| p.is_finite()));
            scenes += 1;
        }
    }
    assert!(scenes >= 21);
}
