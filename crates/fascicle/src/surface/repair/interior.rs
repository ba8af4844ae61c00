//! Interior faces of finite-element exports: which side of every triangle is inside the solid.
//!
//! A surface exported from a finite-element model holds every element face, so the faces
//! between elements stay inside the muscle, meeting the skin along non-manifold edges, and
//! their orientations say nothing (each is written by one of its elements, the skin often wound
//! inward). Generalized winding numbers need a consistent orientation, and ray parity counts
//! the interior faces too, so neither sees through them. Instead the triangles are read as an
//! arrangement that cuts space into cells (the elements, and the outside):
//!
//! 1. every triangle has two sides (front: where its right-handed normal points; back);
//! 2. around every edge the triangles are sorted by angle about the edge, and each side facing
//!    a wedge between two angular neighbours is joined (union-find) with the neighbour's side
//!    facing the same wedge; a rim edge joins the two sides of its triangle;
//! 3. the joined sides of one class bound one cell; with their normals turned toward that cell
//!    their signed volume is negative for a bounded cell (an element) and positive for the
//!    outside of a shell; a class holding both sides of some triangle leaks through a rim and
//!    counts as outside.
//!
//! A triangle whose two sides both bound bounded cells lies between elements: an interior
//! face. The same per-side answer tells [`super::manifold`] which wedges around a
//! non-manifold edge are solid. Exact on element exports whose faces meet only along shared
//! edges (the arrangement is then the element mesh itself); a cavity inside the solid is
//! read as outside. O(n log n): the sort of every edge's triangles plus union-find.

use glam::DVec3;

use crate::geom::triangle;
use crate::surface::topology::{EdgeMap, HalfEdge};
use crate::surface::TriMesh;
use crate::union_find::UnionFind;

/// Per triangle, whether its front (`[0]`) and back (`[1]`) side face the inside of the solid.
pub type SolidSides = Vec<[bool; 2]>;

/// The union-find index of one side of a triangle.
#[inline]
fn side(triangle: u32, back: bool) -> u32 {
    2 * triangle + back as u32
}

/// The side of `h`'s triangle that faces increasing angle about the edge axis `lo -> hi`.
/// A triangle traversing `lo -> hi` has its normal `d x u` toward increasing angle.
#[inline]
fn plus_side(h: &HalfEdge) -> u32 {
    side(h.triangle, !h.forward)
}

/// The side of `h`'s triangle that faces decreasing angle about the edge axis.
#[inline]
fn minus_side(h: &HalfEdge) -> u32 {
    side(h.triangle, h.forward)
}

/// The vertex of `h`'s triangle that is not on the edge.
#[inline]
fn apex(mesh: &TriMesh, h: &HalfEdge) -> u32 {
    mesh.triangles[h.triangle as usize][(h.corner as usize + 2) % 3]
}

/// The half-edges of edge `e` sorted by the angle of their triangle about the axis from the
/// edge's `lo` to its `hi` vertex (counter-clockwise looking down the axis), ties by triangle.
pub fn radial_order(mesh: &TriMesh, edges: &EdgeMap, e: usize) -> Vec<HalfEdge> {
    let [lo, hi] = edges.vertices(e);
    let origin = mesh.vertices[lo as usize];
    let axis = (mesh.vertices[hi as usize] - origin).normalize_or_zero();
    let (e1, e2) = if axis == DVec3::ZERO {
        (DVec3::X, DVec3::Y)
    } else {
        let e1 = axis.any_orthonormal_vector();
        (e1, axis.cross(e1))
    };
    let mut keyed: Vec<(f64, HalfEdge)> = edges
        .edge(e)
        .iter()
        .map(|h| {
            let u = mesh.vertices[apex(mesh, h) as usize] - origin;
            (u.dot(e2).atan2(u.dot(e1)), *h)
        })
        .collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    keyed.into_iter().map(|(_, h)| h).collect()
}

/// Which side of every triangle faces the inside of the solid (see the module doc).
pub fn solid_sides(mesh: &TriMesh, edges: &EdgeMap) -> SolidSides {
    let n = mesh.len();
    let mut uf = UnionFind::new(2 * n);
    for e in 0..edges.len() {
        let hs = edges.edge(e);
        match hs {
            [h] => uf.union(side(h.triangle, false), side(h.triangle, true)),
            [a, b] => {
                uf.union(plus_side(a), minus_side(b));
                uf.union(plus_side(b), minus_side(a));
            }
            _ => {
                let order = radial_order(mesh, edges, e);
                for (i, h) in order.iter().enumerate() {
                    let next = &order[(i + 1) % order.len()];
                    uf.union(plus_side(h), minus_side(next));
                }
            }
        }
    }
    let origin = mesh.bounding_box().center();
    let mut volume = vec![0.0f64; 2 * n];
    let mut magnitude = vec![0.0f64; 2 * n];
    let mut leaks = vec![false; 2 * n];
    let mut roots = Vec::with_capacity(n);
    for t in 0..n {
        let [a, b, c] = mesh.corners(t).map(|p| p - origin);
        let v = triangle::signed_volume_from_origin(a, b, c);
        let front = uf.find(side(t as u32, false)) as usize;
        let back = uf.find(side(t as u32, true)) as usize;
        if front == back {
            leaks[front] = true;
        }
        volume[front] += v;
        volume[back] -= v;
        magnitude[front] += v.abs();
        magnitude[back] += v.abs();
        roots.push([front, back]);
    }
    let bounded = |r: usize| !leaks[r] && volume[r] < -1e-9 * magnitude[r];
    roots
        .into_iter()
        .map(|[front, back]| [bounded(front), bounded(back)])
        .collect()
}

/// Removes the triangles with inside cells on both sides, returning how many, and keeps
/// `solid` aligned with the remaining triangles.
pub fn remove_interior_faces(mesh: &mut TriMesh, solid: &mut SolidSides) -> usize {
    let keep: Vec<bool> = solid.iter().map(|s| !(s[0] && s[1])).collect();
    let removed = keep.iter().filter(|&&k| !k).count();
    if removed > 0 {
        super::edit::retain_triangles(mesh, &keep);
        let mut k = keep.iter();
        solid.retain(|_| *k.next().unwrap_or(&true));
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two unit cubes side by side along x as the 12 + 12 faces of their own boundaries (the
    /// shared square twice), the first wound inward.
    fn two_cubes() -> TriMesh {
        let mut v = Vec::new();
        for k in 0..2 {
            for j in 0..2 {
                for i in 0..3 {
                    v.push(DVec3::new(i as f64, j as f64, k as f64));
                }
            }
        }
        let id = |i: u32, j: u32, k: u32| i + 3 * (j + 2 * k);
        let mut t = Vec::new();
        for x in 0..2 {
            // Outward quads of cube x as (a, b, c, d) counter-clockwise from outside.
            let quads = [
                [id(x, 0, 0), id(x, 1, 0), id(x + 1, 1, 0), id(x + 1, 0, 0)],
                [id(x, 0, 1), id(x + 1, 0, 1), id(x + 1, 1, 1), id(x, 1, 1)],
                [id(x, 0, 0), id(x + 1, 0, 0), id(x + 1, 0, 1), id(x, 0, 1)],
                [id(x, 1, 0), id(x, 1, 1), id(x + 1, 1, 1), id(x + 1, 1, 0)],
                [id(x, 0, 0), id(x, 0, 1), id(x, 1, 1), id(x, 1, 0)],
                [
                    id(x + 1, 0, 0),
                    id(x + 1, 1, 0),
                    id(x + 1, 1, 1),
                    id(x + 1, 0, 1),
                ],
            ];
            for [a, b, c, d] in quads {
                if x == 0 {
                    t.push([a, c, b]);
                    t.push([a, d, c]);
                } else {
                    t.push([a, b, c]);
                    t.push([a, c, d]);
                }
            }
        }
        TriMesh::new(v, t)
    }

    #[test]
    fn shared_square_of_two_cubes_is_interior_and_skin_sides_are_found() {
        let mut m = two_cubes();
        // Keep one copy of the shared square, as an export with unique faces would.
        let dup = super::super::clean::drop_duplicate_triangles(&mut m);
        assert_eq!(dup, 2);
        let edges = EdgeMap::new(&m.triangles);
        assert!(edges.counts().non_manifold > 0);
        let mut solid = solid_sides(&m, &edges);
        assert_eq!(remove_interior_faces(&mut m, &mut solid), 2);
        assert_eq!(m.len(), 20);
        // Every skin triangle has exactly one solid side: the back for the outward second
        // cube, the front for the inward first cube.
        for (t, s) in solid.iter().enumerate() {
            assert!(s[0] != s[1], "triangle {t}: {s:?}");
        }
        let inward = solid.iter().filter(|s| s[0]).count();
        assert_eq!(inward, 10);
        let c = EdgeMap::new(&m.triangles).counts();
        assert_eq!((c.boundary, c.non_manifold), (0, 0));
    }

    #[test]
    fn a_closed_surface_has_no_interior_faces() {
        let mut m = two_cubes();
        super::super::clean::drop_duplicate_triangles(&mut m);
        let edges = EdgeMap::new(&m.triangles);
        let mut solid = solid_sides(&m, &edges);
        remove_interior_faces(&mut m, &mut solid);
        let edges = EdgeMap::new(&m.triangles);
        let mut again = solid_sides(&m, &edges);
        assert_eq!(remove_interior_faces(&mut m, &mut again), 0);
        assert_eq!(again, solid);
    }

    #[test]
    fn an_open_sheet_has_no_solid_side() {
        let m = TriMesh::new(
            vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.3)],
            vec![[0, 1, 2], [1, 3, 2]],
        );
        let s = solid_sides(&m, &EdgeMap::new(&m.triangles));
        assert_eq!(s, vec![[false, false]; 2]);
    }
}
