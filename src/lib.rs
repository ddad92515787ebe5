//! rtx: a declarative scene-file Whitted ray tracer.
pub mod camera;
pub mod color;
pub mod light;
pub mod material;
pub mod quadratic;
pub mod ray;
pub mod scene;
pub mod shapes;
pub mod transform;
