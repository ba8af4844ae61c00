//! Combinatorial topology of a triangle surface: the edge map, edge classes, connected
//! components, boundary loops and pinched vertices.
//!
//! Everything is derived from one sorted array of half-edges (each triangle contributes its
//! three directed edges), so the whole analysis is O(n log n) in the number of triangles, with
//! the sort in parallel; union-find ([`crate::union_find`]) does the rest in near linear time. Results are deterministic for any thread count.
//!
//! Indices are taken as given: vertices are not merged by position (see the `weld` stage for
//! that), so a triangle soup has every edge on the boundary.

use glam::DVec3;
use rayon::prelude::*;

use crate::union_find::UnionFind;

/// One directed edge of a triangle, filed under its undirected vertex pair `(lo, hi)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct HalfEdge {
    /// The smaller vertex index of the edge.
    pub lo: u32,
    /// The larger vertex index of the edge.
    pub hi: u32,
    /// The triangle the half-edge belongs to.
    pub triangle: u32,
    /// The edge runs from corner `corner` to corner `(corner + 1) % 3` of its triangle.
    pub corner: u8,
    /// True when the triangle traverses the edge from `lo` to `hi`.
    pub forward: bool,
}

impl HalfEdge {
    /// The vertex the triangle's edge starts at.
    #[inline]
    pub fn from(&self) -> u32 {
        if self.forward {
            self.lo
        } else {
            self.hi
        }
    }

    /// The vertex the triangle's edge ends at.
    #[inline]
    pub fn to(&self) -> u32 {
        if self.forward {
            self.hi
        } else {
            self.lo
        }
    }
}

/// How the triangles around one undirected edge fit together.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeKind {
    /// Exactly one triangle: the edge is on a hole or the rim of an open surface.
    Boundary,
    /// Exactly two triangles; `consistent` when they traverse the edge in opposite directions
    /// (compatible orientations).
    Manifold { consistent: bool },
    /// Three or more triangles.
    NonManifold,
}

/// All undirected edges of a surface with the half-edges on each, sorted by `(lo, hi)`.
///
/// Edges of a triangle that repeats a vertex index (`[a, a, b]`) join a vertex to itself; they
/// are left out (the triangle is degenerate and reported as such elsewhere).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EdgeMap {
    /// Every half-edge, sorted by `(lo, hi, triangle, corner)`.
    pub half_edges: Vec<HalfEdge>,
    /// Edge `e` owns `half_edges[starts[e]..starts[e + 1]]`; `starts.len()` is edges + 1.
    pub starts: Vec<u32>,
}

impl EdgeMap {
    /// The neighbours of each of `n` vertices as CSR arrays (`starts`, `adjacent`): vertex
    /// `v`'s are `adjacent[starts[v]..starts[v + 1]]`, in edge order. O(e).
    pub fn vertex_adjacency(&self, n: usize) -> (Vec<u32>, Vec<u32>) {
        let mut starts = vec![0u32; n + 1];
        for e in 0..self.len() {
            let [a, b] = self.vertices(e);
            starts[a as usize + 1] += 1;
            starts[b as usize + 1] += 1;
        }
        for i in 0..n {
            starts[i + 1] += starts[i];
        }
        let mut fill = starts.clone();
        let mut adjacent = vec![0u32; starts[n] as usize];
        for e in 0..self.len() {
            let [a, b] = self.vertices(e);
            adjacent[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
            adjacent[fill[b as usize] as usize] = a;
            fill[b as usize] += 1;
        }
        (starts, adjacent)
    }

    /// Builds the map from triangles: O(n log n), parallel sort.
    pub fn new(triangles: &[[u32; 3]]) -> Self {
        let mut half_edges: Vec<HalfEdge> = triangles
            .par_iter()
            .enumerate()
            .flat_map_iter(|(t, tri)| {
                (0..3u8).filter_map(move |c| {
                    let from = tri[c as usize];
                    let to = tri[(c as usize + 1) % 3];
                    (from != to).then(|| HalfEdge {
                        lo: from.min(to),
                        hi: from.max(to),
                        triangle: t as u32,
                        corner: c,
                        forward: from < to,
                    })
                })
            })
            .collect();
        half_edges.par_sort_unstable();
        let mut starts = Vec::with_capacity(half_edges.len() / 2 + 2);
        for (i, h) in half_edges.iter().enumerate() {
            if i == 0 || (h.lo, h.hi) != (half_edges[i - 1].lo, half_edges[i - 1].hi) {
                starts.push(i as u32);
            }
        }
        starts.push(half_edges.len() as u32);
        EdgeMap { half_edges, starts }
    }

    /// Number of undirected edges.
    pub fn len(&self) -> usize {
        self.starts.len().saturating_sub(1)
    }

    /// True when there is no edge.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The half-edges of edge `e` (at least one).
    #[inline]
    pub fn edge(&self, e: usize) -> &[HalfEdge] {
        &self.half_edges[self.starts[e] as usize..self.starts[e + 1] as usize]
    }

    /// The two vertices `[lo, hi]` of edge `e`.
    #[inline]
    pub fn vertices(&self, e: usize) -> [u32; 2] {
        let h = self.half_edges[self.starts[e] as usize];
        [h.lo, h.hi]
    }

    /// The class of edge `e`.
    pub fn kind(&self, e: usize) -> EdgeKind {
        match self.edge(e) {
            [_] => EdgeKind::Boundary,
            [a, b] => EdgeKind::Manifold {
                consistent: a.forward != b.forward,
            },
            _ => EdgeKind::NonManifold,
        }
    }

    /// Counts of every edge class.
    pub fn counts(&self) -> EdgeCounts {
        let mut c = EdgeCounts {
            edges: self.len(),
            ..EdgeCounts::default()
        };
        for e in 0..self.len() {
            match self.kind(e) {
                EdgeKind::Boundary => c.boundary += 1,
                EdgeKind::Manifold { consistent } => {
                    c.manifold += 1;
                    if !consistent {
                        c.inconsistent += 1;
                    }
                }
                EdgeKind::NonManifold => c.non_manifold += 1,
            }
        }
        c
    }
}

/// How many edges of each class a surface has.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EdgeCounts {
    /// All undirected edges.
    pub edges: usize,
    /// Edges of exactly one triangle.
    pub boundary: usize,
    /// Edges of exactly two triangles.
    pub manifold: usize,
    /// Manifold edges whose two triangles traverse them in the same direction.
    pub inconsistent: usize,
    /// Edges of three or more triangles.
    pub non_manifold: usize,
}

/// The number of vertex slots the triangles refer to (at least `vertex_count`), so that
/// per-vertex arrays never overflow even for unvalidated input.
fn vertex_slots(triangles: &[[u32; 3]], vertex_count: usize) -> usize {
    let max = triangles
        .iter()
        .flatten()
        .max()
        .map_or(0, |&m| m as usize + 1);
    max.max(vertex_count)
}

/// Connected components of a surface: triangles are connected when they share a vertex.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Components {
    /// Number of components (0 for no triangles).
    pub count: usize,
    /// Per triangle, its component, numbered `0..count` in order of first triangle.
    pub of_triangle: Vec<u32>,
}

/// Labels the components of the triangles by union-find over their vertices: O(n α(n)).
pub fn connected_components(triangles: &[[u32; 3]], vertex_count: usize) -> Components {
    let mut uf = UnionFind::new(vertex_slots(triangles, vertex_count));
    for t in triangles {
        uf.union(t[0], t[1]);
        uf.union(t[0], t[2]);
    }
    let mut label_of_root = vec![u32::MAX; uf.len()];
    let mut count = 0u32;
    let of_triangle = triangles
        .iter()
        .map(|t| {
            let r = uf.find(t[0]) as usize;
            if label_of_root[r] == u32::MAX {
                label_of_root[r] = count;
                count += 1;
            }
            label_of_root[r]
        })
        .collect();
    Components {
        count: count as usize,
        of_triangle,
    }
}

/// A chain of boundary edges: a hole's rim or the border of an open surface.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BoundaryLoop {
    /// The vertices in order; for a closed loop the last joins back to the first.
    pub vertices: Vec<u32>,
    /// False when the chain could not be closed (boundary edges meeting non-manifold edges).
    pub closed: bool,
}

impl BoundaryLoop {
    /// Total length of the loop's edges (including the closing edge of a closed loop), in the
    /// units of `positions`.
    pub fn perimeter(&self, positions: &[DVec3]) -> f64 {
        let p = |i: usize| positions[self.vertices[i] as usize];
        let n = self.vertices.len();
        let open: f64 = (1..n).map(|i| p(i).distance(p(i - 1))).sum();
        if self.closed && n > 1 {
            open + p(n - 1).distance(p(0))
        } else {
            open
        }
    }

    /// Mean position of the loop's vertices: where the hole is.
    pub fn centroid(&self, positions: &[DVec3]) -> DVec3 {
        let sum: DVec3 = self.vertices.iter().map(|&v| positions[v as usize]).sum();
        sum / self.vertices.len().max(1) as f64
    }
}

/// Extracts the boundary loops: every boundary edge lies on exactly one loop. Walks follow the
/// triangles' edge direction where they can and any unused boundary edge otherwise, so
/// inconsistently oriented rims are still traced; at a vertex with several boundary edges the
/// lowest-numbered continuation is taken, so two holes touching at one vertex may come out as
/// one loop through it. O(b log b) for b boundary edges; deterministic.
pub fn boundary_loops(edges: &EdgeMap) -> Vec<BoundaryLoop> {
    let boundary: Vec<(u32, u32)> = (0..edges.len())
        .filter(|&e| edges.kind(e) == EdgeKind::Boundary)
        .map(|e| {
            let h = edges.edge(e)[0];
            (h.from(), h.to())
        })
        .collect();
    // Incidence lists: (vertex, boundary edge), sorted, with CSR offsets by binary search.
    let mut incidence: Vec<(u32, u32)> = boundary
        .iter()
        .enumerate()
        .flat_map(|(i, &(a, b))| [(a, i as u32), (b, i as u32)])
        .collect();
    incidence.sort_unstable();
    let incident = |v: u32| {
        let lo = incidence.partition_point(|&(x, _)| x < v);
        let hi = incidence.partition_point(|&(x, _)| x <= v);
        &incidence[lo..hi]
    };
    let mut used = vec![false; boundary.len()];
    let mut loops = Vec::new();
    for first in 0..boundary.len() {
        if used[first] {
            continue;
        }
        used[first] = true;
        let (start, mut cur) = boundary[first];
        let mut vertices = vec![start];
        let mut closed = false;
        loop {
            if cur == start {
                closed = true;
                break;
            }
            vertices.push(cur);
            let candidates = incident(cur);
            let next = candidates
                .iter()
                .map(|&(_, e)| e as usize)
                .find(|&e| !used[e] && boundary[e].0 == cur)
                .or_else(|| {
                    candidates
                        .iter()
                        .map(|&(_, e)| e as usize)
                        .find(|&e| !used[e])
                });
            let Some(e) = next else { break };
            used[e] = true;
            let (a, b) = boundary[e];
            cur = if a == cur { b } else { a };
        }
        loops.push(BoundaryLoop { vertices, closed });
    }
    loops
}

/// Vertices where the surface is pinched: their triangles form two or more fans that share only
/// the vertex (no edge through it joins them), like the tip where two cones touch. Found by
/// union-find over triangle corners, joining the corners at both ends of every edge:
/// O(n α(n)). Sorted ascending.
pub fn pinched_vertices(triangles: &[[u32; 3]], edges: &EdgeMap, vertex_count: usize) -> Vec<u32> {
    let mut uf = UnionFind::new(3 * triangles.len());
    let corner_at = |h: &HalfEdge, v: u32| {
        let c = if h.from() == v {
            h.corner as u32
        } else {
            (h.corner as u32 + 1) % 3
        };
        3 * h.triangle + c
    };
    for e in 0..edges.len() {
        let hs = edges.edge(e);
        let [lo, hi] = edges.vertices(e);
        for h in &hs[1..] {
            uf.union(corner_at(&hs[0], lo), corner_at(h, lo));
            uf.union(corner_at(&hs[0], hi), corner_at(h, hi));
        }
    }
    let mut fans = vec![0u32; vertex_slots(triangles, vertex_count)];
    for (t, tri) in triangles.iter().enumerate() {
        for (c, &v) in tri.iter().enumerate() {
            // A triangle repeating a vertex has two corners there; count it once.
            if tri[..c].contains(&v) {
                continue;
            }
            let corner = (3 * t + c) as u32;
            if uf.find(corner) == corner {
                fans[v as usize] += 1;
            }
        }
    }
    fans.iter()
        .enumerate()
        .filter(|&(_, &f)| f > 1)
        .map(|(v, _)| v as u32)
        .collect()
}

/// Vertices that no triangle uses.
pub fn unreferenced_vertices(triangles: &[[u32; 3]], vertex_count: usize) -> usize {
    let mut used = vec![false; vertex_slots(triangles, vertex_count)];
    for &v in triangles.iter().flatten() {
        used[v as usize] = true;
    }
    used[..vertex_count].iter().filter(|&&u| !u).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2x2 grid of squares (3x3 vertices) split into 8 triangles, all counter-clockwise.
    fn sheet() -> Vec<[u32; 3]> {
        let mut t = Vec::new();
        for j in 0..2u32 {
            for i in 0..2u32 {
                let a = i + 3 * j;
                t.push([a, a + 1, a + 4]);
                t.push([a, a + 4, a + 3]);
            }
        }
        t
    }

    #[test]
    fn open_sheet_has_one_boundary_loop_of_eight_edges() {
        let t = sheet();
        let map = EdgeMap::new(&t);
        let c = map.counts();
        assert_eq!(c.edges, 16);
        assert_eq!(c.boundary, 8);
        assert_eq!(c.manifold, 8);
        assert_eq!(c.inconsistent, 0);
        let loops = boundary_loops(&map);
        assert_eq!(loops.len(), 1);
        assert!(loops[0].closed);
        assert_eq!(loops[0].vertices.len(), 8);
        assert!(!loops[0].vertices.contains(&4), "centre vertex is interior");
        let pos: Vec<DVec3> = (0..9)
            .map(|i| DVec3::new((i % 3) as f64, (i / 3) as f64, 0.0))
            .collect();
        assert!((loops[0].perimeter(&pos) - 8.0).abs() < 1e-12);
        assert!((loops[0].centroid(&pos) - DVec3::new(1.0, 1.0, 0.0)).length() < 1e-12);
        assert!(pinched_vertices(&t, &map, 9).is_empty());
    }

    #[test]
    fn flipped_triangle_makes_inconsistent_edges() {
        let mut t = sheet();
        t[0].swap(1, 2);
        let c = EdgeMap::new(&t).counts();
        // Triangle 0 has two interior edges; both now disagree with their neighbours.
        assert_eq!(c.inconsistent, 2);
        let loops = boundary_loops(&EdgeMap::new(&t));
        assert_eq!(loops.len(), 1);
        assert!(loops[0].closed);
    }

    #[test]
    fn three_triangles_on_an_edge_are_non_manifold() {
        let t = [[0, 1, 2], [1, 0, 3], [0, 1, 4]];
        let c = EdgeMap::new(&t).counts();
        assert_eq!(c.non_manifold, 1);
        assert_eq!(c.boundary, 6);
    }

    #[test]
    fn components_join_triangles_sharing_a_vertex() {
        let t = [[0, 1, 2], [2, 3, 4], [5, 6, 7]];
        let c = connected_components(&t, 8);
        assert_eq!(c.count, 2);
        assert_eq!(c.of_triangle, vec![0, 0, 1]);
        assert_eq!(connected_components(&[], 3).count, 0);
    }

    #[test]
    fn two_fans_touching_at_a_vertex_pinch_it() {
        // Two triangles sharing only vertex 0, plus a normal fan elsewhere.
        let t = [[0, 1, 2], [0, 3, 4], [5, 6, 7], [5, 7, 8]];
        let map = EdgeMap::new(&t);
        assert_eq!(pinched_vertices(&t, &map, 9), vec![0]);
        // Two boundary loops meet at 0: each triangle is its own rim.
        let loops = boundary_loops(&map);
        assert_eq!(
            loops.iter().map(|l| l.vertices.len()).sum::<usize>(),
            3 + 3 + 4
        );
    }

    #[test]
    fn degenerate_and_out_of_range_input_does_not_panic() {
        let t = [[0, 0, 1], [1, 2, 9]];
        let map = EdgeMap::new(&t);
        assert_eq!(map.counts().edges, 4);
        assert_eq!(connected_components(&t, 3).count, 1);
        assert_eq!(unreferenced_vertices(&t, 3), 0);
        let _ = pinched_vertices(&t, &map, 3);
        let _ = boundary_loops(&map);
    }
}
