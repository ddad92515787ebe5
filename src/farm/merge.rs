//! Merging tiles: check that they belong together, then copy pixels.

use std::path::{Path, PathBuf};

use super::FarmError;
use crate::provenance::Provenance;
use crate::render::PixelRect;

/// Largest tile file read; a tile is at most a full image.
const MAX_TILE_FILE_BYTES: u64 = 2 << 30;

/// One tile as read from its PNG file.
#[derive(Clone, Debug)]
pub struct TileImage {
    pub path: PathBuf,
    pub provenance: Provenance,
    pub rect: PixelRect,
    /// 16-bit samples (big-endian, as in the PNG) rather than 8-bit.
    pub sixteen_bit: bool,
    /// RGB samples, row by row.
    pub samples: Vec<u8>,
}

/// The merged image, ready to be written as a PNG.
#[derive(Clone, Debug)]
pub struct MergedImage {
    pub width: u32,
    pub height: u32,
    pub sixteen_bit: bool,
    pub samples: Vec<u8>,
    /// The provenance of the full render: the tiles' own, with the region
    /// of the whole image and no tile index.
    pub provenance: Provenance,
}

/// Reads a tile PNG with its provenance. Any RGB PNG rtx wrote (8- or
/// 16-bit) is a tile; its region says where it goes.
pub fn read_tile(path: &Path) -> Result<TileImage, FarmError> {
    let read_error = |message: String| FarmError::Read {
        path: path.to_path_buf(),
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| read_error(e.to_string()))?;
    let bytes = crate::bounded_read::read_at_most(file, MAX_TILE_FILE_BYTES)
        .map_err(|e| read_error(e.to_string()))?
        .ok_or_else(|| read_error(format!("the file is larger than {MAX_TILE_FILE_BYTES} bytes")))?;
    let provenance = crate::output::read_provenance(&bytes).ok_or_else(|| FarmError::NoProvenance {
        path: path.to_path_buf(),
    })?;
    let rect = provenance.region_rect().ok_or_else(|| FarmError::NoProvenance {
        path: path.to_path_buf(),
    })?;
    // The decoded size is at most the largest image rtx renders.
    let side = u64::from(crate::scene::validate::MAX_IMAGE_SIDE);
    let limits = png::Limits {
        bytes: (side * side * 6).min(usize::MAX as u64) as usize,
    };
    let mut reader = png::Decoder::new_with_limits(std::io::Cursor::new(&bytes), limits)
        .read_info()
        .map_err(|e| read_error(e.to_string()))?;
    let info = reader.info();
    let (width, height) = (info.width, info.height);
    let sixteen_bit = match (info.color_type, info.bit_depth) {
        (png::ColorType::Rgb, png::BitDepth::Eight) => false,
        (png::ColorType::Rgb, png::BitDepth::Sixteen) => true,
        (color, depth) => {
            return Err(read_error(format!(
                "{color:?} {depth:?}-bit; rtx tiles are 8- or 16-bit RGB"
            )));
        }
    };
    if (width, height) != (rect.width, rect.height) {
        return Err(FarmError::BadRegion {
            path: path.to_path_buf(),
            region: provenance.region.clone(),
            resolution: provenance.resolution.clone(),
        });
    }
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| read_error("the image is too large".to_string()))?;
    let mut samples = vec![0u8; size];
    let frame = reader
        .next_frame(&mut samples)
        .map_err(|e| read_error(e.to_string()))?;
    samples.truncate(frame.buffer_size());
    Ok(TileImage {
        path: path.to_path_buf(),
        provenance,
        rect,
        sixteen_bit,
        samples,
    })
}

/// Merges tiles into the full image, refusing tiles from different
/// renders, overlapping tiles and missing ones.
pub fn merge_tiles(tiles: &[TileImage]) -> Result<MergedImage, FarmError> {
    let first = tiles.first().ok_or(FarmError::NoTiles)?;
    for tile in &tiles[1..] {
        let fields = first.provenance.render_differences(&tile.provenance);
        if !fields.is_empty() {
            return Err(FarmError::Mismatch {
                path: tile.path.clone(),
                first: first.path.clone(),
                fields: fields.iter().map(|f| f.to_string()).collect(),
            });
        }
        if tile.sixteen_bit != first.sixteen_bit {
            let depth = |sixteen: bool| if sixteen { "16-bit" } else { "8-bit" }.to_string();
            return Err(FarmError::BitDepth {
                path: tile.path.clone(),
                first: first.path.clone(),
                expected: depth(first.sixteen_bit),
                actual: depth(tile.sixteen_bit),
            });
        }
    }
    let (width, height) = first
        .provenance
        .resolution_size()
        .ok_or_else(|| FarmError::NoProvenance {
            path: first.path.clone(),
        })?;
    for tile in tiles {
        let r = tile.rect;
        let fits = r.width > 0
            && r.height > 0
            && u64::from(r.x) + u64::from(r.width) <= u64::from(width)
            && u64::from(r.y) + u64::from(r.height) <= u64::from(height);
        if !fits {
            return Err(FarmError::BadRegion {
                path: tile.path.clone(),
                region: tile.provenance.region.clone(),
                resolution: tile.provenance.resolution.clone(),
            });
        }
    }
    check_tile_indices(tiles)?;
    check_overlaps(tiles)?;
    let bytes_per_pixel = if first.sixteen_bit { 6 } else { 3 };
    let covered: u64 = tiles
        .iter()
        .map(|t| u64::from(t.rect.width) * u64::from(t.rect.height))
        .sum();
    if covered < u64::from(width) * u64::from(height) {
        // No overlaps, so the shortfall is the uncovered area.
        let (x, y) = first_uncovered_pixel(tiles, width, height);
        return Err(FarmError::Uncovered {
            uncovered: u64::from(width) * u64::from(height) - covered,
            resolution: first.provenance.resolution.clone(),
            x,
            y,
        });
    }
    let row_bytes = width as usize * bytes_per_pixel;
    let mut samples = vec![0u8; row_bytes * height as usize];
    for tile in tiles {
        let tile_row_bytes = tile.rect.width as usize * bytes_per_pixel;
        for (row, source) in tile.samples.chunks_exact(tile_row_bytes).enumerate() {
            let start = (tile.rect.y as usize + row) * row_bytes + tile.rect.x as usize * bytes_per_pixel;
            samples[start..start + tile_row_bytes].copy_from_slice(source);
        }
    }
    let provenance = first.provenance.clone().with_region(
        PixelRect {
            x: 0,
            y: 0,
            width,
            height,
        },
        None,
    );
    Ok(MergedImage {
        width,
        height,
        sixteen_bit: first.sixteen_bit,
        samples,
        provenance,
    })
}

/// Tiles of a plan (`K/N`) must agree on N, appear once each, and all be
/// there: the missing indices are named.
fn check_tile_indices(tiles: &[TileImage]) -> Result<(), FarmError> {
    let indexed: Vec<(&TileImage, (u32, u32))> = tiles
        .iter()
        .filter_map(|t| t.provenance.tile_index().map(|index| (t, index)))
        .collect();
    let Some(&(_, (_, count))) = indexed.first() else {
        return Ok(());
    };
    let mut owner: Vec<Option<&TileImage>> = vec![None; count as usize];
    for (tile, (index, tile_count)) in indexed {
        if tile_count != count || index >= count {
            return Err(FarmError::TileCountMismatch {
                path: tile.path.clone(),
                index,
                count: tile_count,
                expected: count,
            });
        }
        if let Some(earlier) = owner[index as usize] {
            return Err(FarmError::Overlap {
                first: earlier.path.clone(),
                second: tile.path.clone(),
                first_region: format!("tile {}", earlier.provenance.tile),
                second_region: format!("tile {}", tile.provenance.tile),
            });
        }
        owner[index as usize] = Some(tile);
    }
    let missing: Vec<u32> = (0..count).filter(|k| owner[*k as usize].is_none()).collect();
    if missing.is_empty() {
        Ok(())
    } else {
        Err(FarmError::MissingTiles { missing, count })
    }
}

fn check_overlaps(tiles: &[TileImage]) -> Result<(), FarmError> {
    // Sorted by top row, a tile can only overlap later tiles that start
    // above its bottom row.
    let mut order: Vec<&TileImage> = tiles.iter().collect();
    order.sort_by_key(|t| (t.rect.y, t.rect.x));
    for (i, a) in order.iter().enumerate() {
        let bottom = a.rect.y + a.rect.height;
        for b in order[i + 1..].iter().take_while(|b| b.rect.y < bottom) {
            let columns_meet = a.rect.x < b.rect.x + b.rect.width && b.rect.x < a.rect.x + a.rect.width;
            if columns_meet {
                return Err(FarmError::Overlap {
                    first: a.path.clone(),
                    second: b.path.clone(),
                    first_region: a.provenance.region.clone(),
                    second_region: b.provenance.region.clone(),
                });
            }
        }
    }
    Ok(())
}

/// The first pixel, in reading order, that no tile holds.
fn first_uncovered_pixel(tiles: &[TileImage], width: u32, height: u32) -> (u32, u32) {
    for y in 0..height {
        let mut spans: Vec<(u32, u32)> = tiles
            .iter()
            .filter(|t| t.rect.y <= y && y < t.rect.y + t.rect.height)
            .map(|t| (t.rect.x, t.rect.x + t.rect.width))
            .collect();
        spans.sort_unstable();
        let mut x = 0;
        for (start, end) in spans {
            if start > x {
                break;
            }
            x = x.max(end);
        }
        if x < width {
            return (x, y);
        }
    }
    (0, 0)
}
