//! The film: the linear-RGB pixels a render produces, and their encoding
//! for display. Output formats ([`crate::output`]) and image metrics
//! ([`crate::analysis`]) read it; the tracer never does.

use crate::color::{Color, encode_srgb8};

/// Linear RGB pixels, row-major from the top-left.
#[derive(Clone, Debug, PartialEq)]
pub struct Framebuffer {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Color>,
}

impl Framebuffer {
    pub fn pixel(&self, x: u32, y: u32) -> Color {
        self.pixels[(y as usize) * (self.width as usize) + x as usize]
    }

    /// Interleaved 8-bit sRGB, three bytes per pixel.
    pub fn to_srgb8(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|c| [encode_srgb8(c.x), encode_srgb8(c.y), encode_srgb8(c.z)])
            .collect()
    }
}
