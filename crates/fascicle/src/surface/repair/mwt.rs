//! Minimum-weight triangulation of a hole, after Liepa 2003 ("Filling holes in meshes",
//! Eurographics Symposium on Geometry Processing), section 3.1.
//!
//! The hole is the closed polygon of its loop vertices `p_0 .. p_{n-1}`. Among all
//! triangulations using only those vertices, dynamic programming (Barequet & Sharir 1995)
//! finds the one of least weight, where a triangle's weight is the pair (largest dihedral angle
//! with its neighbours — patch triangles, or the surface triangles across the loop edges —,
//! area), pairs add as (max, sum) and compare lexicographically: the patch is as flat against
//! its surroundings as it can be, and the smallest such. Diagonals that are already surface
//! edges (a bridge across the hole) are not allowed. O(n³) time, O(n²) memory, so
//! [`fan_triangulation`] (a fan around a new centre vertex, O(n)) stands in for very long
//! loops; refinement and fairing then shape either.

use glam::DVec3;

use super::patch::Patch;

/// Angles closer than this (radians) count as equal, so that the area decides between
/// triangulations of a flat hole instead of round-off.
const ANGLE_TIE: f64 = 1e-6;

/// The angle between two normals, in [0, π]; π when either is zero (a degenerate triangle is
/// the worst possible neighbour).
fn dihedral(a: DVec3, b: DVec3) -> f64 {
    if a == DVec3::ZERO || b == DVec3::ZERO {
        return std::f64::consts::PI;
    }
    a.cross(b).length().atan2(a.dot(b))
}

/// The minimum-weight triangulation of the loop `points` (see the module doc).
/// `apex[i]` is the third corner of the surface triangle on the loop edge `i -> i + 1`
/// (cyclically); `forbidden(i, k)` is true when the diagonal between loop vertices `i < k`
/// already exists as a surface edge. None when fewer than three points or no triangulation
/// avoids the forbidden diagonals.
pub fn minimum_weight_triangulation(
    points: &[DVec3],
    apex: &[DVec3],
    forbidden: impl Fn(usize, usize) -> bool,
) -> Option<Patch> {
    let n = points.len();
    if n < 3 || apex.len() != n {
        return None;
    }
    let at = |i: usize, k: usize| i * n + k;
    let mut angle = vec![f64::INFINITY; n * n];
    let mut area = vec![f64::INFINITY; n * n];
    let mut choice = vec![u32::MAX; n * n];
    for i in 0..n - 1 {
        angle[at(i, i + 1)] = 0.0;
        area[at(i, i + 1)] = 0.0;
    }
    let p = points;
    let surface_normal = |i: usize| (p[(i + 1) % n] - p[i]).cross(apex[i] - p[i]);
    for gap in 2..n {
        for i in 0..n - gap {
            let k = i + gap;
            let closing = i == 0 && k == n - 1;
            if !closing && forbidden(i, k) {
                continue;
            }
            // The neighbour across edge (a, b) of the sub-polygon a..b: the surface triangle
            // for a loop edge, else the sub-solution's triangle (b, choice, a).
            let neighbour = |a: usize, b: usize, choice: &[u32]| {
                if b == a + 1 {
                    surface_normal(a)
                } else {
                    let c = choice[at(a, b)] as usize;
                    (p[c] - p[b]).cross(p[a] - p[b])
                }
            };
            let mut best: Option<(f64, f64, usize)> = None;
            for m in i + 1..k {
                let (a1, a2) = (angle[at(i, m)], angle[at(m, k)]);
                if !a1.is_finite() || !a2.is_finite() {
                    continue;
                }
                let normal = (p[m] - p[k]).cross(p[i] - p[k]);
                let mut worst = a1
                    .max(a2)
                    .max(dihedral(normal, neighbour(i, m, &choice)))
                    .max(dihedral(normal, neighbour(m, k, &choice)));
                if closing {
                    worst = worst.max(dihedral(normal, surface_normal(n - 1)));
                }
                let total = area[at(i, m)] + area[at(m, k)] + 0.5 * normal.length();
                let better = match best {
                    None => true,
                    Some((ba, bs, _)) => {
                        worst < ba - ANGLE_TIE || (worst <= ba + ANGLE_TIE && total < bs)
                    }
                };
                if better {
                    best = Some((worst, total, m));
                }
            }
            if let Some((a, s, m)) = best {
                angle[at(i, k)] = a;
                area[at(i, k)] = s;
                choice[at(i, k)] = m as u32;
            }
        }
    }
    if choice[at(0, n - 1)] == u32::MAX {
        return None;
    }
    let mut triangles = Vec::with_capacity(n - 2);
    let mut stack = vec![(0usize, n - 1)];
    while let Some((i, k)) = stack.pop() {
        if k < i + 2 {
            continue;
        }
        let m = choice[at(i, k)] as usize;
        triangles.push([k as u32, m as u32, i as u32]);
        stack.push((m, k));
        stack.push((i, m));
    }
    Some(Patch {
        positions: points.to_vec(),
        boundary: n,
        triangles,
    })
}

/// A fan of triangles from a new vertex at the loop's centroid: the O(n) triangulation used
/// for loops too long for [`minimum_weight_triangulation`]. None for fewer than three points.
pub fn fan_triangulation(points: &[DVec3]) -> Option<Patch> {
    let n = points.len();
    if n < 3 {
        return None;
    }
    let centre = points.iter().sum::<DVec3>() / n as f64;
    let mut positions = points.to_vec();
    positions.push(centre);
    let triangles = (0..n as u32)
        .map(|i| [(i + 1) % n as u32, i, n as u32])
        .collect();
    Some(Patch {
        positions,
        boundary: n,
        triangles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::topology::EdgeMap;

    /// A regular hexagon in the plane z = 0, traversed clockwise seen from +z (so the patch,
    /// which traverses it the other way, faces +z), with surface triangles around it flat.
    fn hexagon() -> (Vec<DVec3>, Vec<DVec3>) {
        let p: Vec<DVec3> = (0..6)
            .map(|i| {
                let a = -(i as f64) * std::f64::consts::PI / 3.0;
                DVec3::new(a.cos(), a.sin(), 0.0)
            })
            .collect();
        let apex = (0..6)
            .map(|i| {
                let mid = 0.5 * (p[i] + p[(i + 1) % 6]);
                mid * 1.8
            })
            .collect();
        (p, apex)
    }

    #[test]
    fn flat_hexagon_is_triangulated_flat_and_consistently() {
        let (p, apex) = hexagon();
        let patch = minimum_weight_triangulation(&p, &apex, |_, _| false).unwrap();
        assert_eq!(patch.triangles.len(), 4);
        let area = 1.5 * 3f64.sqrt();
        assert!((patch.area() - area).abs() < 1e-12);
        for t in &patch.triangles {
            let [a, b, c] = t.map(|v| p[v as usize]);
            assert!((b - a).cross(c - a).z > 0.0, "patch faces +z");
        }
        // Every loop edge is traversed once by the patch, against the loop's direction.
        let e = EdgeMap::new(&patch.triangles);
        assert_eq!(e.counts().boundary, 6);
        for i in 0..6u32 {
            let j = (i + 1) % 6;
            assert!(patch
                .triangles
                .iter()
                .any(|t| (0..3).any(|r| t[r] == j && t[(r + 1) % 3] == i)));
        }
    }

    #[test]
    fn forbidden_diagonals_are_avoided() {
        let (p, apex) = hexagon();
        // Forbid every diagonal from vertex 0 and the long ones: 1-3, 3-5, 1-5 remain.
        let forbid = |i: usize, k: usize| i == 0 || k - i == 3;
        let patch = minimum_weight_triangulation(&p, &apex, forbid).unwrap();
        for t in &patch.triangles {
            for r in 0..3 {
                let (a, b) = (t[r].min(t[(r + 1) % 3]), t[r].max(t[(r + 1) % 3]));
                let loop_edge = b - a == 1 || (a == 0 && b == 5);
                assert!(loop_edge || !forbid(a as usize, b as usize), "{a}-{b}");
            }
        }
        assert!(minimum_weight_triangulation(&p, &apex, |_, _| true).is_none());
    }

    /// Largest dihedral angle (patch-patch and patch-surface) and area of a triangulation.
    fn weight(p: &[DVec3], apex: &[DVec3], tris: &[[u32; 3]]) -> (f64, f64) {
        let n = p.len() as u32;
        let normal = |t: &[u32; 3]| {
            let [a, b, c] = t.map(|v| p[v as usize]);
            (b - a).cross(c - a)
        };
        let mut worst = 0.0f64;
        for t in tris {
            for r in 0..3 {
                let (a, b) = (t[r], t[(r + 1) % 3]);
                let other = tris
                    .iter()
                    .find(|u| (0..3).any(|s| u[s] == b && u[(s + 1) % 3] == a))
                    .map(normal)
                    .unwrap_or_else(|| {
                        // A loop edge b -> a of the surface.
                        assert_eq!((b + 1) % n, a);
                        let i = b as usize;
                        (p[a as usize] - p[i]).cross(apex[i] - p[i])
                    });
                worst = worst.max(dihedral(normal(t), other));
            }
        }
        let area = tris.iter().map(|t| 0.5 * normal(t).length()).sum();
        (worst, area)
    }

    fn all_triangulations(i: u32, k: u32) -> Vec<Vec<[u32; 3]>> {
        if k == i + 1 {
            return vec![Vec::new()];
        }
        let mut out = Vec::new();
        for m in i + 1..k {
            for l in all_triangulations(i, m) {
                for r in all_triangulations(m, k) {
                    let mut t = l.clone();
                    t.extend(r);
                    t.push([k, m, i]);
                    out.push(t);
                }
            }
        }
        out
    }

    /// The dihedral angle to a sub-polygon's triangle depends on which triangle the sub-problem
    /// chose, so the O(n³) programme is Liepa's heuristic, not an exact optimum: on random
    /// heptagons it finds the best of all 42 triangulations most of the time and is never far.
    #[test]
    fn dynamic_programme_is_mostly_optimal_and_always_near_the_best() {
        let mut rng = crate::random::SplitMix64::new(7);
        let mut optimal = 0;
        for _ in 0..20 {
            // A wavy heptagon with surface triangles leaning outward and down.
            let p: Vec<DVec3> = (0..7)
                .map(|i| {
                    let a = -(i as f64) * std::f64::consts::TAU / 7.0;
                    let r = 1.0 + 0.3 * rng.next_signed();
                    DVec3::new(r * a.cos(), r * a.sin(), 0.4 * rng.next_signed())
                })
                .collect();
            let apex: Vec<DVec3> = (0..7)
                .map(|i| {
                    let mid = 0.5 * (p[i] + p[(i + 1) % 7]);
                    DVec3::new(
                        1.7 * mid.x,
                        1.7 * mid.y,
                        mid.z - 0.3 + 0.2 * rng.next_signed(),
                    )
                })
                .collect();
            let patch = minimum_weight_triangulation(&p, &apex, |_, _| false).unwrap();
            let (a, s) = weight(&p, &apex, &patch.triangles);
            let all = all_triangulations(0, 6);
            assert_eq!(all.len(), 42);
            let beaten = all
                .iter()
                .filter(|t| {
                    let (ta, ts) = weight(&p, &apex, t);
                    ta < a - ANGLE_TIE || (ta <= a + ANGLE_TIE && ts < s - 1e-9)
                })
                .count();
            assert!(beaten <= 6, "{beaten} of 42 triangulations are better");
            optimal += usize::from(beaten == 0);
        }
        assert!(optimal >= 12, "optimal in {optimal} of 20");
    }

    #[test]
    fn fan_closes_the_loop_around_its_centroid() {
        let (p, _) = hexagon();
        let patch = fan_triangulation(&p).unwrap();
        assert_eq!(patch.interior_vertices(), 1);
        assert!(patch.positions[6].length() < 1e-12);
        assert!((patch.area() - 1.5 * 3f64.sqrt()).abs() < 1e-12);
        assert!(fan_triangulation(&p[..2]).is_none());
    }
}
