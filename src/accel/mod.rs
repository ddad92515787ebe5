//! Ray queries against the world's primitives: `intersect` (the nearest
//! hit) and `occluded` (any hit, for shadow rays).
//!
//! Three accelerators answer them: the [`linear`] scan, the [`bvh`] and the
//! [`wide`] tree of the `obvhs` crate.
//! All return exactly the same hits, so the choice changes speed, never an
//! image. [`AcceleratorChoice::Auto`] (the default) takes the BVH for
//! scenes of more than [`LINEAR_SCAN_LIMIT`] bounded primitives, where it
//! starts to pay (`docs/performance.md`). A new accelerator is a module here
//! plus a variant of [`Accelerator`], and must return exactly the hits the
//! linear scan returns. The folder depends on `geometry` only: it never sees
//! materials or lights.

pub mod bvh;
pub mod linear;
pub mod mesh;
pub mod primitive;
pub mod wide;

pub use mesh::TriangleMesh;
pub use primitive::{Primitive, PrimitiveShape, SurfaceHit};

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

/// Which accelerator a world should use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum AcceleratorChoice {
    /// The BVH above [`LINEAR_SCAN_LIMIT`] bounded primitives.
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
        let use_bvh = match choice {
            AcceleratorChoice::Auto => bounded > LINEAR_SCAN_LIMIT,
            AcceleratorChoice::Linear => false,
            AcceleratorChoice::Bvh | AcceleratorChoice::Wide => true,
        };
        let started = Instant::now();
        if choice == AcceleratorChoice::Wide {
            let wide = WideBvh::build(primitives, shared);
            let summary = AcceleratorSummary {
                name: "wide",
                nodes: wide.node_count(),
                memory_bytes: wide.memory_bytes(),
                build_seconds: started.elapsed().as_secs_f64(),
            };
            return (Accelerator::Wide(Box::new(wide)), summary);
        }
        if !use_bvh {
            let scan = LinearScan::build(primitives, shared);
            let summary = AcceleratorSummary {
                name: "linear",
                nodes: 0,
                memory_bytes: scan.memory_bytes(),
                build_seconds: started.elapsed().as_secs_f64(),
            };
            return (Accelerator::Linear(scan), summary);
        }
        let boxes: Vec<_> = primitives.iter().map(|p| p.world_bounds(shared)).collect();
        let (bvh, order) = Bvh::build(boxes.into_iter());
        let mut taken: Vec<Option<Primitive>> = std::mem::take(primitives).into_iter().map(Some).collect();
        *primitives = order
            .iter()
            .map(|&index| taken[index as usize].take().expect("a permutation"))
            .collect();
        let summary = AcceleratorSummary {
            name: "bvh",
            nodes: bvh.node_count(),
            memory_bytes: bvh.memory_bytes(),
            build_seconds: started.elapsed().as_secs_f64(),
        };
        (Accelerator::Bvh(bvh), summary)
    }

    /// The nearest `(t, part, primitive)` along `ray` within `(0, ray.t_max)`.
    #[inline]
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

    /// Whether anything lies along `ray` within `(0, ray.t_max)`; `hint`
    /// carries the last blocker between the rays of one soft shadow.
    #[inline]
    pub fn occluded(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
        hint: &mut Option<u32>,
    ) -> bool {
        match self {
            Accelerator::Unbuilt => false,
            Accelerator::Linear(scan) => scan.occluded(primitives, shared, ray),
            Accelerator::Bvh(bvh) => bvh.any(
                ray,
                |index| primitives[index as usize].nearest_hit(ray, shared).is_some(),
                hint,
            ),
            Accelerator::Wide(wide) => wide.any(primitives, shared, ray, hint),
        }
    }
}
