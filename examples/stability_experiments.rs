//! Measures what naive choices do on the stiff cases of
//! `tests/numerical_stability.rs`, for the figures in `docs/stability.md`:
//! `cargo run --release --example stability_experiments` (tables), or with a
//! folder argument to write the naive/rtx image pair there.
//!
//! The "naive" variants are written out here on purpose (schoolbook
//! discriminant, no refinement, a fixed `1e-3` epsilon or none, `f32`); the
//! "rtx" rows call the library itself.

use std::time::Instant;

use glam::{DVec3, Vec3};
use rtx::geometry::ray::Ray;
use rtx::scene::{SceneOverrides, load_scene_text};

/// R2 sequence on the sphere, as in the tests.
fn direction(i: u32) -> DVec3 {
    let g = 1.324_717_957_244_746f64;
    let (u, v) = (
        (0.5 + f64::from(i) / g).fract(),
        (0.5 + f64::from(i) / (g * g)).fract(),
    );
    let z = 1.0 - 2.0 * u;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = std::f64::consts::TAU * v;
    DVec3::new(r * phi.cos(), r * phi.sin(), z)
}

macro_rules! naive_sphere {
    ($name:ident, $float:ty, $vec:ty) => {
        /// Schoolbook `b^2 - 4ac`, smallest root above `t_min`.
        fn $name(
            origin: $vec,
            direction: $vec,
            center: $vec,
            radius: $float,
            t_min: $float,
        ) -> Option<$float> {
            let oc = origin - center;
            let a = direction.dot(direction);
            let b = 2.0 * oc.dot(direction);
            let c = oc.dot(oc) - radius * radius;
            let discriminant = b * b - 4.0 * a * c;
            if discriminant < 0.0 {
                return None;
            }
            let root = discriminant.sqrt();
            let t0 = (-b - root) / (2.0 * a);
            let t1 = (-b + root) / (2.0 * a);
            if t0 > t_min {
                Some(t0)
            } else if t1 > t_min {
                Some(t1)
            } else {
                None
            }
        }
    };
}
naive_sphere!(naive_sphere_f32, f32, Vec3);
naive_sphere!(naive_sphere_f64, f64, DVec3);

fn to_f32(v: DVec3) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

/// Self-shadow acne and light leaks on a sphere at `scale`, for a naive
/// variant: returns (acne fraction, leak fraction), or `None` when no camera
/// ray hits the sphere at all (every hit closer than the epsilon).
fn naive_shadow_rates(scale: f64, use_f32: bool, epsilon: f64) -> Option<(f64, f64)> {
    // The variant's sphere test, in f32 or f64, as one function.
    let naive_hit = |origin: DVec3, direction: DVec3, center: DVec3, radius: f64| -> Option<f64> {
        if use_f32 {
            naive_sphere_f32(
                to_f32(origin),
                to_f32(direction),
                to_f32(center),
                radius as f32,
                epsilon as f32,
            )
            .map(f64::from)
        } else {
            naive_sphere_f64(origin, direction, center, radius, epsilon)
        }
    };
    let center = DVec3::splat(0.3 * scale);
    let (mut acne, mut leaks, mut tested) = (0u32, 0u32, 0u32);
    for i in 0..20_000 {
        let from = center + direction(i) * (8.0 * scale);
        let towards_center = (center - from).normalize();
        let hit = naive_hit(from, towards_center, center, scale);
        let Some(t) = hit else { continue };
        let point = from + towards_center * t;
        let normal = (point - center).normalize();
        let light_direction = (normal + direction(i + 7919) * 0.9).normalize();
        if normal.dot(light_direction) <= 0.0 {
            continue;
        }
        tested += 1;
        // Acne: the sphere blocks its own shadow ray right at the start.
        let again = naive_hit(point, light_direction, center, scale);
        if again.is_some_and(|t| t < 1e-6 * scale)
            || (epsilon == 0.0 && again.is_some_and(|t| t < 1e-3 * scale))
        {
            acne += 1;
        }
        // Leak: a small blocker 5e-4 * scale along the shadow ray is missed.
        let blocker = point + light_direction * (5e-4 * scale);
        let blocked = naive_hit(point, light_direction, blocker, 2e-4 * scale).is_some();
        if !blocked {
            leaks += 1;
        }
    }
    (tested > 0).then(|| {
        (
            f64::from(acne) / f64::from(tested),
            f64::from(leaks) / f64::from(tested),
        )
    })
}

/// The same two rates for rtx itself.
fn rtx_shadow_rates(scale: f64) -> (f64, f64) {
    let center = DVec3::splat(0.3 * scale);
    let (mut acne, mut leaks, mut tested) = (0u32, 0u32, 0u32);
    let sphere = |c: DVec3, r: f64| {
        load_scene_text(
            &format!(
                "(objects: [Sphere(center: ({}, {}, {}), radius: {r})])",
                c.x, c.y, c.z
            ),
            "experiment.ron",
            &SceneOverrides::default(),
        )
        .expect("valid")
    };
    let scene = sphere(center, scale);
    for i in 0..20_000 {
        let from = center + direction(i) * (8.0 * scale);
        let Some(hit) = scene
            .world
            .intersect(&Ray::new(from, (center - from).normalize()))
        else {
            continue;
        };
        let normal = hit.point.normal;
        let light_direction = (normal + direction(i + 7919) * 0.9).normalize();
        if normal.dot(light_direction) <= 0.0 {
            continue;
        }
        tested += 1;
        let shadow_ray = hit
            .point
            .spawn_ray_towards(hit.point.position + light_direction * (20.0 * scale));
        if scene
            .world
            .intersect(&shadow_ray)
            .is_some_and(|b| b.distance < 1e-6 * scale)
        {
            acne += 1;
        }
        let blocker = sphere(
            hit.point.position + light_direction * (5e-4 * scale),
            2e-4 * scale,
        );
        if !blocker.world.occluded(&shadow_ray) {
            leaks += 1;
        }
    }
    (
        f64::from(acne) / f64::from(tested),
        f64::from(leaks) / f64::from(tested),
    )
}

/// Fraction of rays whose hit/miss on a unit sphere at `distance` disagrees
/// with the exact closest-approach oracle (rays within 1e-3 r of tangency
/// excluded).
fn far_sphere_disagreement(distance: f64, variant: &str) -> f64 {
    let center = DVec3::new(0.3, -0.2, 1.0).normalize() * distance;
    let side = center.cross(DVec3::Y).normalize();
    let scene = load_scene_text(
        &format!(
            "(objects: [Sphere(center: ({}, {}, {}), radius: 1)])",
            center.x, center.y, center.z
        ),
        "experiment.ron",
        &SceneOverrides::default(),
    )
    .expect("valid");
    let (mut wrong, mut checked) = (0u32, 0u32);
    for i in 0..4000 {
        let rho = 2.0 * f64::from(i) / 4000.0;
        let closest = rho * distance / (distance * distance + rho * rho).sqrt();
        if (closest - 1.0).abs() < 1e-3 {
            continue;
        }
        let d = (center + side * rho).normalize();
        let hit = match variant {
            "f32 naive" => naive_sphere_f32(Vec3::ZERO, to_f32(d), to_f32(center), 1.0, 0.0).is_some(),
            "f64 naive" => naive_sphere_f64(DVec3::ZERO, d, center, 1.0, 0.0).is_some(),
            _ => scene.world.intersect(&Ray::new(DVec3::ZERO, d)).is_some(),
        };
        checked += 1;
        if hit != (closest < 1.0) {
            wrong += 1;
        }
    }
    f64::from(wrong) / f64::from(checked)
}

/// Relative error of the naive quadratic's near root on the hyperboloid
/// x^2 + z^2 - y^2 = 0.25 for rays tilted `tilt` off the asymptote.
fn naive_hyperboloid_error(tilt: f64) -> f64 {
    let d = DVec3::new(1.0, 1.0 + tilt, 0.0).normalize();
    let o = DVec3::new(-3.0, 0.0, 0.0);
    let a = d.x * d.x + d.z * d.z - d.y * d.y;
    let b = 2.0 * (o.x * d.x + o.z * d.z - o.y * d.y);
    let c = o.x * o.x + o.z * o.z - o.y * o.y - 0.25;
    let root = (b * b - 4.0 * a * c).sqrt();
    let candidates = [(-b - root) / (2.0 * a), (-b + root) / (2.0 * a)];
    let naive = candidates
        .into_iter()
        .filter(|t| *t > 0.0 && t.is_finite())
        .fold(f64::INFINITY, f64::min);
    // Oracle: x = -3 + t d.x, y = t d.y, so the root solves a linear-ish
    // equation; bisect F along the ray.
    let f = |t: f64| {
        let p = o + d * t;
        p.x * p.x + p.z * p.z - p.y * p.y - 0.25
    };
    let (mut low, mut high) = (0.0, 1e7);
    for _ in 0..300 {
        let middle = 0.5 * (low + high);
        if f(middle).signum() == f(low).signum() {
            low = middle;
        } else {
            high = middle;
        }
    }
    let oracle = 0.5 * (low + high);
    if naive.is_finite() {
        (naive - oracle).abs() / oracle
    } else {
        f64::INFINITY
    }
}

/// Sphere-intersection throughput (millions of ray-sphere tests per second,
/// one thread) for the naive f32 kernel, the naive f64 kernel and rtx's.
fn throughput() -> [(String, f64); 3] {
    let centers: Vec<DVec3> = (0..16).map(|i| direction(i + 100) * 10.0).collect();
    let rays: Vec<DVec3> = (0..200_000).map(direction).collect();
    let mut results = Vec::new();
    for variant in ["f32 naive", "f64 naive", "rtx f64 precise"] {
        let spheres: Vec<rtx::geometry::shapes::Sphere> = centers
            .iter()
            .map(|c| rtx::geometry::shapes::Sphere {
                center: *c,
                radius: 1.0,
            })
            .collect();
        let centers32: Vec<Vec3> = centers.iter().map(|c| to_f32(*c)).collect();
        let rays32: Vec<Vec3> = rays.iter().map(|d| to_f32(*d)).collect();
        let started = Instant::now();
        let mut hits = 0u64;
        for _ in 0..5 {
            match variant {
                "f32 naive" => {
                    for d in &rays32 {
                        for c in &centers32 {
                            hits += u64::from(naive_sphere_f32(Vec3::ZERO, *d, *c, 1.0, 0.0).is_some());
                        }
                    }
                }
                "f64 naive" => {
                    for d in &rays {
                        for c in &centers {
                            hits += u64::from(naive_sphere_f64(DVec3::ZERO, *d, *c, 1.0, 0.0).is_some());
                        }
                    }
                }
                _ => {
                    for d in &rays {
                        let ray = Ray::new(DVec3::ZERO, *d);
                        for sphere in &spheres {
                            hits += u64::from(sphere.nearest_hit_distance(&ray).is_some());
                        }
                    }
                }
            }
        }
        let seconds = started.elapsed().as_secs_f64();
        let tests = (rays.len() * centers.len() * 5) as f64;
        std::hint::black_box(hits);
        results.push((variant.to_string(), tests / seconds / 1e6));
    }
    [results[0].clone(), results[1].clone(), results[2].clone()]
}

/// The scene of the image pair: a sphere on a floor under one light.
const PAIR_SCENE: &str = r#"(
    camera: (eye: (0, 1.2, 4), look_at: (0, 0.6, 0), fov: 40, width: 320, height: 240),
    render: (mode: [Shadow], ambient: (0.05, 0.05, 0.05)),
    materials: {"matte": (diffuse: (0.8, 0.8, 0.8), specular: (0, 0, 0))},
    lights: [Point(position: (2, 4, 3))],
    objects: [Plane(material: "matte"), Sphere(center: (0, 0.7, 0), radius: 0.7, material: "matte")],
)"#;

/// Renders `PAIR_SCENE` the naive way: f32, schoolbook sphere, shadow rays
/// from the raw hit point with no offset. Returns 8-bit sRGB.
fn naive_render(scene: &rtx::scene::LoadedScene) -> Vec<u8> {
    let (width, height) = (scene.settings.camera.width, scene.settings.camera.height);
    let light = to_f32(scene.world.lights[0].position);
    let center = Vec3::new(0.0, 0.7, 0.0);
    let nearest = |origin: Vec3, direction: Vec3| -> Option<(f32, Vec3)> {
        let sphere = naive_sphere_f32(origin, direction, center, 0.7, 0.0);
        let plane = (direction.y != 0.0)
            .then(|| -origin.y / direction.y)
            .filter(|t| *t > 0.0);
        match (sphere, plane) {
            (Some(s), Some(p)) if p < s => Some((p, Vec3::Y)),
            (Some(s), _) => Some((s, (origin + direction * s - center).normalize())),
            (None, Some(p)) => Some((p, Vec3::Y)),
            (None, None) => None,
        }
    };
    let mut rgb = Vec::with_capacity((width * height * 3) as usize);
    for y in 0..height {
        for x in 0..width {
            let ray = scene
                .settings
                .camera
                .primary_ray(f64::from(x) + 0.5, f64::from(y) + 0.5);
            let (origin, direction) = (to_f32(ray.origin), to_f32(ray.direction));
            let value = match nearest(origin, direction) {
                None => 0.0,
                Some((t, normal)) => {
                    let point = origin + direction * t;
                    let to_light = light - point;
                    let distance = to_light.length();
                    let l = to_light / distance;
                    let lit = match nearest(point, l) {
                        Some((blocker, _)) => blocker >= distance,
                        None => true,
                    };
                    0.05 * 0.8 + if lit { 0.8 * normal.dot(l).max(0.0) } else { 0.0 }
                }
            };
            let byte = rtx::color::encode_srgb8(f64::from(value));
            rgb.extend_from_slice(&[byte, byte, byte]);
        }
    }
    rgb
}

/// Writes the naive and the rtx image of `PAIR_SCENE` into `folder`.
fn write_image_pair(folder: &std::path::Path) {
    let scene = load_scene_text(PAIR_SCENE, "pair.ron", &SceneOverrides::default()).expect("valid");
    let naive = naive_render(&scene);
    let options = rtx::render::RenderOptions {
        threads: Some(1),
        ..Default::default()
    };
    let (framebuffer, _) =
        rtx::render::render(&scene.world, &scene.settings, &options, &|| {}).expect("render");
    for (name, rgb) in [
        ("stability_naive_f32.png", naive),
        ("stability_rtx.png", framebuffer.to_srgb8()),
    ] {
        let path = folder.join(name);
        rtx::output::write_image_atomically(
            &path,
            scene.settings.camera.width,
            scene.settings.camera.height,
            &rgb,
            None,
        )
        .expect("write");
        println!("wrote {}", path.display());
    }
}

fn main() {
    if let Some(folder) = std::env::args().nth(1) {
        write_image_pair(std::path::Path::new(&folder));
        return;
    }
    println!("## Self-shadowing (acne) and light leaks on a sphere, 20,000 shading points\n");
    println!(
        "| scale | variant | acne (self-hit < 1e-6 r) | leaks (blocker of radius 2e-4 r, 5e-4 r away, missed) |"
    );
    println!("|---|---|---|---|");
    for scale in [1e-6, 1.0, 1e6] {
        for (name, use_f32, epsilon) in [
            ("f32, no offset", true, 0.0),
            ("f32, fixed epsilon 1e-3", true, 1e-3),
            ("f64, no offset", false, 0.0),
            ("f64, fixed epsilon 1e-3", false, 1e-3),
        ] {
            match naive_shadow_rates(scale, use_f32, epsilon) {
                Some((acne, leaks)) => {
                    println!(
                        "| {scale:e} | {name} | {:.2}% | {:.2}% |",
                        acne * 100.0,
                        leaks * 100.0
                    )
                }
                None => println!(
                    "| {scale:e} | {name} | the sphere vanishes: every hit is closer than the epsilon | |"
                ),
            }
        }
        let (acne, leaks) = rtx_shadow_rates(scale);
        println!(
            "| {scale:e} | rtx (f64, scale-aware offset) | {:.2}% | {:.2}% |",
            acne * 100.0,
            leaks * 100.0
        );
    }
    println!("\n## Far unit sphere: hit/miss disagreeing with the exact oracle\n");
    println!("| distance | f32 naive | f64 naive | rtx |");
    println!("|---|---|---|---|");
    for distance in [1e4, 1e5, 1e7] {
        println!(
            "| {distance:e} | {:.2}% | {:.2}% | {:.2}% |",
            far_sphere_disagreement(distance, "f32 naive") * 100.0,
            far_sphere_disagreement(distance, "f64 naive") * 100.0,
            far_sphere_disagreement(distance, "rtx") * 100.0
        );
    }
    println!("\n## Hyperboloid ray near the asymptote: naive quadratic's relative error\n");
    println!("| tilt | naive (-b - sqrt) / 2a |");
    println!("|---|---|");
    for tilt in [0.0, 1e-12, 1e-9, 1e-6] {
        println!("| {tilt:e} | {:e} |", naive_hyperboloid_error(tilt));
    }
    println!("\n## Ray-sphere tests per second, one thread (16 spheres, 200,000 rays x 5)\n");
    println!("| kernel | million tests/s |");
    println!("|---|---|");
    for (name, rate) in throughput() {
        println!("| {name} | {rate:.1} |");
    }
}
