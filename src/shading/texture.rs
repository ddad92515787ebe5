//! Textures: decoded images and procedural patterns, looked up at (u, v).
//!
//! Image texels are decoded once per file, from sRGB to linear RGB, and
//! shared by every material that names the file. A [`Texture`] pairs a
//! pattern with its (u, v) transform; shapes supply (u, v) in their own
//! object space (see [`crate::geometry::shapes::Shape::texture_coordinates`]), so a
//! texture follows its object's transform.
//!
//! Image (u, v) runs from the top-left corner (0, 0) to the bottom-right
//! (1, 1). Bilinear filtering blends the four texels around the lookup
//! point; nearest takes the one that contains it.

use std::path::PathBuf;

use glam::DVec2;

use crate::color::Color;

/// What happens to (u, v) outside [0, 1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum WrapMode {
    /// Tile the image.
    #[default]
    Repeat,
    /// Extend the edge texels.
    Clamp,
    /// Tile with every other copy mirrored, so edges meet seamlessly.
    Mirror,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FilterMode {
    #[default]
    Bilinear,
    Nearest,
}

/// A decoded image in linear RGB.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageTexture {
    pub path: PathBuf,
    pub width: u32,
    pub height: u32,
    texels: Vec<[f32; 3]>,
}

impl ImageTexture {
    /// An image from linear texels, row-major from the top-left.
    pub fn from_linear_texels(width: u32, height: u32, texels: Vec<[f32; 3]>) -> Option<ImageTexture> {
        (width > 0 && height > 0 && texels.len() == width as usize * height as usize).then(|| ImageTexture {
            path: PathBuf::new(),
            width,
            height,
            texels,
        })
    }

    /// Bytes held by the decoded texels.
    pub fn memory_bytes(&self) -> usize {
        self.texels.len() * std::mem::size_of::<[f32; 3]>()
    }

    fn texel(&self, x: i64, y: i64, wrap_u: WrapMode, wrap_v: WrapMode) -> Color {
        let column = wrap_index(x, self.width, wrap_u);
        let row = wrap_index(y, self.height, wrap_v);
        let t = self.texels[row * self.width as usize + column];
        Color::new(f64::from(t[0]), f64::from(t[1]), f64::from(t[2]))
    }

    /// The filtered colour at `uv`.
    pub fn sample(&self, uv: DVec2, filter: FilterMode, wrap_u: WrapMode, wrap_v: WrapMode) -> Color {
        let x = uv.x * f64::from(self.width);
        let y = uv.y * f64::from(self.height);
        if !(x.is_finite() && y.is_finite()) {
            return Color::ZERO;
        }
        let (x, y) = (
            bounded_texel_coordinate(x, self.width, wrap_u),
            bounded_texel_coordinate(y, self.height, wrap_v),
        );
        match filter {
            FilterMode::Nearest => self.texel(x.floor() as i64, y.floor() as i64, wrap_u, wrap_v),
            FilterMode::Bilinear => {
                let (x, y) = (x - 0.5, y - 0.5);
                let (x0, y0) = (x.floor(), y.floor());
                let (fx, fy) = (x - x0, y - y0);
                let (x0, y0) = (x0 as i64, y0 as i64);
                let top = self.texel(x0, y0, wrap_u, wrap_v) * (1.0 - fx)
                    + self.texel(x0 + 1, y0, wrap_u, wrap_v) * fx;
                let bottom = self.texel(x0, y0 + 1, wrap_u, wrap_v) * (1.0 - fx)
                    + self.texel(x0 + 1, y0 + 1, wrap_u, wrap_v) * fx;
                top * (1.0 - fy) + bottom * fy
            }
        }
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

/// Where a texture's colour comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Pattern {
    /// An image from [`crate::world::World::images`].
    Image {
        image: usize,
        filter: FilterMode,
        wrap_u: WrapMode,
        wrap_v: WrapMode,
    },
    /// Squares of two colours, `scale` squares per unit of (u, v).
    Checker {
        colors: [Color; 2],
        scale: f64,
    },
    Solid(Color),
}

/// A pattern with the transform applied to (u, v) before lookup:
/// `uv' = rotate(uv * scale) + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub pattern: Pattern,
    pub scale: DVec2,
    /// Rotation as (cos, sin).
    pub rotation: DVec2,
    pub offset: DVec2,
}

impl Texture {
    pub fn transformed_uv(&self, uv: DVec2) -> DVec2 {
        let scaled = uv * self.scale;
        let rotated = DVec2::new(
            scaled.x * self.rotation.x - scaled.y * self.rotation.y,
            scaled.x * self.rotation.y + scaled.y * self.rotation.x,
        );
        rotated + self.offset
    }

    /// The linear colour at surface coordinates `uv`.
    pub fn evaluate(&self, uv: DVec2, images: &[ImageTexture]) -> Color {
        let uv = self.transformed_uv(uv);
        match &self.pattern {
            Pattern::Image {
                image,
                filter,
                wrap_u,
                wrap_v,
            } => images[*image].sample(uv, *filter, *wrap_u, *wrap_v),
            Pattern::Checker { colors, scale } => {
                let cell = (uv.x * scale).floor() + (uv.y * scale).floor();
                if !cell.is_finite() {
                    return colors[0];
                }
                colors[(cell.rem_euclid(2.0)) as usize & 1]
            }
            Pattern::Solid(color) => *color,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_texture_coordinates_do_not_overflow() {
        // Regression: `x.floor() as i64` saturated and `x0 + 1` overflowed
        // (a panic with overflow checks on) for a plane seen at the horizon.
        let image = tiny();
        for uv in [
            DVec2::new(1e300, -1e300),
            DVec2::new(-1e19, 9.3e18),
            DVec2::splat(f64::MAX),
        ] {
            for filter in [FilterMode::Bilinear, FilterMode::Nearest] {
                for wrap in [WrapMode::Repeat, WrapMode::Clamp, WrapMode::Mirror] {
                    assert!(image.sample(uv, filter, wrap, wrap).is_finite());
                }
            }
        }
    }

    /// 2x2 image: red, green / blue, white (linear values).
    fn tiny() -> ImageTexture {
        ImageTexture::from_linear_texels(
            2,
            2,
            vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 1.0]],
        )
        .expect("valid")
    }

    #[test]
    fn nearest_returns_the_containing_texel() {
        let t = tiny();
        let r = WrapMode::Repeat;
        assert_eq!(
            t.sample(DVec2::new(0.25, 0.25), FilterMode::Nearest, r, r),
            Color::new(1.0, 0.0, 0.0)
        );
        assert_eq!(
            t.sample(DVec2::new(0.75, 0.75), FilterMode::Nearest, r, r),
            Color::ONE
        );
        assert_eq!(
            t.sample(DVec2::new(1.25, 0.25), FilterMode::Nearest, r, r),
            Color::new(1.0, 0.0, 0.0)
        );
    }

    #[test]
    fn bilinear_at_texel_centres_and_between_them() {
        let t = tiny();
        let c = WrapMode::Clamp;
        assert_eq!(
            t.sample(DVec2::new(0.25, 0.25), FilterMode::Bilinear, c, c),
            Color::new(1.0, 0.0, 0.0)
        );
        // The image centre is the mean of all four texels.
        let centre = t.sample(DVec2::new(0.5, 0.5), FilterMode::Bilinear, c, c);
        assert!((centre - Color::new(0.5, 0.5, 0.5)).length() < 1e-12, "{centre}");
        // Halfway between red and green on the top row.
        let top = t.sample(DVec2::new(0.5, 0.25), FilterMode::Bilinear, c, c);
        assert!((top - Color::new(0.5, 0.5, 0.0)).length() < 1e-12, "{top}");
    }

    #[test]
    fn wrap_modes_map_indices_as_documented() {
        let cases = [(-1, [3, 0, 0]), (4, [0, 3, 3]), (5, [1, 3, 2]), (-5, [3, 0, 3])];
        for (index, [repeat, clamp, mirror]) in cases {
            assert_eq!(wrap_index(index, 4, WrapMode::Repeat), repeat, "repeat {index}");
            assert_eq!(wrap_index(index, 4, WrapMode::Clamp), clamp, "clamp {index}");
            assert_eq!(wrap_index(index, 4, WrapMode::Mirror), mirror, "mirror {index}");
        }
    }

    #[test]
    fn bilinear_repeat_blends_across_the_edge_and_clamp_does_not() {
        let t = tiny();
        let (r, c) = (WrapMode::Repeat, WrapMode::Clamp);
        // u = 0 is halfway between the last column and the first when repeating.
        let repeated = t.sample(DVec2::new(0.0, 0.25), FilterMode::Bilinear, r, c);
        assert!(
            (repeated - Color::new(0.5, 0.5, 0.0)).length() < 1e-12,
            "{repeated}"
        );
        let clamped = t.sample(DVec2::new(0.0, 0.25), FilterMode::Bilinear, c, c);
        assert_eq!(clamped, Color::new(1.0, 0.0, 0.0));
    }

    #[test]
    fn checker_alternates_and_transform_applies() {
        let texture = Texture {
            pattern: Pattern::Checker {
                colors: [Color::ZERO, Color::ONE],
                scale: 1.0,
            },
            scale: DVec2::ONE,
            rotation: DVec2::new(1.0, 0.0),
            offset: DVec2::ZERO,
        };
        assert_eq!(texture.evaluate(DVec2::new(0.5, 0.5), &[]), Color::ZERO);
        assert_eq!(texture.evaluate(DVec2::new(1.5, 0.5), &[]), Color::ONE);
        assert_eq!(texture.evaluate(DVec2::new(-0.5, 0.5), &[]), Color::ONE);
        let shifted = Texture {
            offset: DVec2::new(1.0, 0.0),
            ..texture
        };
        assert_eq!(shifted.evaluate(DVec2::new(0.5, 0.5), &[]), Color::ONE);
    }
}
