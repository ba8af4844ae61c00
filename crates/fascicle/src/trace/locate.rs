//! Point location in a tet mesh: a BVH over tet boxes for a first hit, then walks along tet
//! adjacency with barycentric coordinates for every next query near the last one.
//!
//! Two walks are offered. The *visibility walk* ([`Locator::locate`]) moves from a hint tet
//! across the face with the most negative barycentric coordinate of the query point until all
//! are non-negative (Devillers, Pion & Teillaud, "Walking in a triangulation", 2002); it never
//! steps straight back, is bounded to [`MAX_WALK`] steps and falls back to the BVH when it
//! reaches the boundary or runs too long, so it terminates on any mesh (cycles, non-convex
//! domains). The *segment walk* ([`Locator::walk_segment`]) follows the straight segment from a
//! point inside a tet to another point, tet by tet, and reports either the tet holding the end
//! or the boundary face the segment leaves through and where: what the tracer needs to clip a
//! fascicle on the insertion or to slide it along the free surface.
//!
//! Barycentric maps are precomputed per tet (96 bytes each), so a walk step costs three dot
//! products. Build: O(n log n) (face matching and the BVH); a query near its hint: O(1).

use std::collections::HashMap;

use glam::DVec3;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::geom::Label;
use crate::geom::{Aabb, Bvh};
use crate::volume::topology::{face_neighbors, opposite_face, NO_NEIGHBOR};
use crate::volume::TetMesh;

/// Maximum number of tets a walk visits before it falls back to the BVH.
pub const MAX_WALK: usize = 256;

/// Barycentric tolerance: a point whose coordinates are all at least `-INSIDE_TOLERANCE` is
/// inside (dimensionless).
pub const INSIDE_TOLERANCE: f64 = 1e-12;

/// Adjacency entries at or above this bit are boundary faces: `BOUNDARY | face index`.
const BOUNDARY: u32 = 1 << 31;
/// Adjacency entry of a boundary tet face that matches no face of `TetMesh::faces`.
const UNMATCHED: u32 = u32::MAX;

/// The affine map from a point to the barycentric coordinates of corners 1..3 of a tet.
#[derive(Debug, Clone, Copy)]
struct BaryMap {
    origin: DVec3,
    rows: [DVec3; 3],
}

impl BaryMap {
    fn new(p: [DVec3; 4]) -> Self {
        let (e1, e2, e3) = (p[1] - p[0], p[2] - p[0], p[3] - p[0]);
        let det = e1.dot(e2.cross(e3));
        let inv = 1.0 / det;
        BaryMap {
            origin: p[0],
            rows: [e2.cross(e3) * inv, e3.cross(e1) * inv, e1.cross(e2) * inv],
        }
    }

    #[inline]
    fn apply(&self, p: DVec3) -> [f64; 4] {
        let d = p - self.origin;
        let b1 = self.rows[0].dot(d);
        let b2 = self.rows[1].dot(d);
        let b3 = self.rows[2].dot(d);
        [1.0 - b1 - b2 - b3, b1, b2, b3]
    }
}

/// What lies across a face of a tet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Across {
    /// Another tet.
    Tet(u32),
    /// The mesh boundary: the index of the matching face in `TetMesh::faces`, if any.
    Boundary(Option<u32>),
}

/// The result of locating a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// The tet containing the point, or (when `inside` is false) the boundary tet where the
    /// walk towards it stopped, whose linear extension the caller may use to extrapolate.
    pub tet: u32,
    /// Barycentric coordinates of the point in `tet` (negative entries when outside).
    pub bary: [f64; 4],
    /// True when the point lies in `tet` (within [`INSIDE_TOLERANCE`]).
    pub inside: bool,
}

/// The result of walking a straight segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SegmentEnd {
    /// The segment stays in the mesh; `tet` contains its end.
    Inside { tet: u32 },
    /// The segment leaves the mesh through local face `local_face` of `tet` (a boundary
    /// face), at parameter `t` in [0, 1] along the segment; `face` is the matching index into
    /// `TetMesh::faces`, if any.
    Crossed {
        tet: u32,
        local_face: u8,
        t: f64,
        face: Option<u32>,
    },
}

/// Point location structure over a tet mesh (see the module documentation): the mesh and
/// the [`LocatorIndex`] built of it.
#[derive(Debug, Clone)]
pub struct Locator<'a> {
    pub mesh: &'a TetMesh,
    index: LocatorIndex,
}

/// What a [`Locator`] precomputes from its mesh, owned: built from the mesh alone (the
/// pipeline builds it while the potential is solved), then joined to the mesh by
/// [`Locator::with_index`].
#[derive(Debug, Clone)]
pub struct LocatorIndex {
    /// BVH over the boxes of the tets.
    bvh: Bvh,
    /// Per tet and local face (opposite corner `i`): neighbour tet or `BOUNDARY | face`.
    adjacency: Vec<[u32; 4]>,
    maps: Vec<BaryMap>,
    /// For every face of `mesh.faces`, the tet it bounds (`u32::MAX` when none matched).
    face_tet: Vec<u32>,
    /// The mesh's mean edge length: the length scale of walks and of the tracer's defaults.
    edge_length: f64,
}

fn sorted3(mut f: [u32; 3]) -> [u32; 3] {
    f.sort_unstable();
    f
}

impl LocatorIndex {
    /// Builds the index of `mesh`. Errors when the mesh is empty, has more than 2^31 tets, or
    /// a face is shared by more than two tets. O(n log n).
    pub fn new(mesh: &TetMesh) -> Result<Self> {
        if mesh.tets.is_empty() {
            return Err(Error::input("the mesh has no tetrahedra"));
        }
        if mesh.tets.len() >= BOUNDARY as usize || mesh.faces.len() >= BOUNDARY as usize {
            return Err(Error::Limit(format!(
                "the mesh has {} tets and {} boundary faces; point location supports fewer than 2^31",
                mesh.tets.len(),
                mesh.faces.len()
            )));
        }
        let n_nodes = mesh.nodes.len();
        if let Some(i) = mesh
            .tets
            .iter()
            .position(|t| t.iter().any(|&v| v as usize >= n_nodes))
        {
            return Err(Error::input(format!("tet {i} refers to a missing node")));
        }
        let mut adjacency = face_neighbors(&mesh.tets)
            .map_err(|e| Error::input(format!("invalid tet mesh: {e}")))?;
        let face_index = face_lookup(mesh);
        let mut face_tet = vec![u32::MAX; mesh.faces.len()];
        for (t, adj) in adjacency.iter_mut().enumerate() {
            for (i, a) in adj.iter_mut().enumerate() {
                if *a == NO_NEIGHBOR {
                    let key = sorted3(opposite_face(mesh.tets[t], i));
                    *a = match face_index.get(&key) {
                        Some(&f) => {
                            face_tet[f as usize] = t as u32;
                            BOUNDARY | f
                        }
                        None => UNMATCHED,
                    };
                }
            }
        }
        let maps: Vec<BaryMap> = (0..mesh.tets.len())
            .into_par_iter()
            .map(|t| BaryMap::new(mesh.corners(t)))
            .collect();
        let boxes: Vec<Aabb> = (0..mesh.tets.len())
            .into_par_iter()
            .map(|t| Aabb::from_points(&mesh.corners(t)))
            .collect();
        let bvh = Bvh::build(&boxes);
        let edge_length = mean_edge_length(mesh);
        Ok(LocatorIndex {
            bvh,
            adjacency,
            maps,
            face_tet,
            edge_length,
        })
    }
}

/// Boundary faces by sorted corners; the first of duplicated faces wins.
fn face_lookup(mesh: &TetMesh) -> HashMap<[u32; 3], u32> {
    let mut map = HashMap::with_capacity(mesh.faces.len());
    for (i, &f) in mesh.faces.iter().enumerate() {
        map.entry(sorted3(f)).or_insert(i as u32);
    }
    map
}

impl<'a> Locator<'a> {
    /// Builds the locator (its [`LocatorIndex`], then joined to `mesh`). Errors: those of
    /// [`LocatorIndex::new`]. O(n log n).
    pub fn new(mesh: &'a TetMesh) -> Result<Self> {
        Self::with_index(mesh, LocatorIndex::new(mesh)?)
    }

    /// The locator of `mesh` from an index built of it. Errors when the index's tet or face
    /// count is not the mesh's (an index of another mesh).
    pub fn with_index(mesh: &'a TetMesh, index: LocatorIndex) -> Result<Self> {
        if index.adjacency.len() != mesh.tets.len() || index.face_tet.len() != mesh.faces.len() {
            return Err(Error::input(format!(
                "the point-location index was built for {} tets and {} faces, not this mesh's {} and {}",
                index.adjacency.len(),
                index.face_tet.len(),
                mesh.tets.len(),
                mesh.faces.len()
            )));
        }
        Ok(Locator { mesh, index })
    }

    /// The mesh's mean edge length: the length scale of walks and of the tracer's defaults.
    pub fn edge_length(&self) -> f64 {
        self.index.edge_length
    }

    /// Barycentric coordinates of `p` in tet `t` (corner order of `mesh.tets[t]`).
    #[inline]
    pub fn barycentric(&self, t: u32, p: DVec3) -> [f64; 4] {
        self.index.maps[t as usize].apply(p)
    }

    /// What lies across local face `i` (opposite corner `i`) of tet `t`.
    #[inline]
    pub fn across(&self, t: u32, i: usize) -> Across {
        match self.index.adjacency[t as usize][i] {
            UNMATCHED => Across::Boundary(None),
            a if a & BOUNDARY != 0 => Across::Boundary(Some(a & !BOUNDARY)),
            a => Across::Tet(a),
        }
    }

    /// The label of what lies across local face `i` of tet `t`: `None` for another tet, the
    /// face's label on the boundary (`Free` for a boundary face missing from `mesh.faces`).
    pub fn boundary_label(&self, t: u32, i: usize) -> Option<Label> {
        match self.across(t, i) {
            Across::Tet(_) => None,
            Across::Boundary(Some(f)) => Some(
                self.mesh
                    .face_label
                    .get(f as usize)
                    .copied()
                    .unwrap_or(Label::Free),
            ),
            Across::Boundary(None) => Some(Label::Free),
        }
    }

    /// The tet bounded by face `f` of `mesh.faces`, if the face matches a tet face.
    pub fn face_tet(&self, f: usize) -> Option<u32> {
        self.index
            .face_tet
            .get(f)
            .copied()
            .filter(|&t| t != u32::MAX)
    }

    /// The tet containing `p` found with the BVH alone: among the tets whose box holds `p`,
    /// the one where `p` is deepest (largest minimum barycentric), ties to the lower index.
    /// O(log n) plus the overlapping boxes.
    pub fn locate_bvh(&self, p: DVec3) -> Option<Hit> {
        let q = Aabb { min: p, max: p };
        let mut best: Option<(f64, u32, [f64; 4])> = None;
        self.index.bvh.for_each_overlapping(&q, |t| {
            let b = self.barycentric(t, p);
            let depth = b.iter().copied().fold(f64::INFINITY, f64::min);
            if depth >= -INSIDE_TOLERANCE {
                let better = match best {
                    None => true,
                    Some((d, bt, _)) => depth > d || (depth == d && t < bt),
                };
                if better {
                    best = Some((depth, t, b));
                }
            }
        });
        best.map(|(_, tet, bary)| Hit {
            tet,
            bary,
            inside: true,
        })
    }

    /// Locates `p` by a visibility walk from tet `hint` (see the module documentation).
    /// Returns the containing tet, or, for a point outside the mesh, the boundary tet where
    /// the walk stopped with `inside == false`.
    pub fn locate(&self, p: DVec3, hint: u32) -> Hit {
        let mut t = hint.min(self.index.maps.len() as u32 - 1);
        let mut previous = u32::MAX;
        for _ in 0..MAX_WALK {
            let b = self.barycentric(t, p);
            let mut next = None;
            let mut most_negative = -INSIDE_TOLERANCE;
            let mut outside = false;
            for (i, &bi) in b.iter().enumerate() {
                if bi.is_nan() || bi < -INSIDE_TOLERANCE {
                    outside = true;
                    if let Across::Tet(n) = self.across(t, i) {
                        if n != previous && bi < most_negative {
                            most_negative = bi;
                            next = Some(n);
                        }
                    }
                }
            }
            if !outside {
                return Hit {
                    tet: t,
                    bary: b,
                    inside: true,
                };
            }
            match next {
                Some(n) => {
                    previous = t;
                    t = n;
                }
                None => break,
            }
        }
        self.locate_bvh(p).unwrap_or(Hit {
            tet: t,
            bary: self.barycentric(t, p),
            inside: false,
        })
    }

    /// Follows the straight segment `a -> b` from tet `start`, which must contain `a` (up to
    /// rounding), tet by tet (see [`SegmentEnd`]). Bounded to [`MAX_WALK`] tets; past that it
    /// decides with the BVH whether `b` is inside.
    pub fn walk_segment(&self, start: u32, a: DVec3, b: DVec3) -> SegmentEnd {
        let mut t = start.min(self.index.maps.len() as u32 - 1);
        let mut previous = u32::MAX;
        let mut t_done = 0.0f64;
        for _ in 0..MAX_WALK {
            let la = self.barycentric(t, a);
            let lb = self.barycentric(t, b);
            let mut exit: Option<(usize, f64)> = None;
            for i in 0..4 {
                if lb[i] >= -INSIDE_TOLERANCE {
                    continue;
                }
                let drop = la[i] - lb[i];
                let s = if drop > 0.0 {
                    (la[i] / drop).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let leads_back = matches!(self.across(t, i), Across::Tet(n) if n == previous);
                let better = match exit {
                    None => true,
                    Some((_, best)) => s < best,
                };
                if better && !leads_back {
                    exit = Some((i, s));
                }
            }
            let Some((i, s)) = exit else {
                if lb.iter().all(|&x| x >= -INSIDE_TOLERANCE) {
                    return SegmentEnd::Inside { tet: t };
                }
                // Only the way back remains: numerically stuck on an edge.
                break;
            };
            t_done = t_done.max(s);
            match self.across(t, i) {
                Across::Tet(n) => {
                    previous = t;
                    t = n;
                }
                Across::Boundary(face) => {
                    return SegmentEnd::Crossed {
                        tet: t,
                        local_face: i as u8,
                        t: t_done,
                        face,
                    };
                }
            }
        }
        self.segment_fallback(t, a, b, t_done)
    }

    /// When a segment walk is stuck: `b` inside by the BVH, or leaving through the most
    /// violated boundary face of the last tet.
    fn segment_fallback(&self, t: u32, a: DVec3, b: DVec3, t_done: f64) -> SegmentEnd {
        if let Some(hit) = self.locate_bvh(b) {
            return SegmentEnd::Inside { tet: hit.tet };
        }
        let la = self.barycentric(t, a);
        let lb = self.barycentric(t, b);
        let mut best: Option<(usize, f64)> = None;
        for (i, &l) in lb.iter().enumerate() {
            if let Across::Boundary(_) = self.across(t, i) {
                if best.is_none_or(|(_, v)| l < v) {
                    best = Some((i, l));
                }
            }
        }
        let (i, _) = best.unwrap_or((0, 0.0));
        let drop = la[i] - lb[i];
        let s = if drop > 0.0 {
            (la[i] / drop).clamp(t_done, 1.0)
        } else {
            t_done
        };
        let face = match self.across(t, i) {
            Across::Boundary(f) => f,
            Across::Tet(_) => None,
        };
        SegmentEnd::Crossed {
            tet: t,
            local_face: i as u8,
            t: s,
            face,
        }
    }

    /// Outward unit normal and one corner of local face `i` of tet `t`.
    pub fn face_plane(&self, t: u32, i: usize) -> (DVec3, DVec3) {
        let f = opposite_face(self.mesh.tets[t as usize], i);
        let [a, b, c] = f.map(|v| self.mesh.nodes[v as usize]);
        ((b - a).cross(c - a).normalize_or_zero(), a)
    }
}

/// Mean length of the tet edges (each edge counted once per tet that has it). O(n).
pub fn mean_edge_length(mesh: &TetMesh) -> f64 {
    const EDGES: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
    let per_tet: Vec<f64> = (0..mesh.tets.len())
        .into_par_iter()
        .map(|t| {
            let p = mesh.corners(t);
            EDGES.iter().map(|&(i, j)| p[i].distance(p[j])).sum::<f64>()
        })
        .collect();
    let total: f64 = per_tet.iter().sum();
    if mesh.tets.is_empty() {
        0.0
    } else {
        total / (6 * mesh.tets.len()) as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::volume::structured::box_mesh;

    fn unit_box(n: usize) -> TetMesh {
        box_mesh(DVec3::ZERO, DVec3::ONE, [n, n, n], |c| {
            if c.z > 1.0 - 1e-9 {
                Label::Origin
            } else if c.z < 1e-9 {
                Label::Insertion
            } else {
                Label::Free
            }
        })
    }

    fn points(n: usize) -> Vec<DVec3> {
        let mut g = crate::random::SplitMix64::new(5);
        (0..n)
            .map(|_| DVec3::new(g.next_open01(), g.next_open01(), g.next_open01()))
            .collect()
    }

    #[test]
    fn walk_finds_the_tet_that_contains_the_point() {
        let mesh = unit_box(6);
        let loc = Locator::new(&mesh).unwrap();
        let mut hint = 0;
        for p in points(500) {
            let hit = loc.locate(p, hint);
            assert!(hit.inside);
            assert!(hit.bary.iter().all(|&b| b >= -INSIDE_TOLERANCE));
            let corners = mesh.corners(hit.tet as usize);
            let back: DVec3 = (0..4).map(|i| corners[i] * hit.bary[i]).sum();
            assert!((back - p).length() < 1e-12);
            hint = hit.tet;
        }
    }

    #[test]
    fn point_outside_is_reported_with_a_boundary_tet() {
        let mesh = unit_box(4);
        let loc = Locator::new(&mesh).unwrap();
        let hit = loc.locate(DVec3::new(0.5, 0.5, 1.2), 0);
        assert!(!hit.inside);
        // The walk stopped in a tet touching the top.
        let top = (0..4).any(|i| loc.boundary_label(hit.tet, i) == Some(Label::Origin));
        assert!(top);
        assert!(loc.locate_bvh(DVec3::new(2.0, 0.5, 0.5)).is_none());
    }

    #[test]
    fn segment_walk_reports_the_exit_face_and_parameter() {
        let mesh = unit_box(5);
        let loc = Locator::new(&mesh).unwrap();
        let a = DVec3::new(0.31, 0.43, 0.5);
        let start = loc.locate(a, 0).tet;
        match loc.walk_segment(start, a, DVec3::new(0.31, 0.43, -0.5)) {
            SegmentEnd::Crossed {
                tet,
                local_face,
                t,
                face,
            } => {
                assert!((t - 0.5).abs() < 1e-12, "{t}");
                assert_eq!(
                    loc.boundary_label(tet, local_face as usize),
                    Some(Label::Insertion)
                );
                assert_eq!(mesh.face_label[face.unwrap() as usize], Label::Insertion);
                let (n, _) = loc.face_plane(tet, local_face as usize);
                assert!((n - DVec3::NEG_Z).length() < 1e-12);
            }
            other => panic!("expected a crossing, got {other:?}"),
        }
        let b = DVec3::new(0.9, 0.1, 0.95);
        match loc.walk_segment(start, a, b) {
            SegmentEnd::Inside { tet } => assert!(loc.locate(b, tet).tet == tet),
            other => panic!("expected inside, got {other:?}"),
        }
    }

    #[test]
    fn every_boundary_face_maps_to_its_tet() {
        let mesh = unit_box(3);
        let loc = Locator::new(&mesh).unwrap();
        for f in 0..mesh.faces.len() {
            let t = loc.face_tet(f).unwrap();
            let c: DVec3 = mesh.faces[f]
                .iter()
                .map(|&v| mesh.nodes[v as usize])
                .sum::<DVec3>()
                / 3.0;
            let b = loc.barycentric(t, c);
            assert!(b.iter().all(|&x| x >= -1e-12));
        }
        assert!((loc.edge_length() - mean_edge_length(&mesh)).abs() < 1e-15);
    }

    #[test]
    fn empty_or_broken_meshes_are_errors() {
        assert!(Locator::new(&TetMesh::default()).is_err());
        let mut mesh = unit_box(1);
        mesh.tets[0][0] = 999;
        let msg = Locator::new(&mesh).unwrap_err().to_string();
        assert!(msg.contains("tet 0"), "{msg}");
    }
}
