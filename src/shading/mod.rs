//! Shading: what surfaces and lights do with light.
//!
//! - [`material`]: Phong coefficients, reflection, refraction, presets.
//! - [`fresnel`]: reflection and refraction directions and the Fresnel split.
//! - [`light`]: point and spot lights.
//! - [`texture`]: image and procedural textures looked up at (u, v).
//!
//! A new material property goes in `material` (and its file syntax in
//! `scene::description`, its checks in `scene::validate::materials`). This
//! folder depends on `geometry` and `color` only; it never traces rays.

pub mod fresnel;
pub mod light;
pub mod material;
pub mod texture;
