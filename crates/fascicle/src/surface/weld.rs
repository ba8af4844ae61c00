//! Welding: merging coincident or nearly coincident vertices of a triangle surface.
//!
//! STL files and `--soup` phantoms store every triangle with its own three corners; nothing
//! downstream (inspection, orientation, hole filling) works until shared corners are one vertex.
//!
//! * Exact welding merges vertices with equal coordinates (`-0.0` equals `0.0`), through hash
//!   maps keyed by the coordinate bits: O(n) expected, in parallel over chunks
//!   ([`weld_exact_parallel`]). [`ExactWelder`] does it one position at a time, for readers
//!   that decode a soup sequentially, so the soup itself is never stored.
//! * Tolerance welding merges each vertex into the nearest earlier representative within the
//!   tolerance (Euclidean distance), found in a uniform hash grid whose cell is twice the
//!   tolerance: O(n) expected, because representatives are more than one tolerance apart and
//!   so a cell holds a bounded number of them. It is sequential (the greedy order matters).
//!
//! Both visit the vertices in index order, so the result is deterministic: each cluster is
//! represented by its lowest-index vertex, at that vertex's exact position, and the welded
//! vertices keep the order of their representatives.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hash, Hasher};

use glam::DVec3;
use rayon::prelude::*;

use super::TriMesh;

/// How [`weld_with`] merges vertices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeldOptions {
    /// Merge distance in the mesh's units; 0 (or negative, or NaN) welds exactly equal
    /// positions only.
    pub tolerance: f64,
    /// Remove triangles that welding collapsed (two corners became the same vertex). Triangles
    /// that were already degenerate before welding are collapsed too and are counted alike.
    pub drop_collapsed: bool,
}

impl Default for WeldOptions {
    fn default() -> Self {
        WeldOptions {
            tolerance: 0.0,
            drop_collapsed: false,
        }
    }
}

/// What [`weld_with`] did.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct WeldReport {
    /// The tolerance used (0 for exact welding).
    pub tolerance: f64,
    /// Vertices of the input mesh.
    pub vertices_before: usize,
    /// Vertices of the welded mesh.
    pub vertices_after: usize,
    /// Triangles with two or three equal corner indices after welding.
    pub collapsed_triangles: usize,
    /// Collapsed triangles removed (0 unless [`WeldOptions::drop_collapsed`]).
    pub dropped_triangles: usize,
}

impl WeldReport {
    /// Number of vertices merged into another one.
    pub fn merged_vertices(&self) -> usize {
        self.vertices_before - self.vertices_after
    }
}

/// Welds with a tolerance, keeping collapsed triangles (see [`weld_with`]).
pub fn weld(mesh: &TriMesh, tolerance: f64) -> (TriMesh, WeldReport) {
    weld_with(
        mesh,
        &WeldOptions {
            tolerance,
            drop_collapsed: false,
        },
    )
}

/// Merges vertices of `mesh` that are equal (tolerance 0) or within `options.tolerance` of an
/// earlier representative, and renumbers the triangles. Face groups are kept; vertices no
/// triangle uses are kept too (welded like the others).
///
/// Each cluster is represented by its lowest-index vertex, at that vertex's position; the
/// output vertices are the representatives in index order. O(n) expected time and memory.
/// `mesh` must satisfy [`TriMesh::validate`] (every reader's output does); an out-of-range
/// index panics.
pub fn weld_with(mesh: &TriMesh, options: &WeldOptions) -> (TriMesh, WeldReport) {
    let tolerance = if options.tolerance > 0.0 {
        options.tolerance
    } else {
        0.0
    };
    let (vertices, remap) = if tolerance > 0.0 {
        cluster_within(&mesh.vertices, tolerance)
    } else {
        cluster_exact(&mesh.vertices)
    };
    let mut report = WeldReport {
        tolerance,
        vertices_before: mesh.vertices.len(),
        vertices_after: vertices.len(),
        ..WeldReport::default()
    };
    let mut triangles = Vec::with_capacity(mesh.triangles.len());
    let mut face_groups = Vec::with_capacity(mesh.triangles.len());
    for (t, &g) in mesh.triangles.iter().zip(&mesh.face_groups) {
        let w = t.map(|v| remap[v as usize]);
        if is_collapsed(w) {
            report.collapsed_triangles += 1;
            if options.drop_collapsed {
                report.dropped_triangles += 1;
                continue;
            }
        }
        triangles.push(w);
        face_groups.push(g);
    }
    let welded = TriMesh {
        vertices,
        triangles,
        face_groups,
        groups: mesh.groups.clone(),
    };
    (welded, report)
}

/// A merge distance suited to welding the round-off of a file: 1e-6 of the bounding-box
/// diagonal (0 for an empty or single-point mesh, which makes welding exact).
pub fn default_weld_tolerance(mesh: &TriMesh) -> f64 {
    let d = mesh.bounding_box().diagonal();
    if d.is_finite() {
        1e-6 * d
    } else {
        0.0
    }
}

/// True when two corners of the triangle are the same vertex.
fn is_collapsed([a, b, c]: [u32; 3]) -> bool {
    a == b || b == c || a == c
}

/// Per vertex, the smallest index of a vertex at bitwise the same position (`-0.0` equals
/// `0.0`, as in exact welding): the vertices an exact weld would merge, without renumbering.
/// Inspection, the attachments' edge matching and the mesher's hole finder compare corners by
/// position through it. O(n log n), parallel sort.
pub fn canonical_vertices(vertices: &[DVec3]) -> Vec<u32> {
    let key = |p: DVec3| p.to_array().map(|c| (c + 0.0).to_bits());
    let mut order: Vec<u32> = (0..vertices.len() as u32).collect();
    order.par_sort_unstable_by_key(|&i| (key(vertices[i as usize]), i));
    let mut canonical: Vec<u32> = (0..vertices.len() as u32).collect();
    let mut i = 0;
    while i < order.len() {
        let k = key(vertices[order[i] as usize]);
        let mut j = i + 1;
        while j < order.len() && key(vertices[order[j] as usize]) == k {
            canonical[order[j] as usize] = order[i];
            j += 1;
        }
        i = j;
    }
    canonical
}

/// Exact clustering: the distinct positions in first-occurrence order, and for every input
/// vertex the index of its position.
fn cluster_exact(points: &[DVec3]) -> (Vec<DVec3>, Vec<u32>) {
    weld_exact_parallel(points.len(), |i| points[i])
}

/// Positions welded by one parallel task of [`weld_exact_parallel`].
const WELD_CHUNK: usize = 1 << 15;

/// Exact welding of the `n` positions `position(0..n)`, in parallel: each chunk of positions
/// is welded on its own (small hash maps that stay in cache), then the chunks' distinct
/// positions are merged in chunk order. The result is that of sequential welding (distinct
/// positions in order of first occurrence, and each input's index among them) for any
/// chunking and thread count. O(n) expected; beyond `u32::MAX` distinct positions the
/// excess indices are `u32::MAX`.
pub fn weld_exact_parallel(
    n: usize,
    position: impl Fn(usize) -> DVec3 + Sync,
) -> (Vec<DVec3>, Vec<u32>) {
    let chunks: Vec<(Vec<DVec3>, Vec<u32>)> = (0..n.div_ceil(WELD_CHUNK))
        .into_par_iter()
        .map(|c| {
            let range = c * WELD_CHUNK..((c + 1) * WELD_CHUNK).min(n);
            let mut local = ExactWelder::with_capacity(range.len());
            // A chunk holds fewer than u32::MAX positions, so insertion cannot fail.
            let ids = range
                .map(|i| local.insert(position(i)).unwrap_or(u32::MAX))
                .collect();
            (local.into_vertices(), ids)
        })
        .collect();
    let total: usize = chunks.iter().map(|(v, _)| v.len()).sum();
    let mut global = ExactWelder::with_capacity(total);
    let maps: Vec<Vec<u32>> = chunks
        .iter()
        .map(|(vertices, _)| {
            vertices
                .iter()
                .map(|&p| global.insert(p).unwrap_or(u32::MAX))
                .collect()
        })
        .collect();
    let ids = chunks
        .par_iter()
        .zip(maps.par_iter())
        .flat_map_iter(|((_, local), map)| {
            local
                .iter()
                .map(move |&l| map.get(l as usize).copied().unwrap_or(u32::MAX))
        })
        .collect();
    (global.into_vertices(), ids)
}

/// Greedy clustering within `tolerance` (> 0): each point joins the nearest earlier
/// representative within the tolerance, or becomes a representative itself.
///
/// The grid cell is twice the tolerance, so the representatives within the tolerance of a
/// point lie in the 2 × 2 × 2 block of cells nearest to it.
fn cluster_within(points: &[DVec3], tolerance: f64) -> (Vec<DVec3>, Vec<u32>) {
    let inv_cell = 0.5 / tolerance;
    if !inv_cell.is_finite() {
        return cluster_exact(points); // a subnormal tolerance: nothing but equal points merge
    }
    let tol2 = tolerance * tolerance;
    // Cell -> most recent representative in it; `chain[r]` -> the previous one in that cell.
    let mut heads: HashMap<[i64; 3], u32, PositionHash> = HashMap::default();
    let mut chain: Vec<u32> = Vec::new();
    let mut reps: Vec<DVec3> = Vec::new();
    let mut remap = Vec::with_capacity(points.len());
    for &p in points {
        let (cell, step) = cell_of(p, inv_cell);
        let mut best: Option<(f64, u32)> = None;
        for mask in 0..8 {
            let c = [0, 1, 2].map(|a| {
                if mask & (1 << a) != 0 {
                    cell[a].saturating_add(step[a])
                } else {
                    cell[a]
                }
            });
            let mut r = heads.get(&c).copied().unwrap_or(u32::MAX);
            while let Some(&q) = reps.get(r as usize) {
                let d2 = (q - p).length_squared();
                // Ties go to the lower index so the choice does not depend on chain order.
                let better = match best {
                    None => true,
                    Some((bd, br)) => d2 < bd || (d2 == bd && r < br),
                };
                if d2 <= tol2 && better {
                    best = Some((d2, r));
                }
                r = chain[r as usize];
            }
        }
        let index = match best {
            Some((_, r)) => r,
            None => {
                let r = reps.len() as u32;
                reps.push(p);
                chain.push(heads.insert(cell, r).unwrap_or(u32::MAX));
                r
            }
        };
        remap.push(index);
    }
    (reps, remap)
}

/// The grid cell of `p`, and per axis the direction (±1) of the neighbouring cell nearer to
/// `p`. The float-to-integer casts saturate, which keeps nearby points in nearby (or equal)
/// cells even for huge coordinates.
fn cell_of(p: DVec3, inv_cell: f64) -> ([i64; 3], [i64; 3]) {
    let q = (p * inv_cell).to_array();
    let cell = q.map(|x| x.floor() as i64);
    let step = q.map(|x| if x - x.floor() < 0.5 { -1 } else { 1 });
    (cell, step)
}

/// Incremental exact welding: positions go in one at a time (a reader's decoded corners),
/// equal positions come out as the same index, numbered in order of first occurrence.
/// O(1) expected per insertion.
#[derive(Debug, Default)]
pub struct ExactWelder {
    index: HashMap<PositionKey, u32, PositionHash>,
    vertices: Vec<DVec3>,
}

impl ExactWelder {
    /// A welder with room for about `expected` distinct positions.
    pub fn with_capacity(expected: usize) -> Self {
        ExactWelder {
            index: HashMap::with_capacity_and_hasher(expected, PositionHash::default()),
            vertices: Vec::with_capacity(expected),
        }
    }

    /// The index of position `p`, adding it when new; `None` once more than `u32::MAX`
    /// distinct positions would be needed.
    pub fn insert(&mut self, p: DVec3) -> Option<u32> {
        let next = u32::try_from(self.vertices.len()).ok()?;
        let entry = self.index.entry(PositionKey::of(p));
        match entry {
            std::collections::hash_map::Entry::Occupied(e) => Some(*e.get()),
            std::collections::hash_map::Entry::Vacant(e) => {
                if next == u32::MAX {
                    return None;
                }
                e.insert(next);
                self.vertices.push(p);
                Some(next)
            }
        }
    }

    /// Number of distinct positions so far.
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    /// True before the first insertion.
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }

    /// The distinct positions, in order of first occurrence.
    pub fn into_vertices(self) -> Vec<DVec3> {
        self.vertices
    }
}

/// The bits of a position, with `-0.0` folded onto `0.0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct PositionKey([u64; 3]);

impl PositionKey {
    fn of(p: DVec3) -> Self {
        // Adding +0.0 turns -0.0 into +0.0 and leaves every other value unchanged.
        PositionKey([
            (p.x + 0.0).to_bits(),
            (p.y + 0.0).to_bits(),
            (p.z + 0.0).to_bits(),
        ])
    }
}

impl Hash for PositionKey {
    fn hash<H: Hasher>(&self, state: &mut H) {
        for w in self.0 {
            state.write_u64(w);
        }
    }
}

/// A fast hasher for fixed-size integer keys (multiply-rotate mixing with a final avalanche,
/// because the low mantissa bits of coordinates decoded from `f32` are all zero). Not
/// DoS-resistant, which does not matter for file contents processed once.
#[derive(Debug, Default, Clone, Copy)]
struct MixHasher(u64);

type PositionHash = BuildHasherDefault<MixHasher>;

impl Hasher for MixHasher {
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut w = [0u8; 8];
            w[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(w));
        }
    }

    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }

    fn write_i64(&mut self, x: i64) {
        self.write_u64(x as u64);
    }

    fn finish(&self) -> u64 {
        // MurmurHash3's fmix64 finalizer.
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        h ^ (h >> 33)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::soup;

    /// An octahedron (6 vertices, 8 outward triangles).
    fn octahedron() -> TriMesh {
        let v = vec![
            DVec3::new(1.0, 0.0, 0.0),
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::new(0.0, 0.0, 1.0),
            DVec3::new(0.0, 0.0, -1.0),
        ];
        let t = vec![
            [0, 2, 4],
            [2, 1, 4],
            [1, 3, 4],
            [3, 0, 4],
            [2, 0, 5],
            [1, 2, 5],
            [3, 1, 5],
            [0, 3, 5],
        ];
        let mut m = TriMesh::new(v, t);
        let cap = m.group_index_or_insert("cap");
        m.face_groups[0] = cap;
        m
    }

    /// Every triangle with its own three corners.
    #[test]
    fn exact_weld_of_a_soup_restores_the_closed_mesh() {
        let m = octahedron();
        let s = soup(&m, |_| false);
        assert_eq!(s.vertices.len(), 24);
        let (w, report) = weld(&s, 0.0);
        assert_eq!(w.vertices.len(), 6);
        assert_eq!(report.merged_vertices(), 18);
        assert_eq!(report.collapsed_triangles, 0);
        assert_eq!(w.face_groups, m.face_groups);
        assert_eq!(w.groups, m.groups);
        // Same triangles, corner for corner.
        for t in 0..m.len() {
            assert_eq!(w.corners(t), m.corners(t));
        }
        assert!(w.validate().is_ok());
        assert!((w.signed_volume() - m.signed_volume()).abs() < 1e-15);
    }

    #[test]
    fn exact_weld_merges_negative_zero_but_not_the_next_float() {
        let p = DVec3::new(0.0, 1.0, 2.0);
        let q = DVec3::new(-0.0, 1.0, 2.0);
        let r = DVec3::new(0.0, f64::from_bits(1.0f64.to_bits() + 1), 2.0);
        let m = TriMesh::new(vec![p, q, r], vec![]);
        let (w, report) = weld(&m, 0.0);
        assert_eq!(w.vertices, vec![p, r]);
        assert_eq!(report.vertices_after, 2);
        // The canonical indices are the same classes, by smallest index.
        assert_eq!(canonical_vertices(&[r, q, p, r]), vec![0, 1, 1, 0]);
    }

    #[test]
    fn tolerance_weld_merges_near_duplicates_and_keeps_distinct_vertices() {
        let m = octahedron();
        let mut s = soup(&m, |_| false);
        // Jitter every corner by at most 1e-7 in a deterministic pattern.
        for (i, v) in s.vertices.iter_mut().enumerate() {
            let k = (i % 7) as f64 - 3.0;
            *v += DVec3::new(k, -k, 0.5 * k) * 3e-8;
        }
        let (exact, _) = weld(&s, 0.0);
        assert!(exact.vertices.len() > 6, "jitter defeats exact welding");
        let (w, report) = weld(&s, 1e-6);
        assert_eq!(w.vertices.len(), 6, "near-duplicates merge");
        assert_eq!(report.collapsed_triangles, 0);
        // Each welded vertex is within the tolerance of the original one.
        for t in 0..m.len() {
            for (a, b) in w.corners(t).iter().zip(m.corners(t)) {
                assert!((*a - b).length() < 1e-6);
            }
        }
        // Vertices 1e-3 apart stay distinct at tolerance 1e-4.
        let line: Vec<DVec3> = (0..10).map(|i| DVec3::X * (i as f64 * 1e-3)).collect();
        let (w, _) = weld(&TriMesh::new(line.clone(), vec![]), 1e-4);
        assert_eq!(w.vertices, line);
    }

    #[test]
    fn tolerance_weld_is_represented_by_the_lowest_index_and_joins_the_nearest() {
        let a = DVec3::new(0.0, 0.0, 0.0);
        let b = DVec3::new(0.9, 0.0, 0.0); // within 1 of a, joins a
        let c = DVec3::new(1.5, 0.0, 0.0); // 1.5 from a: becomes a representative
        let d = DVec3::new(1.2, 0.0, 0.0); // within 1 of a and c; c is nearer
        let m = TriMesh::new(vec![a, b, c, d], vec![[0, 1, 2], [0, 2, 3]]);
        let (w, report) = weld(&m, 1.0);
        assert_eq!(w.vertices, vec![a, c]);
        assert_eq!(w.triangles, vec![[0, 0, 1], [0, 1, 1]]);
        assert_eq!(report.collapsed_triangles, 2);
        assert_eq!(report.dropped_triangles, 0);
        let (w, report) = weld_with(
            &m,
            &WeldOptions {
                tolerance: 1.0,
                drop_collapsed: true,
            },
        );
        assert!(w.is_empty());
        assert_eq!(report.dropped_triangles, 2);
        assert!(w.validate().is_ok());
    }

    #[test]
    fn tolerance_weld_matches_brute_force_on_a_random_cloud() {
        // Deterministic pseudo-random points on a coarse lattice plus small offsets.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let points: Vec<DVec3> = (0..400)
            .map(|_| DVec3::new(next(), next(), next()) * 4.0)
            .collect();
        let tol = 0.3;
        let (reps, remap) = cluster_within(&points, tol);
        // Brute force greedy reference.
        let mut ref_reps: Vec<DVec3> = Vec::new();
        for (i, p) in points.iter().enumerate() {
            let best = ref_reps
                .iter()
                .enumerate()
                .map(|(r, q)| ((*q - *p).length_squared(), r))
                .filter(|(d2, _)| *d2 <= tol * tol)
                .min_by(|x, y| x.partial_cmp(y).unwrap());
            match best {
                Some((_, r)) => assert_eq!(remap[i] as usize, r),
                None => {
                    assert_eq!(remap[i] as usize, ref_reps.len());
                    ref_reps.push(*p);
                }
            }
        }
        assert_eq!(reps, ref_reps);
    }

    #[test]
    fn parallel_exact_weld_equals_sequential_welding_across_chunks() {
        // 3 chunks' worth of positions drawn from 5000 distinct ones, in scrambled order.
        let n = 2 * WELD_CHUNK + 1234;
        let position = |i: usize| {
            let k = (i * 7919 + i / 3) % 5000;
            DVec3::new(k as f64, (k % 7) as f64 * 0.5, -((k % 3) as f64))
        };
        let (vertices, ids) = weld_exact_parallel(n, position);
        let mut sequential = ExactWelder::default();
        let expected: Vec<u32> = (0..n)
            .map(|i| sequential.insert(position(i)).unwrap())
            .collect();
        assert_eq!(ids, expected);
        assert_eq!(vertices, sequential.into_vertices());
        assert_eq!(vertices.len(), 5000);
    }

    #[test]
    fn default_tolerance_is_a_millionth_of_the_diagonal() {
        let m = octahedron();
        let d = (12.0f64).sqrt();
        assert!((default_weld_tolerance(&m) - 1e-6 * d).abs() < 1e-18);
        assert_eq!(default_weld_tolerance(&TriMesh::default()), 0.0);
    }

    #[test]
    fn huge_coordinates_do_not_overflow_the_grid() {
        let big = DVec3::splat(1e300);
        let m = TriMesh::new(vec![big, big + DVec3::X * 1e290, -big], vec![]);
        let (w, _) = weld(&m, 1e-3);
        assert_eq!(w.vertices.len(), 3);
    }
}
