//! Watertight ray/triangle intersection (Woop, Benthin and Wald, "Watertight
//! Ray/Triangle Intersection", JCGT 2013), in `f64`, with a fill rule for
//! rays through edges and vertices.
//!
//! The ray is sheared so that it runs along +z through the origin; each
//! vertex is transformed the same way for every triangle that shares it, and
//! each edge function is a 2x2 determinant of those transformed vertices. A
//! shared edge's function in one triangle is then exactly the negative of
//! the other's, so a ray can never slip between two triangles of a closed
//! mesh.
//!
//! Where an edge function is exactly zero (the ray passes through an edge or
//! a vertex) both triangles would claim the hit. A half-open fill rule
//! decides, as rasterisers do: a zero edge function counts as inside only
//! for the edge whose projected direction, in the triangle's orientation, is
//! "positive" (pointing up, or right when horizontal). The two triangles of
//! a shared edge traverse it in opposite directions, so exactly one owns
//! it; a vertex inside a fan is owned by exactly one triangle of the fan.

use glam::DVec3;

use super::ray::Ray;

/// A ray prepared for triangle tests: the axis permutation and shear that
/// map it onto +z.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    origin: DVec3,
    axes: [usize; 3],
    shear: DVec3,
    t_max: f64,
}

impl ShearedRay {
    pub fn new(ray: &Ray) -> ShearedRay {
        let d = ray.direction;
        let kz = if d.x.abs() >= d.y.abs() && d.x.abs() >= d.z.abs() {
            0
        } else if d.y.abs() >= d.z.abs() {
            1
        } else {
            2
        };
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // Keep the winding: swap when the dominant component is negative.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        ShearedRay {
            origin: ray.origin,
            axes: [kx, ky, kz],
            shear: DVec3::new(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]),
            t_max: ray.t_max,
        }
    }

    /// The same ray with another far limit.
    pub fn set_t_max(&mut self, t_max: f64) {
        self.t_max = t_max;
    }

    /// A vertex in the ray's sheared space.
    #[inline]
    fn transform(&self, vertex: DVec3) -> DVec3 {
        let p = vertex - self.origin;
        let [kx, ky, kz] = self.axes;
        DVec3::new(
            p[kx] - self.shear.x * p[kz],
            p[ky] - self.shear.y * p[kz],
            self.shear.z * p[kz],
        )
    }
}

/// A hit: the ray parameter and the barycentric weights of the three
/// vertices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleHit {
    pub t: f64,
    pub barycentric: DVec3,
}

/// Whether an exactly-zero edge function counts as inside, for the edge
/// from `from` to `to` (sheared 2D coordinates) of a triangle whose edge
/// functions are positive inside.
#[inline]
fn owns_edge(from: DVec3, to: DVec3) -> bool {
    let (dx, dy) = (to.x - from.x, to.y - from.y);
    dy > 0.0 || (dy == 0.0 && dx > 0.0)
}

/// The hit of `ray` on the triangle `(p0, p1, p2)` in `(0, ray.t_max)`.
#[inline(always)]
pub fn intersect(ray: &ShearedRay, p0: DVec3, p1: DVec3, p2: DVec3) -> Option<TriangleHit> {
    let a = ray.transform(p0);
    let b = ray.transform(p1);
    let c = ray.transform(p2);
    // Edge functions: u for the edge b->c, v for c->a, w for a->b.
    let mut u = c.x * b.y - c.y * b.x;
    let mut v = a.x * c.y - a.y * c.x;
    let mut w = b.x * a.y - b.y * a.x;
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let mut det = u + v + w;
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    // Orient so that inside is positive; the edges then run the other way.
    let edges = if det < 0.0 {
        u = -u;
        v = -v;
        w = -w;
        det = -det;
        [(c, b), (a, c), (b, a)]
    } else {
        [(b, c), (c, a), (a, b)]
    };
    for (value, (from, to)) in [u, v, w].into_iter().zip(edges) {
        if value == 0.0 && !owns_edge(from, to) {
            return None;
        }
    }
    let t_scaled = u * a.z + v * b.z + w * c.z;
    let t = t_scaled / det;
    if !(t > 0.0 && t < ray.t_max) {
        return None;
    }
    Some(TriangleHit {
        t,
        barycentric: DVec3::new(u, v, w) / det,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hit(origin: [f64; 3], direction: [f64; 3], triangle: [[f64; 3]; 3]) -> Option<TriangleHit> {
        let ray = Ray::new(DVec3::from(origin), DVec3::from(direction).normalize());
        let [p0, p1, p2] = triangle.map(DVec3::from);
        intersect(&ShearedRay::new(&ray), p0, p1, p2)
    }

    #[test]
    fn centre_hit_has_equal_weights_and_the_right_distance() {
        let h = hit(
            [1.0 / 3.0, 1.0 / 3.0, 5.0],
            [0.0, 0.0, -1.0],
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        )
        .expect("hit");
        assert!((h.t - 5.0).abs() < 1e-12);
        assert!((h.barycentric - DVec3::splat(1.0 / 3.0)).length() < 1e-12);
    }

    #[test]
    fn back_faces_are_hit_too_and_misses_miss() {
        let triangle = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!(hit([0.2, 0.2, -5.0], [0.0, 0.0, 1.0], triangle).is_some());
        assert!(hit([0.8, 0.8, 5.0], [0.0, 0.0, -1.0], triangle).is_none());
        assert!(hit([0.2, 0.2, 5.0], [0.0, 0.0, 1.0], triangle).is_none());
    }

    #[test]
    fn a_shared_edge_belongs_to_exactly_one_triangle_from_either_side() {
        // Two triangles of a square sharing the diagonal (0,0)-(1,1), with
        // consistent winding; rays exactly through points of the diagonal.
        let first = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]];
        let second = [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        for k in 1..64 {
            let s = f64::from(k) / 64.0;
            for (z, dz) in [(5.0, -1.0), (-5.0, 1.0)] {
                let count = [first, second]
                    .iter()
                    .filter(|t| hit([s, s, z], [0.0, 0.0, dz], **t).is_some())
                    .count();
                assert_eq!(count, 1, "diagonal point {s} seen from z = {z}");
            }
        }
    }
}
