//! `transform`: scale, rotate, translate, composed with the enclosing
//! group's, refused when singular.

use glam::DVec3;

use super::{MAX_COORDINATE, Validator, field, vector};
use crate::geometry::transform::Transform;
use crate::scene::description::{ScaleDescription, TransformDescription};

impl Validator<'_> {
    pub(super) fn transform(
        &mut self,
        description: Option<&TransformDescription>,
        path: &str,
        parent: Option<&Transform>,
    ) -> Result<Option<Transform>, ()> {
        let own = match description {
            None => None,
            Some(d) => {
                let tpath = field(path, "transform");
                let scale = match d.scale {
                    None => DVec3::ONE,
                    Some(ScaleDescription::Uniform(s)) => DVec3::splat(s),
                    Some(ScaleDescription::PerAxis(t)) => vector(t),
                };
                let scale_path = field(tpath, "scale");
                if !scale.is_finite() {
                    self.error(scale_path, "scale has a non-finite component");
                    return Err(());
                }
                if scale.abs().min_element() == 0.0 {
                    self.error(
                        scale_path,
                        "scale has a zero component, which flattens the object; use a non-zero scale",
                    );
                    return Err(());
                }
                let rotate = self.point(field(tpath, "rotate"), d.rotate.unwrap_or_default());
                let translate = self.point(field(tpath, "translate"), d.translate.unwrap_or_default());
                if !rotate.is_finite() || !translate.is_finite() {
                    return Err(());
                }
                let largest = scale.abs().max_element().max(translate.abs().max_element());
                if largest > MAX_COORDINATE || scale.abs().min_element() < 1.0 / MAX_COORDINATE {
                    self.error(
                        tpath,
                        format!(
                            "scale and translate must lie between {:e} and {MAX_COORDINATE:e} in size, got {largest:e}; larger or smaller ones overflow",
                            1.0 / MAX_COORDINATE
                        ),
                    );
                    return Err(());
                }
                match Transform::from_scale_rotation_translation(scale, rotate, translate) {
                    Some(t) => Some(t),
                    None => {
                        self.error(tpath, "transform is singular and cannot be inverted");
                        return Err(());
                    }
                }
            }
        };
        match (own, parent) {
            (None, None) => Ok(None),
            (Some(t), None) => Ok(Some(t)),
            (None, Some(p)) => Ok(Some(*p)),
            (Some(t), Some(p)) => match t.followed_by(p) {
                Some(composed) => Ok(Some(composed)),
                None => {
                    self.error(
                        field(path, "transform"),
                        "transform composed with its group's is singular",
                    );
                    Err(())
                }
            },
        }
    }
}
