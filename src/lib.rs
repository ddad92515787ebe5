//! rtx: a declarative scene-file Whitted ray tracer.
//!
//! The pipeline is: scene text ([`scene::description`], what the file says)
//! → validation ([`scene::load`]) → runtime [`scene::Scene`] (what the tracer
//! needs) → [`render::render`] (parallel rows, one [`tracer`] core) →
//! [`output::write_image_atomically`]. The `rtx` binary is a thin command
//! line over these calls.

pub mod camera;
pub mod color;
pub mod convergence;
pub mod image_diff;
pub mod image_metrics;
pub mod light;
pub mod material;
pub mod output;
pub mod plot;
pub mod provenance;
pub mod quadratic;
pub mod ray;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod shapes;
pub mod texture;
pub mod tracer;
pub mod transform;
pub mod visibility;
