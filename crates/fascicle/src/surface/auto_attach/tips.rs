//! Tendon tips of a whole muscle: where the surface tapers into a tendon, found from its shape
//! rather than from an axis.
//!
//! 1. The average geodesic distance (AGD) of every vertex to the rest of the surface, estimated
//!    from [`AutoOptions::tip_samples`] farthest-point samples: it is smallest in the belly and
//!    grows toward every extremity, whatever the muscle's shape (Hilaga et al. 2001 use it for
//!    the same purpose).
//! 2. The tips are its maxima whose persistence ([`SurfaceGraph::persistent_maxima`]) is at
//!    least [`AutoOptions::tip_persistence`] of its range: a head or a tendon is a long
//!    branch of the AGD, a bump of a noisy scan or a corner of a flat tendon's end is not.
//! 3. Each tip's attachment is the tendon's end: the faces nearer to the tip (by geodesic
//!    distance) than the first level whose perimeter (the cross-section's circumference) is
//!    [`AutoOptions::tendon_fraction`] of the largest perimeter seen from that tip (the belly's),
//!    never beyond half the tip's persistence (so it never crosses a fork).
//!
//! O(k n log n) for k samples.

use glam::DVec3;

use super::super::geodesic::SurfaceGraph;
use super::super::TriMesh;
use super::AutoOptions;

/// A tendon tip and its attachment.
#[derive(Debug, Clone)]
pub(super) struct Tip {
    /// The tip's graph node.
    pub node: u32,
    /// The tip's position (the AGD maximum).
    pub position: DVec3,
    /// The persistence of the maximum, as a fraction of the AGD's range.
    pub persistence: f64,
    /// The faces of its attachment (sorted).
    pub faces: Vec<u32>,
    /// Graph distance from the tip to every node.
    pub distances: Vec<f64>,
    /// The diameter of the tendon where its attachment ends (its perimeter over pi).
    pub cross_section: f64,
    /// The attachment's length from the tip along the surface.
    pub length: f64,
}

/// The tips of one component (faces `list`, graph `graph` of those faces), most persistent
/// first.
pub(super) fn find_tips(
    mesh: &TriMesh,
    list: &[u32],
    graph: &SurfaceGraph,
    options: &AutoOptions,
) -> Vec<Tip> {
    use rayon::prelude::*;
    if graph.len() < 4 {
        return Vec::new();
    }
    let agd = average_geodesic_distance(graph, options.tip_samples.max(2));
    let (lo, hi) = agd
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let range = hi - lo;
    if range.is_nan() || range <= 0.0 {
        return Vec::new();
    }
    let maxima: Vec<(u32, f64)> = graph
        .persistent_maxima(&agd)
        .into_iter()
        .filter(|&(_, p)| p >= options.tip_persistence * range)
        .collect();
    let step = 0.5 * mean_edge_length(mesh, list);
    let tips: Vec<Tip> = maxima
        .par_iter()
        .map(|&(node, persistence)| {
            let distances = graph.distances(&[node]);
            let (faces, length, cross_section) =
                tendon_end(mesh, list, graph, &distances, persistence, step, options);
            Tip {
                node,
                position: graph.positions[node as usize],
                persistence: persistence / range,
                faces,
                distances,
                cross_section,
                length,
            }
        })
        .collect();
    drop_overlapping(tips)
}

/// The AGD estimated from `k` farthest-point samples: per node, the mean distance to them.
fn average_geodesic_distance(graph: &SurfaceGraph, k: usize) -> Vec<f64> {
    let samples = graph.farthest_point_samples(k);
    let mut agd = vec![0.0; graph.len()];
    for (_, d) in &samples {
        for (a, &x) in agd.iter_mut().zip(d) {
            *a += if x.is_finite() { x } else { 0.0 };
        }
    }
    let n = samples.len().max(1) as f64;
    agd.iter_mut().for_each(|a| *a /= n);
    agd
}

fn mean_edge_length(mesh: &TriMesh, list: &[u32]) -> f64 {
    let total: f64 = list
        .iter()
        .map(|&t| {
            let [a, b, c] = mesh.corners(t as usize);
            a.distance(b) + b.distance(c) + c.distance(a)
        })
        .sum();
    total / (3 * list.len().max(1)) as f64
}

/// The faces of a tip's tendon end, the end's length and its diameter (see the module doc).
fn tendon_end(
    mesh: &TriMesh,
    list: &[u32],
    graph: &SurfaceGraph,
    distances: &[f64],
    persistence: f64,
    step: f64,
    options: &AutoOptions,
) -> (Vec<u32>, f64, f64) {
    let node_distance = |v: u32| distances[graph.node_of_vertex[v as usize] as usize];
    let perimeters = level_perimeters(mesh, list, &node_distance, step);
    let belly = perimeters.iter().copied().fold(0.0, f64::max);
    let limit = (0.5 * persistence).max(step);
    let first_wide = perimeters
        .iter()
        .position(|&p| p >= options.tendon_fraction * belly)
        .unwrap_or(perimeters.len());
    let length = (first_wide as f64 * step).clamp(step, limit);
    let level = ((length / step).floor() as usize).min(perimeters.len().saturating_sub(1));
    let cross_section = perimeters.get(level).copied().unwrap_or(0.0) / std::f64::consts::PI;
    let mut faces: Vec<u32> = list
        .iter()
        .copied()
        .filter(|&t| {
            let tri = mesh.triangles[t as usize];
            tri.iter().map(|&v| node_distance(v)).sum::<f64>() / 3.0 <= length
        })
        .collect();
    if faces.is_empty() {
        // A tip on a coarse surface: the faces around it.
        faces = list
            .iter()
            .copied()
            .filter(|&t| {
                mesh.triangles[t as usize]
                    .iter()
                    .any(|&v| node_distance(v) == 0.0)
            })
            .collect();
    }
    faces.sort_unstable();
    (faces, length, cross_section)
}

/// The length of the level set `d = (k + 1) step` of the function `d` (given per vertex,
/// linear on each face), for k = 0, 1, … up to the largest value. O(n + total crossings).
fn level_perimeters(mesh: &TriMesh, list: &[u32], d: &impl Fn(u32) -> f64, step: f64) -> Vec<f64> {
    let mut perimeters: Vec<f64> = Vec::new();
    for &t in list {
        let tri = mesh.triangles[t as usize];
        let mut corners: [(f64, DVec3); 3] = [0, 1, 2].map(|i| {
            let v = tri[i];
            (d(v), mesh.vertices[v as usize])
        });
        if corners.iter().any(|c| !c.0.is_finite()) {
            continue;
        }
        corners.sort_by(|a, b| a.0.total_cmp(&b.0));
        let [(d0, p0), (d1, p1), (d2, p2)] = corners;
        if d2.is_nan() || d0.is_nan() || d2 <= d0 {
            continue;
        }
        let first = (d0 / step).floor() as usize; // levels (k + 1) step above d0
        let mut k = first;
        loop {
            let level = (k + 1) as f64 * step;
            if level >= d2 {
                break;
            }
            if level > d0 {
                let on = |a: (f64, DVec3), b: (f64, DVec3)| {
                    let s = (level - a.0) / (b.0 - a.0);
                    a.1 + s * (b.1 - a.1)
                };
                let long = on((d0, p0), (d2, p2));
                let short = if level < d1 {
                    on((d0, p0), (d1, p1))
                } else {
                    on((d1, p1), (d2, p2))
                };
                if perimeters.len() <= k {
                    perimeters.resize(k + 1, 0.0);
                }
                perimeters[k] += long.distance(short);
            }
            k += 1;
        }
    }
    perimeters
}

/// Keeps the more persistent of two tips whose attachments share faces.
fn drop_overlapping(tips: Vec<Tip>) -> Vec<Tip> {
    let mut kept: Vec<Tip> = Vec::new();
    for tip in tips {
        let overlaps = kept
            .iter()
            .any(|k| tip.faces.iter().any(|t| k.faces.binary_search(t).is_ok()));
        if !overlaps {
            kept.push(tip);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::icosphere;

    fn all(mesh: &TriMesh) -> Vec<u32> {
        (0..mesh.len() as u32).collect()
    }

    /// A sphere stretched by `stretch` along z.
    fn ellipsoid(stretch: f64) -> TriMesh {
        let mut m = icosphere(DVec3::ZERO, 1.0, 4);
        for p in &mut m.vertices {
            p.z *= stretch;
        }
        m
    }

    #[test]
    fn an_ellipsoid_has_two_tips_at_its_poles() {
        let m = ellipsoid(4.0);
        let list = all(&m);
        let graph = SurfaceGraph::of_faces(&m, &list);
        let tips = find_tips(&m, &list, &graph, &AutoOptions::default());
        assert_eq!(
            tips.len(),
            2,
            "{:?}",
            tips.iter().map(|t| t.position).collect::<Vec<_>>()
        );
        let mut z: Vec<f64> = tips.iter().map(|t| t.position.z).collect();
        z.sort_by(f64::total_cmp);
        assert!(z[0] < -3.9 && z[1] > 3.9, "{z:?}");
        for tip in &tips {
            assert!(!tip.faces.is_empty());
            // The attachment is a small cap around the pole.
            let centre = tip
                .faces
                .iter()
                .map(|&t| m.corners(t as usize).iter().sum::<DVec3>() / 3.0)
                .sum::<DVec3>()
                / tip.faces.len() as f64;
            assert!(centre.z.abs() > 3.5, "{centre}");
            assert!(tip.faces.len() < m.len() / 10);
        }
    }

    #[test]
    fn a_sphere_has_one_tip() {
        let m = icosphere(DVec3::ZERO, 1.0, 4);
        let list = all(&m);
        let graph = SurfaceGraph::of_faces(&m, &list);
        let tips = find_tips(&m, &list, &graph, &AutoOptions::default());
        assert_eq!(tips.len(), 1);
    }

    #[test]
    fn level_perimeters_of_a_sphere_from_its_pole_are_circles() {
        let m = icosphere(DVec3::ZERO, 1.0, 5);
        let list = all(&m);
        // Distance along the sphere from the north pole: the polar angle.
        let d = |v: u32| m.vertices[v as usize].z.clamp(-1.0, 1.0).acos();
        let step = 0.1;
        let p = level_perimeters(&m, &list, &d, step);
        for (k, &length) in p.iter().enumerate() {
            let exact = 2.0 * std::f64::consts::PI * ((k + 1) as f64 * step).sin();
            // Within 0.3% of the equator's length: near the poles a level circle crosses a few
            // triangles only, and its chords are coarse.
            let equator = 2.0 * std::f64::consts::PI;
            assert!(
                (length - exact).abs() < 3e-3 * equator,
                "{k}: {length} vs {exact}"
            );
        }
    }
}
