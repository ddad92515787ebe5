//! Triangle meshes: vertices, triangles and the mesh's own BVH, built once
//! per file and shared by every instance (the bottom level of a two-level
//! hierarchy; the world's BVH over instances and other primitives is the
//! top).
//!
//! Geometry is `f64` like every other shape: positions as read, triangles
//! intersected watertight ([`crate::geometry::triangle`]). Smooth shading
//! interpolates vertex normals; the geometric normal stays the triangle's
//! own, so every side decision (which way a ray leaves, whether a light is
//! above) is made on the true surface, and the shading normal is only
//! turned to the geometric side.

use glam::{DVec2, DVec3};

use super::bvh::Bvh;
use crate::geometry::math::max_abs_component;
use crate::geometry::ray::{Ray, SurfacePoint, position_error_bound};
use crate::geometry::triangle::{ShearedRay, intersect};

/// A triangle mesh in its own object space.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// The file it came from, for messages.
    pub name: String,
    pub positions: Vec<DVec3>,
    /// Per-vertex unit normals for smooth shading; empty for flat shading.
    pub normals: Vec<DVec3>,
    /// Per-vertex texture coordinates; empty when the file has none.
    pub uvs: Vec<DVec2>,
    /// Vertex indices, in the BVH's leaf order.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle, its group (the OBJ object or group it came from).
    pub triangle_groups: Vec<u16>,
    /// Group names, indexed by `triangle_groups`.
    pub group_names: Vec<String>,
    /// Seconds the BVH took to build.
    pub build_seconds: f64,
    bvh: Bvh,
}

impl TriangleMesh {
    /// A mesh from vertex data and triangles (already validated: indices in
    /// range, positions finite, areas non-zero). Builds its BVH and puts
    /// the triangles in its leaf order.
    pub fn new(
        name: String,
        positions: Vec<DVec3>,
        normals: Vec<DVec3>,
        uvs: Vec<DVec2>,
        triangles: Vec<[u32; 3]>,
        triangle_groups: Vec<u16>,
        group_names: Vec<String>,
    ) -> TriangleMesh {
        let started = std::time::Instant::now();
        let boxes = triangles.iter().map(|t| {
            let [a, b, c] = t.map(|i| positions[i as usize]);
            Some((a.min(b).min(c), a.max(b).max(c)))
        });
        let (bvh, order) = Bvh::build(boxes.collect::<Vec<_>>().into_iter());
        let triangles_in_order = order.iter().map(|&i| triangles[i as usize]).collect();
        let groups_in_order = order.iter().map(|&i| triangle_groups[i as usize]).collect();
        TriangleMesh {
            name,
            positions,
            normals,
            uvs,
            triangles: triangles_in_order,
            triangle_groups: groups_in_order,
            group_names,
            build_seconds: started.elapsed().as_secs_f64(),
            bvh,
        }
    }

    /// The mesh's box in object space.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        self.bvh.bounds()
    }

    /// Bytes held by vertices, triangles and the BVH.
    pub fn memory_bytes(&self) -> usize {
        self.positions.len() * 24
            + self.normals.len() * 24
            + self.uvs.len() * 16
            + self.triangles.len() * (12 + 2)
            + self.bvh.memory_bytes()
    }

    fn corners(&self, triangle: u32) -> [DVec3; 3] {
        self.triangles[triangle as usize].map(|i| self.positions[i as usize])
    }

    /// The nearest `(t, triangle)` of an object-space ray.
    ///
    /// The traversal is a function of its own, too large to inline into
    /// the pixel loop, so it is built twice like the pixel loop (for
    /// baseline x86-64 and for AVX2 and FMA, picked at run time by
    /// [`crate::cpu_features::has_avx2_and_fma`]); the same bits either way.
    pub fn nearest_hit(&self, ray: &Ray) -> Option<(f64, u32)> {
        #[cfg(target_arch = "x86_64")]
        if crate::cpu_features::has_avx2_and_fma() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { self.nearest_hit_avx2_fma(ray) };
        }
        let sheared = ShearedRay::new(ray);
        self.bvh
            .nearest(
                ray,
                |triangle, limited| self.triangle_hit(&sheared, triangle, limited),
                |triangle| triangle,
            )
            .map(|(t, triangle, _)| (t, triangle))
    }

    /// [`TriangleMesh::nearest_hit`] compiled for AVX2 and FMA. The
    /// triangle test's closure is written here, not shared: a closure gets
    /// the features of the function it is written in, and the optimiser
    /// leaves this one out of line.
    ///
    /// # Safety
    /// The CPU must have AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn nearest_hit_avx2_fma(&self, ray: &Ray) -> Option<(f64, u32)> {
        let sheared = ShearedRay::new(ray);
        self.bvh
            .nearest(
                ray,
                |triangle, limited| self.triangle_hit(&sheared, triangle, limited),
                |triangle| triangle,
            )
            .map(|(t, triangle, _)| (t, triangle))
    }

    /// The hit `(t, triangle)` of the ray `sheared` was made from on
    /// `triangle`, within `limited`'s `t_max`.
    #[inline(always)]
    fn triangle_hit(&self, sheared: &ShearedRay, triangle: u32, limited: &Ray) -> Option<(f64, u32)> {
        let [a, b, c] = self.corners(triangle);
        let mut prepared = *sheared;
        prepared.set_t_max(limited.t_max);
        intersect(&prepared, a, b, c).map(|hit| (hit.t, triangle))
    }

    /// The texture coordinates at an object-space point on the plane of
    /// `triangle` (for texture footprints): its barycentric blend of the
    /// corners' coordinates.
    pub fn uv_at(&self, triangle: u32, point: DVec3) -> DVec2 {
        let [a, b, c] = self.corners(triangle);
        let (e1, e2, p) = (b - a, c - a, point - a);
        let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let (p1, p2) = (p.dot(e1), p.dot(e2));
        let det = d11 * d22 - d12 * d12;
        if det == 0.0 || !det.is_finite() {
            return DVec2::ZERO;
        }
        let w1 = (d22 * p1 - d12 * p2) / det;
        let w2 = (d11 * p2 - d12 * p1) / det;
        let weights = DVec3::new(1.0 - w1 - w2, w1, w2);
        self.uv_of(triangle, weights)
    }

    /// Texture coordinates for barycentric `weights` on `triangle`.
    fn uv_of(&self, triangle: u32, weights: DVec3) -> DVec2 {
        if self.uvs.is_empty() {
            // Without texture coordinates: the barycentric coordinates of
            // the second and third corners.
            return DVec2::new(weights.y, weights.z);
        }
        let [ua, ub, uc] = self.triangles[triangle as usize].map(|i| self.uvs[i as usize]);
        ua * weights.x + ub * weights.y + uc * weights.z
    }

    /// The surface point where the object-space ray meets `triangle`:
    /// the barycentric blend of its corners (closer to the surface than the
    /// ray's point), the triangle's geometric normal, and its smooth
    /// shading normal and texture coordinates.
    pub fn surface_point(&self, ray: &Ray, triangle: u32) -> (SurfacePoint, DVec2) {
        let [a, b, c] = self.corners(triangle);
        let weights = intersect(
            &ShearedRay::new(&Ray {
                t_max: f64::INFINITY,
                ..*ray
            }),
            a,
            b,
            c,
        )
        .map_or(DVec3::splat(1.0 / 3.0), |hit| hit.barycentric);
        let position = a * weights.x + b * weights.y + c * weights.z;
        let cross = (b - a).cross(c - a);
        let normal = if cross.length_squared() > 0.0 {
            cross.normalize()
        } else {
            DVec3::Y
        };
        let indices = self.triangles[triangle as usize];
        let shading_normal = if self.normals.is_empty() {
            normal
        } else {
            let [na, nb, nc] = indices.map(|i| self.normals[i as usize]);
            let blended = na * weights.x + nb * weights.y + nc * weights.z;
            if blended.length_squared() > 0.0 {
                let n = blended.normalize();
                // On the geometric side, so no light comes through the back.
                if n.dot(normal) < 0.0 { -n } else { n }
            } else {
                normal
            }
        };
        let uv = self.uv_of(triangle, weights);
        let magnitude = max_abs_component(a)
            .max(max_abs_component(b))
            .max(max_abs_component(c));
        let point = SurfacePoint {
            position,
            normal,
            shading_normal,
            error_bound: position_error_bound(magnitude),
        };
        (point, uv)
    }
}
