//! Signed distance to a closed, oriented triangle surface by angle-weighted pseudo-normals.
//!
//! The sign of `(p - q) · n` at the closest surface point `q` is exact for a closed,
//! edge-manifold, outward surface when `n` is the normal of the feature `q` lies on: the face
//! normal inside a face, the sum of the two face normals on an edge, the angle-weighted sum of
//! the incident face normals at a vertex (Bærentzen & Aanæs, "Signed distance computation
//! using the angle weighted pseudonormal", IEEE TVCG 2005).
//!
//! Building is O(n log n); a query is one closest-point search, O(log n) typical.

use std::collections::HashMap;

use foldhash::fast::FixedState;
use glam::DVec3;

use super::{triangle, SurfaceIndex, TriMesh};

/// A surface with its closest-point index and pseudo-normals.
#[derive(Debug, Clone)]
pub struct SignedDistance<'a> {
    pub index: SurfaceIndex<'a>,
    face_normals: Vec<DVec3>,
    vertex_normals: Vec<DVec3>,
    /// Looked up, never iterated: a fast fixed hasher.
    edge_normals: HashMap<(u32, u32), DVec3, FixedState>,
}

impl<'a> SignedDistance<'a> {
    /// Prepares the queries on `mesh`, which should be closed and outward oriented for the
    /// signs to be meaningful.
    pub fn new(mesh: &'a TriMesh) -> Self {
        let index = SurfaceIndex::new(mesh);
        let mut face_normals = Vec::with_capacity(mesh.len());
        let mut vertex_normals = vec![DVec3::ZERO; mesh.vertices.len()];
        let mut edge_normals: HashMap<(u32, u32), DVec3, FixedState> =
            HashMap::with_capacity_and_hasher(mesh.len() * 2, FixedState::default());
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let c = mesh.corners(t);
            let n = triangle::unit_normal(c[0], c[1], c[2]);
            face_normals.push(n);
            for k in 0..3 {
                let (a, b, o) = (c[k], c[(k + 1) % 3], c[(k + 2) % 3]);
                let angle = (b - a).angle_between(o - a);
                if angle.is_finite() {
                    vertex_normals[tri[k] as usize] += angle * n;
                }
                let (u, v) = (tri[k].min(tri[(k + 1) % 3]), tri[k].max(tri[(k + 1) % 3]));
                *edge_normals.entry((u, v)).or_default() += n;
            }
        }
        SignedDistance {
            index,
            face_normals,
            vertex_normals,
            edge_normals,
        }
    }

    /// Signed distance from `p` to the surface: negative inside, positive outside; `None` for
    /// an empty surface.
    pub fn signed_distance(&self, p: DVec3) -> Option<f64> {
        self.signed_distance_within(p, f64::INFINITY)
    }

    /// As [`SignedDistance::signed_distance`], but only when the surface comes within
    /// `limit` of `p` (`None` otherwise): much cheaper deep inside or far outside, where the
    /// nearest-triangle search would otherwise visit many candidates.
    pub fn signed_distance_within(&self, p: DVec3, limit: f64) -> Option<f64> {
        let c = self.index.closest_point_within(p, limit)?;
        let t = c.triangle as usize;
        let tri = self.index.mesh.triangles[t];
        let zeros = c.barycentric.iter().filter(|&&b| b == 0.0).count();
        let n = match zeros {
            0 => self.face_normals[t],
            1 => {
                let k = c.barycentric.iter().position(|&b| b == 0.0).unwrap_or(0);
                let (a, b) = (tri[(k + 1) % 3], tri[(k + 2) % 3]);
                self.edge_normals
                    .get(&super::edges::undirected(a, b))
                    .copied()
                    .unwrap_or(self.face_normals[t])
            }
            _ => {
                let k = c.barycentric.iter().position(|&b| b != 0.0).unwrap_or(0);
                self.vertex_normals[tri[k] as usize]
            }
        };
        let s = (p - c.point).dot(n);
        Some(if s < 0.0 { -c.distance } else { c.distance })
    }

    /// True when `p` lies inside the surface or on it.
    pub fn is_inside(&self, p: DVec3) -> bool {
        self.signed_distance(p).is_some_and(|d| d <= 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{capped_cylinder, torus};

    #[test]
    fn cylinder_signed_distance_matches_geometry() {
        let m = capped_cylinder(2.0, 10.0, 64, 10);
        let sd = SignedDistance::new(&m);
        // Inside, near the axis: distance to the side wall (the polygon's inradius is ~2).
        let d = sd.signed_distance(DVec3::new(0.0, 0.0, 5.0)).unwrap();
        assert!(d < 0.0 && (d + 2.0).abs() < 0.01, "{d}");
        // Outside, beyond a cap: exactly the distance to the cap plane.
        let d = sd.signed_distance(DVec3::new(0.3, 0.2, 12.0)).unwrap();
        assert!((d - 2.0).abs() < 1e-12, "{d}");
        // Beyond the rim (closest point on an edge or vertex of the rim): outside.
        assert!(!sd.is_inside(DVec3::new(2.5, 0.0, 10.5)));
        assert!(sd.is_inside(DVec3::new(1.9, 0.0, 9.9)));
        // Exactly at a vertex direction (closest point a vertex) inside and outside.
        assert!(sd.is_inside(DVec3::new(0.0, 0.0, 0.0 + 1e-6)));
        assert!(!sd.is_inside(DVec3::new(0.0, 0.0, -1e-6)));
        assert!(sd
            .signed_distance_within(DVec3::new(0.0, 0.0, 5.0), 1.0)
            .is_none());
        let d = sd
            .signed_distance_within(DVec3::new(0.0, 0.0, 9.5), 1.0)
            .unwrap();
        assert!((d + 0.5).abs() < 1e-12);
    }

    #[test]
    fn torus_hole_is_outside() {
        let m = torus(5.0, 1.0, 48, 16);
        let sd = SignedDistance::new(&m);
        assert!(!sd.is_inside(DVec3::ZERO));
        assert!(sd.is_inside(DVec3::new(5.0, 0.0, 0.0)));
        assert!(sd.is_inside(DVec3::new(0.0, -5.2, 0.3)));
        assert!(!sd.is_inside(DVec3::new(0.0, 0.0, 1.5)));
    }
}
