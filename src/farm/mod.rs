//! Render farms: one image split into tiles that separate processes (a
//! Slurm job array, a Kubernetes Indexed Job) render, then merged.
//!
//! **Why tiles merge exactly.** Every pixel is computed from its own
//! samples only (a box filter inside the pixel) and every random number is
//! keyed by the pixel's position in the full image and the seed, so a
//! tile's pixels are the full render's pixels, already tone-mapped and
//! quantised the same way. Tiles can therefore be written in the final
//! format (8-bit or 16-bit PNG) and merged by copying pixels: the merged
//! file is byte-identical to a one-machine `rtx render`. No float film has
//! to travel between machines, so EXR tiles are not needed; merging EXR is
//! not offered, because EXR files carry no provenance here.
//!
//! **Why cost-balanced bands.** A tile is a band of whole rows. Equal
//! bands give a sky strip the same share as a glass sphere; instead
//! [`plan`] traces a small fixed probe (one sample at a grid of pixels)
//! and cuts the rows where the estimated ray count reaches each 1/N share.
//! Every task computes the same plan from the scene alone (it is
//! deterministic), so tasks need no shared state: task K renders band K.
//!
//! **Why provenance decides a merge.** Each tile carries the scene, asset
//! and settings hashes, the build, the seed, the full image's size, its
//! own rectangle and `K/N` ([`crate::provenance`]). [`merge`] refuses tiles
//! that disagree, overlap or leave pixels uncovered, and names the missing
//! tile indices so that only those are resubmitted.

pub mod merge;
pub mod plan;

pub use merge::{MergedImage, TileImage, merge_tiles, read_tile};
pub use plan::{PlannedTile, TileIndex, TilePlan, TileSplit, plan_tiles};

use std::path::PathBuf;

/// Why a tile plan or a merge cannot be made. Every case is a problem
/// with the input (exit status 2), except [`FarmError::Render`].
#[derive(Debug, thiserror::Error)]
pub enum FarmError {
    #[error("--tiles {count}: the image has {height} rows; give between 1 and {height} tiles")]
    TileCount { count: u32, height: u32 },
    #[error("--tile {index}/{count}: tile indices run from 0 to {}; give K/N with K < N", count.saturating_sub(1))]
    TileIndex { index: u32, count: u32 },
    #[error("cannot plan tiles: {0}")]
    Render(#[from] crate::render::RenderError),
    #[error("cannot read tile {}: {message}", path.display())]
    Read { path: PathBuf, message: String },
    #[error("{} carries no rtx provenance (rtx-region, rtx-resolution); only PNG files written by `rtx render` can be merged", path.display())]
    NoProvenance { path: PathBuf },
    #[error("{} is not from the same render as {}: {} differ{}", path.display(), first.display(), fields.join(", "), if fields.len() == 1 { "s" } else { "" })]
    Mismatch {
        path: PathBuf,
        first: PathBuf,
        fields: Vec<String>,
    },
    #[error("{} holds {actual} samples per channel and {} holds {expected}; render every tile with the same --format", path.display(), first.display())]
    BitDepth {
        path: PathBuf,
        first: PathBuf,
        expected: String,
        actual: String,
    },
    #[error("{}: its region {region} does not fit the {resolution} image, or its pixels do not match the region", path.display())]
    BadRegion {
        path: PathBuf,
        region: String,
        resolution: String,
    },
    #[error("{} and {} overlap ({} and {}); give each tile once", first.display(), second.display(), first_region, second_region)]
    Overlap {
        first: PathBuf,
        second: PathBuf,
        first_region: String,
        second_region: String,
    },
    #[error("{} is tile {index}/{count} but other tiles are of {expected} tiles; merge the tiles of one plan", path.display())]
    TileCountMismatch {
        path: PathBuf,
        index: u32,
        count: u32,
        expected: u32,
    },
    #[error("missing tile{} {} of {count}; render {} again (Slurm: sbatch --array={})", if missing.len() == 1 { "" } else { "s" }, list(missing), if missing.len() == 1 { "it" } else { "them" }, list(missing))]
    MissingTiles { missing: Vec<u32>, count: u32 },
    #[error(
        "the tiles leave {uncovered} pixels of the {resolution} image uncovered, first at ({x}, {y}); add the tile that holds them"
    )]
    Uncovered {
        uncovered: u64,
        resolution: String,
        x: u32,
        y: u32,
    },
    #[error("cannot write {}: merged images are PNG (8- or 16-bit, as the tiles); name the output .png", path.display())]
    MergeFormat { path: PathBuf },
    #[error("no tiles to merge; give the tile files")]
    NoTiles,
}

/// `3,7,9`.
fn list(indices: &[u32]) -> String {
    indices.iter().map(u32::to_string).collect::<Vec<_>>().join(",")
}
