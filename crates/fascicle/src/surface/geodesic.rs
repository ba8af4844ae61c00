//! Distances along a surface: the edge graph of some faces (corners matched by position, so
//! soups work), Dijkstra distances from a set of sources, farthest-point samples, the average
//! geodesic distance and the persistent maxima of a function on the graph. `auto` finds the
//! tendon tips of a whole muscle with them ([`super::auto_attach::tips`]).
//!
//! Graph distances run along mesh edges, so they overestimate the true geodesic by a few per
//! cent on a triangulation; every use here compares distances with each other. Everything is
//! O(n log n) in the number of vertices.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::DVec3;

use super::weld::canonical_vertices;
use super::TriMesh;
use crate::union_find::UnionFind;

/// The edge graph of a set of faces: one node per distinct corner position.
#[derive(Debug, Clone)]
pub struct SurfaceGraph {
    /// Per mesh vertex, its node (`u32::MAX` for vertices of no face in the set).
    pub node_of_vertex: Vec<u32>,
    /// Per node, its position.
    pub positions: Vec<DVec3>,
    offsets: Vec<usize>,
    neighbours: Vec<(u32, f64)>,
}

impl SurfaceGraph {
    /// The graph nodes of the corners of `faces` of `mesh`, sorted, each once.
    pub fn nodes_of_faces(&self, mesh: &TriMesh, faces: &[u32]) -> Vec<u32> {
        let mut n: Vec<u32> = faces
            .iter()
            .flat_map(|&t| mesh.triangles[t as usize])
            .map(|v| self.node_of_vertex[v as usize])
            .collect();
        n.sort_unstable();
        n.dedup();
        n
    }

    /// The graph of the faces `faces` of `mesh`. O(n log n).
    pub fn of_faces(mesh: &TriMesh, faces: &[u32]) -> Self {
        let canon = canonical_vertices(&mesh.vertices);
        let mut node_of_vertex = vec![u32::MAX; mesh.vertices.len()];
        let mut positions = Vec::new();
        for &t in faces {
            for v in mesh.triangles[t as usize] {
                let c = canon[v as usize] as usize;
                if node_of_vertex[c] == u32::MAX {
                    node_of_vertex[c] = positions.len() as u32;
                    positions.push(mesh.vertices[c]);
                }
            }
        }
        for v in 0..mesh.vertices.len() {
            node_of_vertex[v] = node_of_vertex[canon[v] as usize];
        }
        let mut edges: Vec<(u32, u32)> = Vec::with_capacity(6 * faces.len());
        for &t in faces {
            let tri = mesh.triangles[t as usize].map(|v| node_of_vertex[v as usize]);
            for e in 0..3 {
                let (a, b) = (tri[e], tri[(e + 1) % 3]);
                if a != b {
                    edges.push((a, b));
                    edges.push((b, a));
                }
            }
        }
        edges.sort_unstable();
        edges.dedup();
        let mut offsets = vec![0usize; positions.len() + 1];
        for &(a, _) in &edges {
            offsets[a as usize + 1] += 1;
        }
        for i in 0..positions.len() {
            offsets[i + 1] += offsets[i];
        }
        let neighbours = edges
            .iter()
            .map(|&(a, b)| (b, positions[a as usize].distance(positions[b as usize])))
            .collect();
        SurfaceGraph {
            node_of_vertex,
            positions,
            offsets,
            neighbours,
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// True without nodes.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The neighbours of `node` and the lengths of the edges to them.
    pub fn neighbours(&self, node: u32) -> &[(u32, f64)] {
        &self.neighbours[self.offsets[node as usize]..self.offsets[node as usize + 1]]
    }

    /// Per node, the graph distance to the nearest source (infinite where none is reachable).
    /// Dijkstra with a binary heap: O(n log n).
    pub fn distances(&self, sources: &[u32]) -> Vec<f64> {
        let mut distance = vec![f64::INFINITY; self.len()];
        let mut heap = BinaryHeap::new();
        for &s in sources {
            if (s as usize) < self.len() && distance[s as usize] > 0.0 {
                distance[s as usize] = 0.0;
                heap.push(Entry(0.0, s));
            }
        }
        while let Some(Entry(d, v)) = heap.pop() {
            if d > distance[v as usize] {
                continue;
            }
            for &(u, w) in self.neighbours(v) {
                let du = d + w;
                if du < distance[u as usize] {
                    distance[u as usize] = du;
                    heap.push(Entry(du, u));
                }
            }
        }
        distance
    }

    /// `k` farthest-point samples (the first is node 0's farthest node, each next the node
    /// farthest from those before) and the distances from each. Sequential by nature:
    /// O(k n log n).
    pub fn farthest_point_samples(&self, k: usize) -> Vec<(u32, Vec<f64>)> {
        if self.is_empty() || k == 0 {
            return Vec::new();
        }
        let first = arg_max(&self.distances(&[0]));
        let mut samples = vec![(first, self.distances(&[first]))];
        let mut nearest = samples[0].1.clone();
        while samples.len() < k {
            let next = arg_max(&nearest);
            let far = nearest[next as usize];
            if far.is_nan() || far <= 0.0 {
                break;
            }
            let d = self.distances(&[next]);
            for (n, &x) in nearest.iter_mut().zip(&d) {
                *n = n.min(x);
            }
            samples.push((next, d));
        }
        samples
    }

    /// The maxima of `f` with their persistence, most persistent first: a node is a maximum
    /// when no neighbour is higher; its persistence is how far `f` must fall from it before
    /// its region of the superlevel set joins that of a higher maximum (the highest maximum's
    /// persistence is the whole range of `f`). Ties are broken by node index, so the result is
    /// deterministic. O(n log n).
    pub fn persistent_maxima(&self, f: &[f64]) -> Vec<(u32, f64)> {
        let mut order: Vec<u32> = (0..self.len() as u32).collect();
        let higher = |a: u32, b: u32| -> Ordering {
            f[b as usize]
                .total_cmp(&f[a as usize])
                .then_with(|| a.cmp(&b))
        };
        order.sort_by(|&a, &b| higher(a, b));
        let mut rank = vec![0u32; self.len()];
        for (r, &v) in order.iter().enumerate() {
            rank[v as usize] = r as u32;
        }
        let low = order.last().map_or(0.0, |&v| f[v as usize]);
        // Sets over ranks: the root of a set is its smallest rank, i.e. its highest node.
        let mut sets = UnionFind::new(self.len());
        let mut done = vec![false; self.len()];
        let mut maxima = Vec::new();
        for (r, &v) in order.iter().enumerate() {
            let mut roots: Vec<u32> = self
                .neighbours(v)
                .iter()
                .filter(|&&(u, _)| done[u as usize])
                .map(|&(u, _)| sets.find(rank[u as usize]))
                .collect();
            roots.sort_unstable();
            roots.dedup();
            for &root in roots.iter().skip(1) {
                let peak = order[root as usize];
                maxima.push((peak, f[peak as usize] - f[v as usize]));
            }
            for &root in &roots {
                sets.union(root, r as u32);
            }
            done[v as usize] = true;
        }
        if let Some(&top) = order.first() {
            maxima.push((top, f[top as usize] - low));
        }
        maxima.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        maxima
    }
}

/// The node of the largest finite value (the first of equal ones).
fn arg_max(values: &[f64]) -> u32 {
    let mut best = 0;
    for (i, &x) in values.iter().enumerate() {
        if x.is_finite() && (!values[best].is_finite() || values[best] < x) {
            best = i;
        }
    }
    best as u32
}

/// A heap entry ordered so that the smallest distance pops first (then the smallest node).
#[derive(PartialEq)]
struct Entry(f64, u32);

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .0
            .total_cmp(&self.0)
            .then_with(|| other.1.cmp(&self.1))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::icosphere;

    fn all_faces(mesh: &TriMesh) -> Vec<u32> {
        (0..mesh.len() as u32).collect()
    }

    #[test]
    fn distances_on_a_sphere_approach_the_great_circle() {
        let sphere = icosphere(DVec3::ZERO, 1.0, 4);
        let graph = SurfaceGraph::of_faces(&sphere, &all_faces(&sphere));
        let top = (0..graph.len() as u32)
            .max_by(|&a, &b| {
                graph.positions[a as usize]
                    .z
                    .total_cmp(&graph.positions[b as usize].z)
            })
            .unwrap();
        let d = graph.distances(&[top]);
        let far = d.iter().copied().fold(0.0, f64::max);
        // Half a great circle is pi: edge paths zigzag (longer), chords cut the arcs (shorter).
        let pi = std::f64::consts::PI;
        assert!((far - pi).abs() < 0.05 * pi, "{far}");
        // Every distance is at least the straight chord.
        for (p, &x) in graph.positions.iter().zip(&d) {
            assert!(x + 1e-12 >= p.distance(graph.positions[top as usize]));
        }
    }

    #[test]
    fn a_soup_is_one_graph_by_position() {
        let sphere = icosphere(DVec3::ZERO, 1.0, 2);
        let mut soup = TriMesh::default();
        for t in 0..sphere.len() {
            let base = soup.vertices.len() as u32;
            soup.vertices.extend(sphere.corners(t));
            soup.triangles.push([base, base + 1, base + 2]);
            soup.face_groups.push(0);
        }
        let graph = SurfaceGraph::of_faces(&soup, &all_faces(&soup));
        let welded = SurfaceGraph::of_faces(&sphere, &all_faces(&sphere));
        assert_eq!(graph.len(), welded.len());
        assert!(graph.distances(&[0]).iter().all(|d| d.is_finite()));
    }

    #[test]
    fn persistent_maxima_of_a_path_with_two_peaks() {
        // A path 0-1-2-3-4 with f = 0, 3, 1, 2, 0: peaks at 1 (persistence 3) and 3 (1).
        let mut mesh = TriMesh::default();
        for i in 0..5 {
            mesh.vertices.push(DVec3::new(i as f64, 0.0, 0.0));
            mesh.vertices.push(DVec3::new(i as f64, 1.0, 0.0));
        }
        for i in 0..4u32 {
            mesh.triangles.push([2 * i, 2 * i + 2, 2 * i + 1]);
            mesh.triangles.push([2 * i + 1, 2 * i + 2, 2 * i + 3]);
            mesh.face_groups.extend([0, 0]);
        }
        let graph = SurfaceGraph::of_faces(&mesh, &all_faces(&mesh));
        let height = [0.0, 3.0, 1.0, 2.0, 0.0];
        let f: Vec<f64> = graph
            .positions
            .iter()
            .map(|p| height[p.x as usize] + 0.01 * p.y)
            .collect();
        let maxima = graph.persistent_maxima(&f);
        let peak = |x: f64| {
            maxima
                .iter()
                .find(|(n, _)| graph.positions[*n as usize].x == x)
                .map(|m| m.1)
        };
        assert!((peak(1.0).unwrap() - 3.01).abs() < 1e-9, "{maxima:?}");
        assert!((peak(3.0).unwrap() - 1.0).abs() < 1e-9, "{maxima:?}");
        assert_eq!(maxima.len(), 2, "{maxima:?}");
    }

    #[test]
    fn farthest_point_samples_start_at_an_extreme_and_spread() {
        let sphere = icosphere(DVec3::ZERO, 1.0, 3);
        let graph = SurfaceGraph::of_faces(&sphere, &all_faces(&sphere));
        let samples = graph.farthest_point_samples(6);
        assert_eq!(samples.len(), 6);
        for (i, (a, _)) in samples.iter().enumerate() {
            for (b, _) in &samples[..i] {
                let gap = graph.positions[*a as usize].distance(graph.positions[*b as usize]);
                assert!(gap > 1.0, "samples {a} and {b} are {gap} apart");
            }
        }
    }
}
