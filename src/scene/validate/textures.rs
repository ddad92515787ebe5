//! `texture`: solid, checker and image textures with their (u, v)
//! transforms. An image is only requested here; the asset pass reads it.

use super::{PathText, Validator, field};
use crate::color::Color;
use crate::scene::assets::AssetRequests;
use crate::scene::description::{FilterName, TextureDescription, WrapName};
use crate::shading::texture::{FilterMode, Pattern, Texture, WrapMode};

/// The runtime filter for the one the file names.
fn filter_mode(name: FilterName) -> FilterMode {
    match name {
        FilterName::Nearest => FilterMode::Nearest,
        FilterName::Bilinear => FilterMode::Bilinear,
        FilterName::Trilinear => FilterMode::Trilinear,
        FilterName::Anisotropic => FilterMode::Anisotropic,
    }
}

/// The runtime wrap mode for the one the file names.
fn wrap_mode(name: WrapName) -> WrapMode {
    match name {
        WrapName::Repeat => WrapMode::Repeat,
        WrapName::Clamp => WrapMode::Clamp,
        WrapName::Mirror => WrapMode::Mirror,
    }
}

impl Validator<'_> {
    fn uv_transform(
        &mut self,
        path: impl PathText,
        scale: (f64, f64),
        offset: (f64, f64),
        rotation: f64,
    ) -> Texture {
        let scale_path = field(path, "uv_scale");
        if self.finite(scale_path, scale.0)
            && self.finite(scale_path, scale.1)
            && (scale.0 == 0.0 || scale.1 == 0.0)
        {
            self.error(scale_path, "uv_scale components must be non-zero");
        }
        let offset_path = field(path, "uv_offset");
        let _ = self.finite(offset_path, offset.0) && self.finite(offset_path, offset.1);
        let _ = self.finite(field(path, "uv_rotation"), rotation);
        let radians = rotation.to_radians();
        Texture {
            pattern: Pattern::Solid(Color::ONE),
            scale: glam::DVec2::new(scale.0, scale.1),
            rotation: glam::DVec2::new(radians.cos(), radians.sin()),
            offset: glam::DVec2::new(offset.0, offset.1),
        }
    }

    pub(super) fn texture(
        &mut self,
        texture: &TextureDescription,
        path: impl PathText,
        assets: &mut AssetRequests,
    ) -> Option<Texture> {
        match texture {
            TextureDescription::Solid(solid) => Some(Texture {
                pattern: Pattern::Solid(self.color(field(path, "color"), solid.color)),
                ..self.uv_transform(path, (1.0, 1.0), (0.0, 0.0), 0.0)
            }),
            TextureDescription::Checker(checker) => {
                let colors = [
                    self.color(field(path, "colors"), checker.colors.0),
                    self.color(field(path, "colors"), checker.colors.1),
                ];
                let scale = self.positive(field(path, "scale"), checker.scale, "checker scale");
                Some(Texture {
                    pattern: Pattern::Checker {
                        colors,
                        scale,
                        filter: filter_mode(checker.filter),
                    },
                    ..self.uv_transform(path, checker.uv_scale, checker.uv_offset, checker.uv_rotation)
                })
            }
            TextureDescription::Image(image) => {
                let index = assets.request_image(&image.path, &field(path, "path").text());
                Some(Texture {
                    pattern: Pattern::Image {
                        image: index,
                        filter: filter_mode(image.filter),
                        wrap_u: wrap_mode(image.wrap),
                        wrap_v: wrap_mode(image.wrap_v.unwrap_or(image.wrap)),
                    },
                    ..self.uv_transform(path, image.uv_scale, image.uv_offset, image.uv_rotation)
                })
            }
        }
    }
}
