//! rtx: a declarative scene-file Whitted ray tracer.
//!
//! Data flows one way, and the modules are the stages it passes through:
//!
//! ```text
//! scene text ─▶ scene::description ─▶ scene::validate ─▶ world::World + render::RenderSettings
//!                                         └─▶ scene::assets (files read once)
//! World ─▶ accel (ray queries) ◀─ integrator (Whitted) ◀─ render (pixels, threads) ─▶ film ─▶ output
//! ```
//!
//! - [`geometry`]: rays, transforms, bounds, shapes; depends on nothing.
//! - [`accel`]: nearest-hit and any-hit queries over primitives.
//! - [`shading`]: materials, Fresnel, lights, textures.
//! - [`integrator`]: the colour along a camera ray.
//! - [`sampling`]: deterministic sample patterns keyed by pixel and seed.
//! - [`camera`], [`film`], [`render`]: the render loop and its settings.
//! - [`cpu_features`]: the run-time choice of code built for newer CPUs.
//! - [`output`], [`provenance`]: atomic image files that say where they
//!   came from.
//! - [`scene`]: scene files to a validated world.
//! - [`watch`]: `rtx watch` (re-render on save) and its preview page.
//! - [`farm`]: tile plans and merges for render farms (Slurm arrays).
//! - [`analysis`]: metrics, `rtx diff`, `rtx converge`; built on top of
//!   rendering, never called by it.
//!
//! `docs/architecture.md` has the rule for each folder and walk-throughs for
//! adding a shape, a material or an output format. The `rtx` binary is a
//! thin command line over these calls.

pub mod accel;
pub mod analysis;
pub mod bounded_read;
pub mod camera;
pub mod color;
pub mod cpu_features;
pub mod farm;
pub mod film;
pub mod geometry;
pub mod integrator;
pub mod output;
pub mod provenance;
pub mod render;
pub mod sampling;
pub mod scene;
pub mod shading;
pub mod watch;
pub mod world;
