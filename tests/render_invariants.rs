//! Properties every render must keep: determinism across thread counts, no
//! work for features a scene does not use, and unbounded reflection depth
//! without stack growth.

mod common;

use common::{load, render_with_threads, scenes_dir};
use rtx::scene::{SceneOverrides, load_scene_file};

#[test]
fn image_is_identical_for_one_and_two_threads_and_across_runs() {
    let overrides = SceneOverrides {
        width: Some(160),
        height: Some(120),
        ..SceneOverrides::default()
    };
    for name in ["hyperboloid.ron", "refraction.ron"] {
        let scene = load_scene_file(&scenes_dir().join(name), &overrides).expect("loads");
        let (one, stats_one) = render_with_threads(&scene, 1);
        let (two, stats_two) = render_with_threads(&scene, 2);
        let (again, _) = render_with_threads(&scene, 2);
        assert_eq!(one.to_srgb8(), two.to_srgb8(), "{name}: 1 vs 2 threads");
        assert_eq!(two.to_srgb8(), again.to_srgb8(), "{name}: run to run");
        assert_eq!(one.pixels, two.pixels, "{name}: linear values differ");
        assert_eq!(stats_one.counts, stats_two.counts);
    }
}

#[test]
fn scene_without_dielectrics_casts_no_refraction_rays() {
    let scene = load(
        "(camera: (width: 40, height: 30), render: (mode: [FullPhong, Shadow, Reflection, Refraction]),
          lights: [Point(position: (2, 3, 4))],
          objects: [Sphere(material: \"mirror\"), Plane(point: (0, -1, 0))])",
    );
    let (_, stats) = render_with_threads(&scene, 1);
    assert_eq!(stats.counts.refraction, 0);
    assert!(stats.counts.reflection > 0 && stats.counts.shadow > 0);
}

#[test]
fn shadows_off_casts_no_shadow_rays() {
    let scene = load(
        "(camera: (width: 40, height: 30), render: (mode: [FullPhong]),
          lights: [Point(position: (2, 3, 4))], objects: [Sphere(material: \"glass\")])",
    );
    let (_, stats) = render_with_threads(&scene, 1);
    assert_eq!(stats.counts.shadow, 0);
    assert_eq!(stats.counts.reflection, 0, "Reflection is off");
    assert_eq!(stats.counts.refraction, 0, "Refraction is off");
    assert_eq!(stats.counts.camera, 40 * 30);
}

/// Two facing perfect mirrors and a ray along their common normal: every
/// bounce returns, so exactly `reflection_depth` reflection rays follow the
/// camera ray.
const MIRROR_CORRIDOR: &str = r#"(
    camera: (eye: (0, 0, 0), look_at: (0, 0, -1), fov: 1, width: 1, height: 1),
    render: (mode: [FullPhong, Reflection], reflection_depth: 400, background: (1, 1, 1)),
    objects: [
        Plane(point: (0, 0, -1), normal: (0, 0, 1), material: "mirror"),
        Plane(point: (0, 0, 1), normal: (0, 0, -1), material: "mirror"),
    ],
)"#;

#[test]
fn four_hundred_mirror_bounces_are_all_traced_on_a_small_stack() {
    let scene = load(MIRROR_CORRIDOR);
    // 64 KiB is far below the 2 MiB default of a spawned thread; a
    // recursive tracer would need a frame per bounce.
    let handle = std::thread::Builder::new()
        .stack_size(64 * 1024)
        .spawn(move || {
            let mut scratch = rtx::integrator::TraceScratch::default();
            let mut stats = rtx::render::RowStats::default();
            let color =
                rtx::render::render_pixel(&scene.world, &scene.settings, 0, 0, &mut scratch, &mut stats);
            (color, stats.counts)
        })
        .expect("spawn");
    let (color, counts) = handle.join().expect("no stack overflow");
    assert_eq!(counts.camera, 1);
    assert_eq!(counts.reflection, 400);
    assert!(color.is_finite());
    // The mirrors are black and never attenuate; the last ray is cut off by
    // the depth limit, so no background reaches the eye.
    assert_eq!(color, rtx::color::Color::ZERO);
}

#[test]
fn mirror_scene_renders_in_parallel_at_depth_400() {
    let overrides = SceneOverrides {
        width: Some(96),
        height: Some(72),
        ..SceneOverrides::default()
    };
    let scene = load_scene_file(&scenes_dir().join("reflect_02.ron"), &overrides).expect("loads");
    assert_eq!(scene.settings.reflection_depth, 400);
    let (image, stats) = render_with_threads(&scene, 2);
    assert!(image.pixels.iter().all(|p| p.is_finite()));
    assert_eq!(stats.counts.non_finite_samples, 0);
    assert!(stats.counts.reflection > 0);
}
