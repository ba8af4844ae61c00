//! Attachment-conforming boundary: the borders of the attachments and the sharp creases of the
//! input surface become chains of mesh edges, and every boundary face takes the label of the
//! input patch it lies on (after Doran 2013, "feature matching").
//!
//! 1. *Patches* of the input: its triangles split along *feature edges* — edges between two
//!    labels (an attachment's border), where the normal turns by more than
//!    [`CREASE_DEGREES`] (a cut's rim), or around a *planar facet*: connected triangles in one
//!    plane, together wider than the mesh's cells and a sizeable part of the surface (a prism's
//!    side, a flat cut), whose border the mesh can follow however gently it turns. Each patch
//!    has one label.
//! 2. Every boundary node of the tet mesh lies on the input surface; it starts in the patch of
//!    its closest triangle.
//! 3. A boundary edge whose ends lie in different patches crosses a feature curve. Its
//!    nearer end, when within [`SNAP_FRACTION`] of the edge from the curve, moves onto the
//!    closest point of the curve between its two patches (or onto the corner where three
//!    patches meet), and then belongs to both; otherwise the edge is split where it meets
//!    the curve. A move or split that would flatten a tet (quality below
//!    [`SNAP_FLOOR_DEG`], in the last rounds [`LAST_SNAP_FLOOR_DEG`]) is refused and the
//!    other end is tried; an edge that nothing resolves is left and counted. A boundary face
//!    whose nodes share a patch two by two but not all three holds a corner: its node nearest
//!    to the corner moves onto it, under the same floors.
//! 4. Poor tets are smoothed ([`super::improve`]): inside vertices move freely, boundary
//!    nodes slide within their patch or along their curve, corners stay. Tets still outside
//!    the FE range (10-170 degrees) are swapped ([`super::swap`]: interior edge removals and
//!    2-3 flips, which keep the nodes and the boundary faces) and smoothed again.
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

mod editable;

use super::improve::{quality_at, smooth_poor_tets, Freedom, Projection};
use super::quality::FE_MIN_DIHEDRAL_DEG;
use super::swap::{swap_poor_tets, SwapReport};
use crate::geom::Label;
use crate::geom::{Aabb, Bvh, SurfaceIndex, TriMesh};
use crate::surface::LabelledSurface;
use editable::Editable;

/// Neighbouring input triangles whose normals differ by more than this meet at a crease.
pub const CREASE_DEGREES: f64 = 60.0;
/// A snap in the first rounds may not leave a tet whose quality
/// ([`tet_quality`](super::improve::tet_quality)) is below that of this dihedral.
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
/// Neighbouring input triangles whose normals differ by less than this angle (radians) from
/// their region's first lie in one plane: well above the rounding of single-precision files.
const COPLANAR_RADIANS: f64 = 1e-4;
/// A planar facet is at least this many boundary cells wide: a narrower one leaves no room
/// between its two borders for tets that do not flatten.
const FACET_WIDTH_CELLS: f64 = 1.25;
/// A border between planar regions that turns by less than this many times
/// [`COPLANAR_RADIANS`] is no facet border (a region grown up to its tolerance).
const FACET_BORDER_FACTOR: f64 = 10.0;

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
    /// What edge removals and flips did to the tets still outside the FE range after
    /// smoothing ([`improve_topology`]); absent when there were none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub swaps: Option<SwapReport>,
    /// The dihedral range after snapping, smoothing and swapping.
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

/// An input edge between exactly two triangles.
struct InteriorEdge {
    /// Its vertices, smaller first.
    ends: (u32, u32),
    faces: [u32; 2],
    length: f64,
}

/// Connected regions of coplanar triangles: each triangle's region, and for each region
/// whether it is a *facet*: [`FACET_WIDTH_CELLS`] times wider than `cell` (twice its area over
/// its perimeter, the width of a long strip) and holding at least [`MIN_PATCH_FRACTION`] of
/// the surface's area, as a crease patch must (a coarse scan's single triangles and a voxel
/// surface's terraces are neither). `adjacent` holds every interior edge's two triangles and
/// length, `boundary_length` every triangle's length of open edges. O(n).
fn planar_facets(
    normals: &[DVec3],
    areas: &[f64],
    adjacent: &[InteriorEdge],
    boundary_length: &[f64],
    cell: f64,
) -> (Vec<u32>, Vec<bool>) {
    let cos_coplanar = COPLANAR_RADIANS.cos();
    let n = normals.len();
    let mut neighbours: Vec<Vec<u32>> = vec![Vec::new(); n];
    for &InteriorEdge { faces: [f, g], .. } in adjacent {
        neighbours[f as usize].push(g);
        neighbours[g as usize].push(f);
    }
    let mut region = vec![u32::MAX; n];
    let mut count = 0u32;
    let mut stack = Vec::new();
    for seed in 0..n {
        if region[seed] != u32::MAX {
            continue;
        }
        let normal = normals[seed];
        region[seed] = count;
        stack.push(seed as u32);
        while let Some(f) = stack.pop() {
            for &g in &neighbours[f as usize] {
                if region[g as usize] == u32::MAX && normals[g as usize].dot(normal) >= cos_coplanar
                {
                    region[g as usize] = count;
                    stack.push(g);
                }
            }
        }
        count += 1;
    }
    let mut area = vec![0.0; count as usize];
    let mut perimeter = vec![0.0; count as usize];
    for t in 0..n {
        area[region[t] as usize] += areas[t];
        perimeter[region[t] as usize] += boundary_length[t];
    }
    for &InteriorEdge {
        faces: [f, g],
        length,
        ..
    } in adjacent
    {
        let (p, q) = (region[f as usize], region[g as usize]);
        if p != q {
            perimeter[p as usize] += length;
            perimeter[q as usize] += length;
        }
    }
    let least = MIN_PATCH_FRACTION * area.iter().sum::<f64>();
    let facet = area
        .iter()
        .zip(&perimeter)
        .map(|(&a, &l)| a >= least && l > 0.0 && 2.0 * a / l >= FACET_WIDTH_CELLS * cell)
        .collect();
    (region, facet)
}

/// The input edges between exactly two triangles, and per triangle the length of its other
/// edges (open or non-manifold). O(n log n).
fn interior_edges(mesh: &TriMesh) -> (Vec<InteriorEdge>, Vec<f64>) {
    let edges = crate::geom::edges::edge_faces(&mesh.triangles);
    let length = |(a, b): (u32, u32)| mesh.vertices[a as usize].distance(mesh.vertices[b as usize]);
    let mut adjacent = Vec::new();
    let mut boundary_length = vec![0.0; mesh.len()];
    for run in edges.chunk_by(|x, y| x.0 == y.0) {
        if let [(ends, f), (_, g)] = run {
            adjacent.push(InteriorEdge {
                ends: *ends,
                faces: [*f, *g],
                length: length(*ends),
            });
        } else {
            for e in run {
                boundary_length[e.1 as usize] += length(e.0);
            }
        }
    }
    (adjacent, boundary_length)
}

/// The feature segments between different patches, a BVH of them per patch pair, and the
/// corners where three or more patches meet ([`Features`]' last three fields).
#[allow(clippy::type_complexity)]
fn feature_curves(
    mesh: &TriMesh,
    feature: &[((u32, u32), u32, u32, bool)],
    patch: &[u32],
) -> (
    Vec<([DVec3; 2], [u32; 2])>,
    BTreeMap<[u32; 2], (Bvh, Vec<u32>)>,
    Vec<(DVec3, Vec<u32>)>,
) {
    let mut segments = Vec::new();
    let mut vertex_patches: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
    for &((a, b), f, g, _) in feature {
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
    (segments, curves, corners)
}

impl Features {
    /// The features of `surface` for a mesh whose boundary cells are about `cell` across.
    fn new(surface: &LabelledSurface, cell: f64) -> Self {
        let mesh = &surface.mesh;
        let normals: Vec<DVec3> = (0..mesh.len())
            .map(|t| {
                let [a, b, c] = mesh.corners(t);
                crate::geom::triangle::unit_normal(a, b, c)
            })
            .collect();
        let (adjacent, boundary_length) = interior_edges(mesh);
        let areas: Vec<f64> = (0..mesh.len())
            .map(|t| {
                let [a, b, c] = mesh.corners(t);
                0.5 * (b - a).cross(c - a).length()
            })
            .collect();
        let (region, facet) = planar_facets(&normals, &areas, &adjacent, &boundary_length, cell);
        let cos_crease = CREASE_DEGREES.to_radians().cos();
        let cos_border = (FACET_BORDER_FACTOR * COPLANAR_RADIANS).cos();
        // (edge, its two faces, whether it borders a facet: then kept whatever the size of
        // the patches on its sides)
        let mut feature = Vec::new();
        let mut smooth_pairs = Vec::new();
        for edge in &adjacent {
            let [f, g] = edge.faces.map(|x| x as usize);
            let turn = normals[f].dot(normals[g]);
            let sharp = turn < cos_crease;
            let (p, q) = (region[f] as usize, region[g] as usize);
            let facet_border = p != q && (facet[p] || facet[q]) && turn < cos_border;
            if sharp || facet_border || surface.labels[f] != surface.labels[g] {
                feature.push((edge.ends, f as u32, g as u32, facet_border));
            } else {
                smooth_pairs.push((f as u32, g as u32));
            }
        }
        // Patches: faces joined across smooth edges. A crease patch of the same label that is
        // small (noise on a scanned surface turns single triangles by more than the crease
        // angle) joins its neighbours: only long creases, such as a cut's rim, are features.
        let (first, first_labels) = flood_patches(mesh.len(), &smooth_pairs, &surface.labels);
        let mut area = vec![0.0; first_labels.len()];
        for (t, &p) in first.iter().enumerate() {
            area[p as usize] += areas[t];
        }
        let small_below = MIN_PATCH_FRACTION * area.iter().sum::<f64>();
        let (joined, feature): (Vec<_>, Vec<_>) =
            feature.into_iter().partition(|&(_, f, g, facet_border)| {
                let (p, q) = (first[f as usize] as usize, first[g as usize] as usize);
                !facet_border
                    && surface.labels[f as usize] == surface.labels[g as usize]
                    && (area[p] < small_below || area[q] < small_below)
            });
        smooth_pairs.extend(joined.iter().map(|&(_, f, g, _)| (f, g)));
        let (patch, patch_label) = flood_patches(mesh.len(), &smooth_pairs, &surface.labels);
        let (segments, curves, corners) = feature_curves(mesh, &feature, &patch);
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
    let features = Features::new(surface, median_edge_length(nodes, faces));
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
            let crossing = crossing_edges(&mesh, &sets);
            if crossing.is_empty() && mesh.corner_faces(&sets).is_empty() {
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
            for face in mesh.corner_faces(&sets) {
                let f = mesh.faces[face as usize];
                if holds_corner(&sets, f)
                    && snap_to_corner(&mut mesh, &features, &mut sets, f, floor)
                {
                    any = true;
                    let split = mesh.nodes.len() > moved.len();
                    report.split_edges += usize::from(split);
                    moved.resize(mesh.nodes.len(), true);
                    f.iter()
                        .for_each(|&n| moved[n as usize] |= sets[&n].len() >= 3);
                }
            }
            if !any {
                if floor == LAST_SNAP_FLOOR_DEG {
                    break;
                }
                floor = LAST_SNAP_FLOOR_DEG;
            }
        }
        report.unresolved_edges = crossing_edges(&mesh, &sets).len();
        mesh.finish(nodes, tets, faces);
    }
    report.snapped_nodes = moved.iter().filter(|&&m| m).count() - report.split_edges;
    let within = WithinPatch {
        index,
        features: &features,
        sets: &sets,
    };
    if report.snapped_nodes + report.split_edges > 0 {
        let freedom = node_freedom(&sets, nodes.len());
        smooth_poor_tets(nodes, tets, &freedom, Some(&within), SMOOTH_AFTER_DEG);
    }
    report.swaps = improve_topology(nodes, tets, faces, &within);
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

/// How each of the first `count` nodes may move in smoothing: inside nodes freely, boundary
/// nodes within their patch or along their curve (one or two patches), corners not at all.
fn node_freedom(sets: &BTreeMap<u32, PatchSet>, count: usize) -> Vec<Freedom> {
    (0..count)
        .map(|n| match sets.get(&(n as u32)) {
            None => Freedom::Free,
            Some(set) if set.len() <= 2 => Freedom::OnSurface,
            Some(_) => Freedom::Fixed,
        })
        .collect()
}

/// Rounds of smoothing and swapping after the first swaps, while they change something.
const TOPOLOGY_ROUNDS: usize = 4;

/// Swaps the tets outside the FE dihedral range ([`super::swap`]), then smooths around them
/// and swaps again, for up to [`TOPOLOGY_ROUNDS`] rounds while the swaps change something and
/// poor tets remain: smoothing cannot mend a tet no single node's move undoes (three boundary
/// nodes in a line), swapping cannot move a node. `None` when no tet was outside the range.
fn improve_topology(
    nodes: &mut [DVec3],
    tets: &mut Vec<[u32; 4]>,
    faces: &[[u32; 3]],
    within: &WithinPatch,
) -> Option<SwapReport> {
    let mut report = swap_poor_tets(nodes, tets, faces, FE_MIN_DIHEDRAL_DEG);
    if report.poor_before == 0 {
        return None;
    }
    let mut changed = report.changed();
    for _ in 0..TOPOLOGY_ROUNDS {
        if !changed || report.poor_after == 0 {
            break;
        }
        let freedom = node_freedom(within.sets, nodes.len());
        smooth_poor_tets(nodes, tets, &freedom, Some(within), SMOOTH_AFTER_DEG);
        let again = swap_poor_tets(nodes, tets, faces, FE_MIN_DIHEDRAL_DEG);
        report.edges_removed += again.edges_removed;
        report.faces_flipped += again.faces_flipped;
        report.poor_after = again.poor_after;
        changed = again.changed();
    }
    Some(report)
}

/// The boundary edges whose ends share no patch, in order. O(e log e), in parallel.
fn crossing_edges(mesh: &Editable, sets: &BTreeMap<u32, PatchSet>) -> Vec<(u32, u32)> {
    mesh.boundary_edges()
        .into_par_iter()
        .filter(|&(u, v)| disjoint(&sets[&u], &sets[&v]))
        .collect()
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
    if let Some((d, n, q, set)) = ends.first() {
        if *d <= SNAP_FRACTION * length && mesh.try_move(*n, *q, floor) {
            join_patches(sets, *n, set);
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
            join_patches(sets, w, &pair);
            return true;
        }
    }
    // A far end whose move keeps the tets good (the near one may be pinned by its tets).
    for (_, n, q, set) in ends.iter().skip(1) {
        if mesh.try_move(*n, *q, floor) {
            join_patches(sets, *n, set);
            moved[*n as usize] = true;
            return true;
        }
    }
    false
}

/// Adds the patches `set` to node `n`'s.
fn join_patches(sets: &mut BTreeMap<u32, PatchSet>, n: u32, set: &[u32]) {
    let e = sets.entry(n).or_default();
    e.extend_from_slice(set);
    e.sort_unstable();
    e.dedup();
}

/// Whether the boundary face `f` holds a corner: its nodes share a patch two by two, but
/// no patch is common to all three.
fn holds_corner(sets: &BTreeMap<u32, PatchSet>, f: [u32; 3]) -> bool {
    let [a, b, c] = f.map(|n| sets[&n].as_slice());
    let pairwise = !disjoint(a, b) && !disjoint(b, c) && !disjoint(c, a);
    pairwise && !a.iter().any(|p| b.contains(p) && c.contains(p))
}

/// Moves the node of face `f` nearest to the corner inside it onto that corner (the corner
/// joining a patch of each node, nearest to the face's centroid), the next nearest when that
/// would flatten a tet below `floor_deg`; nodes already on a corner stay. Returns whether one
/// moved.
fn snap_to_corner(
    mesh: &mut Editable,
    features: &Features,
    sets: &mut BTreeMap<u32, PatchSet>,
    f: [u32; 3],
    floor_deg: f64,
) -> bool {
    let centroid = f.iter().map(|&n| mesh.nodes[n as usize]).sum::<DVec3>() / 3.0;
    let corner = features
        .corners
        .iter()
        .filter(|(_, ps)| f.iter().all(|n| !disjoint(&sets[n], ps)))
        .min_by(|x, y| {
            (x.0 - centroid)
                .length_squared()
                .total_cmp(&(y.0 - centroid).length_squared())
        });
    let Some((c, patches)) = corner else {
        return false;
    };
    let mut order: Vec<(f64, u32)> = f
        .iter()
        .filter(|&&n| sets[&n].len() < 3)
        .map(|&n| ((mesh.nodes[n as usize] - *c).length(), n))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let floor = quality_at(floor_deg);
    for (_, n) in order {
        if mesh.try_move(n, *c, floor) {
            join_patches(sets, n, patches);
            return true;
        }
    }
    // No node can move that far: split the edge passing nearest to the corner at it.
    let mut edges: Vec<(f64, u32, u32)> = (0..3)
        .map(|k| {
            let (u, v) = (f[k].min(f[(k + 1) % 3]), f[k].max(f[(k + 1) % 3]));
            let (a, b) = (mesh.nodes[u as usize], mesh.nodes[v as usize]);
            let t = ((*c - a).dot(b - a) / (b - a).length_squared().max(f64::MIN_POSITIVE))
                .clamp(0.0, 1.0);
            ((a + t * (b - a) - *c).length(), u, v)
        })
        .collect();
    edges.sort_by(|a, b| a.0.total_cmp(&b.0).then((a.1, a.2).cmp(&(b.1, b.2))));
    for (_, u, v) in edges {
        if let Some(w) = mesh.try_split(u, v, *c, floor) {
            join_patches(sets, w, patches);
            return true;
        }
    }
    false
}

/// The median length of the boundary faces' edges: the cell size the features are judged by.
fn median_edge_length(nodes: &[DVec3], faces: &[[u32; 3]]) -> f64 {
    let mut lengths: Vec<f64> = faces
        .iter()
        .flat_map(|f| (0..3).map(move |k| (f[k], f[(k + 1) % 3])))
        .map(|(a, b)| nodes[a as usize].distance(nodes[b as usize]))
        .collect();
    if lengths.is_empty() {
        return 0.0;
    }
    let mid = lengths.len() / 2;
    *lengths.select_nth_unstable_by(mid, f64::total_cmp).1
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

/// The smallest and largest dihedral angles of the mesh, in degrees (from the largest and
/// smallest cosines: one arccosine each, not six per tet).
fn dihedral_range(nodes: &[DVec3], tets: &[[u32; 4]]) -> (f64, f64) {
    let (min_cos, max_cos) = tets
        .par_iter()
        .with_min_len(4096)
        .map(|t| {
            let [a, b, c, d] = t.map(|n| nodes[n as usize]);
            let cosines = super::quality::dihedral_cosines(a, b, c, d);
            (
                cosines.iter().copied().fold(f64::INFINITY, f64::min),
                cosines.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            )
        })
        .reduce(
            || (f64::INFINITY, f64::NEG_INFINITY),
            |x, y| (x.0.min(y.0), x.1.max(y.1)),
        );
    let degrees = |cos: f64| cos.clamp(-1.0, 1.0).acos().to_degrees();
    (degrees(max_cos), degrees(min_cos))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::surface::phantom::tube::{z_tube, Rings};
    use crate::surface::{label_surface, AttachmentSpec};

    fn tube(rings: Rings, h: f64) -> LabelledSurface {
        let mesh = z_tube(100.0, |_| (20.0, 20.0), h, rings).unwrap();
        let auto = [AttachmentSpec::Auto];
        label_surface(&mesh, &auto, &auto).unwrap().0
    }

    #[test]
    fn a_prisms_wide_facets_are_patches_and_a_staggered_tubes_triangles_are_not() {
        // 2.5 mm edges: 50 facets 2.5 mm wide, each 1.7% of the area, against 1.8 mm cells.
        let prism = Features::new(&tube(Rings::Aligned, 2.5), 1.8);
        assert_eq!(prism.patch_label.len(), 52);
        // The caps' rims (two 50-gons) and the 50 vertical creases, one corner per crease end.
        assert_eq!(prism.corners.len(), 100);
        // Cells wider than the facets: the side is one patch again.
        assert_eq!(
            Features::new(&tube(Rings::Aligned, 2.5), 3.0)
                .patch_label
                .len(),
            3
        );
        // Finer facets (1% of the area each is the floor): one patch.
        assert_eq!(
            Features::new(&tube(Rings::Aligned, 1.0), 0.5)
                .patch_label
                .len(),
            3
        );
        // Staggered rings: every triangle leans its own way; the side stays one patch.
        assert_eq!(
            Features::new(&tube(Rings::Staggered, 2.5), 1.8)
                .patch_label
                .len(),
            3
        );
    }

    #[test]
    fn planar_regions_are_facets_when_wide_and_large() {
        // Four unit triangles: two coplanar (a 1 x 1 square), two turned by 1 degree and by
        // 1e-5 radians from the first.
        let up = DVec3::Z;
        let tilt = |a: f64| DVec3::new(a.sin(), 0.0, a.cos());
        let normals = [up, up, tilt(1f64.to_radians()), tilt(1e-5)];
        let areas = [0.5, 0.5, 0.5, 0.5];
        // 0-1 share the diagonal, 1-2 and 0-3 an edge each.
        let adjacent = [(0, 1, 1.4), (1, 2, 1.0), (0, 3, 1.0)].map(|(f, g, length)| InteriorEdge {
            ends: (0, 0),
            faces: [f, g],
            length,
        });
        let boundary = [1.0, 1.0, 2.4, 2.4];
        let (region, facet) = planar_facets(&normals, &areas, &adjacent, &boundary, 0.4);
        assert_eq!(region[0], region[1]);
        assert_eq!(region[0], region[3], "within the coplanar tolerance");
        assert_ne!(region[0], region[2]);
        // The square plus triangle 3: area 1.5 of 2 over a perimeter of 5.4 (its boundary
        // edges, 4.4, and the edge to triangle 2): 0.556 wide, 1.25 cells of 0.44.
        assert!(facet[region[0] as usize]);
        assert!(
            !facet[region[2] as usize],
            "one triangle of 0.5 over 3.4: 0.29 wide"
        );
        let (_, facet) = planar_facets(&normals, &areas, &adjacent, &boundary, 0.45);
        assert!(!facet[region[0] as usize], "narrower than the cells");
    }

    #[test]
    fn a_face_holds_a_corner_when_its_nodes_share_patches_only_two_by_two() {
        let sets: BTreeMap<u32, PatchSet> = [
            (0, vec![0, 1]),
            (1, vec![1, 2]),
            (2, vec![0, 2]),
            (3, vec![0, 1, 2]),
            (4, vec![0]),
        ]
        .into_iter()
        .collect();
        assert!(holds_corner(&sets, [0, 1, 2]));
        assert!(!holds_corner(&sets, [0, 1, 3]), "node 3 is the corner");
        assert!(!holds_corner(&sets, [0, 2, 4]), "patch 0 is common");
        assert!(
            !holds_corner(&sets, [1, 4, 0]),
            "1 and 4 share none: an edge crossing"
        );
    }
}
