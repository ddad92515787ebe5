//! Rectangle (in general a parallelogram) spanned by two edge vectors.

use glam::DVec3;

use super::{plane_hit_parameter, point_on_plane};
use crate::geometry::ray::{Ray, SurfacePoint};

/// The points `center + s * edge_u + t * edge_v` for `s, t` in [-1/2, 1/2].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rectangle {
    pub center: DVec3,
    /// Unit normal, `normalize(edge_u x edge_v)`.
    pub normal: DVec3,
    /// Dual vectors: `dual_u . (p - center)` is the `s` coordinate of `p`.
    dual_u: DVec3,
    dual_v: DVec3,
    /// Half the longer diagonal: the radius of a sphere around it.
    half_diagonal: f64,
    /// Half the size of its axis-aligned bounding box.
    half_extent: DVec3,
}

impl Rectangle {
    /// Half the size of the rectangle's axis-aligned bounding box.
    pub fn half_extent(&self) -> DVec3 {
        self.half_extent
    }

    /// `None` when the edges are zero or parallel.
    pub fn new(center: DVec3, edge_u: DVec3, edge_v: DVec3) -> Option<Self> {
        let cross = edge_u.cross(edge_v);
        let area = cross.length();
        if area.is_nan() || area <= 1e-12 * edge_u.length() * edge_v.length() {
            return None;
        }
        let normal = cross / area;
        let perpendicular_to_v = edge_v.cross(normal);
        let perpendicular_to_u = normal.cross(edge_u);
        Some(Rectangle {
            center,
            normal,
            dual_u: perpendicular_to_v / edge_u.dot(perpendicular_to_v),
            dual_v: perpendicular_to_u / edge_v.dot(perpendicular_to_u),
            half_diagonal: 0.5 * (edge_u + edge_v).length().max((edge_u - edge_v).length()),
            half_extent: 0.5 * (edge_u.abs() + edge_v.abs()),
        })
    }

    pub fn half_diagonal(&self) -> f64 {
        self.half_diagonal
    }

    #[inline]
    pub fn nearest_hit_distance(&self, ray: &Ray) -> Option<f64> {
        let t = plane_hit_parameter(ray, self.center, self.normal)?;
        let offset = ray.at(t) - self.center;
        let inside = self.dual_u.dot(offset).abs() <= 0.5 && self.dual_v.dot(offset).abs() <= 0.5;
        inside.then_some(t)
    }

    pub fn surface_point(&self, ray: &Ray, t: f64) -> SurfacePoint {
        point_on_plane(ray, t, self.center, self.normal)
    }
}

impl Rectangle {
    /// Planar over the rectangle: `u` from 0 to 1 along `edge_u`, `v` from
    /// 0 at the `+edge_v` side to 1 at the `-edge_v` side, so an image
    /// stands upright on a wall whose `edge_v` points up.
    pub fn texture_coordinates(&self, point: DVec3) -> glam::DVec2 {
        let offset = point - self.center;
        glam::DVec2::new(self.dual_u.dot(offset) + 0.5, 0.5 - self.dual_v.dot(offset))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shapes::Shape;
    use crate::geometry::shapes::test_support::*;

    fn wall() -> Shape {
        // 4 wide along x, 2 high along y, facing +z.
        Shape::Rectangle(
            Rectangle::new(DVec3::ZERO, DVec3::new(4.0, 0.0, 0.0), DVec3::new(0.0, 2.0, 0.0)).expect("valid"),
        )
    }

    #[test]
    fn hit_inside_and_normal_follows_right_hand_rule() {
        let p = hit(&wall(), &ray([1.9, 0.9, 3.0], [0.0, 0.0, -1.0])).expect("hit");
        assert_close(p.position, DVec3::new(1.9, 0.9, 0.0), 1e-12);
        assert_close(p.normal, DVec3::Z, 1e-12);
    }

    #[test]
    fn miss_past_each_edge() {
        assert!(hit(&wall(), &ray([2.1, 0.0, 3.0], [0.0, 0.0, -1.0])).is_none());
        assert!(hit(&wall(), &ray([0.0, 1.1, 3.0], [0.0, 0.0, -1.0])).is_none());
    }

    #[test]
    fn parallel_edges_are_rejected() {
        assert!(Rectangle::new(DVec3::ZERO, DVec3::X, DVec3::X * 2.0).is_none());
        assert!(Rectangle::new(DVec3::ZERO, DVec3::ZERO, DVec3::Y).is_none());
    }
}
