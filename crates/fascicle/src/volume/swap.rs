//! Topological mesh improvement: poor tets are replaced by better ones over the same nodes, by
//! *edge removal* (the tets around an interior edge become a triangulation of the ring of
//! nodes around it, the best one found by Shewchuk's dynamic program, "Two discrete
//! optimization algorithms for the topological improvement of tetrahedral meshes", 2002; a
//! ring of three is the 3-2 flip) and the *2-3 flip* (two tets across an interior face become
//! three around the edge joining their far corners): the swapping half of Freitag &
//! Ollivier-Gooch, "Tetrahedral mesh improvement using swapping and smoothing" (1997), whose
//! smoothing half is [`super::improve`].
//!
//! Smoothing moves one node at a time and cannot mend a tet whose flatness no single node's
//! move undoes: three boundary nodes left in a line on a ridge of a noisy scan (each was
//! projected onto the same input edge) make every tet holding the three flat, and no node
//! may leave the ridge. Removing the interior edge that spans the line takes those tets away.
//!
//! Only interior edges and faces change: the nodes, the boundary faces (and so their labels)
//! and the volume stay those of the input. An operation is taken when it raises the worst
//! quality ([`tet_quality`]) of the tets it replaces by at least [`MIN_GAIN`] and leaves no
//! inverted tet. Poor tets are visited in id order and replaced tets take the freed slots in
//! order, so the result does not depend on threads. O(t) for the scan over all tets (in
//! parallel), O(p r³) for `p` poor tets and rings of up to [`MAX_RING`] nodes.

use std::collections::BTreeSet;

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use super::improve::{quality_at, quality_below, tet_quality};
use crate::geom::edges::{sorted_face_edges, undirected};
use crate::geom::tetrahedron::opposite_face;

/// The largest ring of tets around an edge that edge removal tries (Shewchuk finds larger
/// rings rarely help).
const MAX_RING: usize = 8;
/// Passes over the poor tets.
const PASSES: usize = 4;
/// An operation must raise the worst quality of the tets it replaces by at least this much.
const MIN_GAIN: f64 = 1e-3;

/// What swapping did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct SwapReport {
    /// Tets below the threshold before and after.
    pub poor_before: usize,
    pub poor_after: usize,
    /// Interior edges removed (their tets retriangulated) and faces flipped 2-3.
    pub edges_removed: usize,
    pub faces_flipped: usize,
}

impl SwapReport {
    /// Whether any tet changed.
    pub fn changed(&self) -> bool {
        self.edges_removed + self.faces_flipped > 0
    }
}

/// Replaces the tets of quality below `quality_at(threshold_deg)` by better ones where an edge
/// removal or a 2-3 flip finds them (see the module doc). `boundary` is the mesh's boundary
/// faces: their edges and faces are never swapped.
pub fn swap_poor_tets(
    nodes: &[DVec3],
    tets: &mut Vec<[u32; 4]>,
    boundary: &[[u32; 3]],
    threshold_deg: f64,
) -> SwapReport {
    let threshold = quality_at(threshold_deg);
    let poor = |tets: &[[u32; 4]]| -> Vec<u32> {
        (0..tets.len() as u32)
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&t| {
                let [a, b, c, d] = tets[t as usize].map(|n| nodes[n as usize]);
                quality_below(a, b, c, d, threshold)
            })
            .collect()
    };
    let first = poor(tets);
    let mut report = SwapReport {
        poor_before: first.len(),
        ..Default::default()
    };
    if first.is_empty() {
        return report;
    }
    let mut mesh = Swapper::new(nodes, std::mem::take(tets), boundary);
    let mut candidates = first;
    for _ in 0..PASSES {
        let mut any = false;
        for t in candidates {
            if !mesh.alive[t as usize] || mesh.quality(mesh.tets[t as usize]) >= threshold {
                continue;
            }
            match mesh.improve(t) {
                Some(Swap::EdgeRemoval) => report.edges_removed += 1,
                Some(Swap::FaceFlip) => report.faces_flipped += 1,
                None => continue,
            }
            any = true;
        }
        if !any {
            break;
        }
        candidates = mesh.poor_alive(threshold);
    }
    *tets = mesh.finish();
    report.poor_after = poor(tets).len();
    report
}

/// The kind of operation taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Swap {
    EdgeRemoval,
    FaceFlip,
}

/// A proposed operation: the tets it removes, the ones it adds, and the worst quality of each.
struct Proposal {
    kind: Swap,
    old: Vec<u32>,
    new: Vec<[u32; 4]>,
    old_worst: f64,
    new_worst: f64,
}

/// The tet mesh being swapped: tets (a removed one keeps its slot, marked dead, until
/// [`Swapper::finish`]) and the tets around each node.
struct Swapper<'a> {
    nodes: &'a [DVec3],
    tets: Vec<[u32; 4]>,
    alive: Vec<bool>,
    node_tets: Vec<Vec<u32>>,
    boundary_edges: BTreeSet<(u32, u32)>,
}

impl<'a> Swapper<'a> {
    fn new(nodes: &'a [DVec3], tets: Vec<[u32; 4]>, boundary: &[[u32; 3]]) -> Self {
        let mut node_tets = vec![Vec::new(); nodes.len()];
        for (i, t) in tets.iter().enumerate() {
            for &n in t {
                node_tets[n as usize].push(i as u32);
            }
        }
        Swapper {
            nodes,
            alive: vec![true; tets.len()],
            tets,
            node_tets,
            boundary_edges: sorted_face_edges(boundary).into_iter().collect(),
        }
    }

    fn quality(&self, t: [u32; 4]) -> f64 {
        let [a, b, c, d] = t.map(|n| self.nodes[n as usize]);
        tet_quality(a, b, c, d)
    }

    fn worst(&self, tets: impl IntoIterator<Item = [u32; 4]>) -> f64 {
        tets.into_iter()
            .map(|t| self.quality(t))
            .fold(f64::INFINITY, f64::min)
    }

    /// The live tets below `threshold`, in id order. O(t), in parallel.
    fn poor_alive(&self, threshold: f64) -> Vec<u32> {
        (0..self.tets.len() as u32)
            .into_par_iter()
            .with_min_len(4096)
            .filter(|&t| {
                let [a, b, c, d] = self.tets[t as usize].map(|n| self.nodes[n as usize]);
                self.alive[t as usize] && quality_below(a, b, c, d, threshold)
            })
            .collect()
    }

    /// Takes the best operation on tet `t`'s edges and faces that improves it, if any.
    fn improve(&mut self, t: u32) -> Option<Swap> {
        let tet = self.tets[t as usize];
        let edges = (0..4).flat_map(|i| (i + 1..4).map(move |j| (tet[i], tet[j])));
        let removals = edges.filter_map(|(a, b)| self.edge_removal(a, b));
        let flips = (0..4).filter_map(|i| self.face_flip(t, i));
        // The first of the best, in the order tried (edges, then faces).
        let best = removals
            .chain(flips)
            .filter(|p| p.new_worst > 0.0 && p.new_worst >= p.old_worst + MIN_GAIN)
            .reduce(|best, p| {
                if p.new_worst > best.new_worst {
                    p
                } else {
                    best
                }
            });
        let best = best?;
        let kind = best.kind;
        self.replace(&best.old, &best.new);
        Some(kind)
    }

    /// The live tets holding both `a` and `b`.
    fn around(&self, a: u32, b: u32) -> Vec<u32> {
        self.node_tets[a as usize]
            .iter()
            .copied()
            .filter(|&t| self.tets[t as usize].contains(&b))
            .collect()
    }

    /// Edge removal of `ab`: the tets around it replaced by the best triangulation of their
    /// ring. `None` for a boundary edge, a ring that does not close or one too large.
    fn edge_removal(&self, a: u32, b: u32) -> Option<Proposal> {
        if self.boundary_edges.contains(&undirected(a, b)) {
            return None;
        }
        let old = self.around(a, b);
        let ring = edge_ring(&self.tets, &old, a, b)?;
        let (new_worst, new) = triangulate_ring(self.nodes, a, b, &ring);
        Some(Proposal {
            kind: Swap::EdgeRemoval,
            old_worst: self.worst(old.iter().map(|&t| self.tets[t as usize])),
            old,
            new,
            new_worst,
        })
    }

    /// The 2-3 flip of tet `t`'s face opposite its corner `i` with the tet across it.
    fn face_flip(&self, t: u32, i: usize) -> Option<Proposal> {
        let tet = self.tets[t as usize];
        let [u, v, w] = opposite_face(tet, i);
        let d = tet[i];
        let other = self
            .around(u, v)
            .into_iter()
            .find(|&x| x != t && self.tets[x as usize].contains(&w))?;
        let e = *self.tets[other as usize]
            .iter()
            .find(|&&n| n != u && n != v && n != w)?;
        let new = vec![[u, v, d, e], [v, w, d, e], [w, u, d, e]];
        Some(Proposal {
            kind: Swap::FaceFlip,
            old_worst: self.worst([tet, self.tets[other as usize]]),
            old: vec![t, other],
            new_worst: self.worst(new.iter().copied()),
            new,
        })
    }

    /// Removes the tets `old` and adds `new`, in `old`'s slots first.
    fn replace(&mut self, old: &[u32], new: &[[u32; 4]]) {
        for &t in old {
            self.alive[t as usize] = false;
            for n in self.tets[t as usize] {
                self.node_tets[n as usize].retain(|&x| x != t);
            }
        }
        let mut slots = old.iter().copied();
        for &tet in new {
            let slot = slots.next().unwrap_or_else(|| {
                self.tets.push(tet);
                self.alive.push(false);
                self.tets.len() as u32 - 1
            });
            self.tets[slot as usize] = tet;
            self.alive[slot as usize] = true;
            for n in tet {
                self.node_tets[n as usize].push(slot);
            }
        }
    }

    /// The live tets, in slot order.
    fn finish(self) -> Vec<[u32; 4]> {
        self.tets
            .into_iter()
            .zip(self.alive)
            .filter_map(|(t, alive)| alive.then_some(t))
            .collect()
    }
}

/// Whether `[a, b, x, y]` is an even permutation of the positively oriented tet `t` (so that
/// it is positively oriented too).
fn even_permutation(t: [u32; 4], order: [u32; 4]) -> bool {
    let position = order.map(|n| t.iter().position(|&m| m == n).unwrap_or(0));
    let inversions = (0..4)
        .flat_map(|i| (i + 1..4).map(move |j| (i, j)))
        .filter(|&(i, j)| position[i] > position[j])
        .count();
    inversions % 2 == 0
}

/// The ring of nodes around edge `ab` through the tets `around` (each holding `a` and `b`),
/// ordered so that every `(a, b, r[k], r[k + 1])` is positively oriented; `None` unless the
/// tets close one ring of 3 to [`MAX_RING`] distinct nodes.
fn edge_ring(tets: &[[u32; 4]], around: &[u32], a: u32, b: u32) -> Option<Vec<u32>> {
    if around.len() < 3 || around.len() > MAX_RING {
        return None;
    }
    let links: Vec<(u32, u32)> = around
        .iter()
        .map(|&t| {
            let tet = tets[t as usize];
            let mut others = tet.iter().copied().filter(|&n| n != a && n != b);
            let (x, y) = (others.next().unwrap_or(a), others.next().unwrap_or(a));
            if even_permutation(tet, [a, b, x, y]) {
                (x, y)
            } else {
                (y, x)
            }
        })
        .collect();
    let mut ring = vec![links[0].0];
    let mut next = links[0].1;
    while next != ring[0] {
        if ring.len() == links.len() {
            return None;
        }
        ring.push(next);
        next = links.iter().find(|l| l.0 == next)?.1;
    }
    let mut distinct = ring.clone();
    distinct.sort_unstable();
    distinct.dedup();
    (ring.len() == links.len() && distinct.len() == ring.len()).then_some(ring)
}

/// The triangulation of `ring` (around edge `ab`, oriented as [`edge_ring`] gives it) whose
/// tets, each triangle joined to `a` and to `b`, have the best worst quality; with that
/// quality. Shewchuk's O(m³) dynamic program over the sub-polygons `ring[i..=j]`.
fn triangulate_ring(nodes: &[DVec3], a: u32, b: u32, ring: &[u32]) -> (f64, Vec<[u32; 4]>) {
    let m = ring.len();
    let pair = |i: usize, k: usize, j: usize| {
        let (ri, rk, rj) = (ring[i], ring[k], ring[j]);
        [[rk, ri, rj, a], [ri, rk, rj, b]]
    };
    let quality = |t: [u32; 4]| {
        let [p, q, r, s] = t.map(|n| nodes[n as usize]);
        tet_quality(p, q, r, s)
    };
    // best[i][j]: the best worst quality of ring[i..=j]'s triangulations; split[i][j] its apex.
    let mut best = vec![vec![f64::INFINITY; m]; m];
    let mut split = vec![vec![0usize; m]; m];
    for span in 2..m {
        for i in 0..m - span {
            let j = i + span;
            best[i][j] = f64::NEG_INFINITY;
            for k in i + 1..j {
                let [ta, tb] = pair(i, k, j);
                let q = best[i][k].min(best[k][j]).min(quality(ta)).min(quality(tb));
                if q > best[i][j] {
                    best[i][j] = q;
                    split[i][j] = k;
                }
            }
        }
    }
    let mut tets = Vec::with_capacity(2 * (m - 2));
    let mut stack = vec![(0, m - 1)];
    while let Some((i, j)) = stack.pop() {
        if j - i < 2 {
            continue;
        }
        let k = split[i][j];
        tets.extend(pair(i, k, j));
        stack.extend([(i, k), (k, j)]);
    }
    (best[0][m - 1], tets)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::quality::dihedral_angles_deg;
    use crate::volume::tet_signed_volume;

    fn volume(nodes: &[DVec3], tets: &[[u32; 4]]) -> f64 {
        tets.iter()
            .map(|t| {
                let [a, b, c, d] = t.map(|n| nodes[n as usize]);
                tet_signed_volume(a, b, c, d)
            })
            .sum()
    }

    fn min_dihedral(nodes: &[DVec3], tets: &[[u32; 4]]) -> f64 {
        tets.iter()
            .flat_map(|t| {
                let [a, b, c, d] = t.map(|n| nodes[n as usize]);
                dihedral_angles_deg(a, b, c, d)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// The boundary faces of a tet set: faces held by one tet, outward.
    fn boundary_of(tets: &[[u32; 4]]) -> Vec<[u32; 3]> {
        let mut faces: Vec<([u32; 3], [u32; 3])> = tets
            .iter()
            .flat_map(|&t| (0..4).map(move |i| opposite_face(t, i)))
            .map(|f| {
                let mut key = f;
                key.sort_unstable();
                (key, f)
            })
            .collect();
        faces.sort_unstable();
        let mut out = Vec::new();
        let mut i = 0;
        while i < faces.len() {
            let j = (i..faces.len())
                .find(|&j| faces[j].0 != faces[i].0)
                .unwrap_or(faces.len());
            if j - i == 1 {
                // The same face whichever corner it starts from: the smallest first.
                let f = faces[i].1;
                let k = (0..3).min_by_key(|&k| f[k]).unwrap_or(0);
                out.push([f[k], f[(k + 1) % 3], f[(k + 2) % 3]]);
            }
            i = j;
        }
        out.sort_unstable();
        out
    }

    /// `m` tets around the edge from `a` (top) to `b` (bottom) through a ring of radius 1.
    fn ring_of(m: usize, height: f64) -> (Vec<DVec3>, Vec<[u32; 4]>) {
        let mut nodes = vec![DVec3::new(0.0, 0.0, height), DVec3::new(0.0, 0.0, -height)];
        for k in 0..m {
            // Clockwise seen from a, so that (a, b, r[k], r[k + 1]) is positive.
            let phi = -(k as f64) * std::f64::consts::TAU / m as f64;
            nodes.push(DVec3::new(phi.cos(), phi.sin(), 0.0));
        }
        let tets = (0..m as u32)
            .map(|k| [0, 1, 2 + k, 2 + (k + 1) % m as u32])
            .collect();
        (nodes, tets)
    }

    #[test]
    fn even_permutations_keep_the_orientation() {
        let t = [4, 7, 1, 9];
        assert!(even_permutation(t, [4, 7, 1, 9]));
        assert!(!even_permutation(t, [7, 4, 1, 9]));
        assert!(even_permutation(t, [7, 4, 9, 1]));
        assert!(even_permutation(t, [1, 9, 4, 7]));
    }

    #[test]
    fn a_long_edge_through_three_tets_becomes_two_tets_3_2() {
        // The edge is far longer than the ring is wide: three thin tets around it.
        let (nodes, mut tets) = ring_of(3, 4.0);
        assert!(tets.iter().all(|t| {
            let [a, b, c, d] = t.map(|n| nodes[n as usize]);
            tet_signed_volume(a, b, c, d) > 0.0
        }));
        let before = min_dihedral(&nodes, &tets);
        let vol = volume(&nodes, &tets);
        let outside = boundary_of(&tets);
        let r = swap_poor_tets(&nodes, &mut tets, &outside, 20.0);
        assert_eq!((r.edges_removed, tets.len()), (1, 2), "{r:?}");
        assert!(min_dihedral(&nodes, &tets) > before, "{before}");
        assert!((volume(&nodes, &tets) - vol).abs() < 1e-12 * vol);
        assert_eq!(boundary_of(&tets), outside);
    }

    /// The best worst quality over every triangulation of `ring[i..=j]`, by enumeration.
    fn brute_force(nodes: &[DVec3], a: u32, b: u32, ring: &[u32], i: usize, j: usize) -> f64 {
        if j - i < 2 {
            return f64::INFINITY;
        }
        (i + 1..j)
            .map(|k| {
                let (ri, rk, rj) = (ring[i], ring[k], ring[j]);
                let q = |t: [u32; 4]| {
                    let [p, q, r, s] = t.map(|n| nodes[n as usize]);
                    tet_quality(p, q, r, s)
                };
                q([rk, ri, rj, a])
                    .min(q([ri, rk, rj, b]))
                    .min(brute_force(nodes, a, b, ring, i, k))
                    .min(brute_force(nodes, a, b, ring, k, j))
            })
            .fold(f64::NEG_INFINITY, f64::max)
    }

    #[test]
    fn rings_are_triangulated_for_the_best_worst_tet() {
        for m in 3..=MAX_RING {
            let (mut nodes, tets) = ring_of(m, 1.5);
            // An uneven ring, so that the triangulations differ.
            for (k, p) in nodes.iter_mut().enumerate().skip(2) {
                let r = 0.6 + 0.4 * ((k * 7919) % 11) as f64 / 11.0;
                *p = DVec3::new(
                    p.x * r,
                    p.y * r,
                    0.2 * ((k * 104_729) % 5) as f64 / 5.0 - 0.1,
                );
            }
            let ring: Vec<u32> = (2..2 + m as u32).collect();
            let around: Vec<u32> = (0..m as u32).collect();
            assert_eq!(
                edge_ring(&tets, &around, 0, 1),
                Some(ring.clone()),
                "m = {m}"
            );
            let (worst, new) = triangulate_ring(&nodes, 0, 1, &ring);
            let expected = brute_force(&nodes, 0, 1, &ring, 0, m - 1);
            assert_eq!(worst, expected, "m = {m}");
            assert_eq!(new.len(), 2 * (m - 2), "m = {m}");
            assert!(worst > 0.0, "m = {m}: every new tet positive");
            assert!(
                (volume(&nodes, &new) - volume(&nodes, &tets)).abs() < 1e-12,
                "m = {m}"
            );
            assert_eq!(boundary_of(&new), boundary_of(&tets), "m = {m}");
        }
    }

    #[test]
    fn a_flat_pair_across_a_face_becomes_three_tets_2_3() {
        // Two tets across a wide triangle, each far flatter than the three around the edge
        // joining their apexes.
        let nodes = vec![
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(3.0, 0.0, 0.0),
            DVec3::new(1.5, 2.6, 0.0),
            DVec3::new(1.5, 0.87, 0.2),
            DVec3::new(1.5, 0.87, -0.2),
        ];
        // (0, 1, 2) has its normal up: the apex above is on the positive side of it.
        let mut tets = vec![[0, 1, 2, 3], [1, 0, 2, 4]];
        let before = min_dihedral(&nodes, &tets);
        let vol = volume(&nodes, &tets);
        let outside = boundary_of(&tets);
        let r = swap_poor_tets(&nodes, &mut tets, &outside, 20.0);
        assert_eq!((r.faces_flipped, tets.len()), (1, 3), "{r:?}");
        assert!(min_dihedral(&nodes, &tets) > before + 5.0, "{before}");
        assert!((volume(&nodes, &tets) - vol).abs() < 1e-12 * vol);
        assert_eq!(boundary_of(&tets), outside);
    }

    #[test]
    fn three_nodes_in_a_line_lose_their_flat_tets() {
        // The ridge case: m lies on the segment ab (all three on the boundary), and the edge
        // ab runs inside through a ring that holds m; the tets holding the line are flat.
        let (mut nodes, mut tets) = ring_of(6, 0.5);
        let (a, b) = (nodes[0], nodes[1]);
        nodes[2] = a + 0.3 * (b - a);
        // Each flat tet is (a, b, m, x): it keeps its orientation only as a sliver of zero
        // volume; the quality sees it flat.
        let flat = tets
            .iter()
            .filter(|t| {
                let [p, q, r, s] = t.map(|n| nodes[n as usize]);
                tet_quality(p, q, r, s) < 0.01
            })
            .count();
        assert_eq!(flat, 2);
        let outside = boundary_of(&tets);
        let vol = volume(&nodes, &tets);
        let r = swap_poor_tets(&nodes, &mut tets, &outside, 10.0);
        assert_eq!(r.poor_after, 0, "{r:?}");
        assert!(min_dihedral(&nodes, &tets) > 10.0);
        assert!((volume(&nodes, &tets) - vol).abs() < 1e-12 * vol);
        assert_eq!(boundary_of(&tets), outside);
    }

    #[test]
    fn boundary_edges_and_faces_are_never_swapped() {
        let (nodes, mut tets) = ring_of(3, 4.0);
        let before = tets.clone();
        // Declare the edge itself a boundary edge (as if the ring were open to the outside).
        let boundary = vec![[0, 1, 2]];
        let r = swap_poor_tets(&nodes, &mut tets, &boundary, 20.0);
        assert_eq!(r.edges_removed, 0, "{r:?}");
        // The 2-3 flips of its faces would invert tets: nothing is taken.
        assert_eq!(tets, before);
    }

    #[test]
    fn good_meshes_are_left_as_they_are() {
        let (nodes, mut tets) = ring_of(4, 1.0);
        let before = tets.clone();
        let r = swap_poor_tets(&nodes, &mut tets, &boundary_of(&before), 10.0);
        assert_eq!(r, SwapReport::default());
        assert_eq!(tets, before);
    }
}
