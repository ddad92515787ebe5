//! The film: the linear-RGB pixels a render produces, and their encoding
//! for display. Output formats ([`crate::output`]) and image metrics
//! ([`crate::analysis`]) read it; the tracer never does.

use crate::color::{Color, srgb8_table};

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

    /// Interleaved 8-bit sRGB, three bytes per pixel
    /// ([`crate::color::encode_srgb8`] of each channel).
    pub fn to_srgb8(&self) -> Vec<u8> {
        let table = srgb8_table();
        let mut bytes = Vec::with_capacity(3 * self.pixels.len());
        for color in &self.pixels {
            bytes.extend_from_slice(&[
                table.encode(color.x),
                table.encode(color.y),
                table.encode(color.z),
            ]);
        }
        bytes
    }
}
