//! Orientation: consistent across every manifold edge, then outward per component.
//!
//! * Consistency: breadth-first search over the triangles, across manifold edges, giving each
//!   neighbour the orientation that traverses the shared edge opposite to the triangle it was
//!   reached from. Of the two consistent orientations of a piece, the one that flips fewer
//!   triangles is applied. A piece that cannot be oriented (a Möbius strip) keeps its
//!   conflicts, which are counted. O(n log n) for the edge map, O(n) for the search.
//! * Outward: a closed, consistently oriented component whose signed volume is negative is
//!   wound inward (as finite-element skins often are) and is reversed as a whole.

use std::collections::VecDeque;

use crate::geom::{triangle, Aabb};
use crate::surface::topology::{connected_components, EdgeKind, EdgeMap};
use crate::surface::TriMesh;

/// What [`orient_consistently`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ConsistencyReport {
    /// Triangles reversed to agree with their neighbours.
    pub flipped: usize,
    /// Manifold edges still inconsistent because their piece is not orientable.
    pub conflicts: usize,
}

/// Makes the orientation consistent across manifold edges (see the module doc).
pub fn orient_consistently(mesh: &mut TriMesh) -> ConsistencyReport {
    let n = mesh.len();
    let edges = EdgeMap::new(&mesh.triangles);
    // Neighbours across manifold edges: (triangle, same) where `same` says the two traverse
    // the edge in opposite directions already (keep relative orientation).
    let mut starts = vec![0u32; n + 1];
    let mut links: Vec<(u32, u32, bool)> = Vec::new();
    for e in 0..edges.len() {
        if let EdgeKind::Manifold { consistent } = edges.kind(e) {
            let [a, b] = [edges.edge(e)[0].triangle, edges.edge(e)[1].triangle];
            links.push((a, b, consistent));
            links.push((b, a, consistent));
        }
    }
    links.sort_unstable();
    for &(a, _, _) in &links {
        starts[a as usize + 1] += 1;
    }
    for i in 0..n {
        starts[i + 1] += starts[i];
    }
    let mut flip: Vec<Option<bool>> = vec![None; n];
    let mut report = ConsistencyReport::default();
    let mut queue = VecDeque::new();
    let mut piece = Vec::new();
    for seed in 0..n {
        if flip[seed].is_some() {
            continue;
        }
        flip[seed] = Some(false);
        queue.push_back(seed as u32);
        piece.clear();
        while let Some(t) = queue.pop_front() {
            piece.push(t);
            let ft = flip[t as usize].unwrap_or(false);
            for &(_, u, same) in
                &links[starts[t as usize] as usize..starts[t as usize + 1] as usize]
            {
                let want = if same { ft } else { !ft };
                match flip[u as usize] {
                    None => {
                        flip[u as usize] = Some(want);
                        queue.push_back(u);
                    }
                    Some(f) if f != want => report.conflicts += 1,
                    Some(_) => {}
                }
            }
        }
        let flipped = piece
            .iter()
            .filter(|&&t| flip[t as usize] == Some(true))
            .count();
        let invert = 2 * flipped > piece.len();
        for &t in &piece {
            let f = flip[t as usize].unwrap_or(false) != invert;
            if f {
                mesh.triangles[t as usize].swap(1, 2);
                report.flipped += 1;
            }
        }
    }
    // Each conflicting edge was seen from both of its triangles.
    report.conflicts /= 2;
    report
}

/// Reverses every vertex-connected component whose signed volume is negative. Returns, per
/// component (numbered as [`connected_components`] does), whether it was reversed.
/// Meaningful for closed, consistently oriented components. O(n).
pub fn orient_outward(mesh: &mut TriMesh) -> Vec<bool> {
    let comps = connected_components(&mesh.triangles, mesh.vertices.len());
    let mut boxes = vec![Aabb::empty(); comps.count];
    for (t, &c) in comps.of_triangle.iter().enumerate() {
        boxes[c as usize] = boxes[c as usize].union(Aabb::from_points(&mesh.corners(t)));
    }
    let mut volume = vec![0.0; comps.count];
    for (t, &c) in comps.of_triangle.iter().enumerate() {
        let o = boxes[c as usize].center();
        let [a, b, d] = mesh.corners(t).map(|p| p - o);
        volume[c as usize] += triangle::signed_volume_from_origin(a, b, d);
    }
    let inverted: Vec<bool> = volume.iter().map(|&v| v < 0.0).collect();
    for (t, &c) in comps.of_triangle.iter().enumerate() {
        if inverted[c as usize] {
            mesh.triangles[t].swap(1, 2);
        }
    }
    inverted
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    use crate::test_support::unit_cube as cube;

    #[test]
    fn scrambled_cube_becomes_consistent_with_the_fewest_flips_then_outward() {
        let mut m = cube();
        m.flip();
        for t in [1, 4, 9] {
            m.triangles[t].swap(1, 2);
        }
        let r = orient_consistently(&mut m);
        assert_eq!(
            r,
            ConsistencyReport {
                flipped: 3,
                conflicts: 0
            }
        );
        assert_eq!(EdgeMap::new(&m.triangles).counts().inconsistent, 0);
        assert!(m.signed_volume() < 0.0);
        assert_eq!(orient_outward(&mut m), vec![true]);
        assert!((m.signed_volume() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn moebius_strip_reports_a_conflict() {
        // A strip of 6 quads whose ends are glued with a half twist.
        let k = 6;
        let v: Vec<DVec3> = (0..2 * k)
            .map(|i| DVec3::new(i as f64, (i % 2) as f64, 0.0))
            .collect();
        let mut t = Vec::new();
        for i in 0..k as u32 {
            let (a, b) = (2 * i, 2 * i + 1);
            let (c, d) = if i + 1 < k as u32 {
                (2 * i + 2, 2 * i + 3)
            } else {
                (1, 0) // the twist
            };
            t.push([a, b, d]);
            t.push([a, d, c]);
        }
        let mut m = TriMesh::new(v, t);
        let r = orient_consistently(&mut m);
        assert_eq!(r.conflicts, 1);
    }
}
