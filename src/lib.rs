//! rtx: a declarative scene-file Whitted ray tracer.
pub mod quadratic;
pub mod ray;
pub mod shapes;
pub mod transform;
