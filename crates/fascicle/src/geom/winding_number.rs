//! Generalized winding number of a triangle soup and the signed distance built on it.
//!
//! The winding number `w(q)` of a closed, outward-oriented surface is 1 inside and 0 outside;
//! for an open surface, a soup or a self-intersecting mesh it degrades gracefully (a small hole
//! leaves `w` near 1 inside), so `w(q) >= 0.5` is an inside test that survives what scans
//! contain (Jacobson, Kavan & Sorkine-Hornung, "Robust inside-outside segmentation using
//! generalized winding numbers", SIGGRAPH 2013).
//!
//! [`FastWindingNumber`] evaluates it hierarchically (Barill, Dickson, Schmidt, Levin &
//! Jacobson, "Fast winding numbers for soups and clouds", SIGGRAPH 2018): every BVH node stores
//! the dipole of its triangles (area-weighted normal sum at the area-weighted centroid, its
//! exact second-order moment, and a radius bounding its triangles); a node farther than `beta` radii from the
//! query contributes its dipole, nearer leaves contribute the exact solid angles of their
//! triangles (Van Oosterom & Strackee 1983). Cost O(log n) per query far from the surface and
//! O(sqrt n)-ish worst case near it; a batch of queries runs in parallel.

use std::f64::consts::PI;

use glam::DVec3;
use rayon::prelude::*;

use super::bvh::Bvh;
use super::{SurfaceIndex, TriMesh};

/// The default accuracy parameter: a node is treated as a dipole when the query lies farther
/// than `beta` times the node's (exact) radius from its centre, as Barill et al. With tight
/// radii the truncated expansion errs by up to ~0.07 on a sphere (2.5 keeps it below ~0.05,
/// at 1.5 times the cost); the inside test only needs `|w − 0.5|` larger than that.
pub const DEFAULT_BETA: f64 = 2.0;

/// Signed solid angle of triangle `abc` seen from `q`, in steradians (in `[-2π, 2π]`), positive
/// when `q` sees the triangle's back side (i.e. `q` lies behind its right-handed normal).
///
/// Van Oosterom & Strackee, "The solid angle of a plane triangle", IEEE TBME 30 (1983):
/// `tan(Ω/2) = a·(b×c) / (|a||b||c| + (a·b)|c| + (a·c)|b| + (b·c)|a|)`. Zero for a degenerate
/// triangle or a query on its plane outside it.
#[inline]
pub fn solid_angle(q: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (a, b, c) = (a - q, b - q, c - q);
    let (la, lb, lc) = (a.length(), b.length(), c.length());
    let det = a.dot(b.cross(c));
    let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
    2.0 * det.atan2(den)
}

/// The exact generalized winding number of `mesh` at `q`: the sum of the triangles' solid
/// angles over 4π. O(n) per query; the reference for [`FastWindingNumber`].
pub fn winding_number_exact(mesh: &TriMesh, q: DVec3) -> f64 {
    (0..mesh.len())
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            solid_angle(q, a, b, c)
        })
        .sum::<f64>()
        / (4.0 * PI)
}

/// First-order far-field data of the triangles below one BVH node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dipole {
    /// Area-weighted centroid of the node's triangles.
    pub center: DVec3,
    /// Sum of area-weighted unit normals (half the cross products).
    pub normal_sum: DVec3,
    /// Total triangle area.
    pub area: f64,
    /// Radius about `center` of a ball containing every triangle of the node.
    pub radius: f64,
    /// Second-order moment `m[i][j] = Σ area · n_i · (centroid − center)_j` over the
    /// triangles (exact for flat triangles, whose normal is constant).
    pub moment: [[f64; 3]; 3],
}

impl Dipole {
    /// The far-field winding number (times 4π) of the node at `q`: the dipole term
    /// `N·r/|r|³` plus the second-order term `tr(M)/|r|³ − 3 rᵀMr/|r|⁵`, `r = center − q`.
    #[inline]
    fn far_field(&self, q: DVec3) -> f64 {
        let r = self.center - q;
        let d2 = r.length_squared();
        let d = d2.sqrt();
        let inv3 = 1.0 / (d2 * d);
        let m = &self.moment;
        let rv = r.to_array();
        let mut rmr = 0.0;
        for (i, row) in m.iter().enumerate() {
            for (j, mij) in row.iter().enumerate() {
                rmr += rv[i] * mij * rv[j];
            }
        }
        let trace = m[0][0] + m[1][1] + m[2][2];
        self.normal_sum.dot(r) * inv3 + trace * inv3 - 3.0 * rmr * inv3 / d2
    }
}

/// Hierarchical winding numbers over the BVH of a [`SurfaceIndex`], and the signed distance
/// (closest-point distance, negative inside) that the mesher uses.
#[derive(Debug, Clone)]
pub struct FastWindingNumber<'i, 'm> {
    pub index: &'i SurfaceIndex<'m>,
    /// One entry per node of `index.bvh.nodes`, at the same position.
    pub dipoles: Vec<Dipole>,
    /// Triangle corners in the order of `index.bvh.order` (leaves read contiguous memory).
    corners: Vec<[DVec3; 3]>,
    /// The traversal's compact copy of each node (centre, squared reach, children or leaf
    /// range), so that a visit touches 40 bytes.
    compact: Vec<CompactNode>,
    pub beta: f64,
}

/// What the traversal reads of a node.
#[derive(Debug, Clone, Copy)]
struct CompactNode {
    center: DVec3,
    /// `(beta · radius)²`.
    reach2: f64,
    /// Right child of an inner node, or first triangle (in `corners`) of a leaf.
    index: u32,
    /// Triangles of a leaf; 0 for an inner node.
    count: u32,
}

impl<'i, 'm> FastWindingNumber<'i, 'm> {
    /// Precomputes the dipoles bottom-up over `index.bvh`: O(n). `beta` is the far-field
    /// threshold in node radii (see [`DEFAULT_BETA`]); larger is more accurate and slower.
    pub fn new(index: &'i SurfaceIndex<'m>, beta: f64) -> Self {
        let dipoles = compute_dipoles(index.mesh, &index.bvh);
        let corners = index
            .bvh
            .order
            .iter()
            .map(|&t| index.mesh.corners(t as usize))
            .collect();
        let beta = beta.max(1.0);
        let compact = index
            .bvh
            .nodes
            .iter()
            .zip(&dipoles)
            .map(|(n, d)| CompactNode {
                center: d.center,
                reach2: (beta * d.radius) * (beta * d.radius),
                index: n.index,
                count: n.count,
            })
            .collect();
        FastWindingNumber {
            index,
            dipoles,
            corners,
            compact,
            beta,
        }
    }

    /// The winding number at `q` (≈1 inside, ≈0 outside a closed outward surface; 0 for an
    /// empty surface).
    pub fn winding_number(&self, q: DVec3) -> f64 {
        if self.compact.is_empty() {
            return 0.0;
        }
        let bvh = &self.index.bvh;
        // With beta >= √3 a point outside the ball is outside the node's box too.
        let check_box = self.beta < 1.75;
        let mut sum = 0.0;
        let mut stack = [0u32; 128];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let n = stack[top] as usize;
            let node = &self.compact[n];
            let dist2 = (node.center - q).length_squared();
            if dist2 > node.reach2 && !(check_box && bvh.nodes[n].bbox.contains(q)) {
                sum += self.dipoles[n].far_field(q);
            } else if node.count > 0 {
                let range = node.index as usize..(node.index + node.count) as usize;
                for &[a, b, c] in &self.corners[range] {
                    sum += solid_angle(q, a, b, c);
                }
            } else if top + 2 <= stack.len() {
                stack[top] = node.index;
                stack[top + 1] = n as u32 + 1;
                top += 2;
            } else {
                // Deeper than any median-split tree gets: finish this subtree recursively.
                sum += 4.0 * PI * self.subtree(n as u32, q);
            }
        }
        sum / (4.0 * PI)
    }

    /// The winding number contribution (over 4π) of the subtree at `n`, with a heap stack.
    fn subtree(&self, n: u32, q: DVec3) -> f64 {
        let mut sum = 0.0;
        let mut stack = vec![n];
        while let Some(n) = stack.pop() {
            let node = &self.compact[n as usize];
            if (node.center - q).length_squared() > node.reach2 {
                sum += self.dipoles[n as usize].far_field(q);
            } else if node.count > 0 {
                let range = node.index as usize..(node.index + node.count) as usize;
                for &[a, b, c] in &self.corners[range] {
                    sum += solid_angle(q, a, b, c);
                }
            } else {
                stack.push(node.index);
                stack.push(n + 1);
            }
        }
        sum / (4.0 * PI)
    }

    /// Winding numbers of many points, in parallel, in the order of `points`.
    pub fn winding_numbers(&self, points: &[DVec3]) -> Vec<f64> {
        points
            .par_iter()
            .with_min_len(256)
            .map(|&q| self.winding_number(q))
            .collect()
    }

    /// True when `q` is inside: winding number at least 0.5.
    #[inline]
    pub fn is_inside(&self, q: DVec3) -> bool {
        self.winding_number(q) >= 0.5
    }

    /// Signed distance to the surface: the closest-point distance, negative inside (winding
    /// number >= 0.5). `f64::INFINITY` for an empty surface.
    pub fn signed_distance(&self, q: DVec3) -> f64 {
        match self.index.closest_point(q) {
            None => f64::INFINITY,
            Some(c) if self.is_inside(q) => -c.distance,
            Some(c) => c.distance,
        }
    }

    /// Signed distances of many points, in parallel.
    pub fn signed_distances(&self, points: &[DVec3]) -> Vec<f64> {
        points
            .par_iter()
            .with_min_len(128)
            .map(|&q| self.signed_distance(q))
            .collect()
    }
}

/// Dipoles of every node, children before parents (nodes are in depth-first order, so a
/// reverse sweep sees both children of a node before the node). Radii are then tightened to
/// the exact largest distance from each node's centre to its triangles' corners (every subtree
/// covers a contiguous range of `bvh.order`): O(n log n), in parallel.
fn compute_dipoles(mesh: &TriMesh, bvh: &Bvh) -> Vec<Dipole> {
    let mut dipoles = vec![
        Dipole {
            center: DVec3::ZERO,
            normal_sum: DVec3::ZERO,
            area: 0.0,
            radius: 0.0,
            moment: [[0.0; 3]; 3],
        };
        bvh.nodes.len()
    ];
    let mut ranges = vec![(0u32, 0u32); bvh.nodes.len()];
    for n in (0..bvh.nodes.len()).rev() {
        let node = &bvh.nodes[n];
        if node.is_leaf() {
            dipoles[n] = leaf_dipole(mesh, bvh.leaf_primitives(node), node.bbox.center());
            ranges[n] = (node.index, node.index + node.count);
        } else {
            let (l, r) = (n + 1, node.index as usize);
            dipoles[n] = merge_dipoles(&dipoles[l], &dipoles[r], node.bbox.center());
            ranges[n] = (ranges[l].0, ranges[r].1);
        }
    }
    dipoles
        .par_iter_mut()
        .zip(ranges.par_iter())
        .with_min_len(64)
        .for_each(|(d, &(start, end))| {
            let mut radius: f64 = 0.0;
            for &t in &bvh.order[start as usize..end as usize] {
                for p in mesh.corners(t as usize) {
                    radius = radius.max((p - d.center).length_squared());
                }
            }
            d.radius = radius.sqrt();
        });
    dipoles
}

fn leaf_dipole(mesh: &TriMesh, triangles: &[u32], fallback_center: DVec3) -> Dipole {
    let mut area = 0.0;
    let mut weighted = DVec3::ZERO;
    let mut normal_sum = DVec3::ZERO;
    for &t in triangles {
        let [a, b, c] = mesh.corners(t as usize);
        let n = 0.5 * (b - a).cross(c - a);
        let ar = n.length();
        area += ar;
        weighted += ar * (a + b + c) / 3.0;
        normal_sum += n;
    }
    let center = if area > 0.0 {
        weighted / area
    } else {
        fallback_center
    };
    let mut radius: f64 = 0.0;
    let mut moment = [[0.0; 3]; 3];
    for &t in triangles {
        let [a, b, c] = mesh.corners(t as usize);
        for p in [a, b, c] {
            radius = radius.max((p - center).length());
        }
        let n = (0.5 * (b - a).cross(c - a)).to_array();
        let d = ((a + b + c) / 3.0 - center).to_array();
        add_outer(&mut moment, n, d);
    }
    Dipole {
        center,
        normal_sum,
        area,
        radius,
        moment,
    }
}

fn merge_dipoles(l: &Dipole, r: &Dipole, fallback_center: DVec3) -> Dipole {
    let area = l.area + r.area;
    let center = if area > 0.0 {
        (l.area * l.center + r.area * r.center) / area
    } else {
        fallback_center
    };
    let radius =
        ((l.center - center).length() + l.radius).max((r.center - center).length() + r.radius);
    // Shift each child's moment to the new centre: M' = M + N ⊗ (c_child − c).
    let mut moment = [[0.0; 3]; 3];
    for child in [l, r] {
        for (row, crow) in moment.iter_mut().zip(&child.moment) {
            for (m, cm) in row.iter_mut().zip(crow) {
                *m += cm;
            }
        }
        add_outer(
            &mut moment,
            child.normal_sum.to_array(),
            (child.center - center).to_array(),
        );
    }
    Dipole {
        center,
        normal_sum: l.normal_sum + r.normal_sum,
        area,
        radius,
        moment,
    }
}

/// `m += n ⊗ d` (`m[i][j] += n_i d_j`).
#[inline]
fn add_outer(m: &mut [[f64; 3]; 3], n: [f64; 3], d: [f64; 3]) {
    for (row, ni) in m.iter_mut().zip(n) {
        for (mij, dj) in row.iter_mut().zip(d) {
            *mij += ni * dj;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::icosphere;

    fn pseudo_random(n: usize, seed: u64) -> Vec<DVec3> {
        let mut s = seed;
        let mut next = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| DVec3::new(next(), next(), next()) * 4.0 - DVec3::splat(2.0))
            .collect()
    }

    #[test]
    fn solid_angle_of_octant_triangle_is_an_eighth_sphere() {
        let w = solid_angle(DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z);
        assert!((w - 4.0 * PI / 8.0).abs() < 1e-12, "{w}");
        let back = solid_angle(DVec3::ZERO, DVec3::X, DVec3::Z, DVec3::Y);
        assert!((back + w).abs() < 1e-12);
    }

    #[test]
    fn exact_winding_number_is_one_inside_and_zero_outside_a_sphere() {
        let s = icosphere(DVec3::new(0.3, -0.2, 0.1), 1.0, 2);
        for q in pseudo_random(200, 7) {
            let w = winding_number_exact(&s, q);
            let d = (q - DVec3::new(0.3, -0.2, 0.1)).length();
            if d < 0.9 {
                assert!((w - 1.0).abs() < 1e-9, "inside {q} {w}");
            } else if d > 1.01 {
                assert!(w.abs() < 1e-9, "outside {q} {w}");
            }
        }
    }

    fn max_error(s: &TriMesh, beta: f64, pts: &[DVec3]) -> f64 {
        let index = SurfaceIndex::new(s);
        let fast = FastWindingNumber::new(&index, beta);
        let ws = fast.winding_numbers(pts);
        pts.iter()
            .zip(&ws)
            .map(|(q, w)| (w - winding_number_exact(s, *q)).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn fast_winding_number_agrees_with_exact_within_tolerance() {
        let s = icosphere(DVec3::ZERO, 1.0, 4);
        let pts = pseudo_random(300, 3);
        let e2 = max_error(&s, DEFAULT_BETA, &pts);
        let e = max_error(&s, 2.5, &pts);
        let e4 = max_error(&s, 4.0, &pts);
        eprintln!("max error beta 2: {e2}, default: {e}, beta 4: {e4}");
        assert!(e2 < 0.08, "beta 2: max error {e2}");
        assert!(e < 0.05, "beta 2.5: max error {e}");
        assert!(e4 < 0.02, "beta 4: max error {e4}");
        assert!(e4 < e && e < e2);
        // Inside/outside classification is exact away from the surface.
        let index = SurfaceIndex::new(&s);
        let fast = FastWindingNumber::new(&index, DEFAULT_BETA);
        for q in &pts {
            let d = q.length();
            if (d - 1.0).abs() > 0.02 {
                assert_eq!(fast.is_inside(*q), d < 1.0, "{q}");
            }
        }
    }

    #[test]
    fn winding_number_stays_near_one_inside_a_sphere_with_small_holes() {
        let mut s = icosphere(DVec3::ZERO, 1.0, 3);
        // Remove every 97th triangle: 13 small holes.
        let keep: Vec<[u32; 3]> = s
            .triangles
            .iter()
            .enumerate()
            .filter(|(i, _)| i % 97 != 0)
            .map(|(_, t)| *t)
            .collect();
        s = TriMesh::new(s.vertices.clone(), keep);
        let index = SurfaceIndex::new(&s);
        let fast = FastWindingNumber::new(&index, DEFAULT_BETA);
        for q in pseudo_random(300, 11) {
            let w = fast.winding_number(q);
            if q.length() < 0.8 {
                assert!((w - 1.0).abs() < 0.08, "{q} {w}");
            } else if q.length() > 1.2 {
                assert!(w.abs() < 0.08, "{q} {w}");
            }
        }
    }

    #[test]
    fn winding_number_of_a_soup_matches_the_welded_sphere() {
        let s = icosphere(DVec3::ZERO, 1.0, 3);
        // Unweld: every triangle gets its own three vertices.
        let mut v = Vec::new();
        let mut t = Vec::new();
        for i in 0..s.len() {
            let c = s.corners(i);
            let b = v.len() as u32;
            v.extend(c);
            t.push([b, b + 1, b + 2]);
        }
        let soup = TriMesh::new(v, t);
        let index = SurfaceIndex::new(&soup);
        let fast = FastWindingNumber::new(&index, DEFAULT_BETA);
        for q in pseudo_random(200, 5) {
            let d = q.length();
            if (d - 1.0).abs() > 0.05 {
                assert_eq!(fast.is_inside(q), d < 1.0);
            }
        }
    }

    #[test]
    fn signed_distance_is_negative_inside_with_the_right_magnitude() {
        let s = icosphere(DVec3::ZERO, 2.0, 4);
        let index = SurfaceIndex::new(&s);
        let fast = FastWindingNumber::new(&index, DEFAULT_BETA);
        let d_in = fast.signed_distance(DVec3::new(0.5, 0.0, 0.0));
        let d_out = fast.signed_distance(DVec3::new(3.0, 0.0, 0.0));
        assert!((d_in + 1.5).abs() < 0.02, "{d_in}");
        assert!((d_out - 1.0).abs() < 0.02, "{d_out}");
        let empty = TriMesh::default();
        let ei = SurfaceIndex::new(&empty);
        let ef = FastWindingNumber::new(&ei, DEFAULT_BETA);
        assert_eq!(ef.winding_number(DVec3::ZERO), 0.0);
    }
}
