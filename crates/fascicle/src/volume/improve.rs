//! Mesh improvement by optimization-based smoothing: the interior vertices of poor tets move
//! to where the worst tet around them is best (Freitag & Ollivier-Gooch, "Tetrahedral mesh
//! improvement using swapping and smoothing", 1997, the smoothing half).
//!
//! A tet's quality here is `min(θ_min, π − θ_max) / (π / 2)` for its smallest and largest
//! dihedral angles `θ` (about 0.78 for the regular tet, 0 for slivers, caps and flat tets),
//! and below `−1` for an inverted one, rising as its signed volume grows, so that the search
//! first un-inverts and then opens up. Each candidate vertex runs a compass search (a step
//! toward the centroid of its neighbours, along the axes or the diagonals, halving the step
//! when none improves)
//! on the minimum quality over its tets, so a move never makes its worst tet worse. Vertices
//! are visited in id order (Gauss–Seidel), which keeps the result independent of threads.
//!
//! O(p s i) for `p` vertices of poor tets, `s` tets around each and `i` search steps; the
//! scan for poor tets is O(t), in parallel.

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use super::incidence::NodeTets;
use super::quality::dihedral_cosines;
use super::tet_signed_volume;
use crate::geom::SurfaceIndex;

/// How a vertex may move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Freedom {
    /// It stays.
    Fixed,
    /// Anywhere (an interior vertex).
    Free,
    /// Along the input surface (a boundary vertex): every trial position goes through the
    /// projection given to [`smooth_poor_tets`], which may refuse it.
    OnSurface,
}

/// Where a boundary vertex may go: the allowed position nearest to a trial one, or `None`.
pub trait Projection {
    fn project(&self, vertex: u32, p: DVec3) -> Option<DVec3>;
}

/// Projection onto a surface's closest point.
impl Projection for SurfaceIndex<'_> {
    fn project(&self, _vertex: u32, p: DVec3) -> Option<DVec3> {
        self.closest_point(p).map(|c| c.point)
    }
}

/// Steps of one vertex's compass search.
const SEARCH_STEPS: usize = 48;
/// The compass directions of the search: the six axes and the eight cube diagonals.
const COMPASS: [DVec3; 14] = {
    const D: f64 = 0.577_350_269_189_625_8;
    [
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(-1.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.0, -1.0, 0.0),
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(0.0, 0.0, -1.0),
        DVec3::new(D, D, D),
        DVec3::new(-D, D, D),
        DVec3::new(D, -D, D),
        DVec3::new(-D, -D, D),
        DVec3::new(D, D, -D),
        DVec3::new(-D, D, -D),
        DVec3::new(D, -D, -D),
        DVec3::new(-D, -D, -D),
    ]
};
/// Passes over the poor tets.
const PASSES: usize = 8;
/// A move must raise the worst quality around the vertex (or, when that cannot change, the
/// clipped sum) by at least this much (about 0.05 degrees): smaller gains are not worth the
/// search, and without a floor neighbours trade hairs back and forth for every pass.
const MIN_GAIN: f64 = 5e-4;

/// What smoothing did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SmoothReport {
    /// Tets below the threshold (or inverted) before and after.
    pub poor_before: usize,
    pub poor_after: usize,
    /// Inverted tets before and after.
    pub inverted_before: usize,
    pub inverted_after: usize,
    /// Vertices that moved.
    pub moved_vertices: usize,
}

/// The quality of tet `abcd` (see the module doc).
pub fn tet_quality(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    let v = tet_signed_volume(a, b, c, d);
    let l2 = [(a, b), (a, c), (a, d), (b, c), (b, d), (c, d)]
        .iter()
        .map(|(p, q)| (*p - *q).length_squared())
        .sum::<f64>()
        / 6.0;
    if v.is_nan() || v <= 0.0 || l2 == 0.0 {
        // A regular tet of edge l has volume l³ / (6 √2).
        let relative = (v * 6.0 * std::f64::consts::SQRT_2 / l2.powf(1.5)).max(-1e6);
        return if relative.is_nan() {
            -2.0
        } else {
            -1.0 + relative
        };
    }
    worst_dihedral_cosine(a, b, c, d).clamp(-1.0, 1.0).acos() / std::f64::consts::FRAC_PI_2
}

/// The largest absolute dihedral cosine of tet `abcd`: min(θ_min, π − θ_max) is its arccosine.
fn worst_dihedral_cosine(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    let cos = dihedral_cosines(a, b, c, d);
    cos.iter().fold(f64::NEG_INFINITY, |m, &x| m.max(x).max(-x))
}

/// Whether `tet_quality(a, b, c, d) < threshold`, for a `threshold` in `(0, 1]`: the same
/// answer, without the arccosine when the worst dihedral cosine is clearly on one side of the
/// threshold's (nearly every tet of a mesh, in the passes over all of them).
pub fn quality_below(a: DVec3, b: DVec3, c: DVec3, d: DVec3, threshold: f64) -> bool {
    let v = tet_signed_volume(a, b, c, d);
    if !(v > 0.0 && threshold > 0.0 && threshold <= 1.0) {
        return tet_quality(a, b, c, d) < threshold;
    }
    // quality = acos(worst) / (pi / 2) falls as `worst` rises; far above the rounding of
    // acos and cos, a margin decides without either.
    const MARGIN: f64 = 1e-9;
    let at_threshold = (threshold * std::f64::consts::FRAC_PI_2).cos();
    let worst = worst_dihedral_cosine(a, b, c, d);
    if worst < at_threshold - MARGIN {
        false
    } else if worst > at_threshold + MARGIN {
        true
    } else {
        tet_quality(a, b, c, d) < threshold
    }
}

/// The quality of a tet whose smallest and largest dihedral angles are `threshold_deg` and
/// `180 − threshold_deg`.
pub fn quality_at(threshold_deg: f64) -> f64 {
    threshold_deg.to_radians() / std::f64::consts::FRAC_PI_2
}

/// Moves the `movable` vertices of tets whose quality is below `quality_at(threshold_deg)`
/// (or that are inverted) to improve the worst tet around each (see the module doc).
pub fn smooth_poor_tets(
    nodes: &mut [DVec3],
    tets: &[[u32; 4]],
    freedom: &[Freedom],
    surface: Option<&dyn Projection>,
    threshold_deg: f64,
) -> SmoothReport {
    let threshold = quality_at(threshold_deg);
    let quality_of = |nodes: &[DVec3], t: &[u32; 4]| {
        let [a, b, c, d] = t.map(|n| nodes[n as usize]);
        tet_quality(a, b, c, d)
    };
    let poor = |nodes: &[DVec3]| -> Vec<u32> {
        (0..tets.len() as u32)
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&t| {
                let [a, b, c, d] = tets[t as usize].map(|n| nodes[n as usize]);
                quality_below(a, b, c, d, threshold)
            })
            .collect()
    };
    let inverted = |nodes: &[DVec3], list: &[u32]| {
        list.iter()
            .filter(|&&t| quality_of(nodes, &tets[t as usize]) < 0.0)
            .count()
    };
    let mut bad: std::collections::BTreeSet<u32> = poor(nodes).into_iter().collect();
    let mut report = SmoothReport {
        poor_before: bad.len(),
        inverted_before: inverted(nodes, &bad.iter().copied().collect::<Vec<_>>()),
        ..Default::default()
    };
    if bad.is_empty() {
        return report;
    }
    let star = NodeTets::new(nodes.len(), tets);
    let mut moved = vec![false; nodes.len()];
    // Vertices whose search failed and whose tets have not changed since.
    let mut stuck = vec![false; nodes.len()];
    for _ in 0..PASSES {
        let mut candidates: Vec<u32> = bad
            .iter()
            .flat_map(|&t| tets[t as usize])
            .filter(|&n| match freedom[n as usize] {
                Freedom::Fixed => false,
                Freedom::Free => true,
                Freedom::OnSurface => surface.is_some(),
            })
            .collect();
        candidates.sort_unstable();
        candidates.dedup();
        candidates.retain(|&v| !stuck[v as usize]);
        let mut any = false;
        for v in candidates {
            let project = |p: DVec3| match (freedom[v as usize], surface) {
                (Freedom::OnSurface, Some(surface)) => surface.project(v, p),
                _ => Some(p),
            };
            if let Some(p) = best_position(nodes, tets, star.of(v as usize), v, threshold, &project)
            {
                nodes[v as usize] = p;
                moved[v as usize] = true;
                any = true;
                for &t in star.of(v as usize) {
                    if quality_of(nodes, &tets[t as usize]) < threshold {
                        bad.insert(t);
                    } else {
                        bad.remove(&t);
                    }
                    for &n in &tets[t as usize] {
                        stuck[n as usize] = false;
                    }
                }
            } else {
                stuck[v as usize] = true;
            }
        }
        if !any || bad.is_empty() {
            break;
        }
    }
    let bad: Vec<u32> = bad.into_iter().collect();
    report.poor_after = bad.len();
    report.inverted_after = inverted(nodes, &bad);
    report.moved_vertices = moved.iter().filter(|&&m| m).count();
    report
}

/// Worst qualities this close are the same to the search, which then compares the sums.
const HAIR: f64 = 1e-12;

/// The qualities of a vertex's tets, as compared by the search.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Score {
    worst: f64,
    sum: f64,
}

impl Score {
    /// Whether `self` beats `other` by at least [`MIN_GAIN`]: in the worst quality, or with
    /// the same worst (within a hair), in the clipped sum.
    fn beats(&self, other: &Score) -> bool {
        if (self.worst - other.worst).abs() > HAIR {
            self.worst > other.worst + MIN_GAIN
        } else {
            self.sum > other.sum + MIN_GAIN
        }
    }
}

/// A better position for vertex `v` by compass search on the qualities of its `star`, or
/// `None` when none improves them. Positions are compared by their worst quality, then (so
/// that a tet `v` cannot help does not block the others) by the sum of the qualities clipped
/// at `threshold`. `project` maps a trial position to an allowed one (or refuses it).
fn best_position(
    nodes: &[DVec3],
    tets: &[[u32; 4]],
    star: &[u32],
    v: u32,
    threshold: f64,
    project: &dyn Fn(DVec3) -> Option<DVec3>,
) -> Option<DVec3> {
    let start = nodes[v as usize];
    // The score at `p`, or `None` as soon as one tet falls below `floor` (a position whose
    // worst is lower cannot beat the best so far: the rest of its star need not be computed).
    let score_above = |p: DVec3, floor: f64| {
        let (mut worst, mut sum) = (f64::INFINITY, 0.0);
        for &t in star {
            let [a, b, c, d] = tets[t as usize].map(|n| if n == v { p } else { nodes[n as usize] });
            let q = tet_quality(a, b, c, d);
            if q < floor {
                return None;
            }
            worst = worst.min(q);
            sum += q.min(threshold);
        }
        Some(Score { worst, sum })
    };
    let mut neighbours: Vec<u32> = star
        .iter()
        .flat_map(|&t| tets[t as usize])
        .filter(|&n| n != v)
        .collect();
    neighbours.sort_unstable();
    neighbours.dedup();
    if neighbours.is_empty() {
        return None;
    }
    let centroid =
        neighbours.iter().map(|&n| nodes[n as usize]).sum::<DVec3>() / neighbours.len() as f64;
    let reach = neighbours
        .iter()
        .map(|&n| (nodes[n as usize] - start).length())
        .sum::<f64>()
        / neighbours.len() as f64;
    let mut step = 0.25 * reach;
    let floor = 1e-4 * reach;
    let (mut p, mut best) = (start, score_above(start, f64::NEG_INFINITY)?);
    for _ in 0..SEARCH_STEPS {
        let to_centroid = (centroid - p).normalize_or_zero();
        let mut improved = false;
        for d in std::iter::once(to_centroid).chain(COMPASS) {
            if d == DVec3::ZERO {
                continue;
            }
            let Some(q) = project(p + step * d) else {
                continue;
            };
            let Some(value) = score_above(q, best.worst - HAIR) else {
                continue;
            };
            if value.beats(&best) {
                p = q;
                best = value;
                improved = true;
                break;
            }
        }
        if !improved {
            step *= 0.5;
            if step < floor {
                break;
            }
        }
    }
    (p != start).then_some(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quality_below_agrees_with_the_quality_everywhere_and_at_the_threshold() {
        let mut rng = crate::random::SplitMix64::new(7);
        let mut point = || DVec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64());
        let thresholds = [quality_at(5.0), quality_at(15.0), quality_at(30.0), 1.0];
        for _ in 0..20_000 {
            let [a, b, c, d] = [point(), point(), point(), point()];
            for &q in &thresholds {
                let exact = tet_quality(a, b, c, d) < q;
                assert_eq!(quality_below(a, b, c, d, q), exact);
                assert_eq!(quality_below(b, a, c, d, q), tet_quality(b, a, c, d) < q);
            }
        }
        // A tet exactly at a threshold (its own quality) and the degenerate ones.
        let (a, b, c, d) = (DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(0.3, 0.2, 0.05));
        let q = tet_quality(a, b, c, d);
        assert!(!quality_below(a, b, c, d, q));
        assert!(quality_below(a, b, c, d, q + 1e-15));
        assert!(quality_below(a, a, c, d, 0.1));
        assert!(quality_below(DVec3::NAN, b, c, d, 0.1));
    }

    #[test]
    fn quality_orders_regular_sliver_and_inverted_tets() {
        let regular = [
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(1.0, -1.0, -1.0),
            DVec3::new(-1.0, 1.0, -1.0),
            DVec3::new(-1.0, -1.0, 1.0),
        ];
        let [a, b, c, d] = regular;
        let (b, c) = if tet_signed_volume(a, b, c, d) > 0.0 {
            (b, c)
        } else {
            (c, b)
        };
        let regular = [a, b, c, d];
        let q = tet_quality(regular[0], regular[1], regular[2], regular[3]);
        assert!((q - 70.5288f64.to_radians() / std::f64::consts::FRAC_PI_2).abs() < 1e-4);
        // A sliver: four nearly coplanar points around a square.
        let sliver = [
            DVec3::new(0.0, 0.0, 0.01),
            DVec3::new(1.0, 0.0, -0.01),
            DVec3::new(1.0, 1.0, 0.01),
            DVec3::new(0.0, 1.0, -0.01),
        ];
        let s = tet_quality(sliver[0], sliver[1], sliver[2], sliver[3])
            .max(tet_quality(sliver[1], sliver[0], sliver[2], sliver[3]));
        assert!(s < 0.05, "{s}");
        let inverted = tet_quality(regular[1], regular[0], regular[2], regular[3]);
        assert!(inverted < -1.0);
        let flat = tet_quality(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0));
        assert!(flat <= -1.0);
    }

    #[test]
    fn smoothing_repairs_an_inverted_interior_vertex() {
        // An octahedron around a centre vertex: eight tets; the centre pushed far out of it
        // inverts half of them, and smoothing brings it back inside.
        let mut nodes = vec![
            DVec3::X,
            -DVec3::X,
            DVec3::Y,
            -DVec3::Y,
            DVec3::Z,
            -DVec3::Z,
            DVec3::new(0.0, 0.0, 1.6),
        ];
        let mut tets = Vec::new();
        for (a, b) in [(0, 2), (2, 1), (1, 3), (3, 0)] {
            for c in [4u32, 5] {
                let mut t = [6u32, a, b, c];
                let [p, q, r, s] = t.map(|n| nodes[n as usize]);
                let reference = [DVec3::ZERO, q, r, s];
                if tet_signed_volume(reference[0], reference[1], reference[2], reference[3]) < 0.0 {
                    t.swap(2, 3);
                }
                let _ = p;
                tets.push(t);
            }
        }
        let mut freedom = vec![Freedom::Fixed; 7];
        freedom[6] = Freedom::Free;
        let report = smooth_poor_tets(&mut nodes, &tets, &freedom, None, 15.0);
        assert!(report.inverted_before > 0, "{report:?}");
        assert_eq!(report.inverted_after, 0, "{report:?}");
        assert_eq!(report.poor_after, 0, "{report:?}");
        assert!(nodes[6].length() < 0.5, "{}", nodes[6]);
        // Fixed vertices did not move.
        assert_eq!(nodes[0], DVec3::X);
    }
}
