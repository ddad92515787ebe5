//! Textures: decoded images and procedural patterns, looked up at (u, v)
//! over the footprint of the ray that hit.
//!
//! Image texels are decoded once per file, from sRGB to linear RGB, and
//! shared by every material that names the file. A [`Texture`] pairs a
//! pattern with its (u, v) transform; shapes supply (u, v) in their own
//! object space (see [`crate::geometry::shapes::Shape::texture_coordinates`]),
//! so a texture follows its object's transform.
//!
//! A hit carries a [`UvFootprint`]: how (u, v) changes from this pixel to
//! the next one right and down, from the ray differentials the integrator
//! carries through reflection and refraction. Images filter over it with
//! their mip-map pyramid ([`image`]); the checker integrates its squares
//! over it exactly ([`checker`]). Without a footprint (filter `Nearest` or
//! `Bilinear`, or a ray whose differentials were lost), lookups are at one
//! point, as the report does it.

pub mod checker;
pub mod image;

pub use image::{ImageTexture, wrap_index};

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

/// How a texture is filtered.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FilterMode {
    /// The texel containing the point; the checker unfiltered.
    Nearest,
    /// The four texels around the point (no footprint).
    Bilinear,
    /// Mip-mapped over the footprint's larger axis.
    Trilinear,
    /// Mip-mapped over the footprint's smaller axis, with several probes
    /// along the larger: sharp along a plane seen at a grazing angle.
    #[default]
    Anisotropic,
}

impl FilterMode {
    /// Whether lookups need the ray's footprint.
    pub fn uses_footprint(self) -> bool {
        matches!(self, FilterMode::Trilinear | FilterMode::Anisotropic)
    }
}

/// The change of texture coordinates from a pixel to its right and lower
/// neighbours (scaled down for supersampling), in the coordinates the
/// texture is looked up in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvFootprint {
    pub along_x: DVec2,
    pub along_y: DVec2,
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
    /// Squares of two colours, `scale` squares per unit of (u, v),
    /// box-filtered over the footprint unless `filter` is `Nearest`.
    Checker {
        colors: [Color; 2],
        scale: f64,
        filter: FilterMode,
    },
    Solid(Color),
}

impl Pattern {
    /// Whether lookups need the ray's footprint.
    pub fn uses_footprint(&self) -> bool {
        match self {
            Pattern::Image { filter, .. } | Pattern::Checker { filter, .. } => filter.uses_footprint(),
            Pattern::Solid(_) => false,
        }
    }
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
    /// The linear part of the (u, v) transform, applied to a difference.
    fn transformed_difference(&self, duv: DVec2) -> DVec2 {
        let scaled = duv * self.scale;
        DVec2::new(
            scaled.x * self.rotation.x - scaled.y * self.rotation.y,
            scaled.x * self.rotation.y + scaled.y * self.rotation.x,
        )
    }

    pub fn transformed_uv(&self, uv: DVec2) -> DVec2 {
        self.transformed_difference(uv) + self.offset
    }

    /// Whether lookups need the ray's footprint.
    pub fn uses_footprint(&self) -> bool {
        self.pattern.uses_footprint()
    }

    /// The linear colour at surface coordinates `uv`, filtered over
    /// `footprint` (in surface coordinates) where the filter uses one.
    #[inline(always)]
    pub fn evaluate(&self, uv: DVec2, footprint: Option<&UvFootprint>, images: &[ImageTexture]) -> Color {
        let uv = self.transformed_uv(uv);
        let footprint = footprint.map(|f| UvFootprint {
            along_x: self.transformed_difference(f.along_x),
            along_y: self.transformed_difference(f.along_y),
        });
        match &self.pattern {
            Pattern::Image {
                image,
                filter,
                wrap_u,
                wrap_v,
            } => images[*image].sample(uv, footprint.as_ref(), *filter, *wrap_u, *wrap_v),
            Pattern::Checker {
                colors,
                scale,
                filter,
            } => match footprint {
                Some(footprint) if filter.uses_footprint() => {
                    checker::box_filtered(*colors, *scale, uv, &footprint)
                }
                _ => checker::point(*colors, *scale, uv),
            },
            Pattern::Solid(color) => *color,
        }
    }
}

#[cfg(test)]
mod tests;
