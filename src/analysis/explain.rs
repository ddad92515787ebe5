//! `rtx explain`: the ray tree of one pixel, and its colour as a sum of
//! terms.
//!
//! It answers "why is this pixel black?". The pixel is computed by the
//! renderer's own [`render_pixel_observed`], with an observer that records
//! every ray (kind, origin, direction, weight, what it hit, where in the
//! scene file, the material, the distance), every Fresnel or reflectivity
//! share, and every term added to the colour: the ambient term and each
//! light's, with its shadow-ray result, or the background for a miss. The
//! explained colour is therefore the rendered one bit for bit, and the
//! terms sum to it up to rounding (the tracer adds `factor * (a + b)`, the
//! terms list `factor * a` and `factor * b`).

use glam::DVec3;
use serde::Serialize;

use crate::accel::SurfaceHit;
use crate::color::Color;
use crate::geometry::ray::Ray;
use crate::integrator::{LightOutcome, RayKind, TraceObserver, TraceScratch};
use crate::render::{RenderSettings, RowStats, render_pixel_observed};
use crate::world::World;

/// One pixel, explained.
#[derive(Clone, Debug, Serialize)]
pub struct PixelExplanation {
    pub x: u32,
    pub y: u32,
    pub samples: Vec<SampleExplanation>,
    /// The pixel's linear colour: the mean of the samples, as rendered.
    pub color: [f64; 3],
    /// The sum of every term of every sample, divided by the sample count.
    pub sum_of_terms: [f64; 3],
    /// The 8-bit sRGB value a PNG of the render holds.
    pub srgb8: [u8; 3],
}

/// One camera sample and the rays it caused, in tracing order.
#[derive(Clone, Debug, Serialize)]
pub struct SampleExplanation {
    pub index: u32,
    /// Where on the film the camera ray starts (pixel units).
    pub film: [f64; 2],
    pub rays: Vec<RayRecord>,
    /// The sample's colour as it enters the pixel's mean.
    pub color: [f64; 3],
}

/// One ray.
#[derive(Clone, Debug, Serialize)]
pub struct RayRecord {
    /// Its number within the sample, from 0 (the camera ray).
    pub id: usize,
    /// The ray that spawned it.
    pub parent: Option<usize>,
    pub kind: &'static str,
    pub depth: u32,
    pub origin: [f64; 3],
    pub direction: [f64; 3],
    /// The Fresnel (or reflectivity) share of its parent's weight; 1 for
    /// the camera ray and for rays going on past a false interface.
    pub share: [f64; 3],
    /// Its weight in the pixel's sample.
    pub weight: [f64; 3],
    /// What it met.
    pub outcome: RayOutcome,
    /// Secondary rays too weak to trace (below the weight limit).
    pub dropped: Vec<DroppedRay>,
}

/// What a ray met.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum RayOutcome {
    /// Left the scene: the background, times the ray's weight.
    Missed {
        term: [f64; 3],
    },
    Hit(HitRecord),
}

/// A ray's hit.
#[derive(Clone, Debug, Serialize)]
pub struct HitRecord {
    /// The element path (`objects[3]`) of the object hit.
    pub element: String,
    /// `line:column` of that element in the scene file.
    pub location: Option<String>,
    pub material: String,
    pub distance: f64,
    pub position: [f64; 3],
    pub normal: [f64; 3],
    /// The weight after attenuation along the segment (Beer's law,
    /// reflection falloff).
    pub attenuated_weight: [f64; 3],
    /// Weight times the base colour (texture): the local terms' factor.
    pub factor: [f64; 3],
    /// It went on unshaded past a false interface.
    pub false_interface: bool,
    /// The terms this hit adds to the sample, already times `factor`.
    pub terms: Vec<Term>,
}

/// One term of a hit's colour.
#[derive(Clone, Debug, Serialize)]
pub struct Term {
    /// `ambient`, or `lights[i]`.
    pub source: String,
    /// What became of the light: `lit`, `shadowed`, `partly lit`,
    /// `below the horizon`, `at the light`, `outside the cone`,
    /// `shadows off`; empty for the ambient term.
    pub light: String,
    /// Fraction of the light seen, and the shadow rays cast for it.
    pub visibility: Option<f64>,
    pub shadow_rays: u32,
    pub value: [f64; 3],
}

/// A secondary ray that was not traced.
#[derive(Clone, Debug, Serialize)]
pub struct DroppedRay {
    pub kind: &'static str,
    pub share: [f64; 3],
    pub weight: [f64; 3],
}

fn triple(v: DVec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn kind_name(kind: RayKind) -> &'static str {
    match kind {
        RayKind::Camera => "camera",
        RayKind::Reflection => "reflection",
        RayKind::Refraction => "refraction",
    }
}

/// Records the events of [`TraceObserver`] into [`SampleExplanation`]s.
struct Recorder<'w> {
    world: &'w World,
    samples: Vec<SampleExplanation>,
    /// Mirror of the tracer's work list: (parent id, share) of each
    /// queued ray, popped when the tracer takes it.
    queued: Vec<(Option<usize>, Color)>,
    /// Unscaled local terms of the current hit, until `shaded` scales them.
    local_terms: Vec<Term>,
}

impl Recorder<'_> {
    fn current_sample(&mut self) -> &mut SampleExplanation {
        self.samples.last_mut().expect("a sample has started")
    }

    fn current_ray(&mut self) -> &mut RayRecord {
        self.current_sample().rays.last_mut().expect("a ray has started")
    }

    fn current_hit(&mut self) -> Option<&mut HitRecord> {
        match &mut self.current_ray().outcome {
            RayOutcome::Hit(hit) => Some(hit),
            RayOutcome::Missed { .. } => None,
        }
    }
}

impl TraceObserver for Recorder<'_> {
    fn sample_started(&mut self, sample: u32, film: (f64, f64)) {
        self.queued.clear();
        self.samples.push(SampleExplanation {
            index: sample,
            film: [film.0, film.1],
            rays: Vec::new(),
            color: [0.0; 3],
        });
    }

    fn sample_finished(&mut self, color: Color) {
        self.current_sample().color = triple(color);
    }

    fn ray_started(&mut self, kind: RayKind, depth: u32, ray: &Ray, weight: Color) {
        let (parent, share) = self.queued.pop().unwrap_or((None, Color::ONE));
        let sample = self.current_sample();
        let id = sample.rays.len();
        sample.rays.push(RayRecord {
            id,
            parent,
            kind: kind_name(kind),
            depth,
            origin: triple(ray.origin),
            direction: triple(ray.direction),
            share: triple(share),
            weight: triple(weight),
            outcome: RayOutcome::Missed { term: [0.0; 3] },
            dropped: Vec::new(),
        });
    }

    fn ray_missed(&mut self, term: Color) {
        self.current_ray().outcome = RayOutcome::Missed { term: triple(term) };
    }

    fn ray_hit(&mut self, hit: &SurfaceHit, weight: Color) {
        let world = self.world;
        let material = world.material_index(hit);
        let primitive = &world.primitives[hit.primitive];
        let element = world.elements.get(primitive.element as usize);
        self.current_ray().outcome = RayOutcome::Hit(HitRecord {
            element: element.map_or_else(|| "?".to_string(), |e| e.path.clone()),
            location: element.and_then(|e| e.location).map(|l| l.to_string()),
            material: world.materials[material].name.clone(),
            distance: hit.distance,
            position: triple(hit.point.position),
            normal: triple(hit.point.normal),
            attenuated_weight: triple(weight),
            factor: [0.0; 3],
            false_interface: false,
            terms: Vec::new(),
        });
        self.local_terms.clear();
    }

    fn passed_false_interface(&mut self) {
        if let Some(hit) = self.current_hit() {
            hit.false_interface = true;
        }
    }

    fn ambient_term(&mut self, term: Color) {
        self.local_terms.push(Term {
            source: "ambient".to_string(),
            light: String::new(),
            visibility: None,
            shadow_rays: 0,
            value: triple(term),
        });
    }

    fn light_term(&mut self, light: usize, outcome: LightOutcome, term: Color) {
        let (description, visibility, shadow_rays) = match outcome {
            LightOutcome::BelowHorizon => ("below the horizon", None, 0),
            LightOutcome::AtTheLight => ("at the light", None, 0),
            LightOutcome::OutsideCone => ("outside the cone", None, 0),
            LightOutcome::NotShadowTested => ("shadows off", Some(1.0), 0),
            LightOutcome::NoDirectResponse => ("material reflects no direct light", None, 0),
            LightOutcome::Tested { fraction, rays_cast } => (
                if fraction == 0.0 {
                    "shadowed"
                } else if fraction == 1.0 {
                    "lit"
                } else {
                    "partly lit"
                },
                Some(fraction),
                rays_cast,
            ),
        };
        self.local_terms.push(Term {
            source: format!("lights[{light}]"),
            light: description.to_string(),
            visibility,
            shadow_rays,
            value: triple(term),
        });
    }

    fn shaded(&mut self, factor: Color, _local: Color) {
        let mut terms = std::mem::take(&mut self.local_terms);
        for term in &mut terms {
            let value = DVec3::from_array(term.value) * factor;
            term.value = triple(value);
        }
        if let Some(hit) = self.current_hit() {
            hit.factor = triple(factor);
            hit.terms = terms;
        }
    }

    fn ray_queued(&mut self, kind: RayKind, share: Color, weight: Color, queued: bool) {
        let parent = self.current_sample().rays.len().checked_sub(1);
        if queued {
            self.queued.push((parent, share));
        } else {
            self.current_ray().dropped.push(DroppedRay {
                kind: kind_name(kind),
                share: triple(share),
                weight: triple(weight),
            });
        }
    }
}

/// Explains pixel `(x, y)` of the full image: the same samples and rays
/// as the render, recorded.
pub fn explain_pixel(world: &World, settings: &RenderSettings, x: u32, y: u32) -> PixelExplanation {
    let mut recorder = Recorder {
        world,
        samples: Vec::new(),
        queued: Vec::new(),
        local_terms: Vec::new(),
    };
    let mut scratch = TraceScratch::default();
    let mut stats = RowStats::default();
    let color = render_pixel_observed(world, settings, x, y, &mut scratch, &mut stats, &mut recorder);
    let mut sum = DVec3::ZERO;
    for sample in &recorder.samples {
        for ray in &sample.rays {
            match &ray.outcome {
                RayOutcome::Missed { term } => sum += DVec3::from_array(*term),
                RayOutcome::Hit(hit) => {
                    for term in &hit.terms {
                        sum += DVec3::from_array(term.value);
                    }
                }
            }
        }
    }
    let count = recorder.samples.len().max(1) as f64;
    let film = crate::film::Framebuffer {
        width: 1,
        height: 1,
        pixels: vec![color],
    };
    let srgb = film.to_srgb8();
    PixelExplanation {
        x,
        y,
        samples: recorder.samples,
        color: triple(color),
        sum_of_terms: triple(sum / count),
        srgb8: [srgb[0], srgb[1], srgb[2]],
    }
}

fn show(v: [f64; 3]) -> String {
    format!("({:.6}, {:.6}, {:.6})", v[0], v[1], v[2])
}

impl PixelExplanation {
    /// The explanation for people: one block per ray, indented by depth.
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        let mut line = |text: String| {
            out.push_str(&text);
            out.push('\n');
        };
        line(format!(
            "pixel ({}, {}): {} sample{}",
            self.x,
            self.y,
            self.samples.len(),
            if self.samples.len() == 1 { "" } else { "s" }
        ));
        let mut terms = 0usize;
        for sample in &self.samples {
            line(format!(
                "sample {} through film ({:.4}, {:.4}): colour {}",
                sample.index,
                sample.film[0],
                sample.film[1],
                show(sample.color)
            ));
            for ray in &sample.rays {
                let indent = "  ".repeat(ray.depth as usize + 1);
                let from = ray.parent.map_or(String::new(), |p| format!(" from #{p}"));
                line(format!(
                    "{indent}#{} {} ray{from}: origin {}, direction {}, share {}, weight {}",
                    ray.id,
                    ray.kind,
                    show(ray.origin),
                    show(ray.direction),
                    show(ray.share),
                    show(ray.weight)
                ));
                match &ray.outcome {
                    RayOutcome::Missed { term } => {
                        terms += 1;
                        line(format!(
                            "{indent}  missed: background x weight = + {}",
                            show(*term)
                        ));
                    }
                    RayOutcome::Hit(hit) => {
                        line(format!(
                            "{indent}  hit {}{} material \"{}\" at distance {:.6}, point {}, normal {}",
                            hit.element,
                            hit.location
                                .as_ref()
                                .map_or(String::new(), |l| format!(" (line {l})")),
                            hit.material,
                            hit.distance,
                            show(hit.position),
                            show(hit.normal)
                        ));
                        if hit.false_interface {
                            line(format!(
                                "{indent}  a false interface (leaving a medium the ray is not innermost in): goes on unshaded"
                            ));
                        }
                        if !hit.terms.is_empty() {
                            line(format!(
                                "{indent}  weight after attenuation {}, x base colour = factor {}",
                                show(hit.attenuated_weight),
                                show(hit.factor)
                            ));
                        }
                        for term in &hit.terms {
                            terms += 1;
                            let what = if term.light.is_empty() {
                                term.source.clone()
                            } else if term.shadow_rays > 0 {
                                format!(
                                    "{}: {} ({} of {} shadow ray{} unblocked)",
                                    term.source,
                                    term.light,
                                    term.visibility.map_or("?".to_string(), |v| format!("{v:.4}")),
                                    term.shadow_rays,
                                    if term.shadow_rays == 1 { "" } else { "s" }
                                )
                            } else {
                                format!("{}: {}", term.source, term.light)
                            };
                            line(format!("{indent}  {what} = + {}", show(term.value)));
                        }
                    }
                }
                for dropped in &ray.dropped {
                    line(format!(
                        "{indent}  {} ray not traced: weight {} is below the limit",
                        dropped.kind,
                        show(dropped.weight)
                    ));
                }
            }
        }
        line(format!(
            "sum of {terms} terms / {} sample{} = {}",
            self.samples.len(),
            if self.samples.len() == 1 { "" } else { "s" },
            show(self.sum_of_terms)
        ));
        line(format!(
            "rendered pixel {} = sRGB ({}, {}, {})",
            show(self.color),
            self.srgb8[0],
            self.srgb8[1],
            self.srgb8[2]
        ));
        out
    }
}
