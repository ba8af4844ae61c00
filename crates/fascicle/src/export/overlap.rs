//! Exact overlap checks between closed shells: do tubes cross each other or the muscle
//! surface, and does every tube lie inside it? The precondition of the 3MF body difference and
//! the verification of `fit`.
//!
//! Candidate triangle pairs come from a [`Bvh`] over the triangle boxes (O(n log n) plus the
//! number of overlapping boxes); each pair is decided by the exact Guigue–Devillers test of
//! [`crate::geom::triangle_intersection`]. Touching counts as crossing, which is what a
//! printable, non-overlapping model needs.

use rayon::prelude::*;

use crate::geom::pseudo_normal::SignedDistance;
use crate::geom::triangle_intersection::triangles_intersect;
use crate::geom::{Aabb, Bvh};
use crate::surface::TriMesh;

/// What the overlap check found.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct OverlapReport {
    /// Pairs of shells (by shell index) whose triangles cross or touch, sorted.
    pub crossing_shells: Vec<(u32, u32)>,
    /// Shells with a triangle crossing or touching the container surface, sorted.
    pub crossing_container: Vec<u32>,
    /// Shells lying entirely outside the container, sorted.
    pub outside_container: Vec<u32>,
}

impl OverlapReport {
    /// True when no shell crosses another or the container, and all lie inside it.
    pub fn is_clear(&self) -> bool {
        self.crossing_shells.is_empty()
            && self.crossing_container.is_empty()
            && self.outside_container.is_empty()
    }

    /// Every shell involved in a problem, sorted, without repeats.
    pub fn offenders(&self) -> Vec<u32> {
        let mut v: Vec<u32> = self
            .crossing_shells
            .iter()
            .flat_map(|&(a, b)| [a, b])
            .chain(self.crossing_container.iter().copied())
            .chain(self.outside_container.iter().copied())
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }
}

/// Checks the shells of `shells` (triangle `t` belongs to shell `shell_of[t]`) against each
/// other and, when given, against `container` (closed, outward): crossings between different
/// shells, crossings with the container, and shells outside it (tested at one vertex per
/// shell, valid once no triangle crosses).
///
/// Each triangle queries a BVH over all triangles for nearby triangles of other shells, so
/// memory stays linear in the triangles. Deterministic (the result is sorted); parallel over
/// triangles.
pub fn check_shells(
    shells: &TriMesh,
    shell_of: &[u32],
    container: Option<&TriMesh>,
) -> OverlapReport {
    let count = shell_of.iter().map(|&s| s as usize + 1).max().unwrap_or(0);
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); count];
    for (t, &s) in shell_of.iter().enumerate().take(shells.len()) {
        members[s as usize].push(t as u32);
    }
    let boxes: Vec<Aabb> = (0..shells.len())
        .into_par_iter()
        .map(|t| Aabb::from_points(&shells.corners(t)))
        .collect();
    let tri_box = |t: u32| boxes[t as usize];
    let bvh = Bvh::build(&boxes);
    // Every triangle against the triangles of higher-numbered shells near it: one pass, no
    // list of all overlapping box pairs (tubes have many within themselves).
    let mut crossing_shells: Vec<(u32, u32)> = (0..shells.len())
        .into_par_iter()
        .flat_map_iter(|t| {
            let mut found: Vec<(u32, u32)> = Vec::new();
            let st = shell_of[t];
            let tri = shells.corners(t);
            bvh.for_each_overlapping(&boxes[t], |c| {
                let sc = shell_of[c as usize];
                if sc > st
                    && !found.contains(&(st, sc))
                    && triangles_intersect(&tri, &shells.corners(c as usize))
                {
                    found.push((st, sc));
                }
            });
            found
        })
        .collect();
    crossing_shells.sort_unstable();
    crossing_shells.dedup();
    let mut report = OverlapReport {
        crossing_shells,
        ..OverlapReport::default()
    };
    let Some(container) = container else {
        return report;
    };
    let cboxes: Vec<Aabb> = (0..container.len())
        .map(|t| Aabb::from_points(&container.corners(t)))
        .collect();
    let cbvh = Bvh::build(&cboxes);
    let present: Vec<u32> = (0..count as u32)
        .filter(|&s| !members[s as usize].is_empty())
        .collect();
    let crossing: Vec<u32> = present
        .par_iter()
        .copied()
        .filter(|&s| {
            members[s as usize].iter().any(|&t| {
                let tri = shells.corners(t as usize);
                let mut hit = false;
                cbvh.for_each_overlapping(&tri_box(t), |c| {
                    if !hit {
                        hit = triangles_intersect(&tri, &container.corners(c as usize));
                    }
                });
                hit
            })
        })
        .collect();
    let sd = SignedDistance::new(container);
    report.outside_container = present
        .par_iter()
        .copied()
        .filter(|s| {
            let t = members[*s as usize][0] as usize;
            let v = shells.triangles[t][0] as usize;
            crossing.binary_search(s).is_err() && !sd.is_inside(shells.vertices[v])
        })
        .collect();
    report.crossing_container = crossing;
    report
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{capped_cylinder, sphere};
    use glam::DVec3;

    fn tri(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [DVec3; 3] {
        [a.into(), b.into(), c.into()]
    }

    fn triangles_intersect(t: [DVec3; 3], u: [DVec3; 3]) -> bool {
        super::triangles_intersect(&t, &u)
    }

    #[test]
    fn triangle_pairs_are_classified_exactly() {
        let t = tri([0., 0., 0.], [1., 0., 0.], [0., 1., 0.]);
        // Piercing.
        assert!(triangles_intersect(
            t,
            tri([0.2, 0.2, -1.], [0.2, 0.2, 1.], [2., 2., 0.5])
        ));
        // Above.
        assert!(!triangles_intersect(
            t,
            tri([0., 0., 1.], [1., 0., 1.], [0., 1., 2.])
        ));
        // Touching at a vertex on the face.
        assert!(triangles_intersect(
            t,
            tri([0.2, 0.2, 0.], [0.2, 0.2, 1.], [1., 1., 1.])
        ));
        // Planes cross but the triangles miss each other.
        assert!(!triangles_intersect(
            t,
            tri([2., 2., -1.], [2., 2., 1.], [3., 1., 0.])
        ));
        // Coplanar overlapping, coplanar disjoint, coplanar contained.
        assert!(triangles_intersect(
            t,
            tri([0.5, 0.5, 0.], [-0.5, 0.2, 0.], [0.3, -1., 0.])
        ));
        assert!(!triangles_intersect(
            t,
            tri([2., 2., 0.], [3., 2., 0.], [2., 3., 0.])
        ));
        assert!(triangles_intersect(
            t,
            tri([0.1, 0.1, 0.], [0.2, 0.1, 0.], [0.1, 0.2, 0.])
        ));
        // An edge lying in the other's plane, crossing it.
        assert!(triangles_intersect(
            t,
            tri([-1., 0.3, 0.], [2., 0.3, 0.], [0., 0.3, 1.])
        ));
    }

    #[test]
    fn nested_and_crossing_shells_are_told_apart() {
        let container = sphere(10.0, 32, 16);
        let mut shells = TriMesh::default();
        let mut shell_of = Vec::new();
        let place = |dx: f64, dz: f64| {
            let mut c = capped_cylinder(1.0, 4.0, 12, 2);
            for v in &mut c.vertices {
                *v += DVec3::new(dx, 0.0, dz);
            }
            c
        };
        // 0 and 1 cross each other; 2 is clear; 3 crosses the sphere; 4 is outside.
        for (i, (dx, dz)) in [
            (0.0, 0.0),
            (1.5, 1.0),
            (-5.0, -2.0),
            (0.0, 8.0),
            (20.0, 0.0),
        ]
        .into_iter()
        .enumerate()
        {
            let c = place(dx, dz);
            shell_of.extend(std::iter::repeat_n(i as u32, c.len()));
            shells.append(&c);
        }
        let r = check_shells(&shells, &shell_of, Some(&container));
        assert_eq!(r.crossing_shells, vec![(0, 1)]);
        assert_eq!(r.crossing_container, vec![3]);
        assert_eq!(r.outside_container, vec![4]);
        assert_eq!(r.offenders(), vec![0, 1, 3, 4]);
        assert!(!r.is_clear());
    }
}
