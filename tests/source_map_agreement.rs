//! The source map and the validator agree: the path of every element the
//! validator reports on resolves to the line where that element is written,
//! never silently to a parent's line.

use proptest::prelude::*;
use rtx::scene::{SceneError, SceneOverrides, load_scene_text};

/// What a generated object is, and which of its fields is broken.
#[derive(Clone, Debug)]
enum Broken {
    SphereRadius,
    DiscNormal,
    HyperboloidSlope,
    RectangleEdge,
    MaterialName,
}

fn object_line(kind: &Broken, bad: bool) -> (String, &'static str) {
    match kind {
        Broken::SphereRadius => (
            format!("Sphere(radius: {}),", if bad { "-2" } else { "1" }),
            "radius",
        ),
        Broken::DiscNormal => (
            format!("Disc(normal: {}),", if bad { "(0, 0, 0)" } else { "(0, 1, 0)" }),
            "normal",
        ),
        Broken::HyperboloidSlope => (
            format!("Hyperboloid(slope: {}),", if bad { "-1" } else { "1" }),
            "slope",
        ),
        Broken::RectangleEdge => (
            format!(
                "Rectangle(edge_u: {}),",
                if bad { "(0, 0, 0)" } else { "(1, 0, 0)" }
            ),
            "edge_u",
        ),
        Broken::MaterialName => (
            format!(
                "Sphere(material: \"{}\"),",
                if bad { "nowhere" } else { "mirror" }
            ),
            "material",
        ),
    }
}

fn kind() -> impl Strategy<Value = Broken> {
    prop_oneof![
        Just(Broken::SphereRadius),
        Just(Broken::DiscNormal),
        Just(Broken::HyperboloidSlope),
        Just(Broken::RectangleEdge),
        Just(Broken::MaterialName),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn every_reported_element_resolves_to_its_own_line(
        kinds in proptest::collection::vec(kind(), 1..12),
        bad_index in 0usize..12,
        depth in 0usize..4,
        blank_lines in 0usize..3,
    ) {
        let bad_index = bad_index % kinds.len();
        // Objects one per line, inside `depth` nested groups.
        let mut lines = vec!["(".to_string(), "  objects: [".to_string()];
        let mut prefix = String::new();
        for _ in 0..depth {
            lines.push("    Group(objects: [".to_string());
            prefix.push_str(".objects[0]");
        }
        let mut expected_line = 0;
        let mut expected_path = String::new();
        for (index, kind) in kinds.iter().enumerate() {
            for _ in 0..blank_lines {
                lines.push(String::new());
            }
            let (text, field) = object_line(kind, index == bad_index);
            lines.push(format!("      {text}"));
            if index == bad_index {
                expected_line = lines.len();
                let element = if depth == 0 {
                    format!("objects[{index}]")
                } else {
                    format!("objects[0]{}", &prefix[..prefix.len() - ".objects[0]".len()])
                        + &format!(".objects[{index}]")
                };
                expected_path = format!("{element}.{field}");
            }
        }
        for _ in 0..depth {
            lines.push("    ]),".to_string());
        }
        lines.push("  ],".to_string());
        lines.push(")".to_string());
        let text = lines.join("\n");
        match load_scene_text(&text, "generated.ron", &SceneOverrides::default()) {
            Err(SceneError::Invalid { diagnostics }) => {
                let error = diagnostics
                    .iter()
                    .find(|d| d.path == expected_path)
                    .unwrap_or_else(|| panic!("no error at {expected_path}: {diagnostics:?}\n{text}"));
                let location = error.location.expect("located");
                prop_assert_eq!(location.line as usize, expected_line, "{}\n{}", expected_path, text);
            }
            other => panic!("expected an error: {:?}\n{}", other.map(|_| ()), text),
        }
    }
}
