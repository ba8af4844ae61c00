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

impl SurfaceIndex<'_> {
    /// The first triangle hit by the ray `origin + t dir` with `min_t < t <= max_t`, as
    /// `(triangle, t)`, nearest first, ties by the lower triangle. `dir` need not be unit.
    /// O(log n) typical.
    pub fn first_hit(
        &self,
        origin: DVec3,
        dir: DVec3,
        min_t: f64,
        max_t: f64,
    ) -> Option<(u32, f64)> {
        let nodes = &self.bvh.nodes;
        if nodes.is_empty() || max_t.partial_cmp(&min_t) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let inv = DVec3::ONE / dir;
        let end = origin + max_t * dir;
        let mut best: Option<(u32, f64)> = None;
        let mut limit = max_t;
        let mut stack = vec![0u32];
        while let Some(n) = stack.pop() {
            let node = &nodes[n as usize];
            let Some((t0, _)) = node.bbox.ray_interval(origin, inv, limit) else {
                continue;
            };
            if t0 > limit {
                continue;
            }
            if node.is_leaf() {
                for &t in self.bvh.leaf_primitives(node) {
                    let [a, b, c] = self.mesh.corners(t as usize);
                    let Some(s) = super::segment_triangle::segment_triangle(origin, end, a, b, c)
                    else {
                        continue;
                    };
                    let hit = s * max_t;
                    if hit <= min_t {
                        continue;
                    }
                    let better = match best {
                        None => hit <= limit,
                        Some((bt, bh)) => hit < bh || (hit == bh && t < bt),
                    };
                    if better {
                        best = Some((t, hit));
                        limit = hit;
                    }
                }
            } else {
                stack.push(node.index);
                stack.push(n + 1);
            }
        }
        best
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
        // A ray from inside hits the top face first; one pointing away hits nothing.
        let (t, d) = idx
            .first_hit(
                DVec3::new(0.3, 0.6, 0.25),
                DVec3::new(0.0, 0.0, 2.0),
                0.0,
                10.0,
            )
            .unwrap();
        assert!((d - 0.375).abs() < 1e-12, "{d}");
        assert!(m.corners(t as usize).iter().all(|p| p.z == 1.0));
        let (_, d) = idx
            .first_hit(DVec3::new(0.3, 0.6, -1.0), DVec3::Z, 0.0, 10.0)
            .unwrap();
        assert!((d - 1.0).abs() < 1e-12);
        assert!(idx
            .first_hit(DVec3::new(0.3, 0.6, 2.0), DVec3::Z, 0.0, 10.0)
            .is_none());
        // Hits at or before min_t are skipped: the next face along the ray is found.
        let (_, d) = idx
            .first_hit(DVec3::new(0.3, 0.6, -1.0), DVec3::Z, 1.0 + 1e-9, 10.0)
            .unwrap();
        assert!((d - 2.0).abs() < 1e-12);
    }
}
