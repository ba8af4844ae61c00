//! Making a surface manifold: pairing the triangles around non-manifold edges and splitting
//! pinched vertices.
//!
//! Every edge should have at most two triangles and every vertex one fan. Around an edge with
//! more, the triangles are sorted by angle ([`super::interior::radial_order`]) and paired with
//! their angular neighbour across each wedge of solid (from [`super::interior::solid_sides`]),
//! which is how two elements, or two muscles, touching along an edge separate; where no wedge
//! is known to be solid, angular neighbours that traverse the edge in opposite directions are
//! paired. Then the triangle corners at each vertex are grouped into fans (union-find over
//! triangle corners, joined across manifold edges and paired triangles only, as in Guéziec,
//! Taubin, Lazarus & Horn 2001, "Cutting and stitching") and every fan after the first gets
//! its own copy of the vertex. That also splits a vertex where two sheets touch at a point.
//! Triangles left unpaired at an edge get a rim there. O(n log n).
//!
//! A copy is then moved a hair (some 1e-5 of its coordinates) into its own fan ([`separate_copies`]): formats that keep only
//! positions (STL) would otherwise weld the copies back together when the file is read, and the
//! written surface would be pinched again.

use super::interior::{radial_order, SolidSides};
use crate::surface::topology::{pinched_vertices, EdgeMap, HalfEdge};
use crate::surface::TriMesh;
use crate::union_find::UnionFind;

/// What [`make_manifold`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ManifoldReport {
    /// Non-manifold edges before.
    pub non_manifold_edges: usize,
    /// Non-manifold edges left after (0 unless fans touch around both ends of an edge).
    pub non_manifold_edges_left: usize,
    /// Pinched vertices before (fans sharing only the vertex).
    pub pinched_vertices: usize,
    /// Vertex copies added.
    pub vertices_added: usize,
}

/// Pairs the triangles around non-manifold edges and gives every fan of triangles around a
/// vertex its own vertex (see the module doc). `solid` (per triangle, front and back side
/// inside the solid) guides the pairing; `None` pairs by orientation.
pub fn make_manifold(mesh: &mut TriMesh, solid: Option<&SolidSides>) -> ManifoldReport {
    let edges = EdgeMap::new(&mesh.triangles);
    let non_manifold_edges = edges.counts().non_manifold;
    let pinched = pinched_vertices(&mesh.triangles, &edges, mesh.vertices.len()).len();
    let mut report = ManifoldReport {
        non_manifold_edges,
        pinched_vertices: pinched,
        ..ManifoldReport::default()
    };
    if non_manifold_edges == 0 && pinched == 0 {
        return report;
    }
    let mut uf = UnionFind::new(3 * mesh.len());
    for e in 0..edges.len() {
        let [lo, hi] = edges.vertices(e);
        let pairs = match edges.edge(e) {
            [_] => Vec::new(),
            [a, b] => vec![(*a, *b)],
            _ => fan_pairs(mesh, &edges, e, solid),
        };
        for (a, b) in pairs {
            uf.union(corner_at(&a, lo), corner_at(&b, lo));
            uf.union(corner_at(&a, hi), corner_at(&b, hi));
        }
    }
    let first_copy = mesh.vertices.len();
    report.vertices_added = split_fans(mesh, &mut uf);
    separate_copies(mesh, first_copy);
    report.non_manifold_edges_left = EdgeMap::new(&mesh.triangles).counts().non_manifold;
    report
}

/// The triangle corner (`3 * triangle + corner`) of `h` at its vertex `v`.
#[inline]
fn corner_at(h: &HalfEdge, v: u32) -> u32 {
    let c = if h.from() == v {
        h.corner as u32
    } else {
        (h.corner as u32 + 1) % 3
    };
    3 * h.triangle + c
}

/// Pairs of angular neighbours around a non-manifold edge.
fn fan_pairs(
    mesh: &TriMesh,
    edges: &EdgeMap,
    e: usize,
    solid: Option<&SolidSides>,
) -> Vec<(HalfEdge, HalfEdge)> {
    let order = radial_order(mesh, edges, e);
    let k = order.len();
    // Wedge i lies between order[i] and order[i + 1]; order[i] faces it with its side toward
    // increasing angle: the front when it traverses lo -> hi.
    let wedge_solid: Vec<bool> = order
        .iter()
        .map(|h| {
            solid.is_some_and(|s| {
                s.get(h.triangle as usize)
                    .is_some_and(|sides| sides[usize::from(!h.forward)])
            })
        })
        .collect();
    let any_solid = wedge_solid.iter().any(|&w| w);
    // Start after a wedge that is not solid, so that a run of solid wedges pairs from its start.
    let start = (0..k)
        .find(|&i| {
            if any_solid {
                wedge_solid[i] && !wedge_solid[(i + k - 1) % k]
            } else {
                order[i].forward != order[(i + 1) % k].forward
            }
        })
        .unwrap_or(0);
    let mut paired = vec![false; k];
    let mut pairs = Vec::new();
    for s in 0..k {
        let i = (start + s) % k;
        let j = (i + 1) % k;
        let fits = if any_solid {
            wedge_solid[i]
        } else {
            order[i].forward != order[j].forward
        };
        if fits && !paired[i] && !paired[j] && i != j {
            paired[i] = true;
            paired[j] = true;
            pairs.push((order[i], order[j]));
        }
    }
    pairs
}

/// Gives every corner class after the first at a vertex a copy of that vertex; returns the
/// number of copies. Classes are visited in corner order, so the result is deterministic.
fn split_fans(mesh: &mut TriMesh, uf: &mut UnionFind) -> usize {
    let n_corners = 3 * mesh.len();
    let mut vertex_of_root = vec![u32::MAX; n_corners];
    let mut claimed = vec![false; mesh.vertices.len()];
    let mut added = 0;
    for corner in 0..n_corners {
        let (t, c) = (corner / 3, corner % 3);
        let v = mesh.triangles[t][c];
        let root = uf.find(corner as u32) as usize;
        if vertex_of_root[root] == u32::MAX {
            vertex_of_root[root] = if claimed[v as usize] {
                mesh.vertices.push(mesh.vertices[v as usize]);
                added += 1;
                (mesh.vertices.len() - 1) as u32
            } else {
                claimed[v as usize] = true;
                v
            };
        }
        mesh.triangles[t][c] = vertex_of_root[root];
    }
    added
}

/// How far a vertex copy moves, in units of single precision's epsilon at the largest
/// coordinate of the vertex: enough that STL's float coordinates tell it from its original.
const SEPARATION_ULPS: f64 = 64.0;

/// Moves every vertex from `first_copy` on toward the mean of its neighbours in its own fan, by
/// [`SEPARATION_ULPS`] single-precision steps of its largest coordinate (never more than a
/// tenth of the way), so that single-precision coordinates (STL) still tell it from the vertex
/// it was copied from. The original vertex stays, so surfaces that only touched keep their
/// shape and volume to within that hair (some 1e-5 of the coordinates).
pub fn separate_copies(mesh: &mut TriMesh, first_copy: usize) {
    let n = mesh.vertices.len();
    if first_copy >= n {
        return;
    }
    let mut sum = vec![glam::DVec3::ZERO; n - first_copy];
    let mut count = vec![0u32; n - first_copy];
    for t in &mesh.triangles {
        for c in 0..3 {
            let v = t[c] as usize;
            if v >= first_copy {
                let others =
                    mesh.vertices[t[(c + 1) % 3] as usize] + mesh.vertices[t[(c + 2) % 3] as usize];
                sum[v - first_copy] += others;
                count[v - first_copy] += 2;
            }
        }
    }
    for (i, (s, &k)) in sum.iter().zip(&count).enumerate() {
        if k == 0 {
            continue;
        }
        let p = mesh.vertices[first_copy + i];
        let toward = *s / f64::from(k) - p;
        let distance = toward.length();
        if distance <= 0.0 || !distance.is_finite() {
            continue;
        }
        let step = (SEPARATION_ULPS
            * f64::from(f32::EPSILON)
            * p.abs().max_element().max(f64::MIN_POSITIVE))
        .min(0.1 * distance);
        mesh.vertices[first_copy + i] = p + toward * (step / distance);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// Two closed tetrahedra sharing one edge (0-1) and nothing else.
    fn two_tets_on_an_edge() -> TriMesh {
        let v = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(1.0, 0.0, 0.5),
            DVec3::new(1.0, 1.0, 0.5),
            DVec3::new(-1.0, 0.0, 0.5),
            DVec3::new(-1.0, -1.0, 0.5),
        ];
        let tet = |a: u32, b: u32, c: u32, d: u32| {
            let p = |i: u32| v[i as usize];
            let vol = (p(b) - p(a)).dot((p(c) - p(a)).cross(p(d) - p(a)));
            let (c, d) = if vol > 0.0 { (c, d) } else { (d, c) };
            // Outward faces of a positively oriented tet (a, b, c, d).
            vec![[b, c, d], [a, d, c], [a, b, d], [a, c, b]]
        };
        let mut t = tet(0, 1, 2, 3);
        t.extend(tet(0, 1, 4, 5));
        TriMesh::new(v.clone(), t)
    }

    #[test]
    fn tetrahedra_sharing_an_edge_separate_into_two_closed_surfaces() {
        let mut m = two_tets_on_an_edge();
        let edges = EdgeMap::new(&m.triangles);
        let solid = super::super::interior::solid_sides(&m, &edges);
        let r = make_manifold(&mut m, Some(&solid));
        assert_eq!(r.non_manifold_edges, 1);
        assert_eq!(r.non_manifold_edges_left, 0);
        assert_eq!(r.vertices_added, 2);
        let c = EdgeMap::new(&m.triangles).counts();
        assert_eq!((c.boundary, c.non_manifold, c.inconsistent), (0, 0, 0));
        let comps = crate::surface::topology::connected_components(&m.triangles, 8);
        assert_eq!(comps.count, 2);
    }

    #[test]
    fn pairing_by_orientation_also_separates_them() {
        let mut m = two_tets_on_an_edge();
        let r = make_manifold(&mut m, None);
        assert_eq!(r.non_manifold_edges_left, 0);
        let c = EdgeMap::new(&m.triangles).counts();
        assert_eq!((c.boundary, c.non_manifold, c.inconsistent), (0, 0, 0));
    }

    #[test]
    fn cones_touching_at_a_tip_are_split_there() {
        // Two triangle fans (open cones) sharing only vertex 0.
        let v = (0..7)
            .map(|i| DVec3::new(i as f64, (i * i) as f64, 1.0))
            .collect();
        let t = vec![[0, 1, 2], [0, 2, 3], [0, 4, 5], [0, 5, 6]];
        let mut m = TriMesh::new(v, t);
        let r = make_manifold(&mut m, None);
        assert_eq!(r.pinched_vertices, 1);
        assert_eq!(r.vertices_added, 1);
        let e = EdgeMap::new(&m.triangles);
        assert!(pinched_vertices(&m.triangles, &e, m.vertices.len()).is_empty());
        assert_eq!(m.vertices.len(), 8);
        // The copy moved a hair into its own fan: distinct in single precision, yet close.
        let d = m.vertices[7] - m.vertices[0];
        assert!(d.length() > 0.0 && d.length() < 0.05, "{d}");
        let f32s = |p: DVec3| p.to_array().map(|x| x as f32);
        assert_ne!(f32s(m.vertices[7]), f32s(m.vertices[0]));
    }
}
