//! The world's primitives in an 8-wide compressed BVH built and traversed
//! by the `obvhs` crate (PLOC build, SIMD node tests), with rtx's exact
//! `f64` primitive tests in its callbacks. `docs/performance.md` measures
//! it against [`super::bvh`].
//!
//! **Same answers as the linear scan.** `obvhs` traverses an `f32` copy
//! of each ray through `f32` boxes, so three errors must never cull a box
//! the exact ray enters: the rounding of the ray's origin and direction to
//! `f32`, the rounding of the slab tests, and `obvhs` replacing a
//! direction component below `f32::EPSILON` by `±EPSILON` before
//! inverting it. Each is at most about `1.2e-7` of the distances involved.
//! Every box is therefore grown by [`RELATIVE_PADDING`] times the largest
//! coordinate magnitude `M` of the scene, and each ray's origin is first
//! moved (in `f64`) to just before where it enters the scene's box, so
//! that origin magnitudes and distances inside the traversal stay within a
//! few `M`.
//! The primitive tests, the nearest-hit choice and its tie rule (the
//! earlier element wins an exact tie) are rtx's own, so a hit is the linear
//! scan's bit for bit; `tests/acceleration.rs` checks this at scales from
//! 1e-6 to 1e6, with grazing rays and rays in box faces.
//!
//! `obvhs` also culls every node that a ray leaves within a fixed 1e-4 of
//! its origin; the traversal ray therefore starts at least a few times
//! that before the scene's box (or before its own origin inside it).
//!
//! `obvhs` keeps its traversal stack in a fixed array of 32 entries and
//! overwrites the last one when it is full, which would silently lose
//! subtrees of a deeper tree. [`WideBvh::build`] therefore measures the
//! tree's depth and declines a tree deeper than [`MAX_TRAVERSAL_DEPTH`]
//! (the caller then uses rtx's own BVH).
//!
//! **Build.** `obvhs` builds in parallel (its `parallel` feature, on rayon).
//! Its parallel steps keep their results in input order and its radix sort's
//! algorithm depends on the input's length, not on the thread count, so the
//! tree is the same for any number of threads; `tests/acceleration.rs`
//! checks this. (The image would not change even if the tree did: every
//! answer is the exact nearest hit with a fixed tie rule.)
//!
//! Unbounded primitives (planes) are tested after the tree, as in the BVH.

use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh;
use obvhs::ray::{Ray as TraversalRay, RayHit};
use obvhs::{Boundable, BvhBuildParams};
use obvhs_glam::{UVec2, Vec3A};

use super::{Primitive, SharedGeometry};
use crate::geometry::bounds::LARGEST_BOXED_COORDINATE;
use crate::geometry::ray::Ray;
use glam::DVec3;

/// Growth of every box, relative to the scene's largest coordinate
/// magnitude: the `f32` errors listed in the module docs, over distances
/// of up to about four times that magnitude, with a margin of eight.
pub const RELATIVE_PADDING: f64 = 4e-6;

/// The distance below which `obvhs` node tests cull every child (its
/// `cwbvh::node::EPSILON`, a fixed 1e-4 whatever the scene's scale).
const OBVHS_NODE_MIN_DISTANCE: f64 = 1e-4;

/// Deepest tree the traversal may follow: one below `obvhs`'s fixed
/// 32-entry stack (a traversal pushes at most one entry per level).
pub const MAX_TRAVERSAL_DEPTH: usize = 31;

/// The tree and the scene's box. The world's primitives are in the tree's
/// leaf order: tree item `k` is primitive `k`, and the primitives from
/// `first_unbounded` on have no finite box and are tested after the tree.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WideBvh {
    tree: CwBvh,
    first_unbounded: u32,
    primitive_count: u32,
    /// The padded box around every item (`None` without items).
    scene: Option<(DVec3, DVec3)>,
    /// The absolute padding of every box.
    padding: f64,
}

/// An item's box for the builder.
struct ItemBox(Aabb);

impl Boundable for ItemBox {
    fn aabb(&self) -> Aabb {
        self.0
    }
}

/// `x` as `f32`, rounded down or up.
pub fn to_f32(x: f64, up: bool) -> f32 {
    let y = x as f32;
    if up && f64::from(y) < x {
        y.next_up()
    } else if !up && f64::from(y) > x {
        y.next_down()
    } else {
        y
    }
}

/// `v` as an `obvhs` vector, each component rounded down or up.
pub fn vector(v: DVec3, up: bool) -> Vec3A {
    Vec3A::new(to_f32(v.x, up), to_f32(v.y, up), to_f32(v.z, up))
}

/// Where `ray` is inside `(min, max)`: the parameter interval, or `None`.
fn slab_interval(ray: &Ray, (min, max): (DVec3, DVec3)) -> Option<(f64, f64)> {
    let (mut near, mut far) = (0.0f64, ray.t_max);
    for axis in 0..3 {
        let (o, d) = (ray.origin[axis], ray.direction[axis]);
        if d == 0.0 {
            if o < min[axis] || o > max[axis] {
                return None;
            }
            continue;
        }
        let (a, b) = ((min[axis] - o) / d, (max[axis] - o) / d);
        near = near.max(a.min(b));
        far = far.min(a.max(b));
    }
    (near <= far).then_some((near, far))
}

impl WideBvh {
    /// Builds the tree over `primitives` and the order the world must put
    /// them in (`order[k]` is the primitive that goes to position `k`: each
    /// leaf's primitives together, then the unbounded ones), or `None` when
    /// the tree would be deeper than [`MAX_TRAVERSAL_DEPTH`]. The same tree
    /// for any thread count.
    pub fn build(primitives: &[Primitive], shared: &SharedGeometry) -> Option<(WideBvh, Vec<u32>)> {
        let mut boxes = Vec::new();
        let mut items = Vec::new();
        let mut unbounded = Vec::new();
        for (index, primitive) in primitives.iter().enumerate() {
            match primitive.world_bounds(shared) {
                Some((min, max))
                    if min.is_finite()
                        && max.is_finite()
                        && min.abs().max(max.abs()).max_element() <= LARGEST_BOXED_COORDINATE =>
                {
                    boxes.push((min, max));
                    items.push(index as u32);
                }
                _ => unbounded.push(index as u32),
            }
        }
        if boxes.is_empty() {
            let wide = WideBvh {
                primitive_count: unbounded.len() as u32,
                ..WideBvh::default()
            };
            return Some((wide, unbounded));
        }
        let magnitude = boxes
            .iter()
            .map(|(min, max)| min.abs().max(max.abs()).max_element())
            .fold(0.0, f64::max);
        let pad = DVec3::splat(RELATIVE_PADDING * magnitude.max(f64::MIN_POSITIVE));
        let padded: Vec<(DVec3, DVec3)> = boxes.iter().map(|(min, max)| (*min - pad, *max + pad)).collect();
        let scene = padded
            .iter()
            .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), (min, max)| {
                (lo.min(*min), hi.max(*max))
            });
        let item_boxes: Vec<ItemBox> = padded
            .iter()
            .map(|(min, max)| ItemBox(Aabb::new(vector(*min, false), vector(*max, true))))
            .collect();
        let tree = build_cwbvh(
            &item_boxes,
            BvhBuildParams::medium_build(),
            &mut Default::default(),
        );
        if tree_depth(&tree) > MAX_TRAVERSAL_DEPTH || tree.primitive_indices.len() != items.len() {
            return None;
        }
        let mut order: Vec<u32> = tree
            .primitive_indices
            .iter()
            .map(|&item| items[item as usize])
            .collect();
        order.extend_from_slice(&unbounded);
        // Tree item k is now primitive k: the index table is not needed.
        let tree = CwBvh {
            primitive_indices: Vec::new(),
            ..tree
        };
        let wide = WideBvh {
            tree,
            first_unbounded: items.len() as u32,
            primitive_count: order.len() as u32,
            scene: Some(scene),
            padding: pad.x,
        };
        Some((wide, order))
    }

    pub fn node_count(&self) -> usize {
        self.tree.nodes.len()
    }

    pub fn memory_bytes(&self) -> usize {
        self.tree.nodes.len() * std::mem::size_of::<obvhs::cwbvh::node::CwBvhNode>()
    }

    /// The `f32` ray the traversal follows for `ray`, starting where it
    /// enters the scene's box (`shift` along it), or `None` when it misses
    /// the box.
    fn traversal_ray(&self, ray: &Ray) -> Option<(TraversalRay, f64)> {
        let scene = self.scene?;
        let (near, far) = slab_interval(ray, scene)?;
        // Start a little before the entry: by the box padding (so the start
        // is never on a box face, even after rounding to f32) and by a few
        // times the node test's fixed minimum distance (so every box the ray
        // enters lies beyond it). Origin magnitudes stay within about M. The
        // start may be behind the ray's own origin; the exact f64 tests
        // reject what lies behind it.
        let shift = near - self.padding.max(4.0 * OBVHS_NODE_MIN_DISTANCE);
        let origin = ray.origin + ray.direction * shift;
        // -0.0 becomes +0.0: `obvhs` takes the octant from the comparison
        // with zero but inverts with the sign bit, and the two must agree.
        let component = |x: f64| {
            let f = x as f32;
            if f == 0.0 { 0.0 } else { f }
        };
        let direction = Vec3A::new(
            component(ray.direction.x),
            component(ray.direction.y),
            component(ray.direction.z),
        );
        let reach = to_f32((far - shift).min(f64::from(f32::MAX)), true);
        Some((
            TraversalRay::new(vector(origin, false), direction, 0.0, reach.next_up()),
            shift,
        ))
    }

    /// The nearest `(t, part, primitive)` in `(0, ray.t_max)`; an exact tie
    /// goes to the earlier element, as in the linear scan.
    #[inline(always)]
    pub fn nearest(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
    ) -> Option<(f64, u32, u32)> {
        let mut best: Option<(f64, u32, u32)> = None;
        let mut limited = *ray;
        let better = |candidate: (f64, u32, u32), best: &Option<(f64, u32, u32)>| match best {
            None => true,
            Some((t, _, index)) => {
                candidate.0 < *t
                    || (candidate.0 == *t
                        && primitives[candidate.2 as usize].element < primitives[*index as usize].element)
            }
        };
        if let Some((traversal, shift)) = self.traversal_ray(ray) {
            let mut hit = RayHit::none();
            self.tree.ray_traverse(traversal, &mut hit, |_, item| {
                let index = item as u32;
                let Some((t, part)) = primitives[index as usize].nearest_hit(&limited, shared) else {
                    return f32::INFINITY;
                };
                if better((t, part, index), &best) {
                    best = Some((t, part, index));
                    // Just above t, so an equal hit is still tested.
                    limited.t_max = t.next_up();
                }
                to_f32(t - shift, true).next_up()
            });
        }
        for index in self.first_unbounded..self.primitive_count {
            if let Some((t, part)) = primitives[index as usize].nearest_hit(&limited, shared)
                && better((t, part, index), &best)
            {
                best = Some((t, part, index));
                limited.t_max = t.next_up();
            }
        }
        best
    }

    /// Whether anything lies along `ray` in `(0, ray.t_max)`, the primitive
    /// `hint` names tested first and set to the blocker found.
    #[inline(always)]
    pub fn any(
        &self,
        primitives: &[Primitive],
        shared: &SharedGeometry,
        ray: &Ray,
        hint: &mut Option<u32>,
    ) -> bool {
        let blocks = |index: u32| primitives[index as usize].hit_by(ray, shared);
        if let Some(index) = *hint
            && blocks(index)
        {
            return true;
        }
        let mut blocker = None;
        if let Some((traversal, _)) = self.traversal_ray(ray) {
            let tree = &self.tree;
            let mut state = tree.new_traversal(traversal.direction);
            let mut node;
            // The first blocker ends the traversal (`break` leaves the
            // macro's loop).
            obvhs::traverse!(
                tree,
                node,
                state,
                node.intersect_ray(&traversal, state.oct_inv4),
                {
                    let index = state.primitive_id;
                    if Some(index) != *hint && blocks(index) {
                        blocker = Some(index);
                        break;
                    }
                }
            );
        }
        if blocker.is_none() {
            blocker = (self.first_unbounded..self.primitive_count)
                .find(|&index| Some(index) != *hint && blocks(index));
        }
        if blocker.is_some() {
            *hint = blocker;
        }
        blocker.is_some()
    }
}

/// Levels from the root to the deepest node of `tree` (1: the root only).
fn tree_depth(tree: &CwBvh) -> usize {
    if tree.nodes.is_empty() {
        return 0;
    }
    let mut deepest = 0;
    let mut pending = vec![(0u32, 1usize)];
    while let Some((index, depth)) = pending.pop() {
        deepest = deepest.max(depth);
        let node = &tree.nodes[index as usize];
        // Interior children are stored together from `child_base_idx`.
        for child in 0..node.imask.count_ones() {
            pending.push((node.child_base_idx + child, depth + 1));
        }
    }
    deepest
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::PrimitiveShape;
    use crate::geometry::shapes::{Shape, Sphere};

    fn sphere(center: DVec3, radius: f64, element: u32) -> Primitive {
        Primitive::new(
            PrimitiveShape::Single(Shape::Sphere(Sphere { center, radius })),
            None,
            (0, 0),
            element,
            true,
        )
    }

    /// The tree over `primitives`, and the primitives in its order.
    fn build_in_order(primitives: Vec<Primitive>, shared: &SharedGeometry) -> (WideBvh, Vec<Primitive>) {
        let (wide, order) = WideBvh::build(&primitives, shared).expect("a shallow tree");
        let ordered = order
            .iter()
            .map(|&index| primitives[index as usize].clone())
            .collect();
        (wide, ordered)
    }

    #[test]
    fn finds_the_sphere_a_ray_points_at() {
        let shared = SharedGeometry::default();
        for count in [1usize, 2, 3, 9, 40] {
            let primitives: Vec<Primitive> = (0..count)
                .map(|i| sphere(DVec3::new(i as f64 * 3.0, 0.0, 0.0), 1.0, i as u32))
                .collect();
            let (wide, primitives) = build_in_order(primitives, &shared);
            for i in 0..count {
                let ray = Ray::new(DVec3::new(i as f64 * 3.0, 0.0, 10.0), DVec3::new(0.0, 0.0, -1.0));
                let hit = wide.nearest(&primitives, &shared, &ray);
                let element = hit.map(|h| primitives[h.2 as usize].element);
                assert_eq!(element, Some(i as u32), "{count} spheres, ray at {i}");
                assert!(wide.any(&primitives, &shared, &ray, &mut None));
            }
        }
    }

    #[test]
    fn finds_flat_discs_face_on() {
        let shared = SharedGeometry::default();
        for count in [1usize, 2, 9] {
            let primitives: Vec<Primitive> = (0..count)
                .map(|i| {
                    Primitive::new(
                        PrimitiveShape::Single(Shape::Disc(crate::geometry::shapes::Disc {
                            center: DVec3::new(i as f64 * 3.0, 0.5, -1.3),
                            normal: DVec3::Z,
                            radius: 1.0,
                        })),
                        None,
                        (0, 0),
                        i as u32,
                        false,
                    )
                })
                .collect();
            let (wide, primitives) = build_in_order(primitives, &shared);
            for i in 0..count {
                let ray = Ray::new(
                    DVec3::new(i as f64 * 3.0 + 0.1, 0.6, 0.7),
                    DVec3::new(0.0, 0.0, -1.0),
                );
                let hit = wide.nearest(&primitives, &shared, &ray);
                assert_eq!(
                    hit.map(|h| primitives[h.2 as usize].element),
                    Some(i as u32),
                    "{count} discs, ray at {i}: {:?}",
                    wide.scene
                );
            }
        }
    }

    #[test]
    fn a_tree_deeper_than_the_traversal_stack_is_declined() {
        // Spheres at geometric distances from the origin: every merge adds
        // one sphere to the cluster of the smaller ones, so the tree is a
        // chain about n / 9 levels deep.
        let spheres = |count: usize| -> Vec<Primitive> {
            (0..count)
                .map(|i| {
                    let x = 1.2f64.powi(i as i32 - count as i32 / 2);
                    sphere(DVec3::new(x, 0.0, 0.0), x * 0.01, i as u32)
                })
                .collect()
        };
        let shared = SharedGeometry::default();
        let (shallow, ordered) = build_in_order(spheres(200), &shared);
        assert!(tree_depth(&shallow.tree) <= MAX_TRAVERSAL_DEPTH);
        let ray = Ray::new(DVec3::new(1.0, 0.0, 1.0), -DVec3::Z);
        assert_eq!(
            shallow
                .nearest(&ordered, &shared, &ray)
                .map(|h| ordered[h.2 as usize].element),
            Some(100)
        );
        let mut deep = spheres(400);
        assert!(WideBvh::build(&deep, &shared).is_none());
        let (accelerator, summary) =
            crate::accel::Accelerator::build(crate::accel::AcceleratorChoice::Wide, &mut deep, &shared);
        assert!(matches!(accelerator, crate::accel::Accelerator::Bvh(_)));
        assert!(summary.name.contains("too deep"), "{}", summary.name);
    }
}
