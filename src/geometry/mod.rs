//! Geometry: rays, transforms, bounds and the closed set of shapes.
//!
//! Everything here is pure f64 math on `glam` vectors. It knows nothing of
//! materials, lights, sampling or scene files, and must not depend on any
//! other module of the crate: shading, acceleration and integration build on
//! it, never the other way round.
//!
//! - [`ray`]: rays, surface points and the one rule that offsets secondary
//!   ray origins past the error bound of a hit.
//! - [`lanes`]: four numbers side by side, for code run on one or four.
//! - [`math`]: guarded `sqrt`/`acos`, exact products, tangent frames.
//! - [`quadratic`]: the stable quadratic solution every quadric uses.
//! - [`transform`]: object-from-world maps, inverted once at load.
//! - [`bounds`]: conservative bounding volumes.
//! - [`shapes`]: where a new shape goes (see `docs/architecture.md`).
//! - [`triangle`]: watertight ray/triangle intersection for meshes.

pub mod bounds;
pub mod lanes;
pub mod math;
pub mod quadratic;
pub mod ray;
pub mod shapes;
pub mod transform;
pub mod triangle;
