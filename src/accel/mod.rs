//! Ray queries against the world's primitives: `intersect` (the nearest
//! hit) and `occluded` (any hit, for shadow rays).
//!
//! This is where acceleration structures live. Today there is one, the
//! [`linear`] scan; a new one is a module here plus a variant of
//! [`Accelerator`], and must return exactly the hits the linear scan returns.
//! The folder depends on `geometry` only: it never sees materials or lights.

pub mod linear;
pub mod primitive;

pub use primitive::{Primitive, SurfaceHit};

use crate::geometry::ray::Ray;

/// How the world answers ray queries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Accelerator {
    /// Test every primitive.
    #[default]
    Linear,
}

impl Accelerator {
    /// The nearest hit along `ray` within `(0, ray.t_max)`.
    #[inline]
    pub fn intersect(&self, primitives: &[Primitive], ray: &Ray) -> Option<SurfaceHit> {
        match self {
            Accelerator::Linear => linear::intersect(primitives, ray),
        }
    }

    /// Whether anything lies along `ray` within `(0, ray.t_max)`.
    #[inline]
    pub fn occluded(&self, primitives: &[Primitive], ray: &Ray) -> bool {
        match self {
            Accelerator::Linear => linear::occluded(primitives, ray),
        }
    }
}
