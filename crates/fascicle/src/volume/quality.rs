//! Tetrahedron quality: dihedral angles, the normalized radius ratio, the mean ratio, and
//! mesh-wide summaries.
//!
//! The dihedral angle at an edge is the angle between the two faces meeting there (180° minus
//! the angle between their outward normals). The normalized radius ratio `3 r_in / r_circ` is 1
//! for the regular tetrahedron and 0 for a degenerate one (Shewchuk, "What is a good linear
//! finite element?", 2002); the mesh file's `quality` array holds it. The mean ratio (Liu & Joe
//! 1994) is 1 for the regular tetrahedron too; the field file's `quality` array holds it. All
//! are O(1) per tet; the summary is O(n), in parallel.

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use super::TetMesh;

/// The six dihedral angles of tetrahedron `abcd`, in degrees, at edges ab, ac, ad, bc, bd, cd.
/// A degenerate tet gives NaN or 0/180 values.
pub fn dihedral_angles_deg(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> [f64; 6] {
    dihedral_cosines(a, b, c, d).map(|cos| cos.clamp(-1.0, 1.0).acos().to_degrees())
}

/// Cosines of the six dihedral angles (same order as [`dihedral_angles_deg`]).
pub fn dihedral_cosines(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> [f64; 6] {
    // Outward-or-inward normals of the faces opposite each corner (consistent sign).
    let n = [
        (c - b).cross(d - b), // opposite a
        (d - a).cross(c - a), // opposite b
        (b - a).cross(d - a), // opposite c
        (c - a).cross(b - a), // opposite d
    ];
    // The edge ij is shared by the faces opposite the other two corners k, l.
    let len = n.map(|x| x.length());
    let pair = |k: usize, l: usize| -n[k].dot(n[l]) / (len[k] * len[l]);
    [
        pair(2, 3), // ab
        pair(1, 3), // ac
        pair(1, 2), // ad
        pair(0, 3), // bc
        pair(0, 2), // bd
        pair(0, 1), // cd
    ]
}

/// Normalized radius ratio `3 r_in / r_circ` of tetrahedron `abcd`, in `[0, 1]` (1 regular,
/// 0 flat); negative for an inverted tet.
pub fn radius_ratio(a: DVec3, b: DVec3, c: DVec3, d: DVec3) -> f64 {
    let (u, v, w) = (b - a, c - a, d - a);
    let det = u.dot(v.cross(w));
    let volume6 = det; // six times the signed volume
    let area2 = (v - u).cross(w - u).length()
        + u.cross(v).length()
        + v.cross(w).length()
        + w.cross(u).length(); // twice the total face area
    if area2 == 0.0 || det == 0.0 {
        return 0.0;
    }
    // r_in = 3V / A = volume6 / area2.
    let r_in = volume6 / area2;
    // Circumcentre offset from a: (|u|²(v×w) + |v|²(w×u) + |w|²(u×v)) / (2 det).
    let num = u.length_squared() * v.cross(w)
        + v.length_squared() * w.cross(u)
        + w.length_squared() * u.cross(v);
    let r_circ = num.length() / (2.0 * det.abs());
    3.0 * r_in / r_circ
}

/// Mean-ratio quality `12 (3 |V|)^(2/3) / Σ lᵢ²` of the tet with corners `p` (Liu & Joe
/// 1994): 1 for the regular tet, towards 0 for slivers and needles, 0 for a flat or inverted
/// tet. The `quality` cell data of the field file.
pub fn mean_ratio(p: [DVec3; 4]) -> f64 {
    let v = super::tet_signed_volume(p[0], p[1], p[2], p[3]);
    if v.is_nan() || v <= 0.0 {
        return 0.0;
    }
    let mut s = 0.0;
    for i in 0..4 {
        for j in i + 1..4 {
            s += (p[i] - p[j]).length_squared();
        }
    }
    if s > 0.0 {
        (12.0 * (3.0 * v).powf(2.0 / 3.0) / s).min(1.0)
    } else {
        0.0
    }
}

/// Mesh-wide quality: the dihedral range, the radius-ratio range, and a dihedral histogram.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct QualitySummary {
    pub min_dihedral_deg: f64,
    pub max_dihedral_deg: f64,
    pub min_radius_ratio: f64,
    pub mean_radius_ratio: f64,
    /// Tets whose signed volume is not positive (0 for a valid mesh).
    pub inverted_tets: usize,
    /// Counts of dihedral angles in 18 bins of 10 degrees (0–10, …, 170–180).
    pub dihedral_histogram: Vec<u64>,
}

/// The dihedral range a mesh should hold for FE solvers: tets with an angle outside it are
/// reported ([`poor_tets`]).
pub const FE_MIN_DIHEDRAL_DEG: f64 = 10.0;
/// The largest dihedral angle of the FE range.
pub const FE_MAX_DIHEDRAL_DEG: f64 = 170.0;

/// The tets with a dihedral angle outside `min_deg`-`max_deg`: how many, the worst angle (the
/// one farthest outside) and the worst tet's centroid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoorTets {
    pub count: usize,
    pub worst_deg: f64,
    pub at: DVec3,
    /// When the worst angle lies at an edge of the boundary: the surface's own angle there.
    pub fold: Option<Fold>,
}

/// A boundary edge's fold: the angle the surface makes at it inside the mesh (the sum of the
/// dihedral angles at the edge of the tets around it) and how many tets share it. A fold of
/// 20 degrees shared by two tets leaves one of them at 10 degrees or less wherever the nodes
/// go.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fold {
    pub angle_deg: f64,
    pub tets: usize,
}

/// The corner pairs of a tet's edges, in the order of [`dihedral_angles_deg`].
const EDGE_CORNERS: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];

/// The tets of `mesh` with a dihedral angle outside `min_deg`-`max_deg` (`None` when every
/// tet holds the range). O(n), parallel; the worst is the lowest-numbered on ties, so the
/// result does not depend on the thread count.
pub fn poor_tets(mesh: &TetMesh, min_deg: f64, max_deg: f64) -> Option<PoorTets> {
    let scored: Vec<(usize, f64, f64)> = (0..mesh.tets.len())
        .into_par_iter()
        .with_min_len(1024)
        .filter_map(|t| {
            let [a, b, c, d] = mesh.corners(t);
            let angles = dihedral_angles_deg(a, b, c, d);
            let low = angles.iter().copied().fold(f64::INFINITY, f64::min);
            let high = angles.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let below = if low.is_nan() { max_deg } else { min_deg - low };
            let above = high - max_deg;
            let outside = below.max(above);
            (outside > 0.0).then_some((t, outside, if below >= above { low } else { high }))
        })
        .collect();
    let &(worst, _, angle) = scored
        .iter()
        .min_by(|x, y| y.1.total_cmp(&x.1).then(x.0.cmp(&y.0)))?;
    let [a, b, c, d] = mesh.corners(worst);
    let angles = dihedral_angles_deg(a, b, c, d);
    let edge = (0..6).find(|&e| angles[e] == angle).map(|e| {
        let (i, j) = EDGE_CORNERS[e];
        (mesh.tets[worst][i], mesh.tets[worst][j])
    });
    Some(PoorTets {
        count: scored.len(),
        worst_deg: if angle.is_nan() { 0.0 } else { angle },
        at: (a + b + c + d) / 4.0,
        fold: edge.and_then(|(u, v)| boundary_fold(mesh, u, v)),
    })
}

/// The fold of the boundary at edge `uv` ([`Fold`]), or `None` when `uv` is not an edge of a
/// boundary face. O(t + f), in parallel (asked for one edge, the worst tet's).
fn boundary_fold(mesh: &TetMesh, u: u32, v: u32) -> Option<Fold> {
    let on_boundary = mesh
        .faces
        .par_iter()
        .any(|f| f.contains(&u) && f.contains(&v));
    if !on_boundary {
        return None;
    }
    let angles: Vec<f64> = (0..mesh.tets.len())
        .into_par_iter()
        .with_min_len(4096)
        .filter_map(|t| {
            let tet = mesh.tets[t];
            let i = tet.iter().position(|&n| n == u)?;
            let j = tet.iter().position(|&n| n == v)?;
            let e = EDGE_CORNERS
                .iter()
                .position(|&c| c == (i.min(j), i.max(j)))?;
            let [a, b, c, d] = mesh.corners(t);
            Some(dihedral_angles_deg(a, b, c, d)[e])
        })
        .collect();
    Some(Fold {
        angle_deg: angles.iter().sum(),
        tets: angles.len(),
    })
}

/// Per-tet radius ratio of every tet (the VTU `quality` array), in parallel: O(n).
pub fn radius_ratios(mesh: &TetMesh) -> Vec<f64> {
    (0..mesh.tets.len())
        .into_par_iter()
        .with_min_len(1024)
        .map(|t| {
            let [a, b, c, d] = mesh.corners(t);
            radius_ratio(a, b, c, d)
        })
        .collect()
}

#[derive(Clone)]
struct Acc {
    /// Cosine of the smallest and of the largest dihedral angle.
    max_cos: f64,
    min_cos: f64,
    min_r: f64,
    sum_r: f64,
    inverted: usize,
    hist: [u64; 18],
}

impl Acc {
    fn empty() -> Self {
        Acc {
            max_cos: f64::NEG_INFINITY,
            min_cos: f64::INFINITY,
            min_r: f64::INFINITY,
            sum_r: 0.0,
            inverted: 0,
            hist: [0; 18],
        }
    }

    fn add(mut self, corners: [DVec3; 4], bins: &[f64; 17]) -> Self {
        let [a, b, c, d] = corners;
        let v = super::tet_signed_volume(a, b, c, d);
        if v.is_nan() || v <= 0.0 {
            self.inverted += 1;
        }
        // Track cosines (the angle decreases as the cosine grows); acos only at the end.
        for cos in dihedral_cosines(a, b, c, d) {
            let cos = if cos.is_nan() { 1.0 } else { cos };
            self.max_cos = self.max_cos.max(cos);
            self.min_cos = self.min_cos.min(cos);
            // bins[k] = cos(10 (k + 1) degrees), decreasing.
            let bin = bins.partition_point(|&edge| cos < edge);
            self.hist[bin] += 1;
        }
        let r = radius_ratio(a, b, c, d);
        self.min_r = self.min_r.min(r);
        self.sum_r += r;
        self
    }

    fn merge(mut self, o: Acc) -> Self {
        self.max_cos = self.max_cos.max(o.max_cos);
        self.min_cos = self.min_cos.min(o.min_cos);
        self.min_r = self.min_r.min(o.min_r);
        self.sum_r += o.sum_r;
        self.inverted += o.inverted;
        for (h, x) in self.hist.iter_mut().zip(o.hist) {
            *h += x;
        }
        self
    }
}

/// The quality summary of a mesh (an empty mesh gives zeros). O(n), parallel; the sums are
/// reduced in fixed chunks so the result does not depend on the thread count.
pub fn summarize(mesh: &TetMesh) -> QualitySummary {
    const CHUNK: usize = 4096;
    let n = mesh.tets.len();
    let mut bins = [0.0; 17];
    for (k, b) in bins.iter_mut().enumerate() {
        *b = (10.0 * (k + 1) as f64).to_radians().cos();
    }
    let partial: Vec<Acc> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            (c * CHUNK..((c + 1) * CHUNK).min(n))
                .fold(Acc::empty(), |acc, t| acc.add(mesh.corners(t), &bins))
        })
        .collect();
    let acc = partial.into_iter().fold(Acc::empty(), Acc::merge);
    if n == 0 {
        return QualitySummary {
            min_dihedral_deg: 0.0,
            max_dihedral_deg: 0.0,
            min_radius_ratio: 0.0,
            mean_radius_ratio: 0.0,
            inverted_tets: 0,
            dihedral_histogram: vec![0; 18],
        };
    }
    QualitySummary {
        min_dihedral_deg: acc.max_cos.clamp(-1.0, 1.0).acos().to_degrees(),
        max_dihedral_deg: acc.min_cos.clamp(-1.0, 1.0).acos().to_degrees(),
        min_radius_ratio: acc.min_r,
        mean_radius_ratio: acc.sum_r / n as f64,
        inverted_tets: acc.inverted,
        dihedral_histogram: acc.hist.to_vec(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::structured::box_mesh;

    #[test]
    fn poor_tets_are_counted_with_the_worst_angle_and_where_it_is() {
        let good = box_mesh(DVec3::ZERO, DVec3::ONE, [2, 2, 2], |_| {
            crate::geom::Label::Free
        });
        assert_eq!(
            poor_tets(&good, FE_MIN_DIHEDRAL_DEG, FE_MAX_DIHEDRAL_DEG),
            None
        );
        // A sliver: four nearly coplanar corners of a square, lifted 0.01 apart.
        let mut m = good.clone();
        let base = m.nodes.len() as u32;
        m.nodes.extend([
            DVec3::new(10.0, 0.0, 0.0),
            DVec3::new(11.0, 0.0, 0.0),
            DVec3::new(11.0, 1.0, 0.01),
            DVec3::new(10.0, 1.0, -0.01),
        ]);
        let mut sliver = [base, base + 1, base + 2, base + 3];
        let [a, b, c, d] = sliver.map(|v| m.nodes[v as usize]);
        if crate::volume::tet_signed_volume(a, b, c, d) < 0.0 {
            sliver.swap(2, 3);
        }
        m.tets.push(sliver);
        m.tet_group.push(0);
        let poor = poor_tets(&m, FE_MIN_DIHEDRAL_DEG, FE_MAX_DIHEDRAL_DEG).unwrap();
        assert_eq!(poor.count, 1);
        let angles = {
            let [a, b, c, d] = m.corners(m.tets.len() - 1);
            dihedral_angles_deg(a, b, c, d)
        };
        let worst = angles
            .iter()
            .copied()
            .max_by(|x, y| (x - 90.0).abs().total_cmp(&(y - 90.0).abs()))
            .unwrap();
        assert!((poor.worst_deg - worst).abs() < 1e-9, "{poor:?} {angles:?}");
        assert!(poor.worst_deg < 5.0 || poor.worst_deg > 175.0);
        assert!((poor.at - DVec3::new(10.5, 0.5, 0.0)).length() < 1e-12);
        // The sliver is no part of the boundary faces: no fold is named.
        assert_eq!(poor.fold, None);
        // With a looser range the same tets pass or fail as their angles say.
        assert_eq!(poor_tets(&m, 0.0, 180.0), None);
    }

    #[test]
    fn a_poor_tet_on_a_sharp_fold_of_the_boundary_names_the_fold() {
        // Two tets share the boundary edge from (0, 0, 0) to (0, 0, 1), where the surface
        // folds to 16 degrees: 8 each.
        let at = |deg: f64| {
            let r = deg.to_radians();
            DVec3::new(r.cos(), r.sin(), 0.5)
        };
        let nodes = vec![DVec3::ZERO, DVec3::Z, at(0.0), at(8.0), at(16.0)];
        let mut tets = vec![[0, 1, 2, 3], [0, 1, 3, 4]];
        for t in &mut tets {
            let [a, b, c, d] = t.map(|n| nodes[n as usize]);
            if crate::volume::tet_signed_volume(a, b, c, d) < 0.0 {
                t.swap(2, 3);
            }
        }
        let faces = vec![
            [0, 1, 2],
            [0, 4, 1],
            [0, 2, 3],
            [0, 3, 4],
            [1, 3, 2],
            [1, 4, 3],
        ];
        let labels = vec![crate::geom::Label::Free; faces.len()];
        let m = TetMesh::with_labels(nodes, tets, faces, labels);
        let poor = poor_tets(&m, FE_MIN_DIHEDRAL_DEG, FE_MAX_DIHEDRAL_DEG).unwrap();
        assert_eq!(poor.count, 2);
        assert!((poor.worst_deg - 8.0).abs() < 1e-9, "{poor:?}");
        let fold = poor.fold.unwrap();
        assert_eq!(fold.tets, 2);
        assert!((fold.angle_deg - 16.0).abs() < 1e-9, "{fold:?}");
    }

    #[test]
    fn mean_ratio_is_one_for_the_regular_tet_and_zero_for_a_flat_one() {
        let s = 1.0 / 2f64.sqrt();
        let regular = [
            DVec3::new(1.0, 0.0, -s),
            DVec3::new(-1.0, 0.0, -s),
            DVec3::new(0.0, 1.0, s),
            DVec3::new(0.0, -1.0, s),
        ];
        let q =
            mean_ratio(regular).max(mean_ratio([regular[1], regular[0], regular[2], regular[3]]));
        assert!((q - 1.0).abs() < 1e-12, "{q}");
        let flat = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)];
        assert_eq!(mean_ratio(flat), 0.0);
        // A Kuhn tet of the unit cube: edges 1,1,1,sqrt2,sqrt2,sqrt3 -> 12 (1/2)^(2/3) / 10.
        let kuhn = [DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::ONE];
        let expect = 12.0 * 0.5f64.powf(2.0 / 3.0) / 10.0;
        let q = mean_ratio(kuhn).max(mean_ratio([kuhn[0], kuhn[2], kuhn[1], kuhn[3]]));
        assert!((q - expect).abs() < 1e-12);
    }

    fn regular() -> [DVec3; 4] {
        [
            DVec3::new(1.0, 1.0, 1.0),
            DVec3::new(1.0, -1.0, -1.0),
            DVec3::new(-1.0, 1.0, -1.0),
            DVec3::new(-1.0, -1.0, 1.0),
        ]
    }

    #[test]
    fn regular_tet_has_equal_dihedrals_and_unit_radius_ratio() {
        let [a, b, c, d] = regular();
        let expected = (1.0f64 / 3.0).acos().to_degrees();
        for angle in dihedral_angles_deg(a, b, c, d) {
            assert!((angle - expected).abs() < 1e-9, "{angle}");
        }
        assert!((radius_ratio(a, b, c, d).abs() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn corner_tet_has_right_dihedrals_at_the_corner() {
        let angles = dihedral_angles_deg(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z);
        // Edges at the origin (ab, ac, ad) meet at right angles.
        for angle in &angles[..3] {
            assert!((angle - 90.0).abs() < 1e-9);
        }
        let r = radius_ratio(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z);
        assert!(r > 0.7 && r < 0.75, "{r}");
        let flat = radius_ratio(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0));
        assert_eq!(flat, 0.0);
    }

    #[test]
    fn kuhn_box_mesh_summary() {
        let m = box_mesh(DVec3::ZERO, DVec3::ONE, [2, 2, 2], |_| crate::Label::Free);
        let s = summarize(&m);
        assert_eq!(s.inverted_tets, 0);
        assert!((s.min_dihedral_deg - 45.0).abs() < 1e-9);
        assert!((s.max_dihedral_deg - 90.0).abs() < 1e-9);
        assert_eq!(s.dihedral_histogram.iter().sum::<u64>(), 6 * 48);
        assert_eq!(radius_ratios(&m).len(), 48);
    }
}
