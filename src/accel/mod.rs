//! Ray queries against the world's primitives: `intersect` (the nearest
//! hit) and `occluded` (any hit, for shadow rays).
//!
//! Three accelerators answer them: the [`linear`] scan, the [`bvh`] and the
//! [`wide`] tree of the `obvhs` crate.
//! All return exactly the same hits, so the choice changes speed, never an
//! image. [`AcceleratorChoice::Auto`] (the default) takes the linear scan
//! up to [`LINEAR_SCAN_LIMIT`] bounded primitives, rtx's BVH below
//! [`WIDE_TREE_MIN_PRIMITIVES`] and the wide tree from there on: where each
//! starts to pay, measured in `docs/performance.md`. A new accelerator is a
//! module here plus a variant of [`Accelerator`], and must return exactly
//! the hits the linear scan returns. The folder depends on `geometry` only: it never sees
//! materials or lights.

pub mod bvh;
pub mod linear;
pub mod mesh;
pub mod primitive;
pub mod wide;

pub use linear::{PACKET_RAYS, ShadowBundle};
pub use mesh::TriangleMesh;
pub use primitive::{CappedHyperboloid, Primitive, PrimitiveShape, SurfaceHit};

use std::time::Instant;

use crate::geometry::ray::Ray;
use crate::geometry::transform::Transform;
use bvh::Bvh;
use linear::LinearScan;
use wide::WideBvh;

/// What primitives refer to by index, stored once however many refer to
/// it: transforms (one per object that has one), triangle meshes (one per
/// file, whatever the number of instances) and the group-to-material
/// tables of mesh instances.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SharedGeometry {
    pub transforms: Vec<Transform>,
    pub meshes: Vec<TriangleMesh>,
    /// Per mapping mesh instance: for each group of its mesh, the material
    /// it uses (`None`: the instance's own material).
    pub group_materials: Vec<Vec<Option<u32>>>,
}

impl SharedGeometry {
    /// Bytes held by the meshes.
    pub fn mesh_memory_bytes(&self) -> usize {
        self.meshes.iter().map(TriangleMesh::memory_bytes).sum()
    }
}

/// Scenes with at most this many bounded primitives use the linear scan
/// under [`AcceleratorChoice::Auto`].
pub const LINEAR_SCAN_LIMIT: usize = 8;

/// Scenes with at least this many bounded primitives use the [`wide`]
/// tree under [`AcceleratorChoice::Auto`].
pub const WIDE_TREE_MIN_PRIMITIVES: usize = 2_000;

/// Which accelerator a world should use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AcceleratorChoice {
    /// The linear scan up to [`LINEAR_SCAN_LIMIT`] bounded primitives, the
    /// BVH below [`WIDE_TREE_MIN_PRIMITIVES`], the wide tree from there on
    /// (rtx's BVH where the wide tree is too deep to traverse).
    #[default]
    Auto,
    Linear,
    Bvh,
    /// The `obvhs` crate's 8-wide BVH ([`wide`]).
    Wide,
}

/// How the world answers ray queries.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Accelerator {
    /// No queries answered yet: a world before [`Accelerator::build`].
    #[default]
    Unbuilt,
    /// Test every primitive.
    Linear(LinearScan),
    Bvh(Bvh),
    Wide(Box<WideBvh>),
}

/// What building the accelerator did, for the summary line.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AcceleratorSummary {
    /// `"linear"`, `"bvh"` or `"wide"`.
    pub name: &'static str,
    pub nodes: usize,
    pub memory_bytes: usize,
    pub build_seconds: f64,
}

/// Puts `primitives` in `order` (`order[k]`: the primitive for position `k`;
/// a permutation).
fn permute(primitives: &mut Vec<Primitive>, order: &[u32]) {
    let mut taken: Vec<Option<Primitive>> = std::mem::take(primitives).into_iter().map(Some).collect();
    *primitives = order
        .iter()
        .map(|&index| taken[index as usize].take().expect("a permutation"))
        .collect();
}

impl Accelerator {
    /// Builds the accelerator `choice` asks for over `primitives`, which
    /// it may reorder (the BVH puts each leaf's primitives together; ties
    /// between equal hits go by element, so the order changes no answer).
    pub fn build(
        choice: AcceleratorChoice,
        primitives: &mut Vec<Primitive>,
        shared: &SharedGeometry,
    ) -> (Accelerator, AcceleratorSummary) {
        let bounded = primitives
            .iter()
            .filter(|p| p.shape.bounding_box(shared).is_some())
            .count();
        let wanted = match choice {
            AcceleratorChoice::Auto if bounded <= LINEAR_SCAN_LIMIT => AcceleratorChoice::Linear,
            AcceleratorChoice::Auto if bounded >= WIDE_TREE_MIN_PRIMITIVES => AcceleratorChoice::Wide,
            AcceleratorChoice::Auto => AcceleratorChoice::Bvh,
            other => other,
        };
        let started = Instant::now();
        let mut name = "bvh";
        match wanted {
            AcceleratorChoice::Wide => match WideBvh::build(primitives, shared) {
                Some((wide, order)) => {
                    permute(primitives, &order);
                    let summary = AcceleratorSummary {
                        name: "wide",
                        nodes: wide.node_count(),
                        memory_bytes: wide.memory_bytes(),
                        build_seconds: started.elapsed().as_secs_f64(),
                    };
                    return (Accelerator::Wide(Box::new(wide)), summary);
                }
                None => name = "bvh (the wide tree was too deep to traverse)",
            },
            AcceleratorChoice::Linear => {
                let scan = LinearScan::build(primitives, shared);
                let summary = AcceleratorSummary {
                    name: "linear",
                    nodes: 0,
                    memory_bytes: scan.memory_bytes(),
                    build_seconds: started.elapsed().as_secs_f64(),
                };
                return (Accelerator::Linear(scan), summary);
            }
            AcceleratorChoice::Auto | AcceleratorChoice::Bvh => {}
        }
        let boxes: Vec<_> = primitives.iter().map(|p| p.world_bounds(shared)).collect();
        let (bvh, order) = Bvh::build(boxes.into_iter());
        permute(primitives, &order);
        let summary = AcceleratorSummary {
            name,
            nodes: bvh.node_count(),
            memory_bytes: bvh.memory_bytes(),
            build_seconds: started.elapsed().as_secs_f64(),
        };
        (Accelerator::Bvh(bvh), summary)
    }

    /// The nearest `(t, part, primitive)` along `ray` within `(0, ray.t_max)`.
    #[inline(always)]
    pub fn intersect(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
    ) -> Option<(f64, u32, u32)> {
        match self {
            Accelerator::Unbuilt => None,
            Accelerator::Linear(scan) => scan.intersect(primitives, shared, ray),
            Accelerator::Bvh(bvh) => bvh.nearest(
                ray,
                |index, limited| primitives[index as usize].nearest_hit(limited, shared),
                |index| primitives[index as usize].element,
            ),
            Accelerator::Wide(wide) => wide.nearest(primitives, shared, ray),
        }
    }

    /// The nearest hits of [`PACKET_RAYS`] rays that leave one origin,
    /// written to `nearest` when this accelerator tests such rays side by
    /// side (the linear scan): each [`Accelerator::intersect`]'s answer,
    /// bit for bit. `false` from the trees, which test each ray on its own.
    #[inline(always)]
    pub fn intersect_from_one_origin(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        rays: &[Ray; PACKET_RAYS],
        nearest: &mut [Option<(f64, u32, u32)>; PACKET_RAYS],
    ) -> bool {
        match self {
            Accelerator::Linear(scan) => {
                scan.intersect_from_one_origin(primitives, shared, rays, nearest);
                true
            }
            _ => false,
        }
    }

    /// Prepares `bundle` for shadow rays from `origin` to targets within
    /// `target_radius` of `target_center` (only the linear scan uses it;
    /// the trees test each ray whole).
    #[inline(always)]
    pub fn prepare_shadow_bundle(
        &self,
        origin: glam::DVec3,
        target_center: glam::DVec3,
        target_radius: f64,
        bundle: &mut ShadowBundle,
    ) {
        match self {
            Accelerator::Linear(scan) => {
                scan.prepare_shadow_bundle(origin, target_center, target_radius, bundle)
            }
            _ => bundle.clear(),
        }
    }

    /// [`Accelerator::occluded`] for a ray of a bundle prepared by
    /// [`Accelerator::prepare_shadow_bundle`]: the same answer.
    #[inline(always)]
    pub fn occluded_in_bundle(
        &self,
        bundle: &ShadowBundle,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
        hint: &mut Option<u32>,
    ) -> bool {
        match self {
            Accelerator::Linear(scan) if bundle.prepared_for(ray.origin) => {
                scan.occluded_in_bundle(bundle, primitives, shared, ray)
            }
            _ => self.occluded(primitives, shared, ray, hint, None),
        }
    }

    /// [`Accelerator::occluded_in_bundle`] for four rays of a bundle side
    /// by side: the bits of the lanes among `lanes` whose ray is occluded,
    /// where the bundle was prepared for the rays' origin (the linear
    /// scan's, [`LinearScan::occluded_in_bundle_avx2`]); `None` elsewhere,
    /// where each ray is asked on its own.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    pub fn occluded_in_bundle_avx2(
        &self,
        bundle: &ShadowBundle,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        rays: &crate::geometry::lanes::RaysFromOneOrigin<crate::geometry::lanes::avx::F64x4Avx>,
        lanes: u32,
    ) -> Option<u32> {
        match self {
            Accelerator::Linear(scan) if bundle.prepared_for(rays.origin) => {
                Some(scan.occluded_in_bundle_avx2(bundle, primitives, shared, rays, lanes))
            }
            _ => None,
        }
    }

    /// Whether anything lies along `ray` within `(0, ray.t_max)`; `hint`
    /// carries the last blocker between the rays of one soft shadow.
    /// `leaving` names the primitive a shadow ray leaves from its offset
    /// origin, towards a target on that side, which the linear scan then
    /// need not test where it is a plane (the same answer,
    /// [`LinearScan::occluded_leaving`]).
    #[inline(always)]
    pub fn occluded(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
        hint: &mut Option<u32>,
        leaving: Option<u32>,
    ) -> bool {
        match self {
            Accelerator::Unbuilt => false,
            Accelerator::Linear(scan) => scan.occluded_leaving(primitives, shared, ray, leaving),
            Accelerator::Bvh(bvh) => {
                bvh.any(ray, |index| primitives[index as usize].hit_by(ray, shared), hint)
            }
            Accelerator::Wide(wide) => wide.any(primitives, shared, ray, hint),
        }
    }
}
