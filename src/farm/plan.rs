//! Tile plans: which band of rows each of N tasks renders.

use rayon::prelude::*;

use super::FarmError;
use crate::integrator::TraceScratch;
use crate::render::{PixelRect, RenderSettings, RowStats, SamplingSettings, render_pixel};
use crate::world::World;

/// Columns of the cost probe (fewer when the image is narrower).
pub const PROBE_COLUMNS: u32 = 64;
/// Rows of the cost probe (fewer when the image is shorter); rows between
/// probe rows take the cost of the nearest one above.
pub const PROBE_ROWS: u32 = 512;

/// `K/N`: tile K of N, counted from 0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TileIndex {
    pub index: u32,
    pub count: u32,
}

impl TileIndex {
    /// Parses `K/N`; `None` unless both are whole numbers.
    pub fn parse(text: &str) -> Option<TileIndex> {
        let (index, count) = text.split_once('/')?;
        Some(TileIndex {
            index: index.trim().parse().ok()?,
            count: count.trim().parse().ok()?,
        })
    }
}

/// How the rows are shared out.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TileSplit {
    /// Bands of equal estimated cost (the default).
    #[default]
    Cost,
    /// Bands of equal height, for comparison.
    Rows,
}

/// One tile of a plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannedTile {
    pub rect: PixelRect,
    /// The probe's estimate of this tile's share of all rays, 0 to 1.
    pub estimated_share: f64,
}

/// Tiles that cover the image once, top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct TilePlan {
    pub tiles: Vec<PlannedTile>,
    /// Probe pixels traced to estimate the costs (0 for [`TileSplit::Rows`]).
    pub probe_pixels: u64,
}

/// The plan of `count` tiles for this render. It depends only on the world
/// and the settings (never on `threads`), so every task of a farm render
/// computes the same plan on its own.
pub fn plan_tiles(
    world: &World,
    settings: &RenderSettings,
    count: u32,
    split: TileSplit,
    threads: Option<usize>,
) -> Result<TilePlan, FarmError> {
    let (width, height) = (settings.camera.width, settings.camera.height);
    if count == 0 || count > height {
        return Err(FarmError::TileCount { count, height });
    }
    let (row_costs, probe_pixels) = match split {
        TileSplit::Rows => (vec![1.0; height as usize], 0),
        TileSplit::Cost => probe_row_costs(world, settings, threads)?,
    };
    let total: f64 = row_costs.iter().sum();
    let mut tiles = Vec::with_capacity(count as usize);
    let mut start = 0u32;
    let mut cumulative = 0.0;
    for tile in 0..count {
        let remaining_tiles = count - tile - 1;
        // Leave at least one row for each later tile.
        let last_end = height - remaining_tiles;
        let target = total * f64::from(tile + 1) / f64::from(count);
        let mut end = start + 1;
        let mut tile_cost = row_costs[start as usize];
        while end < last_end && cumulative + tile_cost < target {
            // Stop before a row if stopping there lands nearer the target.
            let next = row_costs[end as usize];
            if (cumulative + tile_cost + next - target).abs() > (target - cumulative - tile_cost).abs()
                && cumulative + tile_cost + next > target
            {
                break;
            }
            tile_cost += next;
            end += 1;
        }
        if tile == count - 1 {
            while end < height {
                tile_cost += row_costs[end as usize];
                end += 1;
            }
        }
        tiles.push(PlannedTile {
            rect: PixelRect {
                x: 0,
                y: start,
                width,
                height: end - start,
            },
            estimated_share: if total > 0.0 { tile_cost / total } else { 0.0 },
        });
        cumulative += tile_cost;
        start = end;
    }
    Ok(TilePlan { tiles, probe_pixels })
}

/// The estimated rays of each image row, from one sample at each of a
/// grid of probe pixels; and the number of probe pixels.
fn probe_row_costs(
    world: &World,
    settings: &RenderSettings,
    threads: Option<usize>,
) -> Result<(Vec<f64>, u64), FarmError> {
    let (width, height) = (settings.camera.width, settings.camera.height);
    let columns = width.min(PROBE_COLUMNS);
    let rows = height.min(PROBE_ROWS);
    // One centred sample per probe pixel: the cost of a pixel is about
    // proportional to its sample count, which is the same everywhere
    // (under a noise target it is not, but the plan must not depend on
    // samples: every task computes it alone, and `rtx plan` without the
    // target must list the same bands).
    let probe_settings = settings.with_sampling(
        SamplingSettings {
            samples_per_pixel: 1,
            replicates: 1,
            budget: crate::render::SampleBudget::Fixed,
            ..settings.sampling
        },
        0,
    );
    let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|error| crate::render::RenderError::ThreadPool {
            threads,
            message: error.to_string(),
        })?;
    let probe_row_y = |row: u32| ((u64::from(row) * u64::from(height)) / u64::from(rows)) as u32;
    let probe_costs: Vec<f64> = pool.install(|| {
        (0..rows)
            .into_par_iter()
            .map_init(TraceScratch::default, |scratch, row| {
                let y = probe_row_y(row);
                let mut stats = RowStats::default();
                for column in 0..columns {
                    let x =
                        ((u64::from(column) * 2 + 1) * u64::from(width) / (2 * u64::from(columns))) as u32;
                    render_pixel(world, &probe_settings, x, y, scratch, &mut stats);
                }
                stats.counts.total() as f64
            })
            .collect()
    });
    // Each image row takes the cost of the last probe row at or above it.
    let mut row_costs = Vec::with_capacity(height as usize);
    let mut probe = 0u32;
    for y in 0..height {
        while probe + 1 < rows && probe_row_y(probe + 1) <= y {
            probe += 1;
        }
        row_costs.push(probe_costs[probe as usize]);
    }
    Ok((row_costs, u64::from(rows) * u64::from(columns)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{SceneOverrides, load_scene_text};

    fn plan_of(text: &str, count: u32, split: TileSplit, threads: usize) -> TilePlan {
        let loaded = load_scene_text(text, "t.ron", &SceneOverrides::default()).expect("valid");
        plan_tiles(&loaded.world, &loaded.settings, count, split, Some(threads)).expect("plan")
    }

    const SKY_AND_GLASS: &str = "(camera: (eye: (0, 0, 5), look_at: (0, 0, 0), width: 40, height: 60),
        render: (mode: [Shadow, Reflection, Refraction]),
        lights: [Point(position: (2, 4, 5))],
        objects: [Sphere(center: (0, -1.2, 0), radius: 1, material: \"glass\")])";

    #[test]
    fn tiles_cover_every_row_once_in_order() {
        for count in [1, 2, 3, 7, 60] {
            let plan = plan_of(SKY_AND_GLASS, count, TileSplit::Cost, 2);
            assert_eq!(plan.tiles.len(), count as usize);
            let mut next = 0;
            for tile in &plan.tiles {
                assert_eq!(tile.rect.y, next);
                assert!(tile.rect.height >= 1);
                assert_eq!((tile.rect.x, tile.rect.width), (0, 40));
                next += tile.rect.height;
            }
            assert_eq!(next, 60);
        }
    }

    #[test]
    fn the_plan_is_the_same_for_any_thread_count() {
        assert_eq!(
            plan_of(SKY_AND_GLASS, 4, TileSplit::Cost, 1),
            plan_of(SKY_AND_GLASS, 4, TileSplit::Cost, 3)
        );
    }

    #[test]
    fn cost_bands_are_short_over_the_glass_and_tall_over_the_sky() {
        // The glass sphere fills the lower half; the upper half is sky.
        let plan = plan_of(SKY_AND_GLASS, 2, TileSplit::Cost, 2);
        assert!(
            plan.tiles[0].rect.height > plan.tiles[1].rect.height,
            "{:?}",
            plan.tiles
        );
        let rows = plan_of(SKY_AND_GLASS, 2, TileSplit::Rows, 2);
        assert_eq!(rows.tiles[0].rect.height, 30);
    }

    #[test]
    fn more_tiles_than_rows_is_refused() {
        let loaded = load_scene_text(SKY_AND_GLASS, "t.ron", &SceneOverrides::default()).expect("valid");
        for count in [0, 61] {
            assert!(matches!(
                plan_tiles(&loaded.world, &loaded.settings, count, TileSplit::Cost, Some(1)),
                Err(FarmError::TileCount { .. })
            ));
        }
    }
}
