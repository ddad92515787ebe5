//! `camera`: a pose with a real viewing direction and an image size within
//! the limits, checked before anything is allocated.

use super::{MAX_COORDINATE, MAX_IMAGE_PIXELS, MAX_IMAGE_SIDE, SceneOverrides, Validator};
use crate::camera::Camera;
use crate::scene::description::CameraDescription;

impl Validator<'_> {
    pub(super) fn camera(
        &mut self,
        camera: &CameraDescription,
        overrides: &SceneOverrides,
    ) -> Option<Camera> {
        let eye = self.point("camera.eye", camera.eye);
        let look_at = self.point("camera.look_at", camera.look_at);
        let up = self.direction("camera.up", camera.up);
        let mut ok = eye.is_finite() && look_at.is_finite();
        for (path, value) in [("camera.eye", eye), ("camera.look_at", look_at)] {
            if ok && value.abs().max_element() > MAX_COORDINATE {
                self.error(
                    path,
                    format!(
                        "coordinates beyond {MAX_COORDINATE:e} cannot be traced (their squares overflow); bring the scene closer to the origin"
                    ),
                );
                ok = false;
            }
        }
        if ok && (look_at - eye).length_squared() == 0.0 {
            self.error(
                "camera.look_at",
                "look_at coincides with eye; the camera has no viewing direction",
            );
            ok = false;
        }
        if ok {
            let forward = (look_at - eye).normalize();
            if forward.cross(up).length() < 1e-9 {
                self.error(
                    "camera.up",
                    "up is parallel to the viewing direction; choose an up vector across it",
                );
                ok = false;
            }
        }
        if !self.finite("camera.fov", camera.fov) {
            ok = false;
        } else if !(camera.fov > 0.0 && camera.fov < 180.0) {
            self.error(
                "camera.fov",
                format!(
                    "vertical field of view must be in (0, 180) degrees, got {}",
                    camera.fov
                ),
            );
            ok = false;
        }
        let width = overrides.width.unwrap_or(camera.width);
        let height = overrides.height.unwrap_or(camera.height);
        for (value, overridden, field, flag) in [
            (width, overrides.width.is_some(), "camera.width", "--width"),
            (height, overrides.height.is_some(), "camera.height", "--height"),
        ] {
            if value == 0 || value > MAX_IMAGE_SIDE {
                let origin = if overridden {
                    format!(" (from {flag})")
                } else {
                    String::new()
                };
                self.error(
                    field,
                    format!("must be between 1 and {MAX_IMAGE_SIDE} pixels, got {value}{origin}"),
                );
                ok = false;
            }
        }
        if ok && u64::from(width) * u64::from(height) > MAX_IMAGE_PIXELS {
            self.error(
                "camera",
                format!("{width}x{height} exceeds the limit of {MAX_IMAGE_PIXELS} pixels"),
            );
            ok = false;
        }
        ok.then(|| Camera::new(eye, look_at, up, camera.fov, width, height))
    }
}
