//! A bounding-volume hierarchy over boxes: the spatial index behind closest-point queries,
//! overlap tests (self-intersections, tube crossings) and fast winding numbers.
//!
//! Built top-down by splitting at the median centroid of the longest axis, which gives a
//! balanced tree of depth O(log n) in O(n log n) time; large subtrees build in parallel. The
//! layout is deterministic: the same boxes give the same tree for any thread count.
//!
//! Nodes are stored in a flat array in depth-first order; node 0 is the root. A leaf holds up
//! to [`LEAF_SIZE`] primitives, a contiguous slice of [`Bvh::order`].

use glam::DVec3;

use super::Aabb;

/// Maximum number of primitives in a leaf.
pub const LEAF_SIZE: usize = 4;

/// A node of the hierarchy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Node {
    pub bbox: Aabb,
    /// For a leaf: first index into `order`. For an inner node: index of the right child (the
    /// left child is always the next node).
    pub index: u32,
    /// Number of primitives for a leaf; 0 for an inner node.
    pub count: u32,
}

impl Node {
    /// True for a leaf.
    #[inline]
    pub fn is_leaf(&self) -> bool {
        self.count > 0
    }
}

/// The hierarchy: nodes plus the primitive order its leaves refer to.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Bvh {
    pub nodes: Vec<Node>,
    /// Primitive indices, grouped by leaf.
    pub order: Vec<u32>,
    /// The box of primitive `order[i]`, at position `i`, for exact tests in the leaves.
    pub boxes: Vec<Aabb>,
}

/// Subtrees larger than this are built with `rayon::join`.
const PARALLEL_BUILD: usize = 4096;

impl Bvh {
    /// Builds the hierarchy over primitive boxes. An empty input gives an empty tree.
    pub fn build(boxes: &[Aabb]) -> Self {
        if boxes.is_empty() {
            return Bvh::default();
        }
        let centroids: Vec<DVec3> = boxes.iter().map(|b| b.center()).collect();
        let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
        let nodes = build_subtree(boxes, &centroids, &mut order, 0);
        let boxes = order.iter().map(|&i| boxes[i as usize]).collect();
        Bvh {
            nodes,
            order,
            boxes,
        }
    }

    /// True when the tree holds no primitive.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The primitives of a leaf node.
    #[inline]
    pub fn leaf_primitives(&self, node: &Node) -> &[u32] {
        &self.order[node.index as usize..(node.index + node.count) as usize]
    }

    /// Calls `visit(primitive)` for every primitive whose box overlaps `query`.
    pub fn for_each_overlapping(&self, query: &Aabb, mut visit: impl FnMut(u32)) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = Stack::new(0u32);
        while let Some(n) = stack.pop() {
            let node = &self.nodes[n as usize];
            if !node.bbox.overlaps(query) {
                continue;
            }
            if node.is_leaf() {
                for i in node.index as usize..(node.index + node.count) as usize {
                    if self.boxes[i].overlaps(query) {
                        visit(self.order[i]);
                    }
                }
            } else {
                stack.push(node.index);
                stack.push(n + 1);
            }
        }
    }

    /// The primitive nearest to `p` under `distance_squared(primitive) -> f64`, which must be
    /// at least the squared distance from `p` to the primitive's box. Returns
    /// `(primitive, squared distance)`, ties broken by the lower primitive index, or `None` for
    /// an empty tree. Only primitives closer than `sqrt(limit_squared)` are considered.
    pub fn nearest(
        &self,
        p: DVec3,
        limit_squared: f64,
        mut distance_squared: impl FnMut(u32) -> f64,
    ) -> Option<(u32, f64)> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best: Option<(u32, f64)> = None;
        let mut best_d = limit_squared;
        let mut stack = Stack::new((0u32, self.nodes[0].bbox.distance_squared(p)));
        while let Some((n, box_d)) = stack.pop() {
            if box_d > best_d {
                continue;
            }
            let node = &self.nodes[n as usize];
            if node.is_leaf() {
                for &prim in self.leaf_primitives(node) {
                    let d = distance_squared(prim);
                    let better = match best {
                        None => d <= best_d,
                        Some((bp, bd)) => d < bd || (d == bd && prim < bp),
                    };
                    if better {
                        best = Some((prim, d));
                        best_d = d;
                    }
                }
            } else {
                let l = n + 1;
                let r = node.index;
                let dl = self.nodes[l as usize].bbox.distance_squared(p);
                let dr = self.nodes[r as usize].bbox.distance_squared(p);
                // Visit the nearer child first (pushed last).
                if dl <= dr {
                    stack.push((r, dr));
                    stack.push((l, dl));
                } else {
                    stack.push((l, dl));
                    stack.push((r, dr));
                }
            }
        }
        best
    }

    /// Every unordered pair of distinct primitives whose boxes overlap, each once with
    /// `a < b`, in a deterministic order (sorted).
    pub fn overlapping_pairs(&self) -> Vec<(u32, u32)> {
        let mut pairs = Vec::new();
        if self.nodes.is_empty() {
            return pairs;
        }
        let mut stack = vec![(0u32, 0u32)];
        while let Some((a, b)) = stack.pop() {
            let na = &self.nodes[a as usize];
            let nb = &self.nodes[b as usize];
            if !na.bbox.overlaps(&nb.bbox) {
                continue;
            }
            match (na.is_leaf(), nb.is_leaf()) {
                (true, true) => {
                    let ra = na.index as usize..(na.index + na.count) as usize;
                    let rb = nb.index as usize..(nb.index + nb.count) as usize;
                    for i in ra {
                        let start = if a == b { i + 1 } else { rb.start };
                        for j in start..rb.end {
                            if self.boxes[i].overlaps(&self.boxes[j]) {
                                let (x, y) = (self.order[i], self.order[j]);
                                pairs.push((x.min(y), x.max(y)));
                            }
                        }
                    }
                }
                _ if a == b => {
                    let (l, r) = (a + 1, na.index);
                    stack.push((l, l));
                    stack.push((r, r));
                    stack.push((l, r));
                }
                (false, true) => {
                    stack.push((a + 1, b));
                    stack.push((na.index, b));
                }
                (true, false) => {
                    stack.push((a, b + 1));
                    stack.push((a, nb.index));
                }
                (false, false) => {
                    for x in [a + 1, na.index] {
                        for y in [b + 1, nb.index] {
                            stack.push((x, y));
                        }
                    }
                }
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        pairs
    }
}

/// Builds the subtree over `order` (a slice of the global order starting at `offset`) and
/// returns its nodes, root first, with indices relative to the subtree (fixed up by caller).
fn build_subtree(boxes: &[Aabb], centroids: &[DVec3], order: &mut [u32], offset: u32) -> Vec<Node> {
    let bbox = order
        .iter()
        .fold(Aabb::empty(), |b, &i| b.union(boxes[i as usize]));
    if order.len() <= LEAF_SIZE {
        return vec![Node {
            bbox,
            index: offset,
            count: order.len() as u32,
        }];
    }
    let centroid_box = Aabb::from_points(order.iter().map(|&i| &centroids[i as usize]));
    let axis = centroid_box.longest_axis();
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| {
        let ca = centroids[a as usize][axis];
        let cb = centroids[b as usize][axis];
        ca.total_cmp(&cb).then(a.cmp(&b))
    });
    let (left_order, right_order) = order.split_at_mut(mid);
    let right_offset = offset + mid as u32;
    let (left, right) = if left_order.len() + right_order.len() > PARALLEL_BUILD {
        rayon::join(
            || build_subtree(boxes, centroids, left_order, offset),
            || build_subtree(boxes, centroids, right_order, right_offset),
        )
    } else {
        (
            build_subtree(boxes, centroids, left_order, offset),
            build_subtree(boxes, centroids, right_order, right_offset),
        )
    };
    let mut nodes = Vec::with_capacity(1 + left.len() + right.len());
    let right_root = (1 + left.len()) as u32;
    nodes.push(Node {
        bbox,
        index: right_root,
        count: 0,
    });
    append_shifted(&mut nodes, left, 1);
    append_shifted(&mut nodes, right, right_root);
    nodes
}

/// Appends a subtree's nodes, shifting its inner-node child indices by `shift`.
fn append_shifted(nodes: &mut Vec<Node>, subtree: Vec<Node>, shift: u32) {
    nodes.extend(subtree.into_iter().map(|mut n| {
        if !n.is_leaf() {
            n.index += shift;
        }
        n
    }));
}

/// The traversal stack of one query: on the call stack for the depths a tree has in practice
/// (a query is made millions of times; a heap stack per query cost an allocation and its
/// regrowth each time), spilling to the heap beyond.
struct Stack<T: Copy> {
    inline: [T; STACK_INLINE],
    len: usize,
    spill: Vec<T>,
}

/// Entries held inline by [`Stack`]: a depth-first traversal holds at most one entry per level
/// plus one.
const STACK_INLINE: usize = 64;

impl<T: Copy> Stack<T> {
    fn new(first: T) -> Self {
        Stack {
            inline: [first; STACK_INLINE],
            len: 1,
            spill: Vec::new(),
        }
    }

    #[inline]
    fn push(&mut self, v: T) {
        if self.len < STACK_INLINE {
            self.inline[self.len] = v;
            self.len += 1;
        } else {
            self.spill.push(v);
        }
    }

    #[inline]
    fn pop(&mut self) -> Option<T> {
        if let Some(v) = self.spill.pop() {
            return Some(v);
        }
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        Some(self.inline[self.len])
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_traversal_stack_is_last_in_first_out_past_its_inline_part() {
        let mut s = Stack::new(0usize);
        for v in 1..200 {
            s.push(v);
            if v % 50 == 0 {
                assert_eq!(s.pop(), Some(v));
                s.push(v);
            }
        }
        let popped: Vec<usize> = std::iter::from_fn(|| s.pop()).collect();
        assert_eq!(popped, (0..200).rev().collect::<Vec<_>>());
    }

    use super::*;

    fn point_boxes(points: &[DVec3]) -> Vec<Aabb> {
        points.iter().map(|&p| Aabb::from_points(&[p])).collect()
    }

    fn pseudo_random_points(n: usize) -> Vec<DVec3> {
        let mut s = 12345u64;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n).map(|_| DVec3::new(next(), next(), next())).collect()
    }

    #[test]
    fn nearest_matches_brute_force() {
        let pts = pseudo_random_points(5000);
        let bvh = Bvh::build(&point_boxes(&pts));
        assert_eq!(bvh.order.len(), pts.len());
        for q in pseudo_random_points(200)
            .iter()
            .map(|q| *q * 1.2 - DVec3::splat(0.1))
        {
            let (i, d) = bvh
                .nearest(q, f64::INFINITY, |i| (pts[i as usize] - q).length_squared())
                .unwrap();
            let brute = pts
                .iter()
                .map(|p| (*p - q).length_squared())
                .fold(f64::INFINITY, f64::min);
            assert_eq!(d, brute);
            assert_eq!((pts[i as usize] - q).length_squared(), brute);
        }
    }

    #[test]
    fn overlapping_pairs_match_brute_force() {
        let pts = pseudo_random_points(600);
        let boxes: Vec<Aabb> = pts
            .iter()
            .map(|&p| Aabb::from_points(&[p]).expanded(0.03))
            .collect();
        let bvh = Bvh::build(&boxes);
        let pairs = bvh.overlapping_pairs();
        let mut brute = Vec::new();
        for i in 0..boxes.len() {
            for j in i + 1..boxes.len() {
                if boxes[i].overlaps(&boxes[j]) {
                    brute.push((i as u32, j as u32));
                }
            }
        }
        assert_eq!(pairs, brute);
    }

    #[test]
    fn overlap_query_and_empty_tree() {
        let pts = pseudo_random_points(1000);
        let bvh = Bvh::build(&point_boxes(&pts));
        let q = Aabb::from_points(&[DVec3::splat(0.2), DVec3::splat(0.4)]);
        let mut found = Vec::new();
        bvh.for_each_overlapping(&q, |i| found.push(i));
        found.sort_unstable();
        let brute: Vec<u32> = (0..pts.len() as u32)
            .filter(|&i| q.contains(pts[i as usize]))
            .collect();
        assert_eq!(found, brute);
        let empty = Bvh::build(&[]);
        assert!(empty.nearest(DVec3::ZERO, f64::INFINITY, |_| 0.0).is_none());
        assert!(empty.overlapping_pairs().is_empty());
    }

    #[test]
    fn build_is_deterministic_across_thread_counts() {
        let pts = pseudo_random_points(20000);
        let boxes = point_boxes(&pts);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let a = one.install(|| Bvh::build(&boxes));
        let b = Bvh::build(&boxes);
        assert_eq!(a, b);
    }
}
