//! Edge neighbours of the faces of a surface, matching corners by *position* (so soups and
//! unwelded files work): the region growing of the attachments and of `auto`.

use super::weld::canonical_vertices;
use super::TriMesh;

/// Edge neighbours of every face, matching edges by vertex *positions* so that soups work:
/// O(n log n).
pub(crate) fn edge_adjacency(mesh: &TriMesh) -> (Vec<u32>, Vec<usize>) {
    let canon = canonical_vertices(&mesh.vertices);
    let mut edges: Vec<((u32, u32), u32)> = Vec::with_capacity(3 * mesh.len());
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (canon[tri[e] as usize], canon[tri[(e + 1) % 3] as usize]);
            if a != b {
                edges.push((crate::geom::edges::undirected(a, b), t as u32));
            }
        }
    }
    edges.sort_unstable();
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    for run in edges.chunk_by(|x, y| x.0 == y.0) {
        for (x, &(_, f)) in run.iter().enumerate() {
            for (y, &(_, g)) in run.iter().enumerate() {
                if x != y {
                    pairs.push((f, g));
                }
            }
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    let mut offsets = vec![0usize; mesh.len() + 1];
    for &(a, _) in &pairs {
        offsets[a as usize + 1] += 1;
    }
    for t in 0..mesh.len() {
        offsets[t + 1] += offsets[t];
    }
    (pairs.into_iter().map(|(_, b)| b).collect(), offsets)
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::test_support::{icosphere, soup};

    #[test]
    fn edge_adjacency_matches_corners_that_differ_only_in_the_sign_of_zero() {
        // A soup whose odd triangles store their zero coordinates as -0.0: still one closed
        // surface, every triangle with three edge neighbours.
        let mut s = soup(&icosphere(DVec3::ZERO, 1.0, 1), |_| false);
        for v in s.vertices.chunks_mut(3).skip(1).step_by(2).flatten() {
            *v = DVec3::from_array(v.to_array().map(|c| if c == 0.0 { -0.0 } else { c }));
        }
        assert!(s
            .vertices
            .iter()
            .any(|v| v.x.is_sign_negative() && v.x == 0.0));
        let (_, offsets) = edge_adjacency(&s);
        assert!(offsets.windows(2).all(|w| w[1] - w[0] == 3));
    }
}
