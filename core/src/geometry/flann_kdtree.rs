//! FLANN 1.9's `KDTreeSingleIndex` exactly as PCL 1.13's `KdTreeFLANN` builds and queries
//! it (`KDTreeSingleIndexParams(15)`: at most 15 points per leaf, reordered data), without a
//! heap and without recursion. Its only purpose is to reproduce the order in which an
//! *unsorted* PCL radius search returns neighbours, which stock PCL GRSD depends on (spec
//! `../shared/spec/descriptors.md` §4.3); for plain neighbour queries use [`crate::geometry::spatial`].
//!
//! **Build** (FLANN `buildIndexImpl` → `divideTree`): the index array starts as 0..n and the
//! root box is the exact bounding box (`computeBoundingBox`). A node with at most 15 points
//! is a leaf; otherwise `middleSplit` (not `middleSplit_`, which FLANN leaves unused) picks
//! the axis of the largest span of the node's *approximate* box (the parent's box cut at the
//! parent's split value), measures the exact spread of the node's points on it, switches to
//! another axis only if that axis' approximate span and then its exact spread exceed the
//! best spread so far, and cuts at the exact mid-spread `(min + max) / 2` (f32).
//! `planeSplit` partitions the index range in place with FLANN's two Hoare-style passes
//! (`< cut`, then `<= cut`), giving `lim1 ≤ lim2`; the split index is `lim1` if
//! `lim1 > count/2`, else `lim2` if `lim2 < count/2`, else `count/2`. The children's
//! approximate boxes are the node's box with the high (resp. low) bound on the split axis
//! set to the cut value; `divlow` / `divhigh` are the exact largest / smallest coordinate
//! of the low / high child's points on that axis.
//!
//! **Radius search** (`findNeighbors` → `searchLevel` with a `RadiusResultSet`, `eps` 0):
//! the initial per-axis distances are the query's squared distances to the root box
//! (`computeInitialDistances`). At an inner node the child on the query's side of
//! `(divlow + divhigh) / 2` (tested as `(q − divlow) + (q − divhigh) < 0` in f32) is searched
//! first; the other child follows with `mindist + cut_dist − dists[axis]` (f32, left to
//! right), where `cut_dist` is the squared distance to the far child's bound, and only if
//! that is `<=` the squared radius. A leaf reports its points in index-array order whose
//! `L2_Simple` squared distance (see [`crate::geometry::spatial::sq_dist_f32`]) is strictly below the
//! squared radius. An unsorted PCL search returns neighbours in exactly this order.
//!
//! The recursion is replaced by explicit stacks: the build keeps its pending nodes on a
//! fixed stack of [`BUILD_STACK`] entries (it always descends into the smaller half first,
//! so it never needs more than log₂ n + 2), and a search keeps one pending far child per
//! inner level in a caller slice of [`KdTree::depth`] frames.

use crate::geometry::spatial::sq_dist_f32;
use crate::{Cloud, Error, Point};

/// Most points in a leaf (PCL `KdTreeFLANN::setInputCloud`: `KDTreeSingleIndexParams (15)`).
pub const LEAF_MAX_SIZE: usize = 15;

/// Capacity of the build's pending-node stack: the halving argument above bounds its use by
/// ⌊log₂(n / 16)⌋ + 2 ≤ 31 entries for n < 2³².
pub const BUILD_STACK: usize = 40;

/// One node of the tree. Inner nodes store their two children next to each other.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Node {
    left: u32,
    right: u32,
    /// Index of the low child (the high child follows it); 0 marks a leaf (the root is
    /// never a child).
    children: u32,
    divfeat: u8,
    divlow: f32,
    divhigh: f32,
}

impl Node {
    /// The node's range `left..right` of positions in [`KdTree::index`].
    pub fn range(&self) -> core::ops::Range<usize> {
        self.left as usize..self.right as usize
    }

    /// True for a leaf.
    pub fn is_leaf(&self) -> bool {
        self.children == 0
    }

    /// For an inner node: the split axis (0 = x, 1 = y, 2 = z), FLANN's `divlow` (largest
    /// coordinate of the low child) and `divhigh` (smallest coordinate of the high child).
    pub fn split(&self) -> Option<(usize, f32, f32)> {
        (!self.is_leaf()).then_some((usize::from(self.divfeat), self.divlow, self.divhigh))
    }

    /// For an inner node: the node indices of its low and high child.
    pub fn children(&self) -> Option<(usize, usize)> {
        let c = self.children as usize;
        (!self.is_leaf()).then_some((c, c + 1))
    }
}

/// A pending far child of a radius search (FLANN's recursion state at one inner level).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Frame {
    node: u32,
    mindist: f32,
    dists: [f32; 3],
}

/// Length of the node slice [`KdTree::build`] needs for `n_points` points: every inner
/// node holds more than [`LEAF_MAX_SIZE`] points and both its children at least one, so
/// there are at most n − 15 inner nodes and one more leaf than inner nodes.
pub const fn node_scratch_len(n_points: usize) -> usize {
    if n_points <= LEAF_MAX_SIZE {
        1
    } else {
        2 * (n_points - LEAF_MAX_SIZE) + 1
    }
}

/// Most search frames any tree over `n_points` points can need (a degenerate chain of
/// inner nodes); [`KdTree::depth`] gives the actual need of a built tree.
pub const fn stack_len_bound(n_points: usize) -> usize {
    n_points.saturating_sub(LEAF_MAX_SIZE)
}

/// Exact bounds of the points on one axis (FLANN `Interval`).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Interval {
    low: f32,
    high: f32,
}

type BoundingBox = [Interval; 3];

/// A node still to be built: its slot, point range, approximate box and inner-node depth.
#[derive(Debug, Clone, Copy)]
struct Pending {
    node: u32,
    left: u32,
    right: u32,
    bbox: BoundingBox,
    depth: usize,
}

/// A built tree borrowing its cloud and the caller's index and node slices.
#[derive(Debug, Clone, Copy)]
pub struct KdTree<'a> {
    cloud: Cloud<'a>,
    index: &'a [u32],
    nodes: &'a [Node],
    root_bbox: BoundingBox,
    depth: usize,
}

fn coord(p: &Point, axis: usize) -> f32 {
    match axis {
        0 => p.x,
        1 => p.y,
        _ => p.z,
    }
}

impl<'a> KdTree<'a> {
    /// Builds the tree over `cloud` into `index` (at least `cloud.len()` long) and `nodes`
    /// (at least [`node_scratch_len`]`(cloud.len())` long). Fails on too small buffers,
    /// more than `u32::MAX` points, or coordinates so large that a split value overflows to
    /// infinity (FLANN would assert there).
    pub fn build(
        cloud: &Cloud<'a>,
        index: &'a mut [u32],
        nodes: &'a mut [Node],
    ) -> Result<Self, Error> {
        let points = cloud.points();
        let n = points.len();
        let n32 = u32::try_from(n)
            .map_err(|_| Error::InvalidParameter("kd-tree: more than u32::MAX points"))?;
        let got = index.len();
        let index = index
            .get_mut(..n)
            .ok_or(Error::BufferTooSmall { needed: n, got })?;
        let needed = node_scratch_len(n);
        if nodes.len() < needed {
            return Err(Error::BufferTooSmall {
                needed,
                got: nodes.len(),
            });
        }
        for (i, slot) in (0..n32).zip(index.iter_mut()) {
            *slot = i;
        }
        let root_bbox = bounding_box(points, index);
        let mut stack: heapless::Vec<Pending, BUILD_STACK> = heapless::Vec::new();
        let overflow = Error::CapacityExceeded {
            capacity: BUILD_STACK,
        };
        stack
            .push(Pending {
                node: 0,
                left: 0,
                right: n32,
                bbox: root_bbox,
                depth: 0,
            })
            .map_err(|_| overflow)?;
        let mut next = 1u32;
        let mut depth = 0;
        while let Some(task) = stack.pop() {
            let (left, right) = (task.left as usize, task.right as usize);
            let range = index.get_mut(left..right).ok_or(Error::BufferTooSmall {
                needed: right,
                got: n,
            })?;
            let mut node = Node {
                left: task.left,
                right: task.right,
                ..Node::default()
            };
            if range.len() <= LEAF_MAX_SIZE {
                depth = depth.max(task.depth);
            } else {
                let (split, axis, cut) = middle_split(points, range, &task.bbox)?;
                let (low, high) = range.split_at(split);
                node.divfeat = axis as u8;
                node.divlow = min_max(points, low, axis).1;
                node.divhigh = min_max(points, high, axis).0;
                node.children = next;
                next = next
                    .checked_add(2)
                    .filter(|&end| end as usize <= nodes.len())
                    .ok_or(Error::BufferTooSmall {
                        needed,
                        got: nodes.len(),
                    })?;
                let mut low_box = task.bbox;
                let mut high_box = task.bbox;
                if let (Some(l), Some(h)) = (low_box.get_mut(axis), high_box.get_mut(axis)) {
                    l.high = cut;
                    h.low = cut;
                }
                let mid = task.left + split as u32;
                let low_task = Pending {
                    node: node.children,
                    left: task.left,
                    right: mid,
                    bbox: low_box,
                    depth: task.depth + 1,
                };
                let high_task = Pending {
                    node: node.children + 1,
                    left: mid,
                    right: task.right,
                    bbox: high_box,
                    depth: task.depth + 1,
                };
                // The larger half waits, the smaller is built first: that bounds the stack.
                let (first, later) = if split <= range_len(&task) - split {
                    (low_task, high_task)
                } else {
                    (high_task, low_task)
                };
                stack.push(later).map_err(|_| overflow)?;
                stack.push(first).map_err(|_| overflow)?;
            }
            if let Some(slot) = nodes.get_mut(task.node as usize) {
                *slot = node;
            }
        }
        Ok(KdTree {
            cloud: *cloud,
            index,
            nodes: nodes.get(..next as usize).unwrap_or(&[]),
            root_bbox,
            depth,
        })
    }

    /// The cloud the tree was built over.
    pub fn cloud(&self) -> Cloud<'a> {
        self.cloud
    }

    /// FLANN's `vind_`: the point indices in leaf order.
    pub fn index(&self) -> &'a [u32] {
        self.index
    }

    /// The nodes in use; node 0 is the root.
    pub fn nodes(&self) -> &'a [Node] {
        self.nodes
    }

    /// The number of inner nodes on the longest root-to-leaf path: the [`Frame`]s a
    /// [`KdTree::radius_search`] needs.
    pub fn depth(&self) -> usize {
        self.depth
    }

    /// Calls `visit(point index, squared distance)` for every point whose FLANN squared
    /// distance to `q` is strictly below `radius_sq`, in the order FLANN's unsorted radius
    /// search returns them, using `stack` (at least [`KdTree::depth`] frames).
    pub fn radius_search(
        &self,
        q: [f32; 3],
        radius_sq: f32,
        stack: &mut [Frame],
        mut visit: impl FnMut(u32, f32),
    ) -> Result<(), Error> {
        if stack.len() < self.depth {
            return Err(Error::BufferTooSmall {
                needed: self.depth,
                got: stack.len(),
            });
        }
        // computeInitialDistances
        let mut dists = [0.0f32; 3];
        let mut mindist = 0.0f32;
        for ((d, &v), b) in dists.iter_mut().zip(&q).zip(&self.root_bbox) {
            if v < b.low {
                *d = (v - b.low) * (v - b.low);
                mindist += *d;
            }
            if v > b.high {
                *d = (v - b.high) * (v - b.high);
                mindist += *d;
            }
        }
        let mut pending = 0usize;
        let mut current = Some(Frame {
            node: 0,
            mindist,
            dists,
        });
        loop {
            let frame = match current.take() {
                Some(f) => f,
                None => match pending.checked_sub(1).and_then(|top| stack.get(top)) {
                    Some(&f) => {
                        pending -= 1;
                        f
                    }
                    None => return Ok(()),
                },
            };
            let mut at = frame.node as usize;
            while let Some(node) = self.nodes.get(at) {
                let Some((c1, c2)) = node.children() else {
                    for &i in self.index.get(node.range()).unwrap_or(&[]) {
                        if let Some(p) = self.cloud.points().get(i as usize) {
                            let d = sq_dist_f32(q, p.position());
                            if d < radius_sq {
                                visit(i, d);
                            }
                        }
                    }
                    break;
                };
                let axis = usize::from(node.divfeat);
                let val = q.get(axis).copied().unwrap_or(0.0);
                let (diff1, diff2) = (val - node.divlow, val - node.divhigh);
                let (best, other, cut_dist) = if diff1 + diff2 < 0.0 {
                    (c1, c2, diff2 * diff2)
                } else {
                    (c2, c1, diff1 * diff1)
                };
                let dst = frame.dists.get(axis).copied().unwrap_or(0.0);
                let far = frame.mindist + cut_dist - dst;
                if far <= radius_sq {
                    let mut dists = frame.dists;
                    if let Some(d) = dists.get_mut(axis) {
                        *d = cut_dist;
                    }
                    let slot = stack.get_mut(pending).ok_or(Error::BufferTooSmall {
                        needed: self.depth,
                        got: pending,
                    })?;
                    *slot = Frame {
                        node: other as u32,
                        mindist: far,
                        dists,
                    };
                    pending += 1;
                }
                at = best;
            }
        }
    }
}

fn range_len(task: &Pending) -> usize {
    (task.right - task.left) as usize
}

/// FLANN `computeBoundingBox` (also equal to the union of the leaf boxes `divideTree`
/// leaves in the root's box).
fn bounding_box(points: &[Point], ind: &[u32]) -> BoundingBox {
    core::array::from_fn(|axis| {
        let (low, high) = min_max(points, ind, axis);
        Interval { low, high }
    })
}

/// FLANN `computeMinMax`: first value, then strict comparisons in index order.
fn min_max(points: &[Point], ind: &[u32], axis: usize) -> (f32, f32) {
    let mut values = ind
        .iter()
        .filter_map(|&i| points.get(i as usize))
        .map(|p| coord(p, axis));
    let first = values.next().unwrap_or(0.0);
    values.fold((first, first), |(lo, hi), v| {
        (if v < lo { v } else { lo }, if v > hi { v } else { hi })
    })
}

/// FLANN `middleSplit`: returns (split index within `ind`, axis, cut value) after
/// partitioning `ind`.
fn middle_split(
    points: &[Point],
    ind: &mut [u32],
    bbox: &BoundingBox,
) -> Result<(usize, usize, f32), Error> {
    let span = |axis: usize| bbox.get(axis).map_or(0.0, |b| b.high - b.low);
    let mut cutfeat = 0;
    let mut max_span = span(0);
    for axis in 1..3 {
        if span(axis) > max_span {
            max_span = span(axis);
            cutfeat = axis;
        }
    }
    let (lo, hi) = min_max(points, ind, cutfeat);
    let mut cutval = (lo + hi) / 2.0;
    max_span = hi - lo;
    let first = cutfeat;
    for axis in (0..3).filter(|&a| a != first) {
        if span(axis) > max_span {
            let (lo, hi) = min_max(points, ind, axis);
            if hi - lo > max_span {
                max_span = hi - lo;
                cutfeat = axis;
                cutval = (lo + hi) / 2.0;
            }
        }
    }
    let (lim1, lim2) = plane_split(points, ind, cutfeat, cutval);
    let count = ind.len();
    let split = if lim1 > count / 2 {
        lim1
    } else if lim2 < count / 2 {
        lim2
    } else {
        count / 2
    };
    if split == 0 || split >= count {
        // Only when (lo + hi) overflowed to ±∞.
        return Err(Error::NonFiniteValue("kd-tree split value"));
    }
    Ok((split, cutfeat, cutval))
}

/// FLANN `planeSplit`: reorders `ind` so that coordinates `< cut` come first (`..lim1`),
/// then `== cut` (`lim1..lim2`), then `> cut`, with FLANN's exact swaps.
fn plane_split(points: &[Point], ind: &mut [u32], axis: usize, cut: f32) -> (usize, usize) {
    let value = |ind: &[u32], at: usize| {
        ind.get(at)
            .and_then(|&i| points.get(i as usize))
            .map_or(0.0, |p| coord(p, axis))
    };
    let mut pass = |mut lo: usize, below: &dyn Fn(f32) -> bool| {
        let mut hi = ind.len();
        loop {
            while lo < hi && below(value(ind, lo)) {
                lo += 1;
            }
            while lo < hi && !below(value(ind, hi - 1)) {
                hi -= 1;
            }
            if lo >= hi {
                return lo;
            }
            ind.swap(lo, hi - 1);
            lo += 1;
            hi -= 1;
        }
    };
    let lim1 = pass(0, &|v| v < cut);
    let lim2 = pass(lim1, &|v| v <= cut);
    (lim1, lim2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec;
    use std::vec::Vec;

    /// Builds the tree over `pts` and returns (index array, nodes, depth).
    fn build(pts: &[Point]) -> Result<(Vec<u32>, Vec<Node>, usize), Error> {
        let cloud = Cloud::new(pts)?;
        let mut index = vec![0; pts.len()];
        let mut nodes = vec![Node::default(); node_scratch_len(pts.len())];
        let tree = KdTree::build(&cloud, &mut index, &mut nodes)?;
        let (used, depth) = (tree.nodes().len(), tree.depth());
        nodes.truncate(used);
        Ok((index, nodes, depth))
    }

    /// The indices a radius search returns, in order.
    fn search(pts: &[Point], q: [f32; 3], radius_sq: f32) -> Vec<u32> {
        let cloud = Cloud::new(pts).unwrap();
        let mut index = vec![0; pts.len()];
        let mut nodes = vec![Node::default(); node_scratch_len(pts.len())];
        let tree = KdTree::build(&cloud, &mut index, &mut nodes).unwrap();
        let mut stack = vec![Frame::default(); tree.depth()];
        let mut got = Vec::new();
        tree.radius_search(q, radius_sq, &mut stack, |i, _| got.push(i))
            .unwrap();
        got
    }

    fn on_x(xs: &[f32]) -> Vec<Point> {
        xs.iter().map(|&x| Point::xyz(x, 0.0, 0.0)).collect()
    }

    /// 20 points on the x axis at a shuffle of 0..19.
    const SHUFFLED: [f32; 20] = [
        12.0, 3.0, 17.0, 0.0, 8.0, 19.0, 5.0, 14.0, 1.0, 10.0, 16.0, 7.0, 2.0, 18.0, 11.0, 6.0,
        13.0, 4.0, 9.0, 15.0,
    ];

    #[test]
    fn up_to_15_points_are_one_leaf_searched_in_cloud_order_not_by_distance() {
        let pts = on_x(&[0.4, 0.1, 0.3, 0.0, 0.2]);
        let (index, nodes, depth) = build(&pts).unwrap();
        assert_eq!(index, [0, 1, 2, 3, 4]);
        assert_eq!((nodes.len(), depth), (1, 0));
        assert!(nodes[0].is_leaf() && nodes[0].range() == (0..5));
        // Nearest to 0.0 is point 3, but the leaf reports its points in index order; 0.4
        // (squared distance 0.16) is outside.
        assert_eq!(search(&pts, [0.0, 0.0, 0.0], 0.1), [1, 2, 3, 4]);
    }

    #[test]
    fn one_split_follows_flann_plane_split_swaps() {
        // Root span on x only: cut (0 + 19) / 2 = 9.5. First pass (< 9.5) swaps positions
        // (0,18) (2,17) (5,15) (7,12) (9,11) → lim1 = 10; the second pass (<= 9.5) moves
        // nothing → lim2 = 10 = count/2, so split 10. Both halves are leaves.
        let pts = on_x(&SHUFFLED);
        let (index, nodes, depth) = build(&pts).unwrap();
        assert_eq!(
            index,
            [
                18, 1, 17, 3, 4, 15, 6, 12, 8, 11, 10, 9, 7, 13, 14, 5, 16, 2, 0, 19
            ]
        );
        assert_eq!((nodes.len(), depth), (3, 1));
        assert_eq!(nodes[0].split(), Some((0, 9.0, 10.0)));
        let (lo, hi) = nodes[0].children().unwrap();
        assert_eq!((nodes[lo].range(), nodes[hi].range()), (0..10, 10..20));
    }

    #[test]
    fn search_visits_the_near_child_first_in_leaf_order() {
        let pts = on_x(&SHUFFLED);
        // 9.4: (9.4 − 9) + (9.4 − 10) < 0 → low leaf first: 9, 8, 7 in leaf order, then the
        // high leaf (cut distance 0.36 ≤ 9): 10, 11, 12.
        assert_eq!(search(&pts, [9.4, 0.0, 0.0], 9.0), [18, 4, 11, 9, 14, 0]);
        // 11.9: high leaf first (10, 14, 11, 13, 12), then 9 (cut distance 8.41 ≤ 9); the
        // nearest point, 12 (index 0), comes fifth.
        assert_eq!(search(&pts, [11.9, 0.0, 0.0], 9.0), [9, 7, 14, 16, 0, 18]);
        // 14 with r² = 4: 16 is at exactly r² (strictly-below rule), the low leaf is pruned
        // (cut distance 25 > 4).
        assert_eq!(search(&pts, [14.0, 0.0, 0.0], 4.0), [7, 16, 19]);
        // Off the axis (|x − 9.4| < √2.75 remains): the initial distance 2.5² to the root
        // box counts towards the far child (6.25 + 0.36 ≤ 9), so 10 and 11 still follow.
        assert_eq!(search(&pts, [9.4, 2.5, 0.0], 9.0), [18, 4, 9, 14]);
        // y = 2.95: 8.7025 + 0.36 > 9 prunes the high leaf; only 9 is inside.
        assert_eq!(search(&pts, [9.4, 2.95, 0.0], 9.0), [18]);
    }

    /// 16 points "A" at x ∈ {0, 1}, y spread 0–10, then 4 points "B" at x = 24.
    fn two_level() -> Vec<Point> {
        let ys = [
            6.0, 1.0, 0.0, 8.0, 2.5, 3.0, 10.0, 4.0, 1.5, 7.0, 0.5, 2.0, 9.0, 4.5, 3.5, 6.5,
        ];
        let mut pts: Vec<Point> = ys
            .iter()
            .enumerate()
            .map(|(i, &y)| Point::xyz((i % 2) as f32, y, 0.0))
            .collect();
        pts.extend([0.0, 3.0, 6.0, 9.0].map(|y| Point::xyz(24.0, y, 0.0)));
        pts
    }

    #[test]
    fn inner_split_uses_exact_spread_not_the_approximate_box() {
        // Root: x spread 24 > y 10, cut 12, lim1 = lim2 = 16 > count/2 → A | B. A's
        // approximate box is x [0, 12] (12 > y's 10, so x is tried first) but A's exact x
        // spread is 1 < y's approximate span 10 and exact spread 10 → cut y at 5. First pass
        // swaps (0,14) (3,13) (6,11) (9,10) → lim1 = 10 > 8, so split 10, not 8.
        let (index, nodes, depth) = build(&two_level()).unwrap();
        assert_eq!(
            index,
            [
                14, 1, 2, 13, 4, 5, 11, 7, 8, 10, 9, 6, 12, 3, 0, 15, 16, 17, 18, 19
            ]
        );
        assert_eq!((nodes.len(), depth), (5, 2));
        assert_eq!(nodes[0].split(), Some((0, 1.0, 24.0)));
        let (a, b) = nodes[0].children().unwrap();
        assert_eq!(nodes[a].split(), Some((1, 4.5, 6.0)));
        assert!(nodes[b].is_leaf() && nodes[b].range() == (16..20));
        let (a_lo, a_hi) = nodes[a].children().unwrap();
        assert_eq!((nodes[a_lo].range(), nodes[a_hi].range()), (0..10, 10..16));
    }

    #[test]
    fn traversal_order_over_two_levels() {
        let pts = two_level();
        // From the A side everything is reachable: the leaves in index order.
        let all: Vec<u32> = build(&pts).unwrap().0;
        assert_eq!(search(&pts, [12.0, 3.0, 0.0], 200.0), all);
        // From the B side: B first, then A's low-y leaf, then its high-y leaf.
        let mut b_first = all[16..].to_vec();
        b_first.extend_from_slice(&all[..16]);
        assert_eq!(search(&pts, [20.0, 3.0, 0.0], 500.0), b_first);
        // y = 5.2 is below the middle of (4.5, 6): low-y leaf (4.5) before high-y leaf (6).
        assert_eq!(search(&pts, [0.5, 5.2, 0.0], 1.0), [13, 0]);
        // y = 5.7: high-y leaf only (6, 6.5); the low-y leaf is 1.2² > 1 away.
        assert_eq!(search(&pts, [0.5, 5.7, 0.0], 1.0), [0, 15]);
    }

    #[test]
    fn search_finds_exactly_the_points_strictly_inside() {
        let mut state = 12345u32;
        let mut next = || {
            state = state.wrapping_mul(1_103_515_245).wrapping_add(12345);
            (state >> 8) as f32 / (1u32 << 24) as f32
        };
        let pts: Vec<Point> = (0..500)
            .map(|_| Point::xyz(next(), next() * 0.5, (next() * 4.0).floor() * 0.1))
            .collect();
        for _ in 0..50 {
            let q = [next(), next() * 0.5, next() * 0.3];
            let mut got = search(&pts, q, 0.02);
            got.sort_unstable();
            let want: Vec<u32> = (0..500u32)
                .filter(|&i| sq_dist_f32(q, pts[i as usize].position()) < 0.02)
                .collect();
            assert_eq!(got, want);
        }
    }

    #[test]
    fn scratch_sizes_and_errors() {
        assert_eq!(node_scratch_len(1), 1);
        assert_eq!(node_scratch_len(15), 1);
        assert_eq!(node_scratch_len(16), 3);
        assert_eq!(stack_len_bound(15), 0);
        assert_eq!(stack_len_bound(20), 5);
        let pts = on_x(&SHUFFLED);
        let cloud = Cloud::new(&pts).unwrap();
        let mut index = vec![0; 20];
        let mut nodes = vec![Node::default(); node_scratch_len(20)];
        assert_eq!(
            KdTree::build(&cloud, &mut index[..19], &mut nodes).err(),
            Some(Error::BufferTooSmall {
                needed: 20,
                got: 19
            })
        );
        assert_eq!(
            KdTree::build(&cloud, &mut index, &mut nodes[..10]).err(),
            Some(Error::BufferTooSmall {
                needed: 11,
                got: 10
            })
        );
        let tree = KdTree::build(&cloud, &mut index, &mut nodes).unwrap();
        assert_eq!(
            tree.radius_search([0.0; 3], 1.0, &mut [], |_, _| {}),
            Err(Error::BufferTooSmall { needed: 1, got: 0 })
        );
        // (3e38 + 3.3e38) / 2 overflows: FLANN would assert on the empty half.
        let huge = on_x(&[3.0e38, 3.3e38].repeat(8));
        assert_eq!(
            build(&huge).err(),
            Some(Error::NonFiniteValue("kd-tree split value"))
        );
    }

    #[test]
    fn a_degenerate_chain_reaches_both_scratch_bounds() {
        // x = 3^i: every cut (min + max) / 2 ≈ max / 2 leaves only the largest point above it
        // (lim1 = lim2 = count − 1 > count/2), so the tree is a chain of 41 − 15 inner nodes.
        let xs: Vec<f32> = (0..41)
            .scan(1.0f32 / 3.0, |x, _| {
                *x *= 3.0;
                Some(*x)
            })
            .collect();
        let pts = on_x(&xs);
        let (index, nodes, depth) = build(&pts).unwrap();
        assert_eq!(index, (0..41).collect::<Vec<u32>>());
        assert_eq!(
            (depth, nodes.len()),
            (stack_len_bound(41), node_scratch_len(41))
        );
        // From the low end: the leaf of the 15 smallest, then 3^15 … 3^40 on the way up.
        let up: Vec<u32> = (0..41).collect();
        assert_eq!(search(&pts, [1.0, 0.0, 0.0], f32::MAX), up);
        // From the high end every level takes its singleton first: 3^40 … 3^15, then the
        // leaf in index order, with 26 pending frames at the deepest point.
        let mut down: Vec<u32> = (15..41).rev().collect();
        down.extend(0..15);
        assert_eq!(search(&pts, [xs[40], 0.0, 0.0], f32::MAX), down);
    }

    #[test]
    fn identical_points_split_at_half() {
        // Zero spread: cut = the value, lim1 = 0, lim2 = count → split count/2 (FLANN).
        let pts = on_x(&[1.0; 40]);
        let (index, nodes, depth) = build(&pts).unwrap();
        assert_eq!(index, (0..40).collect::<Vec<u32>>());
        assert_eq!(nodes[0].split(), Some((0, 1.0, 1.0)));
        let (lo, hi) = nodes[0].children().unwrap();
        assert_eq!((nodes[lo].range(), nodes[hi].range()), (0..20, 20..40));
        assert_eq!(depth, 2);
        assert_eq!(search(&pts, [1.0, 0.0, 0.0], 1e-6).len(), 40);
    }
}
