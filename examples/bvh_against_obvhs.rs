//! rtx's hand-written BVH against `obvhs` (PLOC build, 8-wide compressed
//! BVH with SIMD node tests), the crate issue #11 proposed, on the same
//! primitives and the same rays.
//!
//! `cargo run --release --example bvh_against_obvhs SCENE.ron...`
//! (for example the many_spheres_N files `examples/bench_scenes.rs` writes;
//! `bash benches/bvh_against_obvhs.sh` does both).
//!
//! For each scene: build time of each tree over the scene's bounded
//! primitives, then the nearest hit of every camera ray (one per pixel
//! centre) and of every shadow ray from those hits to the first light,
//! timed over the whole set on one thread (the fastest of 3 passes). Both
//! sides run rtx's exact `f64` primitive tests; `obvhs` traverses an `f32`
//! copy of each ray and `f32` boxes rounded outward, and its callback
//! returns the `f64` hit distance rounded up, so it culls no hit. Unbounded
//! primitives (planes) are tested after the tree on both sides. The
//! answers are checked to agree (same primitive, same distance) and
//! counted where they do not.

use std::time::{Duration, Instant};

use obvhs::aabb::Aabb;
use obvhs::cwbvh::builder::build_cwbvh;
use obvhs::ray::{Ray as Ray32, RayHit};
use obvhs::{Boundable, BvhBuildParams};
use rtx::accel::AcceleratorChoice;
use rtx::accel::wide::{to_f32 as rounded, vector};
use rtx::geometry::ray::Ray;
use rtx::scene::{SceneOverrides, load_scene_file};

/// `obvhs` uses its own `glam` version (rtx's is newer).
use obvhs_glam::Vec3A;

/// A box to hand to the `obvhs` builder.
struct BoundedPrimitive(Aabb);

impl Boundable for BoundedPrimitive {
    fn aabb(&self) -> Aabb {
        self.0
    }
}

fn fastest(mut pass: impl FnMut() -> u64) -> (Duration, u64) {
    let mut best = Duration::MAX;
    let mut answer = 0;
    for _ in 0..3 {
        let started = Instant::now();
        answer = pass();
        best = best.min(started.elapsed());
    }
    (best, answer)
}

fn main() {
    println!(
        "| scene | bounded primitives | rtx build s | obvhs build s | rays | rtx Mrays/s | obvhs Mrays/s | obvhs / rtx | disagreements |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for path in std::env::args().skip(1) {
        let overrides = SceneOverrides {
            accelerator: AcceleratorChoice::Bvh,
            ..SceneOverrides::default()
        };
        let loaded = load_scene_file(std::path::Path::new(&path), &overrides).unwrap_or_else(|error| {
            eprintln!("{path}: {error}");
            std::process::exit(2);
        });
        let world = &loaded.world;
        let settings = &loaded.settings;
        let shared = &world.shared;
        // The same bounded/unbounded split rtx makes.
        let mut bounded = Vec::new();
        let mut unbounded = Vec::new();
        for (index, primitive) in world.primitives.iter().enumerate() {
            match primitive.world_bounds(shared) {
                Some((min, max)) if min.is_finite() && max.is_finite() => {
                    bounded.push((index, Aabb::new(vector(min, false), vector(max, true))))
                }
                _ => unbounded.push(index),
            }
        }
        let started = Instant::now();
        let boxes: Vec<BoundedPrimitive> = bounded.iter().map(|(_, b)| BoundedPrimitive(*b)).collect();
        let tree = build_cwbvh(&boxes, BvhBuildParams::medium_build(), &mut Duration::default());
        let obvhs_build = started.elapsed().as_secs_f64();

        // Camera rays through pixel centres, then shadow rays to the first light.
        let (width, height) = (settings.camera.width, settings.camera.height);
        let mut rays: Vec<Ray> = Vec::with_capacity((width * height) as usize * 2);
        for y in 0..height {
            for x in 0..width {
                rays.push(
                    settings
                        .camera
                        .primary_ray(f64::from(x) + 0.5, f64::from(y) + 0.5),
                );
            }
        }
        if let Some(light) = world.lights.first() {
            let camera_rays = rays.len();
            for index in 0..camera_rays {
                if let Some(hit) = world.intersect(&rays[index]) {
                    rays.push(
                        hit.point
                            .spawn_ray_towards_from_side(light.position, hit.point.normal),
                    );
                }
            }
        }

        let nearest_obvhs = |ray: &Ray| -> Option<(f64, usize)> {
            let mut best: Option<(f64, usize)> = None;
            let mut limited = *ray;
            let ray32 = Ray32::new(
                vector(ray.origin, false),
                Vec3A::new(
                    ray.direction.x as f32,
                    ray.direction.y as f32,
                    ray.direction.z as f32,
                ),
                0.0,
                rounded(ray.t_max.min(f64::from(f32::MAX)), true),
            );
            let mut hit = RayHit::none();
            tree.ray_traverse(ray32, &mut hit, |_, id| {
                let index = bounded[tree.primitive_indices[id] as usize].0;
                match world.primitives[index].nearest_hit(&limited, shared) {
                    Some((t, _)) => {
                        if best.is_none_or(|(b, i)| t < b || (t == b && index < i)) {
                            best = Some((t, index));
                            limited.t_max = t.next_up();
                        }
                        rounded(t, true)
                    }
                    None => f32::INFINITY,
                }
            });
            for &index in &unbounded {
                if let Some((t, _)) = world.primitives[index].nearest_hit(&limited, shared)
                    && best.is_none_or(|(b, i)| t < b || (t == b && index < i))
                {
                    best = Some((t, index));
                    limited.t_max = t.next_up();
                }
            }
            best
        };

        let (rtx_time, _) = fastest(|| {
            rays.iter()
                .map(|ray| world.intersect(ray).map_or(0, |hit| hit.primitive as u64 + 1))
                .sum()
        });
        let (obvhs_time, _) = fastest(|| {
            rays.iter()
                .map(|ray| {
                    nearest_obvhs(ray).map_or(0, |(t, index)| {
                        // The same surface point rtx's answer includes.
                        let hit = world.primitives[index].hit(index, ray, t, 0, shared);
                        hit.primitive as u64 + 1
                    })
                })
                .sum()
        });
        let disagreements = rays
            .iter()
            .filter(|ray| {
                let ours = world.intersect(ray).map(|hit| (hit.distance, hit.primitive));
                ours != nearest_obvhs(ray)
            })
            .count();
        let rtx_build = world.accelerator_summary.build_seconds;
        let rate = |time: Duration| rays.len() as f64 / time.as_secs_f64() / 1e6;
        println!(
            "| {} | {} | {rtx_build:.4} | {obvhs_build:.4} | {} | {:.2} | {:.2} | {:.2} | {disagreements} |",
            std::path::Path::new(&path)
                .file_stem()
                .map_or(path.clone(), |s| s.to_string_lossy().into_owned()),
            bounded.len(),
            rays.len(),
            rate(rtx_time),
            rate(obvhs_time),
            rtx_time.as_secs_f64() / obvhs_time.as_secs_f64(),
        );
    }
}
