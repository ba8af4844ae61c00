//! Dropping fins beside holes: triangles that hang off a hole's rim by a single edge, folded
//! away from the surface they hang from (a scan's stray triangle, a face left from a cut).
//! Kept, they put their free corner on the hole's boundary and the fill spans to it (a spike
//! through the muscle); dropped, the hole is the hole of the surface around it.
//!
//! A fin is a triangle with at least two border edges whose one neighbour (across its third
//! edge) it meets at a dihedral fold of more than [`FIN_FOLD_DEG`]: the normals of a
//! consistently oriented surface turn that much only at a crease, and a crease triangle on a
//! rim with two free edges has nothing else holding it. Rounds repeat while they drop
//! something (a strip of fins), at most [`MAX_FIN_ROUNDS`]. O(n log n) per round.
//!
//! Tangled rims are peeled ([`peel_tangled_rims`]): where a hole's border is no simple loop
//! after the fins are gone (it runs into an edge of three or more triangles, or stops short:
//! a scan's overlapping triangles on the rim), the triangles around that border are dropped,
//! a ring at a time, until every border is a simple loop that the filling closes; the hole
//! grows by the peeled rings and the fill spans them.

use super::edit::retain_triangles;
use crate::geom::triangle;
use crate::surface::topology::{boundary_loops, EdgeKind, EdgeMap};
use crate::surface::TriMesh;

/// The fold, between a rim triangle's normal and its one neighbour's, beyond which it is a fin.
pub const FIN_FOLD_DEG: f64 = 60.0;

/// Rounds of fin dropping.
pub const MAX_FIN_ROUNDS: usize = 8;

/// Rounds of rim peeling.
pub const MAX_PEEL_ROUNDS: usize = 4;

/// Peels the rims of holes whose border is not a simple closed loop (module doc): each round
/// drops every triangle with a corner on such a border or on an edge of three or more
/// triangles; returns how many were dropped. The borders it cannot untangle in
/// [`MAX_PEEL_ROUNDS`] are left for the filling to name.
pub fn peel_tangled_rims(mesh: &mut TriMesh) -> usize {
    let mut dropped = 0;
    for _ in 0..MAX_PEEL_ROUNDS {
        let tangled = tangled_vertices(mesh);
        if tangled.is_empty() {
            break;
        }
        let keep: Vec<bool> = mesh
            .triangles
            .iter()
            .map(|t| !t.iter().any(|&v| tangled.contains(&v)))
            .collect();
        dropped += keep.iter().filter(|&&k| !k).count();
        retain_triangles(mesh, &keep);
    }
    dropped
}

/// The vertices of borders that are not simple closed loops and of edges with three or more
/// triangles.
fn tangled_vertices(mesh: &TriMesh) -> std::collections::HashSet<u32> {
    let edges = EdgeMap::new(&mesh.triangles);
    let mut tangled = std::collections::HashSet::new();
    for l in boundary_loops(&edges) {
        let distinct: std::collections::HashSet<u32> = l.vertices.iter().copied().collect();
        if !l.closed || distinct.len() != l.vertices.len() || l.vertices.len() < 3 {
            tangled.extend(distinct);
        }
    }
    for e in 0..edges.len() {
        if edges.edge(e).len() > 2 {
            tangled.extend(edges.vertices(e));
        }
    }
    tangled
}

/// Drops the fins of `mesh` (consistently oriented); returns how many.
pub fn drop_fins(mesh: &mut TriMesh) -> usize {
    let mut dropped = 0;
    for _ in 0..MAX_FIN_ROUNDS {
        let fins = fin_flags(mesh);
        let n = fins.iter().filter(|&&f| f).count();
        if n == 0 {
            break;
        }
        let keep: Vec<bool> = fins.iter().map(|&f| !f).collect();
        retain_triangles(mesh, &keep);
        dropped += n;
    }
    dropped
}

/// Per triangle, whether it is a fin (module doc).
fn fin_flags(mesh: &TriMesh) -> Vec<bool> {
    let edges = EdgeMap::new(&mesh.triangles);
    let mut border = vec![0u8; mesh.len()];
    let mut neighbour: Vec<Option<u32>> = vec![None; mesh.len()];
    let mut shared = vec![0u8; mesh.len()];
    for e in 0..edges.len() {
        match (edges.kind(e), edges.edge(e)) {
            (EdgeKind::Boundary, [h]) => border[h.triangle as usize] += 1,
            (EdgeKind::Manifold { .. }, [a, b]) => {
                for (x, y) in [(a, b), (b, a)] {
                    shared[x.triangle as usize] += 1;
                    neighbour[x.triangle as usize] = Some(y.triangle);
                }
            }
            _ => {}
        }
    }
    let cos_fold = FIN_FOLD_DEG.to_radians().cos();
    let normal = |t: usize| {
        let [a, b, c] = mesh.corners(t);
        triangle::area_vector(a, b, c).normalize_or_zero()
    };
    (0..mesh.len())
        .map(|t| {
            border[t] >= 2
                && shared[t] == 1
                && neighbour[t].is_some_and(|u| normal(t).dot(normal(u as usize)) < cos_fold)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::capped_cylinder;

    /// A capped cylinder with a hole (its first two side triangles removed).
    fn holed_cylinder() -> TriMesh {
        let mut m = capped_cylinder(20.0, 80.0, 48, 32);
        let hole: Vec<bool> = (0..m.len()).map(|t| t >= 2).collect();
        retain_triangles(&mut m, &hole);
        m
    }

    /// The corners of a triangle on the hole's rim, from its rim edge's first vertex on.
    fn rim_triangle(m: &TriMesh) -> [u32; 3] {
        let edges = EdgeMap::new(&m.triangles);
        let e = (0..edges.len())
            .find(|&e| edges.kind(e) == EdgeKind::Boundary)
            .unwrap();
        let h = edges.edge(e)[0];
        let tri = m.triangles[h.triangle as usize];
        [0, 1, 2].map(|k| tri[(h.corner as usize + k) % 3])
    }

    #[test]
    fn a_fin_on_a_holes_rim_is_dropped_and_a_plain_rim_is_kept() {
        let mut m = holed_cylinder();
        let plain = m.clone();
        assert_eq!(
            drop_fins(&mut m),
            0,
            "a hole's own rim triangles are not fins"
        );
        assert_eq!(m.len(), plain.len());
        // A fin on a rim edge, pointing at the axis.
        let [a, b, _] = rim_triangle(&m);
        m.vertices.push(glam::DVec3::new(0.0, 0.0, 1.0));
        let x = m.vertices.len() as u32 - 1;
        m.triangles.push([b, a, x]);
        m.face_groups.push(0);
        assert_eq!(drop_fins(&mut m), 1);
        assert_eq!(m.triangles, plain.triangles);
    }

    #[test]
    fn a_rim_tangled_by_an_overlapping_triangle_is_peeled_and_a_plain_rim_kept() {
        let mut m = holed_cylinder();
        let plain = m.clone();
        assert_eq!(peel_tangled_rims(&mut m), 0);
        assert_eq!(m.triangles, plain.triangles);
        // The rim triangle listed twice more, once reversed (an overlap on the rim, here as
        // exact copies so that no other step would take them): its rim edge then has three
        // triangles and its other edges four, and the border stops short at them.
        let [a, b, c] = rim_triangle(&m);
        m.triangles.push([a, b, c]);
        m.face_groups.push(0);
        m.triangles.push([c, b, a]);
        m.face_groups.push(0);
        assert!(!tangled_vertices(&m).is_empty());
        let dropped = peel_tangled_rims(&mut m);
        // Two rounds of the stars of the rim's vertices, not the whole side.
        assert!(dropped > 2 && dropped < 100, "{dropped}");
        assert!(tangled_vertices(&m).is_empty());
        let rims = boundary_loops(&EdgeMap::new(&m.triangles));
        assert_eq!(rims.len(), 1);
        assert!(rims[0].closed);
    }
}
