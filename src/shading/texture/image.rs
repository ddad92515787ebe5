//! Image textures: decoded texels with a mip-map pyramid, looked up by a
//! point (nearest, bilinear) or by a ray's footprint (trilinear,
//! anisotropic).
//!
//! Image (u, v) runs from the top-left corner (0, 0) to the bottom-right
//! (1, 1). Level 0 holds the decoded texels (8-bit sRGB, looked up through
//! a table: 3 bytes a texel); each further level
//! halves the size, every texel the box-filtered mean of the 2x2 (fewer at
//! odd edges) below it, down to 1x1. The pyramid costs a third more memory
//! and is what lets a plane at the horizon show its average colour instead
//! of moiré.

use std::path::PathBuf;

use glam::DVec2;

use super::{FilterMode, UvFootprint, WrapMode};
use crate::color::Color;
use crate::geometry::math::floor;

/// Most probes along the long axis of an anisotropic footprint; longer
/// footprints are blurred along their short axis instead.
pub const MAX_ANISOTROPY: usize = 8;

/// How a level stores its texels.
#[derive(Clone, Debug, PartialEq)]
enum Texels {
    /// 8-bit sRGB, 3 bytes a texel, turned linear by a 256-entry table on
    /// lookup (the decoded image's level 0: a quarter of the memory of
    /// linear `f32`, and the very same values).
    Srgb8(Vec<[u8; 3]>),
    /// Linear `f32` (the filtered levels, and images made in code).
    Linear(Vec<[f32; 3]>),
}

impl Texels {
    fn len(&self) -> usize {
        match self {
            Texels::Srgb8(t) => t.len(),
            Texels::Linear(t) => t.len(),
        }
    }

    fn bytes(&self) -> usize {
        match self {
            Texels::Srgb8(t) => t.len() * 3,
            Texels::Linear(t) => t.len() * std::mem::size_of::<[f32; 3]>(),
        }
    }

    #[inline]
    fn get(&self, index: usize) -> [f32; 3] {
        match self {
            Texels::Srgb8(t) => {
                let table = srgb8_to_linear_table();
                t[index].map(|b| table[usize::from(b)])
            }
            Texels::Linear(t) => t[index],
        }
    }
}

/// Linear values of the 256 8-bit sRGB codes, as `f32`.
fn srgb8_to_linear_table() -> &'static [f32; 256] {
    static TABLE: std::sync::OnceLock<[f32; 256]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|v| crate::color::srgb_to_linear(v as f64 / 255.0) as f32))
}

/// One level of the pyramid.
#[derive(Clone, Debug, PartialEq)]
struct MipLevel {
    width: u32,
    height: u32,
    texels: Texels,
}

/// A decoded image in linear RGB with its mip-map pyramid.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageTexture {
    pub path: PathBuf,
    pub width: u32,
    pub height: u32,
    /// Level 0 first, down to 1x1.
    levels: Vec<MipLevel>,
}

impl ImageTexture {
    /// An image from linear texels, row-major from the top-left, with its
    /// pyramid built.
    pub fn from_linear_texels(width: u32, height: u32, texels: Vec<[f32; 3]>) -> Option<ImageTexture> {
        Self::with_level_zero(width, height, Texels::Linear(texels))
    }

    /// An image from 8-bit sRGB texels (as decoded from a file), kept at 3
    /// bytes a texel, row-major from the top-left, with its pyramid built.
    pub fn from_srgb8_texels(width: u32, height: u32, texels: Vec<[u8; 3]>) -> Option<ImageTexture> {
        Self::with_level_zero(width, height, Texels::Srgb8(texels))
    }

    fn with_level_zero(width: u32, height: u32, texels: Texels) -> Option<ImageTexture> {
        if width == 0 || height == 0 || texels.len() != width as usize * height as usize {
            return None;
        }
        let mut levels = vec![MipLevel {
            width,
            height,
            texels,
        }];
        while let Some(last) = levels.last()
            && (last.width > 1 || last.height > 1)
        {
            let next = downsample(last);
            levels.push(next);
        }
        Some(ImageTexture {
            path: PathBuf::new(),
            width,
            height,
            levels,
        })
    }

    /// Bytes held by the texels of every level.
    pub fn memory_bytes(&self) -> usize {
        self.levels.iter().map(|level| level.texels.bytes()).sum()
    }

    /// The number of pyramid levels (1 for a 1x1 image).
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// The colour at `uv` by `filter`: nearest and bilinear look at level 0
    /// only and ignore the footprint; trilinear and anisotropic use it, and
    /// fall back to bilinear without one.
    pub fn sample(
        &self,
        uv: DVec2,
        footprint: Option<&UvFootprint>,
        filter: FilterMode,
        wrap_u: WrapMode,
        wrap_v: WrapMode,
    ) -> Color {
        if !uv.is_finite() {
            return Color::ZERO;
        }
        match (filter, footprint) {
            (FilterMode::Nearest, _) => self.nearest(0, uv, wrap_u, wrap_v),
            (FilterMode::Bilinear, _) | (_, None) => self.bilinear(0, uv, wrap_u, wrap_v),
            (FilterMode::Trilinear, Some(footprint)) => {
                let (x_axis, y_axis) = self.texel_axes(footprint);
                let width = x_axis.length().max(y_axis.length());
                self.trilinear(width, uv, wrap_u, wrap_v)
            }
            (FilterMode::Anisotropic, Some(footprint)) => self.anisotropic(uv, footprint, wrap_u, wrap_v),
        }
    }

    /// The footprint's two axes measured in level-0 texels.
    fn texel_axes(&self, footprint: &UvFootprint) -> (DVec2, DVec2) {
        let size = DVec2::new(f64::from(self.width), f64::from(self.height));
        (footprint.along_x * size, footprint.along_y * size)
    }

    /// Up to [`MAX_ANISOTROPY`] trilinear probes spread along the
    /// footprint's long axis, at the level its short axis asks for.
    fn anisotropic(&self, uv: DVec2, footprint: &UvFootprint, wrap_u: WrapMode, wrap_v: WrapMode) -> Color {
        let (x_axis, y_axis) = self.texel_axes(footprint);
        let (major_texels, minor_texels, major_uv) = if x_axis.length() >= y_axis.length() {
            (x_axis.length(), y_axis.length(), footprint.along_x)
        } else {
            (y_axis.length(), x_axis.length(), footprint.along_y)
        };
        let limit = MAX_ANISOTROPY as f64;
        let minor_texels = minor_texels.max(major_texels / limit);
        if minor_texels.is_nan() || minor_texels <= 0.0 || !major_texels.is_finite() {
            return self.bilinear(0, uv, wrap_u, wrap_v);
        }
        let probes = ((major_texels / minor_texels).ceil() as usize).clamp(1, MAX_ANISOTROPY);
        let mut sum = Color::ZERO;
        for probe in 0..probes {
            let offset = (probe as f64 + 0.5) / probes as f64 - 0.5;
            sum += self.trilinear(minor_texels, uv + major_uv * offset, wrap_u, wrap_v);
        }
        sum / probes as f64
    }

    /// Bilinear lookups in the two levels around a filter `width` in
    /// level-0 texels, blended by the fractional level.
    fn trilinear(&self, width: f64, uv: DVec2, wrap_u: WrapMode, wrap_v: WrapMode) -> Color {
        let finest = self.levels.len() - 1;
        let level = if width > 1.0 { width.log2() } else { 0.0 };
        if !level.is_finite() || level >= finest as f64 {
            return self.bilinear(finest, uv, wrap_u, wrap_v);
        }
        let lower = floor(level) as usize;
        let blend = level - floor(level);
        let fine = self.bilinear(lower, uv, wrap_u, wrap_v);
        if blend == 0.0 {
            return fine;
        }
        fine * (1.0 - blend) + self.bilinear(lower + 1, uv, wrap_u, wrap_v) * blend
    }

    fn texel(&self, level: usize, x: i64, y: i64, wrap_u: WrapMode, wrap_v: WrapMode) -> Color {
        let level = &self.levels[level];
        let column = wrap_index(x, level.width, wrap_u);
        let row = wrap_index(y, level.height, wrap_v);
        let t = level.texels.get(row * level.width as usize + column);
        Color::new(f64::from(t[0]), f64::from(t[1]), f64::from(t[2]))
    }

    /// Texel coordinates of `uv` at `level`, brought into a range where
    /// integer arithmetic on them cannot overflow (non-finite when `uv` is
    /// too large to scale).
    fn texel_coordinates(&self, level: usize, uv: DVec2, wrap_u: WrapMode, wrap_v: WrapMode) -> (f64, f64) {
        let size = &self.levels[level];
        (
            bounded_texel_coordinate(uv.x * f64::from(size.width), size.width, wrap_u),
            bounded_texel_coordinate(uv.y * f64::from(size.height), size.height, wrap_v),
        )
    }

    fn nearest(&self, level: usize, uv: DVec2, wrap_u: WrapMode, wrap_v: WrapMode) -> Color {
        let (x, y) = self.texel_coordinates(level, uv, wrap_u, wrap_v);
        if !(x.is_finite() && y.is_finite()) {
            return Color::ZERO;
        }
        self.texel(level, floor(x) as i64, floor(y) as i64, wrap_u, wrap_v)
    }

    fn bilinear(&self, level: usize, uv: DVec2, wrap_u: WrapMode, wrap_v: WrapMode) -> Color {
        let (x, y) = self.texel_coordinates(level, uv, wrap_u, wrap_v);
        if !(x.is_finite() && y.is_finite()) {
            return Color::ZERO;
        }
        let (x, y) = (x - 0.5, y - 0.5);
        let (x0, y0) = (floor(x), floor(y));
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as i64, y0 as i64);
        let top = self.texel(level, x0, y0, wrap_u, wrap_v) * (1.0 - fx)
            + self.texel(level, x0 + 1, y0, wrap_u, wrap_v) * fx;
        let bottom = self.texel(level, x0, y0 + 1, wrap_u, wrap_v) * (1.0 - fx)
            + self.texel(level, x0 + 1, y0 + 1, wrap_u, wrap_v) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}

/// The next pyramid level: half the size (at least 1), each texel the mean
/// of the up-to-2x2 texels it covers.
fn downsample(level: &MipLevel) -> MipLevel {
    let width = (level.width / 2).max(1);
    let height = (level.height / 2).max(1);
    let mut texels = Vec::with_capacity(width as usize * height as usize);
    for y in 0..height {
        for x in 0..width {
            let mut sum = [0.0f32; 3];
            let mut count = 0.0f32;
            for sy in (2 * y)..(2 * y + 2).min(level.height) {
                for sx in (2 * x)..(2 * x + 2).min(level.width) {
                    let t = level.texels.get((sy * level.width + sx) as usize);
                    for channel in 0..3 {
                        sum[channel] += t[channel];
                    }
                    count += 1.0;
                }
            }
            texels.push(sum.map(|v| v / count));
        }
    }
    MipLevel {
        width,
        height,
        texels: Texels::Linear(texels),
    }
}

/// Beyond this magnitude a texel coordinate has no fractional part left,
/// and a cast to `i64` (plus one for the bilinear neighbour) could saturate
/// or overflow.
const LARGEST_DIRECT_TEXEL_COORDINATE: f64 = (1u64 << 52) as f64;

/// A texel coordinate brought into a range where integer arithmetic on it
/// cannot overflow, naming the same texel. Coordinates of ordinary size are
/// returned unchanged, so reducing never moves a lookup by rounding; huge
/// ones (a textured plane near the horizon) are wrapped or clamped in `f64`,
/// which is exact for integers.
fn bounded_texel_coordinate(coordinate: f64, size: u32, wrap: WrapMode) -> f64 {
    if coordinate.abs() < LARGEST_DIRECT_TEXEL_COORDINATE {
        return coordinate;
    }
    let n = f64::from(size);
    match wrap {
        WrapMode::Repeat => coordinate.rem_euclid(n),
        WrapMode::Mirror => coordinate.rem_euclid(2.0 * n),
        WrapMode::Clamp => coordinate.clamp(-1.0, n + 1.0),
    }
}

/// Maps a texel index onto `0..size` by the wrap mode.
pub fn wrap_index(index: i64, size: u32, wrap: WrapMode) -> usize {
    let n = i64::from(size);
    let wrapped = match wrap {
        WrapMode::Repeat => index.rem_euclid(n),
        WrapMode::Clamp => index.clamp(0, n - 1),
        WrapMode::Mirror => {
            let m = index.rem_euclid(2 * n);
            if m < n { m } else { 2 * n - 1 - m }
        }
    };
    wrapped as usize
}
