//! Undirected edges of triangle lists, the mesh core's one edge map: a key per edge (smaller
//! vertex first), the sorted edges of a face list (with their faces: `chunk_by` on the edge
//! gives the faces that share it).
//! Every stage that asks "which faces meet along this edge" or "is this boundary manifold"
//! builds on these instead of spelling the key out again.

use rayon::prelude::*;

/// An undirected edge: its two vertices, the smaller first.
pub type Edge = (u32, u32);

/// The undirected edge between `a` and `b`.
#[inline]
pub fn undirected(a: u32, b: u32) -> Edge {
    (a.min(b), a.max(b))
}

/// The three undirected edges of a triangle, in its corner order (`01`, `12`, `20`).
#[inline]
pub fn triangle_edges(f: [u32; 3]) -> [Edge; 3] {
    [
        undirected(f[0], f[1]),
        undirected(f[1], f[2]),
        undirected(f[2], f[0]),
    ]
}

/// Every face's edges, sorted (each edge as often as faces use it): O(f log f), in parallel.
pub fn sorted_face_edges(faces: &[[u32; 3]]) -> Vec<Edge> {
    let mut edges: Vec<Edge> = faces
        .par_iter()
        .flat_map_iter(|&f| triangle_edges(f))
        .collect();
    edges.par_sort_unstable();
    edges
}

/// Every edge with each face that uses it, sorted by edge then face: O(f log f).
pub fn edge_faces(faces: &[[u32; 3]]) -> Vec<(Edge, u32)> {
    let mut edges: Vec<(Edge, u32)> = faces
        .par_iter()
        .enumerate()
        .flat_map_iter(|(t, &f)| triangle_edges(f).map(|e| (e, t as u32)))
        .collect();
    edges.par_sort_unstable();
    edges
}

/// The edges that are not used by exactly two faces (open or non-manifold), sorted: empty for
/// a closed manifold face list. O(f log f).
pub fn edges_not_in_two_faces(faces: &[[u32; 3]]) -> Vec<Edge> {
    sorted_face_edges(faces)
        .chunk_by(|a, b| a == b)
        .filter(|run| run.len() != 2)
        .map(|run| run[0])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The four faces of a tetrahedron, outward.
    const TET: [[u32; 3]; 4] = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];

    #[test]
    fn a_closed_tetrahedron_has_six_edges_each_in_two_faces() {
        let edges = sorted_face_edges(&TET);
        assert_eq!(edges.len(), 12);
        assert!(edges.windows(2).all(|w| w[0] <= w[1]));
        assert_eq!(edges.chunk_by(|a, b| a == b).count(), 6);
        assert!(edges_not_in_two_faces(&TET).is_empty());
        assert_eq!(undirected(5, 2), (2, 5));
        assert_eq!(triangle_edges([3, 1, 2]), [(1, 3), (1, 2), (2, 3)]);
    }

    #[test]
    fn open_and_non_manifold_edges_are_found_with_their_faces() {
        // One face removed: its three edges are open.
        assert_eq!(
            edges_not_in_two_faces(&TET[1..]),
            vec![(0, 1), (0, 2), (1, 2)]
        );
        // A fin on edge 0-1: that edge has three faces.
        let mut fin = TET.to_vec();
        fin.push([0, 1, 9]);
        assert_eq!(edges_not_in_two_faces(&fin), vec![(0, 1), (0, 9), (1, 9)]);
        let with_faces = edge_faces(&fin);
        let run = with_faces
            .chunk_by(|x, y| x.0 == y.0)
            .find(|run| run[0].0 == (0, 1))
            .unwrap();
        let faces: Vec<u32> = run.iter().map(|x| x.1).collect();
        assert_eq!(faces, vec![0, 1, 4]);
    }
}
