//! Every class of scene error and warning, with its message and location.

use rtx::scene::{Diagnostic, SceneError, SceneOverrides, Severity, load_scene_text};

fn errors_of(text: &str) -> Vec<Diagnostic> {
    match load_scene_text(text, "bad.ron", &SceneOverrides::default()) {
        Ok(_) => panic!("scene should be rejected:\n{text}"),
        Err(SceneError::Invalid { diagnostics }) => diagnostics
            .into_iter()
            .filter(|d| d.severity == Severity::Error)
            .collect(),
        Err(other) => panic!("expected semantic errors, got: {other}"),
    }
}

fn syntax_error_of(text: &str) -> (u32, u32, String) {
    match load_scene_text(text, "bad.ron", &SceneOverrides::default()) {
        Err(SceneError::Syntax {
            location, message, ..
        }) => (location.line, location.column, message),
        Err(other) => panic!("expected a syntax error, got: {other}"),
        Ok(_) => panic!("scene should be rejected"),
    }
}

/// The single error of a scene, checked for path and message fragment.
fn single_error(text: &str, path: &str, fragment: &str) -> Diagnostic {
    let errors = errors_of(text);
    assert_eq!(errors.len(), 1, "expected one error, got {errors:#?}");
    let error = errors.into_iter().next().expect("one error");
    assert_eq!(error.path, path, "{error}");
    assert!(
        error.message.contains(fragment),
        "message {:?} lacks {fragment:?}",
        error.message
    );
    error
}

#[test]
fn syntax_error_reports_line_and_column() {
    let (line, column, _) = syntax_error_of("(\n  camera: (fov: 40,\n  objects: [],\n)");
    assert!(line >= 3, "line {line}");
    assert!(column >= 1);
}

#[test]
fn unknown_field_names_the_field_and_its_line() {
    let (line, _, message) = syntax_error_of("(\n  objects: [\n    Sphere(radus: 1),\n  ],\n)");
    assert_eq!(line, 3);
    assert!(message.contains("radus"), "{message}");
}

#[test]
fn unknown_shape_names_the_variant() {
    let (line, _, message) = syntax_error_of("(\n  objects: [Cube()],\n)");
    assert_eq!(line, 2);
    assert!(message.contains("Cube"), "{message}");
}

#[test]
fn wrong_type_is_a_syntax_error_with_position() {
    let (line, _, message) = syntax_error_of("(\n  objects: [\n    Sphere(radius: \"big\"),\n  ],\n)");
    assert_eq!(line, 3);
    assert!(!message.is_empty());
}

#[test]
fn unknown_material_suggests_the_nearest_name_and_points_at_the_line() {
    let text = "(\n  materials: {\"floor\": ()},\n  objects: [\n    Sphere(),\n    Plane(material: \"flor\"),\n  ],\n)";
    let errors = errors_of(text);
    let error = errors
        .iter()
        .find(|e| e.path == "objects[1].material")
        .unwrap_or_else(|| panic!("no material error in {errors:#?}"));
    assert!(
        error.message.contains("did you mean \"floor\""),
        "{}",
        error.message
    );
    let location = error.location.expect("located");
    assert_eq!((location.line, location.column), (5, 11));
    assert!(
        error
            .to_string()
            .starts_with("bad.ron:5:11: error: objects[1].material"),
        "{error}"
    );
}

#[test]
fn non_positive_radius_is_rejected() {
    single_error(
        "(objects: [Sphere(radius: 0)])",
        "objects[0].radius",
        "must be > 0",
    );
    single_error(
        "(objects: [Disc(radius: -2)])",
        "objects[0].radius",
        "must be > 0",
    );
}

#[test]
fn nan_and_infinity_are_rejected() {
    single_error(
        "(objects: [Sphere(radius: NaN)])",
        "objects[0].radius",
        "not a finite number",
    );
    single_error(
        "(objects: [Sphere(center: (0, inf, 0))])",
        "objects[0].center",
        "non-finite",
    );
}

#[test]
fn zero_or_parallel_up_is_rejected() {
    single_error("(camera: (up: (0, 0, 0)))", "camera.up", "zero length");
    single_error(
        "(camera: (eye: (0, 5, 0), look_at: (0, 0, 0)))",
        "camera.up",
        "parallel",
    );
}

#[test]
fn coincident_eye_and_look_at_are_rejected() {
    single_error(
        "(camera: (eye: (1, 1, 1), look_at: (1, 1, 1)))",
        "camera.look_at",
        "coincides",
    );
}

#[test]
fn field_of_view_outside_the_open_interval_is_rejected() {
    single_error("(camera: (fov: 0))", "camera.fov", "(0, 180)");
    single_error("(camera: (fov: 180))", "camera.fov", "(0, 180)");
}

#[test]
fn resolution_zero_or_beyond_the_limit_is_rejected_before_allocating() {
    single_error("(camera: (width: 0))", "camera.width", "between 1 and");
    single_error("(camera: (height: 100000))", "camera.height", "between 1 and");
    single_error(
        "(camera: (width: 16000, height: 16000))",
        "camera",
        "exceeds the limit",
    );
}

#[test]
fn refractive_index_below_one_is_rejected() {
    single_error(
        "(materials: {\"odd\": (refractive_index: 0.9)}, objects: [Sphere(material: \"odd\")])",
        "materials.odd.refractive_index",
        ">= 1",
    );
}

#[test]
fn zero_scale_is_rejected_as_singular() {
    single_error(
        "(objects: [Sphere(transform: (scale: (1, 0, 1)))])",
        "objects[0].transform.scale",
        "zero component",
    );
}

#[test]
fn hyperboloid_without_a_surface_is_rejected() {
    single_error(
        "(objects: [Hyperboloid(y_min: 1, y_max: 1)])",
        "objects[0].y_max",
        "greater than y_min",
    );
    single_error(
        "(objects: [Hyperboloid(waist_radius: 0)])",
        "objects[0].waist_radius",
        "must be > 0",
    );
}

#[test]
fn spot_cone_outside_its_range_is_rejected() {
    let light = |angle: &str| {
        format!("(lights: [Spot(position: (0, 5, 0), direction: (0, -1, 0), cone_angle: {angle})])")
    };
    single_error(&light("0"), "lights[0].cone_angle", "(0, 180]");
    single_error(&light("190"), "lights[0].cone_angle", "(0, 180]");
    assert!(load_scene_text(&light("180"), "ok.ron", &SceneOverrides::default()).is_ok());
}

#[test]
fn zero_length_direction_is_rejected() {
    single_error(
        "(objects: [Plane(normal: (0, 0, 0))])",
        "objects[0].normal",
        "zero length",
    );
}

#[test]
fn parallel_rectangle_edges_are_rejected() {
    single_error(
        "(objects: [Rectangle(edge_u: (1, 0, 0), edge_v: (2, 0, 0))])",
        "objects[0].edge_u",
        "not parallel",
    );
}

#[test]
fn unknown_preset_suggests_a_preset() {
    single_error(
        "(materials: {\"m\": (preset: \"glas\")}, objects: [Sphere(material: \"m\")])",
        "materials.m.preset",
        "did you mean \"glass\"",
    );
}

#[test]
fn all_errors_are_collected_not_just_the_first() {
    let errors = errors_of("(camera: (fov: 0), objects: [Sphere(radius: -1), Plane(material: \"nope\")])");
    let paths: Vec<&str> = errors.iter().map(|e| e.path.as_str()).collect();
    assert_eq!(paths, ["camera.fov", "objects[0].radius", "objects[1].material"]);
}

#[test]
fn conflicting_sampling_flags_are_rejected() {
    single_error(
        "(render: (mode: [SSAA4, SSAA16]))",
        "render.mode[1]",
        "conflicts with SSAA4",
    );
    single_error(
        "(render: (mode: [Shadow, SoftShadowLow, SoftShadowHigh]))",
        "render.mode[2]",
        "conflicts with SoftShadowLow",
    );
}

#[test]
fn soft_shadows_without_shadows_are_rejected() {
    single_error(
        "(render: (mode: [FullPhong, SoftShadowLow]))",
        "render.mode[1]",
        "need the Shadow flag",
    );
}

#[test]
fn sampling_flags_set_the_ray_counts() {
    let loaded = load_scene_text(
        "(render: (mode: [Shadow, SSAA36, SoftShadowExtreme], sampler: Sobol, early_exit: false))",
        "ok.ron",
        &SceneOverrides::default(),
    )
    .expect("loads");
    let sampling = loaded.settings.sampling;
    assert_eq!(sampling.samples_per_pixel, 36);
    assert_eq!(sampling.soft_shadow_rays, Some(500));
    assert_eq!(sampling.sampler, rtx::sampling::SamplerKind::Sobol);
    assert!(!sampling.early_exit);
}

#[test]
fn unused_material_and_dark_light_are_warnings_not_errors() {
    let loaded = load_scene_text(
        "(materials: {\"spare\": ()}, lights: [Point(position: (0, 1, 0), intensity: 0)], objects: [Sphere(center: (0, -3, 0))])",
        "warn.ron",
        &SceneOverrides::default(),
    )
    .expect("warnings do not fail the load");
    let paths: Vec<&str> = loaded.warnings.iter().map(|w| w.path.as_str()).collect();
    assert_eq!(paths, ["materials.spare", "lights[0]"]);
    assert!(loaded.warnings.iter().all(|w| w.severity == Severity::Warning));
}

#[test]
fn light_inside_a_capped_hyperboloid_is_a_warning_but_not_inside_an_open_one() {
    let warns = |caps: &str| {
        load_scene_text(
            &format!("(lights: [Point(position: (0, 2, 0))], objects: [Hyperboloid(caps: {caps}, transform: (translate: (0, 2, 0)))])"),
            "warn.ron",
            &SceneOverrides::default(),
        )
        .expect("loads")
        .warnings
        .iter()
        .any(|w| w.path == "lights[0].position")
    };
    assert!(warns("true"));
    assert!(!warns("false"));
}

#[test]
fn light_inside_an_opaque_sphere_is_a_warning() {
    let loaded = load_scene_text(
        "(lights: [Point(position: (0, 0, 0))], objects: [Sphere(radius: 2)])",
        "warn.ron",
        &SceneOverrides::default(),
    )
    .expect("loads");
    assert!(
        loaded
            .warnings
            .iter()
            .any(|w| w.path == "lights[0].position" && w.message.contains("inside"))
    );
}

#[test]
fn command_line_overrides_are_validated_like_the_file() {
    let overrides = SceneOverrides {
        width: Some(0),
        ..SceneOverrides::default()
    };
    match load_scene_text("()", "o.ron", &overrides) {
        Err(SceneError::Invalid { diagnostics }) => {
            assert!(diagnostics[0].message.contains("--width"), "{}", diagnostics[0]);
        }
        other => panic!("expected rejection, got {other:?}"),
    }
}

#[test]
fn flags_the_scene_gives_nothing_to_do_are_warnings() {
    let loaded = load_scene_text(
        "(render: (mode: [FullPhong, Shadow, Reflection, Refraction]), objects: [Sphere()])",
        "flags.ron",
        &SceneOverrides::default(),
    )
    .expect("loads");
    let paths: Vec<&str> = loaded.warnings.iter().map(|w| w.path.as_str()).collect();
    assert_eq!(paths, ["render.mode[1]", "render.mode[2]", "render.mode[3]"]);
}
