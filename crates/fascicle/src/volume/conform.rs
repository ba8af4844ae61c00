//! Attachment-conforming boundary: the borders of the attachments and the sharp creases of the
//! input surface become chains of mesh edges, and every boundary face takes the label of the
//! input patch it lies on (after Doran 2013, "feature matching").
//!
//! 1. *Patches* of the input: its triangles split along *feature edges* — edges between two
//!    labels (an attachment's border) or where the normal turns by more than
//!    [`CREASE_DEGREES`] (a cut's rim). Each patch has one label.
//! 2. Every boundary node of the tet mesh lies on the input surface; it starts in the patch of
//!    its closest triangle.
//! 3. A boundary edge whose ends lie in different patches crosses a feature curve. Its
//!    nearer end, when within [`SNAP_FRACTION`] of the edge from the curve, moves onto the
//!    closest point of the curve between its two patches (or onto the corner where three
//!    patches meet), and then belongs to both; otherwise the edge is split where it meets
//!    the curve. A move or split that would flatten a tet (quality below
//!    [`SNAP_FLOOR_DEG`], in the last rounds [`LAST_SNAP_FLOOR_DEG`]) is refused and the
//!    other end is tried; an edge that nothing resolves is left and counted.
//! 4. Poor tets are smoothed ([`super::improve`]): inside vertices move freely, boundary
//!    nodes slide within their patch or along their curve, corners stay.
//! 5. A boundary face takes the label of the patch all its nodes share (a face along a curve
//!    the one its centroid projects onto); a face whose nodes share none (a crossing left
//!    unresolved) takes the label of its centroid's projection.
//!
//! So no face straddles a border: every node of an origin face lies on the origin patch or on
//! its border, on the input's own triangles and edges. O((b + f) log n) for `b` boundary
//! nodes, `f` feature edges and `n` input triangles.

use std::collections::BTreeMap;

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use super::improve::{quality_at, smooth_poor_tets, tet_quality, Freedom, Projection};
use crate::geom::{Aabb, Bvh, SurfaceIndex};
use crate::surface::{Label, LabelledSurface};

/// Neighbouring input triangles whose normals differ by more than this meet at a crease.
pub const CREASE_DEGREES: f64 = 60.0;
/// A snap in the first rounds may not leave a tet whose quality ([`tet_quality`]) is below
/// that of this dihedral.
pub const SNAP_FLOOR_DEG: f64 = 10.0;
/// The floor of the last rounds, for the crossings the first refused: a border off the mesh
/// costs the exactness of the Dirichlet data, a flatter tet only its share of the
/// smoothing afterwards.
pub const LAST_SNAP_FLOOR_DEG: f64 = 3.0;
/// Tets below this quality around moved nodes are smoothed afterwards.
pub const SMOOTH_AFTER_DEG: f64 = 15.0;
/// A patch bounded by creases (not by labels) with less than this fraction of the surface's
/// area is no feature: it joins its neighbours.
pub const MIN_PATCH_FRACTION: f64 = 0.01;
/// Rounds of snapping.
const ROUNDS: usize = 6;

/// What conforming did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ConformReport {
    /// Patches of the input surface and its feature edges.
    pub patches: usize,
    pub feature_edges: usize,
    /// Boundary nodes moved onto a feature curve or corner.
    pub snapped_nodes: usize,
    /// Boundary edges split where they cross a feature far from their ends.
    pub split_edges: usize,
    /// Boundary edges still crossing a feature (neither end could move).
    pub unresolved_edges: usize,
    /// Boundary faces labelled by the projection of their centroid (no shared patch).
    pub faces_by_centroid: usize,
    /// The dihedral range after snapping and smoothing.
    pub min_dihedral_deg: f64,
    pub max_dihedral_deg: f64,
}

/// The input's patches and feature curves.
struct Features {
    /// Patch of every input triangle.
    patch: Vec<u32>,
    /// Label of every patch.
    patch_label: Vec<Label>,
    /// Feature segments with the two patches they separate (sorted pair).
    segments: Vec<([DVec3; 2], [u32; 2])>,
    /// Per patch pair, a BVH over its segments (indices into `segments`).
    curves: BTreeMap<[u32; 2], (Bvh, Vec<u32>)>,
    /// Corners: input vertices where three or more patches meet, with their patches.
    corners: Vec<(DVec3, Vec<u32>)>,
}

impl Features {
    fn new(surface: &LabelledSurface) -> Self {
        let mesh = &surface.mesh;
        let normals: Vec<DVec3> = (0..mesh.len())
            .map(|t| {
                let [a, b, c] = mesh.corners(t);
                crate::geom::triangle::unit_normal(a, b, c)
            })
            .collect();
        // Undirected edges with their faces.
        let mut edges: Vec<((u32, u32), u32)> = mesh
            .triangles
            .iter()
            .enumerate()
            .flat_map(|(t, tri)| {
                (0..3).map(move |e| {
                    let (a, b) = (tri[e], tri[(e + 1) % 3]);
                    ((a.min(b), a.max(b)), t as u32)
                })
            })
            .collect();
        edges.par_sort_unstable();
        let cos_crease = CREASE_DEGREES.to_radians().cos();
        let mut feature = Vec::new();
        let mut smooth_pairs = Vec::new();
        let mut i = 0;
        while i < edges.len() {
            let mut j = i + 1;
            while j < edges.len() && edges[j].0 == edges[i].0 {
                j += 1;
            }
            if j - i == 2 {
                let (f, g) = (edges[i].1 as usize, edges[i + 1].1 as usize);
                let sharp = normals[f].dot(normals[g]) < cos_crease;
                if sharp || surface.labels[f] != surface.labels[g] {
                    feature.push((edges[i].0, f as u32, g as u32));
                } else {
                    smooth_pairs.push((f as u32, g as u32));
                }
            }
            i = j;
        }
        // Patches: faces joined across smooth edges. A crease patch of the same label that is
        // small (noise on a scanned surface turns single triangles by more than the crease
        // angle) joins its neighbours: only long creases, such as a cut's rim, are features.
        let (first, first_labels) = flood_patches(mesh.len(), &smooth_pairs, &surface.labels);
        let mut area = vec![0.0; first_labels.len()];
        for (t, &p) in first.iter().enumerate() {
            let [a, b, c] = mesh.corners(t);
            area[p as usize] += 0.5 * (b - a).cross(c - a).length();
        }
        let small_below = MIN_PATCH_FRACTION * area.iter().sum::<f64>();
        let (joined, feature): (Vec<_>, Vec<_>) = feature.into_iter().partition(|&(_, f, g)| {
            let (p, q) = (first[f as usize] as usize, first[g as usize] as usize);
            surface.labels[f as usize] == surface.labels[g as usize]
                && (area[p] < small_below || area[q] < small_below)
        });
        smooth_pairs.extend(joined.iter().map(|&(_, f, g)| (f, g)));
        let (patch, patch_label) = flood_patches(mesh.len(), &smooth_pairs, &surface.labels);
        let mut segments = Vec::new();
        let mut vertex_patches: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
        for &((a, b), f, g) in &feature {
            let (p, q) = (patch[f as usize], patch[g as usize]);
            if p == q {
                continue; // a crease inside one patch (it wraps around): not a border
            }
            let pair = [p.min(q), p.max(q)];
            segments.push(([mesh.vertices[a as usize], mesh.vertices[b as usize]], pair));
            for v in [a, b] {
                let e = vertex_patches.entry(v).or_default();
                e.extend_from_slice(&pair);
            }
        }
        let corners = vertex_patches
            .into_iter()
            .filter_map(|(v, mut ps)| {
                ps.sort_unstable();
                ps.dedup();
                (ps.len() >= 3).then(|| (mesh.vertices[v as usize], ps))
            })
            .collect();
        let mut by_pair: BTreeMap<[u32; 2], Vec<u32>> = BTreeMap::new();
        for (i, (_, pair)) in segments.iter().enumerate() {
            by_pair.entry(*pair).or_default().push(i as u32);
        }
        let curves = by_pair
            .into_iter()
            .map(|(pair, ids)| {
                let boxes: Vec<Aabb> = ids
                    .iter()
                    .map(|&i| Aabb::from_points(&segments[i as usize].0))
                    .collect();
                (pair, (Bvh::build(&boxes), ids))
            })
            .collect();
        Features {
            patch,
            patch_label,
            segments,
            curves,
            corners,
        }
    }

    /// The closest point to `p` on the curve between patches `pair`, with its distance.
    fn closest_on_curve(&self, pair: [u32; 2], p: DVec3) -> Option<(DVec3, f64)> {
        let (bvh, ids) = self.curves.get(&pair)?;
        let on_segment = |i: u32| {
            let [a, b] = self.segments[ids[i as usize] as usize].0;
            let d = b - a;
            let t = ((p - a).dot(d) / d.length_squared().max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
            a + t * d
        };
        let (i, d2) = bvh.nearest(p, f64::INFINITY, |i| (on_segment(i) - p).length_squared())?;
        Some((on_segment(i), d2.sqrt()))
    }

    /// The closest corner joining patches `a` and `b` to `p`.
    fn closest_corner(&self, a: u32, b: u32, p: DVec3) -> Option<(DVec3, f64, &[u32])> {
        self.corners
            .iter()
            .filter(|(_, ps)| ps.contains(&a) && ps.contains(&b))
            .map(|(c, ps)| (*c, (*c - p).length(), ps.as_slice()))
            .min_by(|x, y| x.1.total_cmp(&y.1))
    }
}

/// Connected sets of `n` faces joined by `pairs`: the patch of every face and the label of
/// every patch (taken from its first face).
fn flood_patches(n: usize, pairs: &[(u32, u32)], labels: &[Label]) -> (Vec<u32>, Vec<Label>) {
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); n];
    for &(f, g) in pairs {
        neighbours[f as usize].push(g);
        neighbours[g as usize].push(f);
    }
    let mut patch = vec![u32::MAX; n];
    let mut patch_label = Vec::new();
    let mut stack = Vec::new();
    for seed in 0..n {
        if patch[seed] != u32::MAX {
            continue;
        }
        let id = patch_label.len() as u32;
        patch_label.push(labels[seed]);
        patch[seed] = id;
        stack.push(seed as u32);
        while let Some(f) = stack.pop() {
            for &g in &neighbours[f as usize] {
                if patch[g as usize] == u32::MAX {
                    patch[g as usize] = id;
                    stack.push(g);
                }
            }
        }
    }
    (patch, patch_label)
}

/// Patches a boundary node belongs to (sorted; two or more on a feature).
type PatchSet = Vec<u32>;

fn disjoint(a: &[u32], b: &[u32]) -> bool {
    !a.iter().any(|x| b.contains(x))
}

/// Makes the boundary of the tet mesh conform to the features of `surface` (see the module
/// doc) and returns the label of every boundary face. Nodes move, and edges crossed far from
/// their ends are split (adding nodes, tets and faces).
pub fn conform_boundary(
    nodes: &mut Vec<DVec3>,
    tets: &mut Vec<[u32; 4]>,
    faces: &mut Vec<[u32; 3]>,
    surface: &LabelledSurface,
    index: &SurfaceIndex,
) -> (Vec<Label>, ConformReport) {
    let features = Features::new(surface);
    let mut report = ConformReport {
        patches: features.patch_label.len(),
        feature_edges: features.segments.len(),
        ..Default::default()
    };
    let mut boundary: Vec<u32> = faces.iter().flatten().copied().collect();
    boundary.par_sort_unstable();
    boundary.dedup();
    let mut sets: BTreeMap<u32, PatchSet> = boundary
        .par_iter()
        .map(|&n| {
            let patch = index
                .closest_point(nodes[n as usize])
                .map_or(0, |c| features.patch[c.triangle as usize]);
            (n, vec![patch])
        })
        .collect();
    let mut moved = vec![false; nodes.len()];
    if !features.segments.is_empty() {
        let mut mesh = Editable::new(nodes, tets, faces);
        // Rounds at the strict floor until they stop helping, then at the last floor.
        let mut floor = SNAP_FLOOR_DEG;
        for _ in 0..ROUNDS {
            let crossing: Vec<(u32, u32)> = mesh
                .boundary_edges()
                .into_iter()
                .filter(|&(u, v)| disjoint(&sets[&u], &sets[&v]))
                .collect();
            if crossing.is_empty() {
                break;
            }
            let mut any = false;
            for (u, v) in crossing {
                if !disjoint(&sets[&u], &sets[&v]) || !mesh.has_boundary_edge(u, v) {
                    continue; // resolved by an earlier move this round
                }
                if resolve_crossing(&mut mesh, &features, &mut sets, &mut moved, u, v, floor) {
                    any = true;
                    report.split_edges += usize::from(mesh.nodes.len() > moved.len());
                    moved.resize(mesh.nodes.len(), true);
                }
            }
            if !any {
                if floor == LAST_SNAP_FLOOR_DEG {
                    break;
                }
                floor = LAST_SNAP_FLOOR_DEG;
            }
        }
        report.unresolved_edges = mesh
            .boundary_edges()
            .into_iter()
            .filter(|&(u, v)| disjoint(&sets[&u], &sets[&v]))
            .count();
        mesh.finish(nodes, tets, faces);
    }
    report.snapped_nodes = moved.iter().filter(|&&m| m).count() - report.split_edges;
    if report.snapped_nodes + report.split_edges > 0 {
        // Boundary nodes slide within their patch or along their curve; corners stay.
        let freedom: Vec<Freedom> = (0..nodes.len())
            .map(|n| match sets.get(&(n as u32)) {
                None => Freedom::Free,
                Some(set) if set.len() <= 2 => Freedom::OnSurface,
                Some(_) => Freedom::Fixed,
            })
            .collect();
        let within = WithinPatch {
            index,
            features: &features,
            sets: &sets,
        };
        smooth_poor_tets(nodes, tets, &freedom, Some(&within), SMOOTH_AFTER_DEG);
    }
    let labels: Vec<(Label, bool)> = faces
        .par_iter()
        .map(|f| face_label(&features, &sets, nodes, index, f))
        .collect();
    report.faces_by_centroid = labels.iter().filter(|x| x.1).count();
    let (lo, hi) = dihedral_range(nodes, tets);
    report.min_dihedral_deg = lo;
    report.max_dihedral_deg = hi;
    (labels.into_iter().map(|x| x.0).collect(), report)
}

/// A crossing edge whose nearer end is within this fraction of its length from the feature
/// moves that end onto it; otherwise the edge is split at the feature.
const SNAP_FRACTION: f64 = 0.3;

/// Resolves the crossing boundary edge `uv`: snaps its nearer end onto the feature when that
/// is close and keeps the tets good, else splits the edge at the feature, else snaps the
/// other end if that keeps the tets good. An edge none of these resolves stays (its faces
/// are labelled by their centroids): a sliver would cost more than a jagged border.
/// Returns whether anything changed.
fn resolve_crossing(
    mesh: &mut Editable,
    features: &Features,
    sets: &mut BTreeMap<u32, PatchSet>,
    moved: &mut [bool],
    u: u32,
    v: u32,
    floor_deg: f64,
) -> bool {
    let length = (mesh.nodes[u as usize] - mesh.nodes[v as usize]).length();
    let mut ends: Vec<(f64, u32, DVec3, PatchSet)> = [(u, v), (v, u)]
        .into_iter()
        .filter_map(|(n, other)| {
            snap_target(features, sets, &mesh.nodes, n, other).map(|(q, d, set)| (d, n, q, set))
        })
        .collect();
    ends.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let floor = quality_at(floor_deg);
    let add = |sets: &mut BTreeMap<u32, PatchSet>, n: u32, set: &[u32]| {
        let e = sets.entry(n).or_default();
        e.extend_from_slice(set);
        e.sort_unstable();
        e.dedup();
    };
    if let Some((d, n, q, set)) = ends.first() {
        if *d <= SNAP_FRACTION * length && mesh.try_move(*n, *q, floor) {
            add(sets, *n, set);
            moved[*n as usize] = true;
            return true;
        }
    }
    // Split at the feature point nearest to the edge's midpoint.
    let mid = 0.5 * (mesh.nodes[u as usize] + mesh.nodes[v as usize]);
    let pairs: Vec<[u32; 2]> = sets[&u]
        .iter()
        .flat_map(|&a| sets[&v].iter().map(move |&b| [a.min(b), a.max(b)]))
        .collect();
    let split_at = pairs
        .iter()
        .filter_map(|&pair| {
            features
                .closest_on_curve(pair, mid)
                .map(|(q, d)| (d, q, pair))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    if let Some((_, q, pair)) = split_at {
        if let Some(w) = mesh.try_split(u, v, q, floor) {
            add(sets, w, &pair);
            return true;
        }
    }
    // A far end whose move keeps the tets good (the near one may be pinned by its tets).
    for (_, n, q, set) in ends.iter().skip(1) {
        if mesh.try_move(*n, *q, floor) {
            add(sets, *n, set);
            moved[*n as usize] = true;
            return true;
        }
    }
    false
}

/// The tet mesh being conformed: tets and boundary faces around each node, for local moves
/// and edge splits.
struct Editable {
    nodes: Vec<DVec3>,
    tets: Vec<[u32; 4]>,
    faces: Vec<[u32; 3]>,
    node_tets: Vec<Vec<u32>>,
    node_faces: BTreeMap<u32, Vec<u32>>,
}

impl Editable {
    fn new(nodes: &mut Vec<DVec3>, tets: &mut Vec<[u32; 4]>, faces: &mut Vec<[u32; 3]>) -> Self {
        let nodes = std::mem::take(nodes);
        let tets = std::mem::take(tets);
        let faces = std::mem::take(faces);
        let mut node_tets = vec![Vec::new(); nodes.len()];
        for (i, t) in tets.iter().enumerate() {
            for &n in t {
                node_tets[n as usize].push(i as u32);
            }
        }
        let mut node_faces: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
        for (i, f) in faces.iter().enumerate() {
            for &n in f {
                node_faces.entry(n).or_default().push(i as u32);
            }
        }
        Editable {
            nodes,
            tets,
            faces,
            node_tets,
            node_faces,
        }
    }

    fn finish(self, nodes: &mut Vec<DVec3>, tets: &mut Vec<[u32; 4]>, faces: &mut Vec<[u32; 3]>) {
        *nodes = self.nodes;
        *tets = self.tets;
        *faces = self.faces;
    }

    /// Undirected boundary edges, sorted.
    fn boundary_edges(&self) -> Vec<(u32, u32)> {
        let mut edges: Vec<(u32, u32)> = self
            .faces
            .iter()
            .flat_map(|f| {
                [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])].map(|(a, b)| (a.min(b), a.max(b)))
            })
            .collect();
        edges.par_sort_unstable();
        edges.dedup();
        edges
    }

    fn has_boundary_edge(&self, u: u32, v: u32) -> bool {
        self.node_faces
            .get(&u)
            .is_some_and(|fs| fs.iter().any(|&f| self.faces[f as usize].contains(&v)))
    }

    fn worst_quality(&self, tets: impl Iterator<Item = [u32; 4]>) -> f64 {
        tets.map(|t| {
            let [a, b, c, d] = t.map(|k| self.nodes[k as usize]);
            tet_quality(a, b, c, d)
        })
        .fold(f64::INFINITY, f64::min)
    }

    /// Moves node `n` to `q` if every tet around it keeps a quality of at least `floor`.
    fn try_move(&mut self, n: u32, q: DVec3, floor: f64) -> bool {
        let old = self.nodes[n as usize];
        self.nodes[n as usize] = q;
        let star = &self.node_tets[n as usize];
        let worst = self.worst_quality(star.iter().map(|&t| self.tets[t as usize]));
        if worst < floor {
            self.nodes[n as usize] = old;
            return false;
        }
        true
    }

    /// Splits edge `uv` at the new node `q` (every tet and boundary face holding it becomes
    /// two) if every new tet has a quality of at least `floor`; returns the new node.
    fn try_split(&mut self, u: u32, v: u32, q: DVec3, floor: f64) -> Option<u32> {
        let around: Vec<u32> = self.node_tets[u as usize]
            .iter()
            .copied()
            .filter(|&t| self.tets[t as usize].contains(&v))
            .collect();
        let w = self.nodes.len() as u32;
        let replace = |t: [u32; 4], from: u32| t.map(|k| if k == from { w } else { k });
        self.nodes.push(q);
        let halves = around.iter().flat_map(|&t| {
            let t = self.tets[t as usize];
            [replace(t, u), replace(t, v)]
        });
        if self.worst_quality(halves) < floor {
            self.nodes.pop();
            return None;
        }
        self.node_tets.push(Vec::new());
        for t in around {
            let old = self.tets[t as usize];
            let (a, b) = (replace(old, v), replace(old, u));
            self.tets[t as usize] = a;
            let new = self.tets.len() as u32;
            self.tets.push(b);
            // t no longer holds v; the new tet holds w instead of u.
            self.node_tets[v as usize].retain(|&x| x != t);
            self.node_tets[v as usize].push(new);
            for k in b {
                if k != u && k != v && k != w {
                    self.node_tets[k as usize].push(new);
                }
            }
            self.node_tets[w as usize].extend([t, new]);
        }
        let faces: Vec<u32> = self.node_faces[&u]
            .iter()
            .copied()
            .filter(|&f| self.faces[f as usize].contains(&v))
            .collect();
        for f in faces {
            let old = self.faces[f as usize];
            let swap = |from: u32| old.map(|k| if k == from { w } else { k });
            self.faces[f as usize] = swap(v);
            let new = self.faces.len() as u32;
            self.faces.push(swap(u));
            let vf = self.node_faces.get_mut(&v).expect("v is on the boundary");
            vf.retain(|&x| x != f);
            vf.push(new);
            for k in swap(u) {
                if k != v && k != w {
                    self.node_faces.entry(k).or_default().push(new);
                }
            }
            self.node_faces.entry(w).or_default().extend([f, new]);
        }
        Some(w)
    }
}

/// Projection onto the input surface that keeps a boundary node within its patch.
struct WithinPatch<'a> {
    index: &'a SurfaceIndex<'a>,
    features: &'a Features,
    sets: &'a BTreeMap<u32, PatchSet>,
}

impl Projection for WithinPatch<'_> {
    /// A node of one patch to its closest point in the patch, a node on a curve to its closest
    /// point on the curve; corners stay.
    fn project(&self, vertex: u32, p: DVec3) -> Option<DVec3> {
        let set = self.sets.get(&vertex)?;
        match set.as_slice() {
            [patch] => {
                let c = self.index.closest_point(p)?;
                (self.features.patch[c.triangle as usize] == *patch).then_some(c.point)
            }
            [a, b] => self.features.closest_on_curve([*a, *b], p).map(|x| x.0),
            _ => None,
        }
    }
}

/// Where node `n` would snap to resolve its edge to `other`: the closest point of the curve
/// between one of its patches and one of `other`'s, or the nearest corner joining them when
/// that is closer; with the patches the node then belongs to.
fn snap_target(
    features: &Features,
    sets: &BTreeMap<u32, PatchSet>,
    nodes: &[DVec3],
    n: u32,
    other: u32,
) -> Option<(DVec3, f64, PatchSet)> {
    let p = nodes[n as usize];
    let mut best: Option<(DVec3, f64, PatchSet)> = None;
    for &a in &sets[&n] {
        for &b in &sets[&other] {
            let pair = [a.min(b), a.max(b)];
            let mut consider = |target: DVec3, d: f64, set: PatchSet| {
                if best.as_ref().is_none_or(|x| d < x.1) {
                    best = Some((target, d, set));
                }
            };
            if let Some((q, d)) = features.closest_on_curve(pair, p) {
                consider(q, d, pair.to_vec());
            }
            if let Some((q, d, ps)) = features.closest_corner(a, b, p) {
                consider(q, d, ps.to_vec());
            }
        }
    }
    best
}

/// The label of a boundary face and whether it came from its centroid's projection alone.
fn face_label(
    features: &Features,
    sets: &BTreeMap<u32, PatchSet>,
    nodes: &[DVec3],
    index: &SurfaceIndex,
    f: &[u32; 3],
) -> (Label, bool) {
    let mut common: Vec<u32> = sets[&f[0]].clone();
    common.retain(|p| sets[&f[1]].contains(p) && sets[&f[2]].contains(p));
    if common.len() == 1 {
        return (features.patch_label[common[0] as usize], false);
    }
    let centroid = (nodes[f[0] as usize] + nodes[f[1] as usize] + nodes[f[2] as usize]) / 3.0;
    let projected = index
        .closest_point(centroid)
        .map(|c| features.patch[c.triangle as usize]);
    match projected {
        Some(p) if common.is_empty() || common.contains(&p) => {
            (features.patch_label[p as usize], common.is_empty())
        }
        // All nodes on one curve, the centroid off both its sides: the curve's first patch.
        _ if !common.is_empty() => (features.patch_label[common[0] as usize], false),
        _ => (Label::Free, true),
    }
}

/// The smallest and largest dihedral angles of the mesh, in degrees.
fn dihedral_range(nodes: &[DVec3], tets: &[[u32; 4]]) -> (f64, f64) {
    tets.par_iter()
        .with_min_len(4096)
        .map(|t| {
            let [a, b, c, d] = t.map(|n| nodes[n as usize]);
            let angles = super::quality::dihedral_angles_deg(a, b, c, d);
            (
                angles.iter().copied().fold(f64::INFINITY, f64::min),
                angles.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            )
        })
        .reduce(
            || (f64::INFINITY, f64::NEG_INFINITY),
            |x, y| (x.0.min(y.0), x.1.max(y.1)),
        )
}
