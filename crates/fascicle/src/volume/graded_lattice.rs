//! The graded stuffing lattice: tetrahedra over the leaves of a 2:1-balanced [`Octree`], BCC
//! where neighbouring cubes agree and bisected where their sizes change.
//!
//! Every leaf cube has a vertex at its centre `R` (a *red* vertex) and its corners (*black*).
//! Its tets are made face by face:
//!
//! - across a face to a leaf of the same size whose four edges carry no midpoint vertex: the
//!   four BCC tets `(R, R', a, b)` spanning both cubes (`R'` the neighbour's centre, `ab` an
//!   edge of the face), made once, by the cube below the face;
//! - across a face to a split neighbour (four smaller cubes): the face is cut into its four
//!   quarters and each quarter's centre `q` and edges give tets `(R, q, a, b)`;
//! - otherwise (a larger neighbour, the box's side, or an edge of the face split at its
//!   midpoint by a smaller cube touching it): the *bisected* tets `(R, F, a, b)`, `F` the
//!   face's centre and `ab` the pieces of its edges.
//!
//! Where all cubes have one size this is exactly the BCC lattice of Labelle & Shewchuk
//! (2007); a bisected tet is half a BCC tet, and the decisions depend only on the face or the
//! edge they are about, so the tets of neighbouring cubes always share whole faces. Vertices
//! are addressed by integer *doubled* coordinates (the finest cube has size 2), exact for
//! every vertex kind.
//!
//! O(L log L) for `L` leaves (hash lookups per face, sorting for vertex ids and edges), in
//! parallel per chunk of leaves, deterministic for any thread count.

use glam::DVec3;
use rayon::prelude::*;

use super::lattice::{Lattice, LatticeEdge};
use super::octree::{Cube, Node, Octree};
use super::stuffing::{ALPHA_LONG, ALPHA_SHORT};
use super::tet_signed_volume;
use crate::geom::FastWindingNumber;

/// Bits per axis of a packed vertex key.
const BITS: u32 = 21;
/// Leaves per tet group (the unit of parallel work in stuffing).
const GROUP_LEAVES: usize = 512;

/// Doubled integer coordinates of a vertex.
type Key = [i64; 3];

#[inline]
fn pack(k: Key) -> u64 {
    k[0] as u64 | (k[1] as u64) << BITS | (k[2] as u64) << (2 * BITS)
}

#[inline]
fn unpack(p: u64) -> Key {
    let m = (1u64 << BITS) - 1;
    [
        (p & m) as i64,
        ((p >> BITS) & m) as i64,
        ((p >> (2 * BITS)) & m) as i64,
    ]
}

/// The graded lattice (see the module doc).
#[derive(Debug, Clone)]
pub struct GradedLattice {
    /// The octree's origin: doubled coordinates are measured from it.
    origin: DVec3,
    /// Length of one doubled unit (half the finest cube's size).
    unit: f64,
    /// Sorted packed keys of the vertices; the id of a vertex is its index.
    keys: Vec<u64>,
    /// The lattice tets, grouped by chunks of leaves.
    tets: Vec<[u32; 4]>,
    /// Start of each group in `tets` (one more entry than groups).
    group_start: Vec<usize>,
    /// Neighbours of each vertex (sorted), in compressed rows.
    adjacency: Vec<u32>,
    adjacency_start: Vec<usize>,
    /// Vertices of tets inside leaves that touch the surface (or a hole of it).
    band: Vec<bool>,
    /// Leaves per level, finest last.
    pub leaves_per_level: Vec<usize>,
}

/// A lattice tet before vertex ids: doubled keys, and whether it lies in a band leaf.
type KeyTet = ([Key; 4], bool);

impl GradedLattice {
    /// Builds the lattice of `octree`; `touching[i]` says whether leaf `leaves[i]` (the
    /// octree's sorted leaves) touches the surface, `keep[i]` whether its tets are wanted (it
    /// touches the surface or lies inside it: the tets of leaves wholly outside would only be
    /// dropped by stuffing).
    pub fn new(octree: &Octree, leaves: &[Cube], touching: &[bool], keep: &[bool]) -> Self {
        let unit = 0.5 * octree.size(octree.levels);
        let groups: Vec<Vec<KeyTet>> = leaves
            .par_chunks(GROUP_LEAVES)
            .enumerate()
            .map(|(g, chunk)| {
                let mut out = Vec::new();
                for (o, &leaf) in chunk.iter().enumerate() {
                    let i = g * GROUP_LEAVES + o;
                    let flags = LeafFlags {
                        touching,
                        keep,
                        index: i,
                    };
                    leaf_tets(octree, leaves, &flags, leaf, &mut out);
                }
                out
            })
            .collect();
        let mut keys: Vec<u64> = groups
            .par_iter()
            .flat_map_iter(|g| g.iter().flat_map(|(t, _)| t.iter().map(|&k| pack(k))))
            .collect();
        keys.par_sort_unstable();
        keys.dedup();
        let id = |k: Key| {
            keys.binary_search(&pack(k))
                .expect("every tet key is a vertex") as u32
        };
        let mut group_start = vec![0];
        for g in &groups {
            group_start.push(group_start.last().unwrap() + g.len());
        }
        let origin = octree.origin;
        let position = |k: Key| origin + unit * DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64);
        let flat: Vec<&KeyTet> = groups.iter().flatten().collect();
        let tets: Vec<[u32; 4]> = flat
            .par_iter()
            .with_min_len(1024)
            .map(|(t, _)| {
                let mut ids = t.map(id);
                let [a, b, c, d] = t.map(position);
                if tet_signed_volume(a, b, c, d) < 0.0 {
                    ids.swap(2, 3);
                }
                ids
            })
            .collect();
        let mut band = vec![false; keys.len()];
        for (tet, (_, in_band)) in tets.iter().zip(&flat) {
            if *in_band {
                for &v in tet {
                    band[v as usize] = true;
                }
            }
        }
        let (adjacency, adjacency_start) = vertex_adjacency(&tets, keys.len());
        let mut leaves_per_level = vec![0; octree.levels as usize + 1];
        for l in leaves {
            leaves_per_level[l.level as usize] += 1;
        }
        GradedLattice {
            origin,
            unit,
            keys,
            tets,
            group_start,
            adjacency,
            adjacency_start,
            band,
            leaves_per_level,
        }
    }

    /// Number of lattice tets.
    pub fn tet_count(&self) -> usize {
        self.tets.len()
    }

    /// Doubled coordinates of vertex `v`.
    #[inline]
    fn key(&self, v: u32) -> Key {
        unpack(self.keys[v as usize])
    }

    /// The BCC parity rule of a face `(a, b, v)` whose `ab` is an axis-aligned edge of a cube
    /// of size `s` (doubled units) and whose `v` lies at the centre of a square around it:
    /// `Some` choice as in [`super::bcc::BccLattice`], `None` when the face is not of that kind.
    fn bcc_parity(&self, a: u32, b: u32, v: u32) -> Option<(u32, u32)> {
        let (ca, cb, cv) = (self.key(a), self.key(b), self.key(v));
        let d = |p: Key, q: Key| [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
        let ab = d(ca, cb);
        let axis = (0..3).find(|&i| ab[i] != 0)?;
        let s = ab[axis].abs();
        if ab.iter().filter(|&&x| x != 0).count() != 1 || s < 2 || s.count_ones() != 1 {
            return None;
        }
        let av = d(ca, cv);
        let half = s / 2;
        let centred = (0..3).all(|j| {
            if j == axis {
                av[j] * 2 == ab[j]
            } else {
                av[j].abs() == half
            }
        });
        if !centred {
            return None;
        }
        // In the lattice of size s: black vertices have coordinates that are multiples of s.
        let black = |c: Key| c.iter().all(|&x| x % s == 0);
        let level = |c: Key| c.map(|x| x / half);
        let (la, lb, lv) = (level(ca), level(cb), level(cv));
        let mut parity = usize::from(la[axis] > lb[axis]) + usize::from(black(ca));
        for j in (0..3).filter(|&j| j != axis) {
            parity += usize::from(lv[j] < la[j]);
        }
        Some(if parity % 2 == 0 { (a, b) } else { (b, a) })
    }
}

impl Lattice for GradedLattice {
    fn vertex_count(&self) -> usize {
        self.keys.len()
    }

    #[inline]
    fn position(&self, v: u32) -> DVec3 {
        let k = self.key(v);
        self.origin + self.unit * DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64)
    }

    fn neighbors(&self, v: u32, out: &mut Vec<u32>) {
        out.clear();
        let v = v as usize;
        out.extend_from_slice(
            &self.adjacency[self.adjacency_start[v]..self.adjacency_start[v + 1]],
        );
    }

    fn edge(&self, u: u32, v: u32) -> Option<LatticeEdge> {
        let row =
            &self.adjacency[self.adjacency_start[u as usize]..self.adjacency_start[u as usize + 1]];
        row.binary_search(&v).ok()?;
        let (a, b) = (u.min(v), u.max(v));
        let (ka, kb) = (self.key(a), self.key(b));
        let axis_aligned = (0..3).filter(|&i| ka[i] != kb[i]).count() == 1;
        Some(LatticeEdge {
            key: (a as u64) << 32 | b as u64,
            first: a,
            alpha: if axis_aligned {
                ALPHA_LONG
            } else {
                std::env::var("FA_SHORT")
                    .ok()
                    .and_then(|s| s.parse().ok())
                    .unwrap_or(ALPHA_SHORT)
            },
        })
    }

    fn band(&self, _fwn: &FastWindingNumber) -> Vec<bool> {
        self.band.clone()
    }

    fn tet_groups(&self) -> usize {
        self.group_start.len() - 1
    }

    fn group_tets(&self, g: usize, out: &mut Vec<[u32; 4]>) {
        out.extend_from_slice(&self.tets[self.group_start[g]..self.group_start[g + 1]]);
    }

    /// The cut point on the longer edge joins the inside vertex of the shorter one (exact
    /// integer lengths); between equal edges, the BCC parity rule on BCC faces, else the
    /// diagonal from the lower vertex id.
    fn quad_diagonal(&self, a: u32, b: u32, v: u32) -> (u32, u32) {
        let (ca, cb, cv) = (self.key(a), self.key(b), self.key(v));
        let len2 = |p: Key| (0..3).map(|i| (p[i] - cv[i]).pow(2)).sum::<i64>();
        let (la, lb) = (len2(ca), len2(cb));
        if la > lb {
            return (b, a);
        }
        if lb > la {
            return (a, b);
        }
        if let Some(choice) = self.bcc_parity(a, b, v) {
            return choice;
        }
        if a < b {
            (a, b)
        } else {
            (b, a)
        }
    }

    fn scale(&self) -> f64 {
        2.0 * self.unit
    }
}

/// Sorted neighbour lists of every vertex from the tets' edges, in compressed rows: each
/// vertex's neighbours are bucketed by a counting pass (three per tet it is in, repeats
/// included), then each short bucket is sorted and deduplicated in parallel. O(t) but for the
/// buckets' sorts of a few dozen entries, instead of one global sort of the 12 t directed
/// edges.
fn vertex_adjacency(tets: &[[u32; 4]], nv: usize) -> (Vec<u32>, Vec<usize>) {
    let mut start = vec![0usize; nv + 1];
    for t in tets {
        for &v in t {
            start[v as usize + 1] += 3;
        }
    }
    for i in 0..nv {
        start[i + 1] += start[i];
    }
    let mut filled = start[..nv].to_vec();
    let mut bucketed = vec![0u32; start[nv]];
    for t in tets {
        for (i, &v) in t.iter().enumerate() {
            let at = &mut filled[v as usize];
            for (j, &u) in t.iter().enumerate() {
                if i != j {
                    bucketed[*at] = u;
                    *at += 1;
                }
            }
        }
    }
    let mut buckets: Vec<&mut [u32]> = Vec::with_capacity(nv);
    let mut rest = bucketed.as_mut_slice();
    for v in 0..nv {
        let (head, tail) = rest.split_at_mut(start[v + 1] - start[v]);
        buckets.push(head);
        rest = tail;
    }
    let lengths: Vec<usize> = buckets
        .into_par_iter()
        .with_min_len(4096)
        .map(|b| {
            b.sort_unstable();
            let mut n = 0;
            for k in 0..b.len() {
                if n == 0 || b[k] != b[n - 1] {
                    b[n] = b[k];
                    n += 1;
                }
            }
            n
        })
        .collect();
    let mut adjacency = Vec::with_capacity(lengths.iter().sum());
    let mut rows = Vec::with_capacity(nv + 1);
    rows.push(0);
    for (v, &n) in lengths.iter().enumerate() {
        adjacency.extend_from_slice(&bucketed[start[v]..start[v] + n]);
        rows.push(adjacency.len());
    }
    (adjacency, rows)
}

/// Doubled-coordinate geometry of one leaf.
struct LeafFrame {
    level: u32,
    /// Size in doubled units.
    size: i64,
    /// Minimum corner in doubled units.
    corner: Key,
}

impl LeafFrame {
    fn new(octree: &Octree, leaf: Cube) -> Self {
        let size = 2i64 << (octree.levels - leaf.level);
        LeafFrame {
            level: leaf.level,
            size,
            corner: leaf.c.map(|x| x as i64 * size),
        }
    }

    fn centre(&self) -> Key {
        self.corner.map(|x| x + self.size / 2)
    }
}

/// Whether the cube edge from `start` along `axis` (doubled coordinates, of a cube of `level`
/// whose size is `size`) has a vertex at its midpoint: one of the four cubes of its level
/// around it is split.
fn edge_is_split(octree: &Octree, level: u32, size: i64, start: Key, axis: usize) -> bool {
    let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
    let base = start.map(|x| x.div_euclid(size));
    (0..4).any(|n| {
        let mut cube = base;
        cube[b] -= n & 1;
        cube[c] -= (n >> 1) & 1;
        octree.node(level, cube) == Node::Split
    })
}

/// The pieces of the segment `p`–`q` (doubled coordinates, axis `axis`): itself, or its two
/// halves when split.
fn pieces(p: Key, q: Key, split: bool) -> impl Iterator<Item = (Key, Key)> {
    let m = [(p[0] + q[0]) / 2, (p[1] + q[1]) / 2, (p[2] + q[2]) / 2];
    let halves = [(p, m), (m, q)];
    let whole = [(p, q)];
    (if split {
        halves.to_vec()
    } else {
        whole.to_vec()
    })
    .into_iter()
}

/// The four corners of a square in the plane `x[axis] = plane`, from `lo` with side `side`,
/// in order around it.
fn square(axis: usize, plane: i64, lo: Key, side: i64) -> [Key; 4] {
    let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
    let at = |u: i64, v: i64| {
        let mut k = lo;
        k[axis] = plane;
        k[b] = lo[b] + u * side;
        k[c] = lo[c] + v * side;
        k
    };
    [at(0, 0), at(1, 0), at(1, 1), at(0, 1)]
}

/// The per-leaf flags of [`GradedLattice::new`] and the leaf at hand.
struct LeafFlags<'a> {
    touching: &'a [bool],
    keep: &'a [bool],
    index: usize,
}

/// Appends the tets that `leaf` makes (see the module doc) with their band flag: all of them
/// when the leaf is kept, else only the BCC tets it shares with a kept neighbour.
fn leaf_tets(
    octree: &Octree,
    leaves: &[Cube],
    flags: &LeafFlags,
    leaf: Cube,
    out: &mut Vec<KeyTet>,
) {
    let in_band = flags.touching[flags.index];
    let kept = flags.keep[flags.index];
    let f = LeafFrame::new(octree, leaf);
    let r = f.centre();
    for axis in 0..3 {
        for side in [-1i64, 1] {
            let mut nb = leaf.c.map(|x| x as i64);
            nb[axis] += side;
            let plane = f.corner[axis] + if side > 0 { f.size } else { 0 };
            let corners = square(axis, plane, f.corner, f.size);
            let edge_axis = |i: usize| {
                let (p, q) = (corners[i], corners[(i + 1) % 4]);
                (0..3).find(|&a| p[a] != q[a]).unwrap_or(0)
            };
            let edge_start = |i: usize| {
                let (p, q) = (corners[i], corners[(i + 1) % 4]);
                [p[0].min(q[0]), p[1].min(q[1]), p[2].min(q[2])]
            };
            let node = octree.node(f.level, nb);
            if !(kept || node == Node::Leaf && side > 0) {
                continue;
            }
            match node {
                Node::Split => {
                    let half = f.size / 2;
                    let (b, c) = ((axis + 1) % 3, (axis + 2) % 3);
                    for u in 0..2 {
                        for v in 0..2 {
                            let mut lo = f.corner;
                            lo[b] += u * half;
                            lo[c] += v * half;
                            let quarter = square(axis, plane, lo, half);
                            let mut q = lo;
                            q[axis] = plane;
                            q[b] += half / 2;
                            q[c] += half / 2;
                            for i in 0..4 {
                                out.push(([r, q, quarter[i], quarter[(i + 1) % 4]], in_band));
                            }
                        }
                    }
                }
                node => {
                    let split: [bool; 4] = std::array::from_fn(|i| {
                        edge_is_split(octree, f.level, f.size, edge_start(i), edge_axis(i))
                    });
                    if node == Node::Leaf && !split.iter().any(|&s| s) {
                        if side > 0 {
                            let mut r2 = r;
                            r2[axis] += f.size;
                            let neighbour = Cube {
                                level: f.level,
                                c: nb.map(|x| x as u32),
                            };
                            let other = leaves.binary_search(&neighbour).ok();
                            let band = in_band || other.is_some_and(|i| flags.touching[i]);
                            if kept || other.is_some_and(|i| flags.keep[i]) {
                                for i in 0..4 {
                                    out.push(([r, r2, corners[i], corners[(i + 1) % 4]], band));
                                }
                            }
                        }
                        continue;
                    }
                    if !kept {
                        continue;
                    }
                    let mut centre = f.corner.map(|x| x + f.size / 2);
                    centre[axis] = plane;
                    for i in 0..4 {
                        for (p, q) in pieces(corners[i], corners[(i + 1) % 4], split[i]) {
                            out.push(([r, centre, p, q], in_band));
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::bcc::BccLattice;
    use crate::volume::quality::dihedral_angles_deg;
    use crate::volume::topology::face_neighbors;

    fn lattice_of(tree: &Octree) -> GradedLattice {
        let leaves = tree.leaves();
        let touching = vec![false; leaves.len()];
        let keep = vec![true; leaves.len()];
        GradedLattice::new(tree, &leaves, &touching, &keep)
    }

    fn tets_volume(l: &GradedLattice) -> f64 {
        l.tets
            .iter()
            .map(|t| {
                let [a, b, c, d] = t.map(|v| l.position(v));
                tet_signed_volume(a, b, c, d)
            })
            .sum()
    }

    /// The smallest and largest dihedral angle of the lattice tets.
    fn dihedral_range(l: &GradedLattice) -> (f64, f64) {
        l.tets.iter().fold((180.0f64, 0.0f64), |(lo, hi), t| {
            let [a, b, c, d] = t.map(|v| l.position(v));
            let angles = dihedral_angles_deg(a, b, c, d);
            (
                angles.iter().copied().fold(lo, f64::min),
                angles.iter().copied().fold(hi, f64::max),
            )
        })
    }

    #[test]
    fn an_unsplit_tree_is_the_bcc_lattice() {
        let tree = Octree::new(DVec3::new(1.0, 2.0, 3.0), 0.5, [3, 4, 5], 0).unwrap();
        let graded = lattice_of(&tree);
        let bcc = BccLattice {
            origin: DVec3::new(1.0, 2.0, 3.0),
            h: 0.5,
            n: [3, 4, 5],
        };
        let mut bcc_tets = Vec::new();
        for g in 0..Lattice::tet_groups(&bcc) {
            bcc.group_tets(g, &mut bcc_tets);
        }
        // Interior BCC tets, plus bisected tets on the box's sides.
        let interior = graded
            .tets
            .iter()
            .filter(|t| {
                let [a, b, c, d] = t.map(|v| graded.position(v));
                (tet_signed_volume(a, b, c, d) - 0.5f64.powi(3) / 12.0).abs() < 1e-12
            })
            .count();
        assert_eq!(interior, bcc_tets.len());
        let box_volume = 0.5f64.powi(3) * 60.0;
        assert!((tets_volume(&graded) - box_volume).abs() < 1e-9);
        let (lo, hi) = dihedral_range(&graded);
        assert!(lo > 44.9 && hi < 135.1, "{lo} {hi}");
    }

    #[test]
    fn a_graded_lattice_tiles_the_box_conformingly() {
        let mut tree = Octree::new(DVec3::ZERO, 4.0, [4, 3, 3], 3).unwrap();
        tree.split_cube(Cube {
            level: 2,
            c: [7, 5, 6],
        });
        tree.split_cube(Cube {
            level: 2,
            c: [0, 0, 0],
        });
        tree.balance();
        let l = lattice_of(&tree);
        assert!(
            l.leaves_per_level.iter().all(|&n| n > 0),
            "{:?}",
            l.leaves_per_level
        );
        // Positive tets filling the box exactly, every face shared by at most two tets, and
        // the only unshared faces on the box's sides.
        for t in &l.tets {
            let [a, b, c, d] = t.map(|v| l.position(v));
            assert!(tet_signed_volume(a, b, c, d) > 0.0);
        }
        let box_volume = 64.0 * 36.0;
        assert!((tets_volume(&l) - box_volume).abs() < 1e-9 * box_volume);
        face_neighbors(&l.tets).expect("conforming");
        let boundary = crate::volume::topology::boundary_faces(&l.tets);
        let extent = DVec3::new(16.0, 12.0, 12.0);
        for (f, _) in boundary {
            let p = f.map(|v| l.position(v));
            let on_side = (0..3).any(|a| {
                p.iter().all(|q| q[a].abs() < 1e-12)
                    || p.iter().all(|q| (q[a] - extent[a]).abs() < 1e-12)
            });
            assert!(on_side, "inner face {p:?} has one tet");
        }
        let (lo, hi) = dihedral_range(&l);
        eprintln!(
            "graded lattice dihedrals {lo:.2} - {hi:.2}, {} tets",
            l.tet_count()
        );
        assert!(lo > 20.0 && hi < 150.0, "{lo} {hi}");
        // Neighbour lists are symmetric, and edges are found both ways.
        let mut nb = Vec::new();
        for v in 0..l.vertex_count() as u32 {
            l.neighbors(v, &mut nb);
            for &w in &nb {
                assert_eq!(l.edge(v, w), l.edge(w, v));
                assert!(l.edge(v, w).is_some());
            }
        }
    }

    #[test]
    fn vertex_adjacency_is_every_edge_once_each_way_in_sorted_rows() {
        let tets = [[0, 1, 2, 3], [1, 2, 3, 4], [4, 5, 6, 1], [6, 7, 0, 2]];
        let (adjacency, start) = vertex_adjacency(&tets, 9);
        let mut expected = vec![Vec::new(); 9];
        for t in &tets {
            for &a in t {
                for &b in t {
                    if a != b && !expected[a as usize].contains(&b) {
                        expected[a as usize].push(b);
                    }
                }
            }
        }
        for (v, row) in expected.iter_mut().enumerate() {
            row.sort_unstable();
            assert_eq!(
                &adjacency[start[v]..start[v + 1]],
                row.as_slice(),
                "vertex {v}"
            );
        }
        assert_eq!(start[9], adjacency.len(), "vertex 8 is in no tet");
        assert_eq!(start[8], start[9]);
    }

    #[test]
    fn quad_diagonals_are_symmetric_in_the_inside_pair() {
        let mut tree = Octree::new(DVec3::ZERO, 4.0, [3, 3, 3], 2).unwrap();
        tree.split_cube(Cube {
            level: 1,
            c: [2, 2, 2],
        });
        tree.balance();
        let l = lattice_of(&tree);
        for t in &l.tets {
            for (i, j, k) in [
                (0, 1, 2),
                (0, 1, 3),
                (0, 2, 3),
                (1, 2, 3),
                (2, 3, 0),
                (1, 3, 0),
            ] {
                let (a, b, v) = (t[i], t[j], t[k]);
                let x = l.quad_diagonal(a, b, v);
                let y = l.quad_diagonal(b, a, v);
                assert_eq!(x, y, "face {a} {b} {v}");
            }
        }
    }
}
