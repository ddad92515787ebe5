//! Analysis tools built on top of rendering: they call the renderer and
//! look at its films and images, and the renderer never calls them.
//!
//! - [`metrics`]: RMSE, PSNR and friends, for linear films and 8-bit images.
//! - [`diff`]: `rtx diff` (tolerances, heat maps, provenance) and the
//!   snapshot tests' judge.
//! - [`convergence`]: `rtx converge`, error against run time.
//! - [`plot`]: a dependency-free log-log chart.

pub mod convergence;
pub mod diff;
pub mod explain;
pub mod metrics;
pub mod plot;
