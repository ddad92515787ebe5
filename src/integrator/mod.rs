//! Integrators: the colour seen along a camera ray.
//!
//! [`whitted`] is the report's recursive Whitted tracer (run as a work list,
//! so 400 bounces need no stack); [`visibility`] decides how much of a light
//! a shading point sees. A new integrator (a path tracer, say) goes here as
//! a module with its own `trace_camera_ray`, reading the world through
//! `World::intersect`/`occluded` and materials through `shading`. Nothing
//! here knows about files, pixels or threads.

pub mod differentials;
pub mod disc_pattern;
pub mod media;
pub mod packet_shading;
pub mod visibility;
pub mod whitted;

pub use whitted::{
    LightOutcome, MIN_RAY_WEIGHT, NoObserver, RayKind, TraceObserver, TraceScratch, trace_camera_ray,
    trace_camera_ray_observed, trace_camera_ray_with_first_hit,
};

/// Rays cast, by kind, and non-finite values caught.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayCounts {
    pub camera: u64,
    pub shadow: u64,
    pub reflection: u64,
    pub refraction: u64,
    /// Light visibility estimates (shading point and light pairs that cast
    /// shadow rays); `shadow / light_queries` is the mean number of shadow
    /// rays per shading point and light.
    pub light_queries: u64,
    /// Pixel samples that came out NaN or infinite and were replaced by
    /// black. Zero on every committed scene; non-zero means a bug.
    pub non_finite_samples: u64,
}

impl RayCounts {
    pub fn total(&self) -> u64 {
        self.camera + self.shadow + self.reflection + self.refraction
    }
}

impl std::ops::AddAssign for RayCounts {
    fn add_assign(&mut self, other: RayCounts) {
        self.camera += other.camera;
        self.shadow += other.shadow;
        self.reflection += other.reflection;
        self.refraction += other.refraction;
        self.light_queries += other.light_queries;
        self.non_finite_samples += other.non_finite_samples;
    }
}
