//! The BVH must answer every ray query exactly as the linear scan does:
//! the same nearest hit (primitive, part, distance, point) and the same
//! any-hit verdict, so that images are bit-identical with either.

mod common;

use glam::DVec3;
use proptest::prelude::*;
use rtx::accel::AcceleratorChoice;
use rtx::geometry::ray::Ray;
use rtx::render::{RenderOptions, render};
use rtx::scene::{LoadedScene, SceneOverrides, load_scene_file, load_scene_text};

fn with_accelerator(text: &str, accelerator: AcceleratorChoice) -> LoadedScene {
    let overrides = SceneOverrides {
        accelerator,
        ..SceneOverrides::default()
    };
    load_scene_text(text, "random.ron", &overrides).unwrap_or_else(|error| panic!("{error}\n{text}"))
}

#[test]
fn bvh_and_linear_scan_render_every_gallery_scene_identically() {
    let list = std::fs::read_to_string(common::scenes_dir().join("gallery.txt")).expect("gallery list");
    let names: Vec<&str> = list
        .lines()
        .map(|line| line.split('#').next().unwrap_or("").trim())
        .filter_map(|line| line.split_whitespace().next())
        .collect();
    assert!(names.len() > 10);
    for name in names {
        let render_with = |accelerator| {
            let overrides = SceneOverrides {
                width: Some(64),
                height: Some(48),
                samples_per_pixel: Some(1),
                accelerator,
                ..SceneOverrides::default()
            };
            let path = common::scenes_dir().join(format!("{name}.ron"));
            let loaded = load_scene_file(&path, &overrides).expect("gallery scene loads");
            let options = RenderOptions {
                threads: Some(2),
                ..RenderOptions::default()
            };
            let (image, stats) = render(&loaded.world, &loaded.settings, &options, &|| {}).expect("render");
            (image, stats.accelerator.name)
        };
        let (linear, linear_name) = render_with(AcceleratorChoice::Linear);
        let (bvh, bvh_name) = render_with(AcceleratorChoice::Bvh);
        let (wide, wide_name) = render_with(AcceleratorChoice::Wide);
        assert_eq!((linear_name, bvh_name, wide_name), ("linear", "bvh", "wide"));
        assert!(linear.pixels == bvh.pixels, "{name}: the BVH changed the image");
        assert!(
            linear.pixels == wide.pixels,
            "{name}: the wide BVH changed the image"
        );
    }
}

/// A small deterministic generator for the random scenes (SplitMix64).
struct Generator(u64);

impl Generator {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [low, high).
    fn range(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }

    fn point(&mut self, extent: f64) -> DVec3 {
        DVec3::new(
            self.range(-extent, extent),
            self.range(-extent, extent),
            self.range(-extent, extent),
        )
    }

    fn direction(&mut self) -> DVec3 {
        loop {
            let d = self.point(1.0);
            if d.length_squared() > 1e-6 && d.length_squared() <= 1.0 {
                return d.normalize();
            }
        }
    }
}

fn triple(v: DVec3) -> String {
    format!("({:?}, {:?}, {:?})", v.x, v.y, v.z)
}

/// A random scene of `count` objects: spheres, flat discs and rectangles
/// (axis-aligned ones have flat boxes), capped and open hyperboloids, some
/// transformed, sometimes with a plane; and the centres of the flat shapes,
/// for rays along their planes.
fn random_scene(generator: &mut Generator, count: usize, scale: f64) -> (String, Vec<(DVec3, DVec3)>) {
    let mut objects = Vec::new();
    let mut flat = Vec::new();
    if generator.next().is_multiple_of(3) {
        objects.push(format!(
            "Plane(point: {}, normal: (0, 1, 0))",
            triple(DVec3::new(0.0, -4.0 * scale, 0.0))
        ));
    }
    for _ in 0..count {
        let center = generator.point(4.0 * scale);
        let size = generator.range(0.05, 1.0) * scale;
        let transform = if generator.next().is_multiple_of(3) {
            format!(
                ", transform: (scale: {:?}, rotate: {}, translate: {})",
                generator.range(0.5, 2.0),
                triple(generator.point(180.0)),
                triple(generator.point(scale))
            )
        } else {
            String::new()
        };
        let object = match generator.next() % 5 {
            0 | 1 => format!("Sphere(center: {}, radius: {size:?}{transform})", triple(center)),
            2 => {
                // Axis-aligned normal: a box flat in one axis.
                let normal = [DVec3::X, DVec3::Y, DVec3::Z][(generator.next() % 3) as usize];
                flat.push((center, normal));
                format!(
                    "Disc(center: {}, normal: {}, radius: {size:?}{transform})",
                    triple(center),
                    triple(normal)
                )
            }
            3 => {
                flat.push((center, DVec3::Z));
                format!(
                    "Rectangle(center: {}, edge_u: {}, edge_v: {}{transform})",
                    triple(center),
                    triple(DVec3::new(size, 0.0, 0.0)),
                    triple(DVec3::new(0.0, size * 0.5, 0.0))
                )
            }
            _ => format!(
                "Hyperboloid(waist_radius: {size:?}, slope: {:?}, y_min: {:?}, y_max: {:?}, caps: {}, transform: (translate: {}))",
                generator.range(0.0, 1.5),
                -size,
                size,
                generator.next().is_multiple_of(2),
                triple(center)
            ),
        };
        objects.push(object);
    }
    (format!("(objects: [{}])", objects.join(", ")), flat)
}

/// Random rays: from outside, from inside boxes (object centres), along the
/// planes of flat shapes (grazing, and lying in box faces), and with a
/// random far limit.
fn random_rays(generator: &mut Generator, flat: &[(DVec3, DVec3)], scale: f64) -> Vec<Ray> {
    let mut rays = Vec::new();
    for _ in 0..48 {
        let origin = generator.point(8.0 * scale);
        rays.push(Ray::new(origin, generator.direction()));
        let inside = generator.point(4.0 * scale);
        let mut limited = Ray::new(inside, generator.direction());
        limited.t_max = generator.range(0.0, 6.0) * scale;
        rays.push(limited);
    }
    for &(center, normal) in flat {
        // In the shape's plane: lies in a face of its flat box.
        let along = if normal == DVec3::Y { DVec3::X } else { DVec3::Y };
        rays.push(Ray::new(center - along * (3.0 * scale), along));
        // Grazing: a hair off the plane's direction.
        let grazing = (along + normal * 1e-7).normalize();
        rays.push(Ray::new(
            center - grazing * (3.0 * scale) + normal * (1e-7 * scale),
            grazing,
        ));
        // Straight through the centre.
        rays.push(Ray::new(center + normal * (2.0 * scale), -normal));
    }
    rays
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn bvh_nearest_and_any_hit_equal_the_linear_scan(seed in any::<u64>(), count in 1usize..120, scale_exponent in -6i32..=6) {
        let scale = 10f64.powi(scale_exponent);
        let mut generator = Generator(seed);
        let (text, flat) = random_scene(&mut generator, count, scale);
        let linear = with_accelerator(&text, AcceleratorChoice::Linear);
        let bvh = with_accelerator(&text, AcceleratorChoice::Bvh);
        let wide = with_accelerator(&text, AcceleratorChoice::Wide);
        // The BVH reorders primitives, so hits are compared by the element
        // (the object in the file) they belong to.
        let key = |scene: &LoadedScene, hit: Option<rtx::accel::SurfaceHit>| {
            hit.map(|h| (scene.world.primitives[h.primitive].element, h.part, h.distance, h.point, h.object_position))
        };
        for ray in random_rays(&mut generator, &flat, scale) {
            let expected = key(&linear, linear.world.intersect(&ray));
            let got = key(&bvh, bvh.world.intersect(&ray));
            prop_assert_eq!(got, expected, "nearest hit of {:?} in {}", ray, text);
            prop_assert_eq!(bvh.world.occluded(&ray), linear.world.occluded(&ray), "any hit of {:?} in {}", ray, text);
            let wide_hit = key(&wide, wide.world.intersect(&ray));
            prop_assert_eq!(wide_hit, expected, "wide nearest hit of {:?} in {}", ray, text);
            prop_assert_eq!(wide.world.occluded(&ray), linear.world.occluded(&ray), "wide any hit of {:?} in {}", ray, text);
        }
    }
}

#[test]
fn soft_shadow_blocker_hint_does_not_change_the_answer() {
    // The hint only reorders the any-hit search: a stale hint that does not
    // block must not make a ray occluded, and one that blocks is found.
    let text = "(objects: [Sphere(center: (0, 0, 0), radius: 1), Sphere(center: (5, 0, 0), radius: 1), Sphere(center: (-5, 0, 0), radius: 1), Sphere(center: (0, 5, 0), radius: 1), Sphere(center: (0, -5, 0), radius: 1), Sphere(center: (0, 0, 5), radius: 1), Sphere(center: (0, 0, -5), radius: 1), Sphere(center: (5, 5, 5), radius: 1), Sphere(center: (-5, -5, -5), radius: 1), Sphere(center: (5, -5, 5), radius: 1)])";
    let scene = with_accelerator(text, AcceleratorChoice::Bvh);
    let mut hint = Some(1);
    let clear = Ray::new(DVec3::new(0.0, 10.0, 10.0), DVec3::Y);
    assert!(!scene.world.occluded_with_hint(&clear, &mut hint));
    let blocked = Ray::new(DVec3::new(0.0, 0.0, 10.0), -DVec3::Z);
    assert!(scene.world.occluded_with_hint(&blocked, &mut hint));
    assert!(hint.is_some());
    assert!(scene.world.occluded_with_hint(&blocked, &mut hint));
}

/// Spheres on a jittered grid, every tenth one a copy of its neighbour (equal
/// Morton codes, which an unstable sort could order by thread count).
fn many_spheres(count: usize) -> Vec<rtx::accel::Primitive> {
    use rtx::accel::{Primitive, PrimitiveShape};
    use rtx::geometry::shapes::{Shape, Sphere};
    let mut generator = Generator(7);
    let mut centers: Vec<DVec3> = Vec::with_capacity(count);
    for index in 0..count {
        let center = if index % 10 == 9 {
            centers[index - 1]
        } else {
            let cell = DVec3::new(
                (index % 100) as f64,
                ((index / 100) % 100) as f64,
                (index / 10_000) as f64,
            );
            cell + DVec3::new(
                generator.range(0.0, 1.0),
                generator.range(0.0, 1.0),
                generator.range(0.0, 1.0),
            ) * 0.5
        };
        centers.push(center);
    }
    centers
        .iter()
        .enumerate()
        .map(|(index, &center)| {
            let sphere = Shape::Sphere(Sphere { center, radius: 0.3 });
            Primitive::new(PrimitiveShape::Single(sphere), None, (0, 0), index as u32, true)
        })
        .collect()
}

#[test]
fn accelerators_build_the_same_tree_for_any_thread_count() {
    // Large enough that both builds run their parallel paths (rtx's BVH
    // splits above 16k primitives; obvhs's radix sort changes algorithm
    // above 260k items).
    let shared = rtx::accel::SharedGeometry::default();
    let primitives = many_spheres(300_000);
    let build = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a pool");
        pool.install(|| {
            let boxes: Vec<_> = primitives.iter().map(|p| p.world_bounds(&shared)).collect();
            let bvh = rtx::accel::bvh::Bvh::build(boxes.into_iter());
            let wide = rtx::accel::wide::WideBvh::build(&primitives, &shared).expect("a shallow tree");
            (bvh, wide)
        })
    };
    let one = build(1);
    for threads in [2, 3, 8] {
        let other = build(threads);
        assert!(
            one.0 == other.0,
            "rtx's BVH differs between 1 and {threads} threads"
        );
        assert!(
            one.1 == other.1,
            "the wide tree differs between 1 and {threads} threads"
        );
    }
}
