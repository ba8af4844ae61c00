//! Dropping duplicate and degenerate triangles.
//!
//! * Duplicates: triangles on the same three vertices as an earlier triangle, in either
//!   orientation (an element face written once by each of its two elements, a file listing a
//!   face twice). The first is kept. O(n log n), parallel sort.
//! * Degenerate triangles: corners exactly collinear, or an area at most
//!   [`DEGENERATE_RELATIVE_AREA`] times the squared bounding-box diagonal. A sliver whose middle
//!   corner lies on its longest edge (the "cap" of marching-cubes output) sits between that
//!   edge's other triangle and the two short edges; removing it alone would leave a zero-area
//!   hole, so the other triangle is split at the middle corner instead, which closes the
//!   surface exactly. Slivers on a rim or a non-manifold edge are simply dropped.
//!   Each round is O(n log n); rounds repeat while they fix something (at most
//!   [`MAX_SLIVER_ROUNDS`]).

use rayon::prelude::*;

use super::edit::retain_triangles;
use crate::geom::triangle;
use crate::geom::triangle_intersection::is_degenerate;
use crate::surface::inspect::DEGENERATE_RELATIVE_AREA;
use crate::surface::topology::EdgeMap;
use crate::surface::TriMesh;

/// Rounds of sliver splitting before the remaining degenerate triangles are dropped.
pub const MAX_SLIVER_ROUNDS: usize = 8;

/// Removes triangles on the same vertex triple as an earlier one (either orientation).
/// Returns how many were removed.
pub fn drop_duplicate_triangles(mesh: &mut TriMesh) -> usize {
    let mut keys: Vec<([u32; 3], u32)> = mesh
        .triangles
        .par_iter()
        .enumerate()
        .map(|(t, tri)| {
            let mut k = *tri;
            k.sort_unstable();
            (k, t as u32)
        })
        .collect();
    keys.par_sort_unstable();
    let mut keep = vec![true; mesh.len()];
    let mut dropped = 0;
    for w in keys.windows(2) {
        if w[0].0 == w[1].0 {
            keep[w[1].1 as usize] = false;
            dropped += 1;
        }
    }
    if dropped > 0 {
        retain_triangles(mesh, &keep);
    }
    dropped
}

/// What [`remove_degenerate_triangles`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DegenerateReport {
    /// Slivers removed by splitting the triangle across their longest edge.
    pub split: usize,
    /// Degenerate triangles removed without a replacement.
    pub dropped: usize,
}

/// Removes degenerate triangles (including ones repeating a vertex index), splitting the
/// neighbour across a sliver's longest edge where there is exactly one. O(n log n) per round.
pub fn remove_degenerate_triangles(mesh: &mut TriMesh) -> DegenerateReport {
    let diagonal = mesh.bounding_box().diagonal();
    let min_area = DEGENERATE_RELATIVE_AREA * diagonal * diagonal;
    let mut report = DegenerateReport::default();
    for _ in 0..MAX_SLIVER_ROUNDS {
        let degenerate = degenerate_flags(mesh, min_area);
        if !degenerate.iter().any(|&d| d) {
            return report;
        }
        let split = split_slivers(mesh, &degenerate);
        if split == 0 {
            break;
        }
        report.split += split;
    }
    let degenerate = degenerate_flags(mesh, min_area);
    let keep: Vec<bool> = degenerate.iter().map(|&d| !d).collect();
    report.dropped = degenerate.iter().filter(|&&d| d).count();
    if report.dropped > 0 {
        retain_triangles(mesh, &keep);
    }
    report
}

fn degenerate_flags(mesh: &TriMesh, min_area: f64) -> Vec<bool> {
    (0..mesh.len())
        .into_par_iter()
        .map(|t| {
            let [a, b, c] = mesh.triangles[t];
            if a == b || b == c || a == c {
                return true;
            }
            let p = mesh.corners(t);
            is_degenerate(&p) || triangle::area(p[0], p[1], p[2]) <= min_area
        })
        .collect()
}

/// One round: every sliver whose longest edge has exactly one other, non-degenerate triangle
/// that no other sliver of this round touches is removed and that triangle split in two at
/// the sliver's middle corner. Returns the number of slivers removed.
fn split_slivers(mesh: &mut TriMesh, degenerate: &[bool]) -> usize {
    let edges = EdgeMap::new(&mesh.triangles);
    let mut touched = vec![false; mesh.len()];
    let mut remove = vec![false; mesh.len()];
    let mut added: Vec<([u32; 3], u32)> = Vec::new();
    for t in (0..mesh.len()).filter(|&t| degenerate[t]) {
        let tri = mesh.triangles[t];
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] || touched[t] {
            continue;
        }
        let p = mesh.corners(t);
        // The longest edge runs from corner `c` to `c + 1`; the middle corner is `c + 2`.
        let c = (0..3)
            .max_by(|&i, &j| {
                let li = p[i].distance_squared(p[(i + 1) % 3]);
                let lj = p[j].distance_squared(p[(j + 1) % 3]);
                li.total_cmp(&lj).then(j.cmp(&i))
            })
            .unwrap_or(0);
        let (a, b, middle) = (tri[c], tri[(c + 1) % 3], tri[(c + 2) % 3]);
        let Some(e) = find_edge(&edges, a, b) else {
            continue;
        };
        let hs = edges.edge(e);
        if hs.len() != 2 {
            continue;
        }
        let other = if hs[0].triangle as usize == t {
            hs[1]
        } else {
            hs[0]
        };
        let o = other.triangle as usize;
        if degenerate[o] || touched[o] {
            continue;
        }
        let ot = mesh.triangles[o];
        let (x, y) = (other.from(), other.to());
        let d = ot[(other.corner as usize + 2) % 3];
        touched[t] = true;
        touched[o] = true;
        remove[t] = true;
        remove[o] = true;
        let g = mesh.face_groups[o];
        added.push(([x, middle, d], g));
        added.push(([middle, y, d], g));
    }
    let count = remove.iter().filter(|&&r| r).count() / 2;
    if count > 0 {
        let keep: Vec<bool> = remove.iter().map(|&r| !r).collect();
        retain_triangles(mesh, &keep);
        for (tri, g) in added {
            mesh.triangles.push(tri);
            mesh.face_groups.push(g);
        }
    }
    count
}

/// The index of the undirected edge `{a, b}` in `edges`, by binary search.
pub(crate) fn find_edge(edges: &EdgeMap, a: u32, b: u32) -> Option<usize> {
    let key = crate::geom::edges::undirected(a, b);
    let (mut lo, mut hi) = (0usize, edges.len());
    while lo < hi {
        let mid = (lo + hi) / 2;
        let [x, y] = edges.vertices(mid);
        match (x, y).cmp(&key) {
            std::cmp::Ordering::Less => lo = mid + 1,
            std::cmp::Ordering::Greater => hi = mid,
            std::cmp::Ordering::Equal => return Some(mid),
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::topology::EdgeMap;
    use glam::DVec3;

    #[test]
    fn duplicates_in_either_orientation_are_dropped_keeping_the_first() {
        let mut m = TriMesh::new(
            vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            vec![[0, 1, 2], [2, 1, 0], [0, 1, 3], [1, 2, 0]],
        );
        assert_eq!(drop_duplicate_triangles(&mut m), 2);
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 1, 3]]);
    }

    #[test]
    fn sliver_on_a_shared_edge_is_removed_by_splitting_its_neighbour() {
        // Square 0-1-2-3 split by the diagonal 0-2, with vertex 4 on the diagonal: the lower
        // half is (0,1,2) but the upper half is two triangles through 4, plus the sliver
        // (0,2,4) between them and the diagonal... built so that the sliver fills the gap.
        let v = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.5, 0.5, 0.0),
        ];
        // Lower (0,1,2) has edge 0->1->2->0; the sliver (0,2,4) traverses 0->2; the upper
        // triangles (4,2,3) and (0,4,3) use 2<-4 and 4<-0.
        let t = vec![[0, 1, 2], [0, 2, 4], [4, 2, 3], [0, 4, 3]];
        let mut m = TriMesh::new(v, t);
        let area = m.area();
        let r = remove_degenerate_triangles(&mut m);
        assert_eq!(
            r,
            DegenerateReport {
                split: 1,
                dropped: 0
            }
        );
        assert_eq!(m.len(), 4);
        assert!((m.area() - area).abs() < 1e-12);
        let c = EdgeMap::new(&m.triangles).counts();
        assert_eq!(c.inconsistent, 0);
        assert_eq!(c.boundary, 4, "only the square's rim is left open");
    }

    #[test]
    fn collapsed_and_rim_slivers_are_dropped() {
        let v = vec![DVec3::ZERO, DVec3::X, DVec3::new(2.0, 0.0, 0.0), DVec3::Y];
        let mut m = TriMesh::new(v, vec![[0, 1, 2], [0, 0, 3], [0, 1, 3]]);
        let r = remove_degenerate_triangles(&mut m);
        assert_eq!(
            r,
            DegenerateReport {
                split: 0,
                dropped: 2
            }
        );
        assert_eq!(m.triangles, vec![[0, 1, 3]]);
    }
}
