//! A bounding volume hierarchy: binned-SAH, built in parallel, traversed
//! nearest child first, with `f32` node boxes and exact `f64` primitives.
//!
//! **Same answers as the linear scan.** Node boxes are padded and rounded
//! outward ([`PaddedBox`]), so no hit is ever culled. The nearest hit is the
//! one the linear scan returns, ties included: a candidate at the same `t`
//! as the best so far wins only when it comes earlier in the file (a
//! smaller element index; each primitive is tested with `t_max` just above
//! the best `t`, so equal hits are seen). Images are therefore
//! bit-identical with either accelerator.
//!
//! **Memory order.** The build returns a permutation that the world applies
//! to its primitives: each leaf's primitives are then contiguous, and a
//! leaf test reads one run of memory instead of scattered primitives.
//!
//! The tree is generic over what it holds: the world's primitives (the top
//! level) and a mesh's triangles (each mesh's own, shared by its instances)
//! use the same build and traversal, each with its own leaf test.
//!
//! **Build.** Primitives are binned by centroid into 16 bins along the
//! longest axis of their centroids' box; the split with the smallest
//! surface-area cost wins, and a node becomes a leaf when splitting would
//! not pay or it holds at most [`LEAF_SIZE`] primitives. Subtrees of more
//! than [`PARALLEL_BUILD_THRESHOLD`] primitives are built on two threads
//! (`rayon::join`); every decision depends only on the boxes, and subtrees
//! are concatenated in a fixed order, so the tree is the same for any
//! thread count.
//!
//! **Layout.** A node is 32 bytes: its box, then either a leaf's range in
//! the primitive order or an interior node's right child (the left child
//! follows it directly) and split axis.

use glam::DVec3;

use crate::geometry::bounds::PaddedBox;
use crate::geometry::ray::Ray;

/// Most primitives in a leaf.
pub const LEAF_SIZE: usize = 4;
/// Subtrees with more primitives than this are built in parallel.
pub const PARALLEL_BUILD_THRESHOLD: usize = 16 * 1024;
/// Centroid bins of the SAH split search.
const BINS: usize = 16;
/// Deepest traversal stack; a binned build stays far below it (each split
/// leaves at least one primitive per side, and the SAH keeps trees near
/// log2(n) deep), and [`Bvh::build`] falls back to median splits beyond.
const MAX_DEPTH: usize = 64;

#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
struct Node {
    bounds: PaddedBox,
    /// Leaf: first primitive (in the permuted order). Interior: offset of the right child
    /// from this node.
    offset: u32,
    /// Leaf: primitive count (> 0). Interior: 0.
    count: u16,
    /// Interior: the split axis (kept for diagnostics; traversal orders
    /// children by their entry distance).
    axis: u16,
}

/// A primitive's box and centroid during the build.
#[derive(Clone, Copy, Debug)]
struct Item {
    bounds: PaddedBox,
    centroid: DVec3,
    primitive: u32,
}

/// The hierarchy over the world's bounded primitives.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// Primitives without a box (planes, or boxes too large for `f32`),
    /// tested by every ray: the permuted primitives from here on.
    first_unbounded: u32,
    /// Primitives in all.
    primitive_count: u32,
}

/// The nearest hit found so far: `(t, part, item)`.
type Best = Option<(f64, u32, u32)>;

impl Bvh {
    /// Builds the hierarchy over items with the given world boxes (`None`
    /// for unbounded ones), and the order the items must be put in for it:
    /// `order[i]` is the index, before, of the item that goes to position
    /// `i`. Bounded items come first, in leaf order; unbounded ones last.
    pub fn build(boxes: impl ExactSizeIterator<Item = Option<(DVec3, DVec3)>>) -> (Bvh, Vec<u32>) {
        let count = boxes.len();
        let mut items = Vec::with_capacity(count);
        let mut unbounded = Vec::new();
        for (index, bounds) in boxes.enumerate() {
            match bounds.and_then(|(min, max)| PaddedBox::around(min, max)) {
                Some(bounds) => items.push(Item {
                    bounds,
                    centroid: bounds.center(),
                    primitive: index as u32,
                }),
                None => unbounded.push(index as u32),
            }
        }
        let nodes = if items.is_empty() {
            Vec::new()
        } else {
            build_subtree(&mut items, 0, 0)
        };
        let first_unbounded = items.len() as u32;
        let mut order: Vec<u32> = items.iter().map(|item| item.primitive).collect();
        order.extend(unbounded);
        let bvh = Bvh {
            nodes,
            first_unbounded,
            primitive_count: count as u32,
        };
        (bvh, order)
    }

    /// Nodes in the tree.
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Bytes held by the nodes.
    pub fn memory_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<Node>()
    }

    /// The world box of the whole tree, if it has bounded items.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let root = self.nodes.first()?;
        Some((
            DVec3::new(
                f64::from(root.bounds.min[0]),
                f64::from(root.bounds.min[1]),
                f64::from(root.bounds.min[2]),
            ),
            DVec3::new(
                f64::from(root.bounds.max[0]),
                f64::from(root.bounds.max[1]),
                f64::from(root.bounds.max[2]),
            ),
        ))
    }

    /// The nearest `(t, part, item)` along `ray` within `(0, ray.t_max)`.
    /// `test(item, ray)` gives an item's nearest `(t, part)` within the
    /// ray's `t_max`; of equal hits the one with the smaller `tie_key(item)`
    /// wins.
    #[inline(always)]
    pub fn nearest(
        &self,
        ray: &Ray,
        mut test: impl FnMut(u32, &Ray) -> Option<(f64, u32)>,
        tie_key: impl Fn(u32) -> u32,
    ) -> Best {
        let mut best: Best = None;
        let mut visit = |index: u32, best: &mut Best| {
            let mut limited = *ray;
            if let Some((t, _, _)) = best {
                // Just above the best t, so an equal hit is seen too.
                limited.t_max = t.next_up();
            }
            if let Some((t, part)) = test(index, &limited) {
                let better = match best {
                    None => true,
                    Some((best_t, _, best_index)) => {
                        t < *best_t || (t == *best_t && tie_key(index) < tie_key(*best_index))
                    }
                };
                if better {
                    *best = Some((t, part, index));
                }
            }
        };
        for index in self.first_unbounded..self.primitive_count {
            visit(index, &mut best);
        }
        if self.nodes.is_empty() {
            return best;
        }
        let inverse = ray.direction.recip();
        let root_limit = best.map_or(ray.t_max, |(t, _, _)| t);
        let Some(root_entry) = self.nodes[0].bounds.entry(ray.origin, inverse, root_limit) else {
            return best;
        };
        // Nodes whose boxes the ray enters, with the entry distance: a node
        // is skipped without a box test once the best hit is nearer.
        let mut stack = [(0u32, 0.0f64); MAX_DEPTH];
        stack[0] = (0, root_entry);
        let mut depth = 1;
        while depth > 0 {
            depth -= 1;
            let (node_index, entry) = stack[depth];
            let limit = best.map_or(ray.t_max, |(t, _, _)| t);
            if entry > limit {
                continue;
            }
            let node = &self.nodes[node_index as usize];
            if node.count > 0 {
                let start = node.offset;
                for index in start..start + u32::from(node.count) {
                    visit(index, &mut best);
                }
                continue;
            }
            let left = node_index + 1;
            let right = node_index + node.offset;
            let left_entry = self.nodes[left as usize].bounds.entry(ray.origin, inverse, limit);
            let right_entry = self.nodes[right as usize]
                .bounds
                .entry(ray.origin, inverse, limit);
            // The nearer child is visited first (pushed last).
            match (left_entry, right_entry) {
                (Some(l), Some(r)) => {
                    let ((near, near_entry), (far, far_entry)) = if l <= r {
                        ((left, l), (right, r))
                    } else {
                        ((right, r), (left, l))
                    };
                    stack[depth] = (far, far_entry);
                    stack[depth + 1] = (near, near_entry);
                    depth += 2;
                }
                (Some(l), None) => {
                    stack[depth] = (left, l);
                    depth += 1;
                }
                (None, Some(r)) => {
                    stack[depth] = (right, r);
                    depth += 1;
                }
                (None, None) => {}
            }
        }
        best
    }

    /// Whether any item blocks `ray` within `(0, ray.t_max)`, `blocks(item)`
    /// telling. `hint` names an item likely to block (the last blocker of a
    /// series of shadow rays), tested first; it is updated to the blocker
    /// found.
    #[inline(always)]
    pub fn any(&self, ray: &Ray, blocks: impl Fn(u32) -> bool, hint: &mut Option<u32>) -> bool {
        if let Some(index) = *hint
            && blocks(index)
        {
            return true;
        }
        for index in self.first_unbounded..self.primitive_count {
            if blocks(index) {
                *hint = Some(index);
                return true;
            }
        }
        if self.nodes.is_empty() {
            return false;
        }
        let inverse = ray.direction.recip();
        let mut stack = [0u32; MAX_DEPTH];
        let mut depth = 1;
        while depth > 0 {
            depth -= 1;
            let node_index = stack[depth] as usize;
            let node = &self.nodes[node_index];
            if node.bounds.entry(ray.origin, inverse, ray.t_max).is_none() {
                continue;
            }
            if node.count > 0 {
                let start = node.offset;
                for index in start..start + u32::from(node.count) {
                    if blocks(index) {
                        *hint = Some(index);
                        return true;
                    }
                }
            } else {
                stack[depth] = node_index as u32 + node.offset;
                stack[depth + 1] = node_index as u32 + 1;
                depth += 2;
            }
        }
        false
    }
}

/// The box around a range of items.
fn bounds_of(items: &[Item]) -> PaddedBox {
    items[1..]
        .iter()
        .fold(items[0].bounds, |acc, item| acc.union(&item.bounds))
}

/// Builds the subtree over `items` (which start at `first` in the final
/// primitive order) at `depth`, returning its nodes with the root first.
fn build_subtree(items: &mut [Item], first: usize, depth: usize) -> Vec<Node> {
    let bounds = bounds_of(items);
    let count = items.len();
    let leaf = |bounds: PaddedBox| {
        vec![Node {
            bounds,
            offset: first as u32,
            count: count as u16,
            axis: 0,
        }]
    };
    if items.len() <= LEAF_SIZE {
        return leaf(bounds);
    }
    let Some((axis, split)) = choose_split(items, &bounds, depth) else {
        // Every split costs more than the leaf; leaves stay small enough
        // for the u16 count because this only happens for few primitives.
        return leaf(bounds);
    };
    let (left_items, right_items) = items.split_at_mut(split);
    let (left, right) = if left_items.len() + right_items.len() > PARALLEL_BUILD_THRESHOLD {
        rayon::join(
            || build_subtree(left_items, first, depth + 1),
            || build_subtree(right_items, first + split, depth + 1),
        )
    } else {
        (
            build_subtree(left_items, first, depth + 1),
            build_subtree(right_items, first + split, depth + 1),
        )
    };
    let mut nodes = Vec::with_capacity(1 + left.len() + right.len());
    nodes.push(Node {
        bounds,
        offset: (1 + left.len()) as u32,
        count: 0,
        axis: axis as u16,
    });
    nodes.extend(left);
    nodes.extend(right);
    nodes
}

/// Picks a split: partitions `items` in place and returns the axis and the
/// number of items on the left, or `None` when a leaf is cheaper.
fn choose_split(items: &mut [Item], bounds: &PaddedBox, depth: usize) -> Option<(usize, usize)> {
    let (mut low, mut high) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for item in items.iter() {
        low = low.min(item.centroid);
        high = high.max(item.centroid);
    }
    let extent = high - low;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    let forced = items.len() > usize::from(u16::MAX) || depth + 2 >= MAX_DEPTH / 2;
    if extent[axis].is_nan() || extent[axis] <= 0.0 || depth + 2 >= MAX_DEPTH / 2 {
        // All centroids coincide (or the tree is unusually deep): split by
        // index, which always shortens both halves.
        if items.len() <= 16 && !forced {
            return None;
        }
        let middle = items.len() / 2;
        items.select_nth_unstable_by(middle, |a, b| {
            a.centroid[axis]
                .total_cmp(&b.centroid[axis])
                .then(a.primitive.cmp(&b.primitive))
        });
        return Some((axis, middle));
    }
    let bin_of = |item: &Item| {
        let relative = (item.centroid[axis] - low[axis]) / extent[axis];
        ((relative * BINS as f64) as usize).min(BINS - 1)
    };
    let mut counts = [0usize; BINS];
    let mut boxes: [Option<PaddedBox>; BINS] = [None; BINS];
    for item in items.iter() {
        let bin = bin_of(item);
        counts[bin] += 1;
        boxes[bin] = Some(boxes[bin].map_or(item.bounds, |b| b.union(&item.bounds)));
    }
    // Sweep from the right for the right sides' areas and counts.
    let mut right_area = [0.0f64; BINS];
    let mut right_count = [0usize; BINS];
    let mut accumulated: Option<PaddedBox> = None;
    let mut count = 0;
    for bin in (1..BINS).rev() {
        if let Some(b) = boxes[bin] {
            accumulated = Some(accumulated.map_or(b, |a| a.union(&b)));
        }
        count += counts[bin];
        right_area[bin] = accumulated.map_or(0.0, |a| a.half_area());
        right_count[bin] = count;
    }
    let mut best: Option<(f64, usize)> = None;
    let mut accumulated: Option<PaddedBox> = None;
    let mut count = 0;
    for bin in 0..BINS - 1 {
        if let Some(b) = boxes[bin] {
            accumulated = Some(accumulated.map_or(b, |a| a.union(&b)));
        }
        count += counts[bin];
        if count == 0 || right_count[bin + 1] == 0 {
            continue;
        }
        let cost = count as f64 * accumulated.map_or(0.0, |a| a.half_area())
            + right_count[bin + 1] as f64 * right_area[bin + 1];
        if best.is_none_or(|(c, _)| cost < c) {
            best = Some((cost, bin));
        }
    }
    let (cost, bin) = best?;
    // A leaf costs one primitive test per item; traversing a node about as
    // much as one test.
    let leaf_cost = items.len() as f64 * bounds.half_area();
    if !forced && items.len() <= 16 && cost + bounds.half_area() >= leaf_cost {
        return None;
    }
    // Stable-order partition: items of bins <= `bin` first.
    let mut split = 0;
    for index in 0..items.len() {
        if bin_of(&items[index]) <= bin {
            items.swap(split, index);
            split += 1;
        }
    }
    Some((axis, split))
}
