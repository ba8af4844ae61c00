//! Closest-point queries on a triangle surface, over a [`Bvh`] of its triangles.

use glam::DVec3;

use super::bvh::Bvh;
use super::{triangle, Aabb, TriMesh};

/// The nearest point of a surface to a query point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closest {
    pub point: DVec3,
    pub triangle: u32,
    pub distance: f64,
    /// Barycentric coordinates of `point` in `triangle`.
    pub barycentric: [f64; 3],
}

/// A triangle surface with its BVH, for nearest-point and overlap queries.
#[derive(Debug, Clone)]
pub struct SurfaceIndex<'a> {
    pub mesh: &'a TriMesh,
    pub bvh: Bvh,
}

impl<'a> SurfaceIndex<'a> {
    /// Builds the BVH over the triangles of `mesh`: O(n log n).
    pub fn new(mesh: &'a TriMesh) -> Self {
        let boxes: Vec<Aabb> = (0..mesh.len())
            .map(|t| Aabb::from_points(&mesh.corners(t)))
            .collect();
        SurfaceIndex {
            mesh,
            bvh: Bvh::build(&boxes),
        }
    }

    /// The surface point nearest to `p` (None for an empty surface). O(log n) typical.
    pub fn closest_point(&self, p: DVec3) -> Option<Closest> {
        self.closest_point_within(p, f64::INFINITY)
    }

    /// As [`SurfaceIndex::closest_point`], considering only points within `max_distance`.
    pub fn closest_point_within(&self, p: DVec3, max_distance: f64) -> Option<Closest> {
        let limit = max_distance * max_distance;
        let (t, d2) = self.bvh.nearest(p, limit, |t| {
            let [a, b, c] = self.mesh.corners(t as usize);
            let (q, _) = triangle::closest_point(p, a, b, c);
            (q - p).length_squared()
        })?;
        let [a, b, c] = self.mesh.corners(t as usize);
        let (point, barycentric) = triangle::closest_point(p, a, b, c);
        Some(Closest {
            point,
            triangle: t,
            distance: d2.sqrt(),
            barycentric,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::unit_cube;

    #[test]
    fn closest_point_on_a_cube() {
        let m = unit_cube();
        let idx = SurfaceIndex::new(&m);
        let c = idx.closest_point(DVec3::new(0.5, 0.4, 3.0)).unwrap();
        assert!((c.point - DVec3::new(0.5, 0.4, 1.0)).length() < 1e-12);
        assert!((c.distance - 2.0).abs() < 1e-12);
        let inside = idx.closest_point(DVec3::new(0.5, 0.5, 0.1)).unwrap();
        assert!((inside.distance - 0.1).abs() < 1e-12);
        assert!(idx
            .closest_point_within(DVec3::new(5.0, 5.0, 5.0), 1.0)
            .is_none());
    }
}
