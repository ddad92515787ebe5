//! Writes the benchmark scenes rtx is measured on, each as an rtx scene, as
//! its POV-Ray 3.7 twin (both renderers trace the same rays) and as a plain
//! JSON description that `benches/mitsuba_whitted.py` builds a Mitsuba 3
//! scene from.
//!
//! `cargo run --release --example bench_scenes -- OUTDIR [N ...]`
//!
//! Writes `OUTDIR/NAME.ron`, `OUTDIR/NAME.pov` and `OUTDIR/NAME.json` for the peer scenes
//! (`spheres_hard`, `soft_shadow`, `glass`, `hyperboloid`, at the sample
//! counts they are measured with) and for `many_spheres_N`, a grid of N
//! spheres on a plane, for every N given (default 100, 1000, 10000, 100000).
//!
//! The twins follow one shading model: Whitted with Phong, lights without
//! distance falloff, global ambient 0.1 times each material's diffuse
//! colour, mirrors without falloff. Conventions mapped here: POV-Ray's field
//! of view is horizontal (rtx's vertical), POV-Ray is left-handed (`right
//! -x*W/H`), its `max_trace_level` is rtx's depth + 1, and its 16-spp
//! antialiasing is `+A0.0 +AM1 +R4 +J1.0` (given on its command line).
//! Known differences: rtx's glass casts shadows like an opaque object (the
//! report's rule) where POV-Ray's does not, and rtx weights highlights by
//! n.l.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Global ambient of every scene.
const AMBIENT: f64 = 0.1;

#[derive(Clone, Copy)]
struct Material {
    name: &'static str,
    color: [f64; 3],
    diffuse: f64,
    specular: f64,
    shininess: f64,
    reflect: f64,
    /// Index of refraction of a clear dielectric.
    glass: Option<f64>,
    /// Checker colours (POV-Ray's first colour first) for a 1-unit checker.
    checker: Option<([f64; 3], [f64; 3])>,
}

const fn plain(name: &'static str, color: [f64; 3], diffuse: f64) -> Material {
    Material {
        name,
        color,
        diffuse,
        specular: 0.0,
        shininess: 1.0,
        reflect: 0.0,
        glass: None,
        checker: None,
    }
}

const WALL_WHITE: Material = plain("wall_white", [0.75, 0.75, 0.75], 0.8);
const WALL_BLUE: Material = plain("wall_blue", [0.25, 0.30, 0.80], 0.8);
const WALL_GREEN: Material = plain("wall_green", [0.25, 0.75, 0.30], 0.8);
const MIRROR: Material = Material {
    reflect: 0.9,
    ..plain("mirror", [1.0, 1.0, 1.0], 0.0)
};
const RED: Material = plain("red", [0.90, 0.10, 0.10], 0.9);
const GLOSSY: Material = Material {
    specular: 0.5,
    shininess: 50.0,
    ..plain("glossy", [0.90, 0.75, 0.20], 0.7)
};
const GLASS: Material = Material {
    glass: Some(1.6),
    ..plain("glass", [1.0, 1.0, 1.0], 0.0)
};
const CHECKER: Material = Material {
    checker: Some(([0.90, 0.90, 0.90], [0.15, 0.15, 0.15])),
    ..plain("checker", [1.0, 1.0, 1.0], 1.0)
};
const FLOOR_GRAY: Material = plain("floor_gray", [0.70, 0.70, 0.70], 0.8);
const HYPER: Material = Material {
    specular: 0.4,
    shininess: 40.0,
    ..plain("hyper", [0.90, 0.45, 0.10], 0.8)
};
const GRID_FLOOR: Material = plain("grid_floor", [0.60, 0.60, 0.60], 0.8);
const GRID_MIRROR: Material = Material {
    reflect: 0.8,
    ..plain("grid_mirror", [1.0, 1.0, 1.0], 0.0)
};
const PALETTE: [[f64; 3]; 8] = [
    [0.90, 0.20, 0.20],
    [0.20, 0.80, 0.25],
    [0.20, 0.35, 0.90],
    [0.90, 0.80, 0.20],
    [0.80, 0.30, 0.80],
    [0.20, 0.80, 0.80],
    [0.95, 0.55, 0.15],
    [0.85, 0.85, 0.85],
];
const GRID_DIFFUSE_NAMES: [&str; 8] = [
    "grid_diffuse_0",
    "grid_diffuse_1",
    "grid_diffuse_2",
    "grid_diffuse_3",
    "grid_diffuse_4",
    "grid_diffuse_5",
    "grid_diffuse_6",
    "grid_diffuse_7",
];

fn grid_diffuse(index: usize) -> Material {
    plain(GRID_DIFFUSE_NAMES[index], PALETTE[index], 0.8)
}

enum Object {
    Plane {
        point: [f64; 3],
        normal: [f64; 3],
        material: Material,
    },
    Sphere {
        center: [f64; 3],
        radius: f64,
        material: Material,
    },
    /// `x^2 + z^2 - y^2 = waist^2` for `|y| <= half_height`, capped, moved by `center`.
    Hyperboloid {
        center: [f64; 3],
        waist: f64,
        half_height: f64,
        material: Material,
    },
}

struct Light {
    position: [f64; 3],
    /// Radius and shadow rays of a soft light (POV-Ray: a 7x7 circular area light).
    soft: Option<(f64, u32)>,
}

struct Scene {
    name: String,
    spp: u32,
    depth: u32,
    background: [f64; 3],
    eye: [f64; 3],
    look_at: [f64; 3],
    horizontal_fov: f64,
    lights: Vec<Light>,
    objects: Vec<Object>,
    early_exit: bool,
    /// For `many_spheres_N`: N, so the POV-Ray twin can loop instead of
    /// listing every sphere.
    grid: Option<usize>,
    /// Whether checkers are filtered over the ray footprint (rtx's
    /// default, ray differentials through every bounce). POV-Ray and
    /// Mitsuba sample a checker at the hit point, so the twins of the peer
    /// scenes use `filter: Nearest`, which does the same; the filtered
    /// variant measures what rtx's default costs.
    filtered_checker: bool,
}

const WIDTH: u32 = 640;
const HEIGHT: u32 = 480;

fn room() -> Vec<Object> {
    let plane = |point, normal, material| Object::Plane {
        point,
        normal,
        material,
    };
    let sphere = |center, radius, material| Object::Sphere {
        center,
        radius,
        material,
    };
    vec![
        plane([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], WALL_WHITE),
        plane([0.0, 5.0, 0.0], [0.0, -1.0, 0.0], WALL_WHITE),
        plane([0.0, 0.0, -6.0], [0.0, 0.0, 1.0], WALL_WHITE),
        plane([-4.0, 0.0, 0.0], [1.0, 0.0, 0.0], WALL_BLUE),
        plane([4.0, 0.0, 0.0], [-1.0, 0.0, 0.0], WALL_GREEN),
        sphere([-1.5, 1.0, -2.5], 1.0, MIRROR),
        sphere([1.6, 0.8, -1.5], 0.8, RED),
        sphere([0.2, 0.6, 0.4], 0.6, GLOSSY),
    ]
}

/// `n` spheres on a 20 x 20 grid: side `s = ceil(sqrt(n))`, spacing
/// `20 / s`, radius 0.35 spacing; checkered between the diffuse palette and
/// mirrors.
fn grid(n: usize) -> Vec<Object> {
    let mut side = (n as f64).sqrt() as usize;
    while side * side < n {
        side += 1;
    }
    let spacing = 20.0 / side as f64;
    let radius = 0.35 * spacing;
    let mut objects = vec![Object::Plane {
        point: [0.0; 3],
        normal: [0.0, 1.0, 0.0],
        material: GRID_FLOOR,
    }];
    for i in 0..n {
        let (row, col) = (i / side, i % side);
        let center = [
            -10.0 + (col as f64 + 0.5) * spacing,
            radius,
            -10.0 + (row as f64 + 0.5) * spacing,
        ];
        let material = if (row + col) % 2 == 0 {
            grid_diffuse((row + 2 * col) % 8)
        } else {
            GRID_MIRROR
        };
        objects.push(Object::Sphere {
            center,
            radius,
            material,
        });
    }
    objects
}

fn scenes(grid_sizes: &[usize]) -> Vec<Scene> {
    let room_camera = ([0.0, 2.5, 7.0], [0.0, 1.5, -2.0], 60.0);
    let point = |position| Light { position, soft: None };
    let mut all = Vec::new();
    for spp in [1, 16] {
        all.push(Scene {
            name: format!("spheres_hard__spp{spp}"),
            spp,
            depth: 4,
            background: [0.0; 3],
            eye: room_camera.0,
            look_at: room_camera.1,
            horizontal_fov: room_camera.2,
            lights: vec![point([0.0, 4.5, 0.0])],
            objects: room(),
            early_exit: true,
            grid: None,
            filtered_checker: false,
        });
    }
    for early_exit in [true, false] {
        all.push(Scene {
            name: format!("soft_shadow__spp16{}", if early_exit { "" } else { "_noexit" }),
            spp: 16,
            depth: 4,
            background: [0.0; 3],
            eye: room_camera.0,
            look_at: room_camera.1,
            horizontal_fov: room_camera.2,
            lights: vec![Light {
                position: [0.0, 4.5, 0.0],
                soft: Some((0.3, 50)),
            }],
            objects: room(),
            early_exit,
            grid: None,
            filtered_checker: false,
        });
    }
    for filtered_checker in [false, true] {
        all.push(Scene {
            name: format!("glass__spp16{}", if filtered_checker { "_filtered" } else { "" }),
            spp: 16,
            depth: 8,
            background: [0.5, 0.7, 1.0],
            eye: [0.0, 1.6, 5.0],
            look_at: [0.0, 0.9, 0.0],
            horizontal_fov: 50.0,
            lights: vec![point([-3.0, 6.0, 4.0])],
            objects: vec![
                Object::Plane {
                    point: [0.0; 3],
                    normal: [0.0, 1.0, 0.0],
                    material: CHECKER,
                },
                Object::Sphere {
                    center: [0.0, 1.0, 0.0],
                    radius: 1.0,
                    material: GLASS,
                },
                Object::Sphere {
                    center: [-1.8, 0.6, -2.5],
                    radius: 0.6,
                    material: RED,
                },
            ],
            early_exit: true,
            grid: None,
            filtered_checker,
        });
    }
    all.push(Scene {
        name: "hyperboloid__spp16".to_string(),
        spp: 16,
        depth: 4,
        background: [0.0; 3],
        eye: [0.0, 2.8, 5.5],
        look_at: [0.0, 0.9, 0.0],
        horizontal_fov: 45.0,
        lights: vec![point([3.0, 5.0, 4.0])],
        objects: vec![
            Object::Plane {
                point: [0.0; 3],
                normal: [0.0, 1.0, 0.0],
                material: FLOOR_GRAY,
            },
            Object::Hyperboloid {
                center: [0.0, 1.0, 0.0],
                waist: 0.5,
                half_height: 1.0,
                material: HYPER,
            },
        ],
        early_exit: true,
        grid: None,
        filtered_checker: false,
    });
    for &n in grid_sizes {
        all.push(Scene {
            name: format!("many_spheres_{n}"),
            spp: 1,
            depth: 2,
            background: [0.0; 3],
            eye: [0.0, 14.0, 16.0],
            look_at: [0.0, 0.0, -1.0],
            horizontal_fov: 60.0,
            lights: vec![point([0.0, 20.0, 10.0])],
            objects: grid(n),
            early_exit: true,
            grid: Some(n),
            filtered_checker: false,
        });
    }
    all
}

fn ron_triple(v: [f64; 3]) -> String {
    format!("({:?}, {:?}, {:?})", v[0], v[1], v[2])
}

fn pov_vector(v: [f64; 3]) -> String {
    format!("<{}, {}, {}>", v[0], v[1], v[2])
}

fn vertical_fov(horizontal: f64) -> f64 {
    let half = (horizontal.to_radians() / 2.0).tan() * f64::from(HEIGHT) / f64::from(WIDTH);
    (2.0 * half.atan()).to_degrees()
}

fn materials_of(scene: &Scene) -> Vec<Material> {
    let mut used: Vec<Material> = Vec::new();
    for object in &scene.objects {
        let material = match object {
            Object::Plane { material, .. }
            | Object::Sphere { material, .. }
            | Object::Hyperboloid { material, .. } => *material,
        };
        if !used.iter().any(|m| m.name == material.name) {
            used.push(material);
        }
    }
    used
}

fn ron_material(m: &Material, filtered_checker: bool) -> String {
    let kd = m.diffuse;
    let mut fields = Vec::new();
    if let Some((first, second)) = m.checker {
        fields.push(format!("diffuse: {}", ron_triple([kd; 3])));
        fields.push(format!("ambient: {}", ron_triple([kd; 3])));
        // rtx's colours[0] sits where POV-Ray's second colour does.
        fields.push(format!(
            "texture: Checker(colors: ({}, {}), scale: 1.0{})",
            ron_triple(second),
            ron_triple(first),
            if filtered_checker { "" } else { ", filter: Nearest" }
        ));
    } else {
        let c = m.color.map(|x| x * kd);
        fields.push(format!("diffuse: {}", ron_triple(c)));
        fields.push(format!("ambient: {}", ron_triple(c)));
    }
    fields.push(format!("specular: {}", ron_triple([m.specular; 3])));
    fields.push(format!("shininess: {:?}", m.shininess));
    if m.reflect > 0.0 {
        fields.push(format!("reflectivity: {:?}, reflection_falloff: 0.0", m.reflect));
    }
    if let Some(index) = m.glass {
        fields.push(format!("refractive_index: {index:?}"));
    }
    format!("\"{}\": ({})", m.name, fields.join(", "))
}

fn ron_scene(scene: &Scene) -> String {
    let materials = materials_of(scene);
    let mut mode = vec!["FullPhong", "Shadow", "Multithread"];
    if materials.iter().any(|m| m.reflect > 0.0 || m.glass.is_some()) {
        mode.push("Reflection");
    }
    if materials.iter().any(|m| m.glass.is_some()) {
        mode.push("Refraction");
    }
    let ssaa = format!("SSAA{}", scene.spp);
    if scene.spp > 1 {
        mode.push(&ssaa);
    }
    if scene.lights.iter().any(|l| l.soft.is_some()) {
        mode.push("SoftShadowHigh");
    }
    let mut text = String::new();
    let _ = writeln!(
        text,
        "// {}: benchmark scene written by examples/bench_scenes.rs.",
        scene.name
    );
    let _ = writeln!(text, "(");
    let _ = writeln!(
        text,
        "    camera: (eye: {}, look_at: {}, fov: {:.6}, width: {WIDTH}, height: {HEIGHT}),",
        ron_triple(scene.eye),
        ron_triple(scene.look_at),
        vertical_fov(scene.horizontal_fov)
    );
    let _ = writeln!(
        text,
        "    render: (mode: [{}], reflection_depth: {}, background: {}, ambient: {}{}),",
        mode.join(", "),
        scene.depth,
        ron_triple(scene.background),
        ron_triple([AMBIENT; 3]),
        if scene.early_exit {
            ""
        } else {
            ", early_exit: false"
        }
    );
    let _ = writeln!(text, "    materials: {{");
    for m in &materials {
        let _ = writeln!(text, "        {},", ron_material(m, scene.filtered_checker));
    }
    let _ = writeln!(text, "    }},");
    let _ = writeln!(text, "    lights: [");
    for light in &scene.lights {
        let radius = light.soft.map_or(0.0, |(r, _)| r);
        let _ = writeln!(
            text,
            "        Point(position: {}, radius: {radius:?}),",
            ron_triple(light.position)
        );
    }
    let _ = writeln!(text, "    ],");
    let _ = writeln!(text, "    objects: [");
    for object in &scene.objects {
        let line = match object {
            Object::Plane {
                point,
                normal,
                material,
            } => format!(
                "Plane(point: {}, normal: {}, material: \"{}\")",
                ron_triple(*point),
                ron_triple(*normal),
                material.name
            ),
            Object::Sphere {
                center,
                radius,
                material,
            } => format!(
                "Sphere(center: {}, radius: {radius:?}, material: \"{}\")",
                ron_triple(*center),
                material.name
            ),
            Object::Hyperboloid {
                center,
                waist,
                half_height,
                material,
            } => format!(
                "Hyperboloid(waist_radius: {waist:?}, slope: 1.0, y_min: {:?}, y_max: {half_height:?}, material: \"{}\", transform: (translate: {}))",
                -half_height,
                material.name,
                ron_triple(*center)
            ),
        };
        let _ = writeln!(text, "        {line},");
    }
    let _ = writeln!(text, "    ],");
    let _ = writeln!(text, ")");
    text
}

fn pov_texture(m: &Material) -> String {
    if let Some(index) = m.glass {
        return format!(
            "texture {{ pigment {{ rgbf <1, 1, 1, 1> }} finish {{ ambient 0 diffuse 0 reflection {{ 0, 1 fresnel on }} conserve_energy }} }} interior {{ ior {index} }}"
        );
    }
    let pigment = match m.checker {
        Some((first, second)) => format!(
            "pigment {{ checker rgb {}, rgb {} translate <0, -0.5, 0> }}",
            pov_vector(first),
            pov_vector(second)
        ),
        None => format!("pigment {{ rgb {} }}", pov_vector(m.color)),
    };
    let mut finish = format!("ambient {} diffuse {}", AMBIENT * m.diffuse, m.diffuse);
    if m.specular > 0.0 {
        let _ = write!(finish, " phong {} phong_size {}", m.specular, m.shininess);
    }
    if m.reflect > 0.0 {
        let _ = write!(finish, " reflection {{ {} }}", m.reflect);
    }
    format!("texture {{ {pigment} finish {{ {finish} }} }}")
}

fn pov_scene(scene: &Scene) -> String {
    let mut text = String::new();
    let _ = writeln!(
        text,
        "// {}: POV-Ray 3.7 twin written by examples/bench_scenes.rs.",
        scene.name
    );
    let _ = writeln!(text, "#version 3.7;");
    let _ = writeln!(
        text,
        "global_settings {{ assumed_gamma 1.0 max_trace_level {} adc_bailout 0 ambient_light rgb <1, 1, 1> }}",
        scene.depth + 1
    );
    let _ = writeln!(text, "background {{ rgb {} }}", pov_vector(scene.background));
    let _ = writeln!(
        text,
        "camera {{ perspective location {} right -x*image_width/image_height up y angle {} look_at {} }}",
        pov_vector(scene.eye),
        scene.horizontal_fov,
        pov_vector(scene.look_at)
    );
    for light in &scene.lights {
        match light.soft {
            None => {
                let _ = writeln!(
                    text,
                    "light_source {{ {} color rgb <1, 1, 1> }}",
                    pov_vector(light.position)
                );
            }
            Some((radius, _)) => {
                let d = 2.0 * radius;
                let _ = writeln!(
                    text,
                    "light_source {{ {} color rgb <1, 1, 1> area_light <{d}, 0, 0>, <0, 0, {d}>, 7, 7 circular orient jitter }}",
                    pov_vector(light.position)
                );
            }
        }
    }
    let listed = if scene.grid.is_some() {
        1
    } else {
        scene.objects.len()
    };
    for object in &scene.objects[..listed] {
        match object {
            Object::Plane {
                point,
                normal,
                material,
            } => {
                let distance = point[0] * normal[0] + point[1] * normal[1] + point[2] * normal[2];
                let _ = writeln!(
                    text,
                    "plane {{ {}, {distance} {} }}",
                    pov_vector(*normal),
                    pov_texture(material)
                );
            }
            Object::Sphere {
                center,
                radius,
                material,
            } => {
                let _ = writeln!(
                    text,
                    "sphere {{ {}, {radius} {} }}",
                    pov_vector(*center),
                    pov_texture(material)
                );
            }
            Object::Hyperboloid {
                center,
                waist,
                half_height,
                material,
            } => {
                let h = *half_height;
                let cap = (waist * waist + h * h).sqrt();
                let _ = writeln!(
                    text,
                    "union {{ quadric {{ <1, -1, 1>, <0, 0, 0>, <0, 0, 0>, {} clipped_by {{ box {{ <-10, {}, -10>, <10, {h}, 10> }} }} }} disc {{ <0, {h}, 0>, <0, 1, 0>, {cap} }} disc {{ <0, {}, 0>, <0, -1, 0>, {cap} }} bounded_by {{ box {{ <{}, {}, {}>, <{}, {}, {}> }} }} {} translate {} }}",
                    -waist * waist,
                    -h,
                    -h,
                    -cap * 1.01,
                    -h * 1.01,
                    -cap * 1.01,
                    cap * 1.01,
                    h * 1.01,
                    cap * 1.01,
                    pov_texture(material),
                    pov_vector(*center)
                );
            }
        }
    }
    if let Some(n) = scene.grid {
        // The same grid as `grid`, generated by POV-Ray's own loop.
        let diffuse: Vec<String> = (0..8)
            .map(|i| format!("  {}", pov_texture(&grid_diffuse(i))))
            .collect();
        let _ = writeln!(
            text,
            "#declare Diffuse = array[8] {{\n{}\n}}",
            diffuse.join(",\n")
        );
        let _ = writeln!(text, "#declare Mirror = {}", pov_texture(&GRID_MIRROR));
        let _ = writeln!(text, "#declare N = {n};");
        let _ = writeln!(
            text,
            "#declare S = ceil(sqrt(N)); #if (S*S < N) #declare S = S + 1; #end"
        );
        let _ = writeln!(text, "#declare Sp = 20/S; #declare R = 0.35*Sp; #declare I = 0;");
        let _ = writeln!(text, "#while (I < N)");
        let _ = writeln!(text, "  #declare Row = floor(I/S); #declare Col = I - Row*S;");
        let _ = writeln!(text, "  sphere {{ <-10 + (Col+0.5)*Sp, R, -10 + (Row+0.5)*Sp>, R");
        let _ = writeln!(
            text,
            "    #if (mod(Row+Col, 2) = 0) texture {{ Diffuse[mod(Row + 2*Col, 8)] }} #else texture {{ Mirror }} #end }}"
        );
        let _ = writeln!(text, "  #declare I = I + 1;");
        let _ = writeln!(text, "#end");
    }
    text
}

/// The scene as plain data (camera, lights, materials by name, objects) for
/// renderers without a scene language of their own here: the Mitsuba 3
/// twin (`benches/mitsuba_whitted.py`) builds its scene from it.
fn json_scene(scene: &Scene) -> String {
    use serde_json::json;
    let materials: serde_json::Map<String, serde_json::Value> = materials_of(scene)
        .iter()
        .map(|m| {
            let value = json!({
                "color": m.color,
                "diffuse": m.diffuse,
                "specular": m.specular,
                "shininess": m.shininess,
                "reflect": m.reflect,
                "refractive_index": m.glass,
                "checker": m.checker.map(|(first, second)| [first, second]),
            });
            (m.name.to_string(), value)
        })
        .collect();
    let objects: Vec<serde_json::Value> = scene
        .objects
        .iter()
        .map(|object| match object {
            Object::Plane {
                point,
                normal,
                material,
            } => json!({"type": "plane", "point": point, "normal": normal, "material": material.name}),
            Object::Sphere {
                center,
                radius,
                material,
            } => json!({"type": "sphere", "center": center, "radius": radius, "material": material.name}),
            Object::Hyperboloid {
                center,
                waist,
                half_height,
                material,
            } => json!({
                "type": "capped_hyperboloid",
                "center": center,
                "waist": waist,
                "half_height": half_height,
                "material": material.name,
            }),
        })
        .collect();
    let lights: Vec<serde_json::Value> = scene
        .lights
        .iter()
        .map(|light| {
            json!({
                "position": light.position,
                "radius": light.soft.map_or(0.0, |(radius, _)| radius),
                "shadow_rays": light.soft.map_or(1, |(_, rays)| rays),
            })
        })
        .collect();
    let description = json!({
        "name": scene.name,
        "width": WIDTH,
        "height": HEIGHT,
        "spp": scene.spp,
        "reflection_depth": scene.depth,
        "background": scene.background,
        "ambient": AMBIENT,
        "early_exit": scene.early_exit,
        "camera": {"eye": scene.eye, "look_at": scene.look_at, "horizontal_fov": scene.horizontal_fov},
        "lights": lights,
        "materials": materials,
        "objects": objects,
    });
    serde_json::to_string(&description).expect("plain data serialises")
}

fn write(path: &Path, text: &str) {
    if let Err(error) = std::fs::write(path, text) {
        eprintln!("cannot write {}: {error}", path.display());
        std::process::exit(1);
    }
}

fn main() {
    let mut arguments = std::env::args().skip(1);
    let Some(out) = arguments.next().map(PathBuf::from) else {
        eprintln!("usage: bench_scenes OUTDIR [N ...]");
        std::process::exit(2);
    };
    let sizes: Vec<usize> = arguments.filter_map(|a| a.parse().ok()).collect();
    let sizes = if sizes.is_empty() {
        vec![100, 1_000, 10_000, 100_000]
    } else {
        sizes
    };
    if let Err(error) = std::fs::create_dir_all(&out) {
        eprintln!("cannot create {}: {error}", out.display());
        std::process::exit(1);
    }
    for scene in scenes(&sizes) {
        write(&out.join(format!("{}.ron", scene.name)), &ron_scene(&scene));
        write(&out.join(format!("{}.pov", scene.name)), &pov_scene(&scene));
        write(&out.join(format!("{}.json", scene.name)), &json_scene(&scene));
    }
    println!("{}", out.display());
}
