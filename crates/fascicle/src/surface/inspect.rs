//! `inspect`: everything a user needs to know about a surface before meshing it.
//!
//! Topology (components, boundary loops, non-manifold and inconsistently oriented edges, pinched
//! vertices) comes from [`super::topology`]; defects (degenerate and duplicate triangles, exact
//! self-intersections through a BVH and [`crate::geom::triangle_intersection`]) and geometry
//! (bounding box, area, enclosed volume, principal axes of the area-weighted covariance) are
//! computed here. O(n log n) overall; the self-intersection pass dominates and runs in
//! parallel. The report is deterministic for any thread count: parallel sums are taken over
//! fixed chunks and added in order.

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use super::auto_summary::AutoAttachmentSummary;
use super::principal_axes::principal_axes;
use super::topology::{
    boundary_loops, connected_components, pinched_vertices, unreferenced_vertices, EdgeMap,
};
use super::weld::canonical_vertices;
use super::TriMesh;
use crate::error::{Error, Result};
use crate::geom::triangle_intersection::{
    is_degenerate, overlap_beyond_shared_edge, overlap_beyond_shared_vertex, triangles_intersect,
};
use crate::geom::{triangle, Aabb, Bvh};
use crate::options::OptionName;
use crate::progress::{check_cancelled, Progress};

/// A triangle is degenerate when its corners are exactly collinear or its area is at most this
/// fraction of the squared bounding-box diagonal.
pub const DEGENERATE_RELATIVE_AREA: f64 = 1e-12;

/// At most this many boundary loops (the longest) are listed in [`InspectReport::loops`].
pub const MAX_LISTED_LOOPS: usize = 100;

/// At most this many intersecting pairs are listed in
/// [`InspectReport::self_intersection_examples`].
pub const MAX_LISTED_INTERSECTIONS: usize = 20;

/// Work units of the self-intersection stage reported per progress step.
const PAIR_CHUNK: usize = 1 << 16;

/// Triangles per chunk of the deterministic parallel sums.
const SUM_CHUNK: usize = 1 << 14;

/// The findings of [`inspect`]. Field names are the keys of `inspect --json`; lengths are in
/// the mesh's units, areas in units², volumes in units³.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InspectReport {
    /// Number of vertices (including unreferenced ones).
    pub vertices: usize,
    /// Number of triangles.
    pub triangles: usize,
    /// Vertices no triangle uses.
    pub unreferenced_vertices: usize,
    /// Vertices at exactly the position of another vertex (a soup has many; a welded mesh none).
    pub coincident_vertices: usize,
    /// Connected components (triangles sharing a vertex are connected).
    pub components: usize,
    /// Undirected edges.
    pub edges: usize,
    /// Edges with one triangle.
    pub boundary_edges: usize,
    /// Number of boundary loops (holes, or rims of an open surface).
    pub boundary_loops: usize,
    /// The longest boundary loops, longest first (at most [`MAX_LISTED_LOOPS`]).
    pub loops: Vec<LoopReport>,
    /// Edges with three or more triangles.
    pub non_manifold_edges: usize,
    /// Vertices whose triangles form several fans joined only at the vertex.
    pub non_manifold_vertices: usize,
    /// Edges whose two triangles traverse them in the same direction.
    pub inconsistent_edges: usize,
    /// Triangles with collinear corners or an area at most [`DEGENERATE_RELATIVE_AREA`] times
    /// the squared bounding-box diagonal.
    pub degenerate_triangles: usize,
    /// Triangles on the same three positions as an earlier triangle (either orientation).
    pub duplicate_triangles: usize,
    /// Pairs of triangles that intersect: pairs with no common corner that touch or cross, and
    /// pairs sharing a corner or an edge that also meet elsewhere (folded or piercing). Corners
    /// are compared by position. Duplicates and pairs involving a degenerate triangle at a
    /// shared corner are counted under `duplicate_triangles` / `degenerate_triangles` instead.
    pub self_intersections: usize,
    /// Some intersecting pairs of triangle indices, smallest first.
    pub self_intersection_examples: Vec<[u32; 2]>,
    /// Bounding box of the vertices.
    pub bbox: BoxReport,
    /// Total triangle area.
    pub area: f64,
    /// Signed enclosed volume (positive for outward orientation); see `volume_meaningful`.
    pub volume: f64,
    /// No boundary and no non-manifold edge.
    pub closed: bool,
    /// True when `volume` is the enclosed volume: closed and consistently oriented.
    pub volume_meaningful: bool,
    /// Closed, consistently oriented and with positive volume: normals point outward.
    pub outward: bool,
    /// Closed, manifold (edges and vertices), consistently oriented, without
    /// self-intersections, and not empty.
    pub watertight: bool,
    /// Unit direction of largest spread of the surface (area-weighted): the long axis.
    pub principal_axis: [f64; 3],
    /// The three principal directions, largest spread first (a right-handed basis).
    pub principal_axes: [[f64; 3]; 3],
    /// Standard deviation of the surface along each principal direction.
    pub principal_spread: [f64; 3],
    /// Length of the vertices' projection on the principal axis.
    pub extent_along_axis: f64,
    /// Triangles per face group, in group order.
    pub groups: Vec<GroupReport>,
    /// What the default attachment specs (`auto`) would choose, or why they fail: filled by
    /// [`super::inspect_with_auto`] ("not computed" from [`inspect`], which only reads).
    pub auto_attachment: AutoAttachmentSummary,
    /// A warning when the size suggests another unit than millimetres ([`unit_warning`]).
    pub unit_warning: Option<String>,
}

/// A muscle's bounding-box diagonal below this (in file units) suggests metres: the smallest
/// muscles people model are some millimetres long, the largest well under 2 m.
const METRES_BELOW: f64 = 2.0;
/// A diagonal above this suggests micrometres: no muscle is 5 m long.
const MICROMETRES_ABOVE: f64 = 5000.0;

/// The warning for a surface whose bounding-box diagonal `diagonal` suggests metres or
/// micrometres rather than millimetres, naming the scale option that converts it; `None` for
/// a plausible size in millimetres.
pub fn unit_warning(diagonal: f64) -> Option<String> {
    let (unit, factor) = if diagonal > 0.0 && diagonal < METRES_BELOW {
        ("metres", "1000")
    } else if diagonal > MICROMETRES_ABOVE {
        ("micrometres", "0.001")
    } else {
        return None;
    };
    Some(format!(
        "the surface is {diagonal:.4} units across: that looks like {unit}, but fascicle's \
         defaults that are lengths (the tube radius, cell sizes in reports, the print's size) \
         assume millimetres; give {} {factor} to convert",
        OptionName::Scale
    ))
}

/// One boundary loop.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopReport {
    /// Number of vertices on the loop.
    pub vertices: usize,
    /// Length of the loop.
    pub perimeter: f64,
    /// Mean position of its vertices.
    pub centroid: [f64; 3],
    /// False when the boundary chain could not be closed.
    pub closed: bool,
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BoxReport {
    /// Smallest coordinates.
    pub min: [f64; 3],
    /// Largest coordinates.
    pub max: [f64; 3],
    /// `max - min`.
    pub size: [f64; 3],
}

/// The size of one face group.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct GroupReport {
    /// The group name (`""` for the unnamed group).
    pub name: String,
    /// Triangles in the group.
    pub triangles: usize,
}

/// Inspects a surface: reads it and changes nothing (what `auto` would choose, which needs a
/// repair first on an open scan, is [`super::auto_summary::inspect_with_auto`]'s; here
/// `auto_attachment` says it was not computed). Fails only for a mesh that breaks the
/// [`TriMesh`] invariants (index out of range, non-finite coordinate) or when cancelled; every
/// defect of a valid mesh is a finding of the report. O(n log n) time, O(n + p) memory for p
/// candidate pairs of the BVH.
pub fn inspect(mesh: &TriMesh, progress: &dyn Progress) -> Result<InspectReport> {
    mesh.validate()
        .map_err(|m| Error::input(format!("cannot inspect the surface: {m}")))?;
    check_index_range(mesh)?;
    progress.begin("inspect: topology", 0);
    let canonical = canonical_vertices(&mesh.vertices);
    let coincident_vertices = canonical
        .iter()
        .enumerate()
        .filter(|&(i, &c)| c as usize != i)
        .count();
    let edges = EdgeMap::new(&mesh.triangles);
    let counts = edges.counts();
    let loops = boundary_loops(&edges);
    let components = connected_components(&mesh.triangles, mesh.vertices.len()).count;
    let pinched = pinched_vertices(&mesh.triangles, &edges, mesh.vertices.len()).len();
    drop(edges);
    progress.end();
    check_cancelled(progress)?;

    let bbox = mesh.bounding_box();
    let degenerate = degenerate_flags(mesh, bbox.diagonal());
    let duplicate_triangles = count_duplicates(&mesh.triangles, &canonical);
    let hits = self_intersections(mesh, &canonical, &degenerate, progress)?;

    let area = chunked_sum(mesh.len(), |t| {
        let [a, b, c] = mesh.corners(t);
        triangle::area(a, b, c)
    });
    let volume = signed_volume(mesh, bbox.center());
    let closed = counts.boundary == 0 && counts.non_manifold == 0 && !mesh.is_empty();
    let volume_meaningful = closed && counts.inconsistent == 0;
    let watertight = volume_meaningful && pinched == 0 && hits.is_empty();
    let axes = principal_axes(mesh);
    let directions = axes.map_or([DVec3::X, DVec3::Y, DVec3::Z], |a| a.directions());
    Ok(InspectReport {
        vertices: mesh.vertices.len(),
        triangles: mesh.len(),
        unreferenced_vertices: unreferenced_vertices(&mesh.triangles, mesh.vertices.len()),
        coincident_vertices,
        components,
        edges: counts.edges,
        boundary_edges: counts.boundary,
        boundary_loops: loops.len(),
        loops: loop_reports(&loops, &mesh.vertices),
        non_manifold_edges: counts.non_manifold,
        non_manifold_vertices: pinched,
        inconsistent_edges: counts.inconsistent,
        degenerate_triangles: degenerate.iter().filter(|d| d.any()).count(),
        duplicate_triangles,
        self_intersections: hits.len(),
        self_intersection_examples: hits
            .iter()
            .take(MAX_LISTED_INTERSECTIONS)
            .map(|&(a, b)| [a, b])
            .collect(),
        bbox: box_report(&bbox),
        area,
        volume,
        closed,
        volume_meaningful,
        outward: volume_meaningful && volume > 0.0,
        watertight,
        principal_axis: directions[0].to_array(),
        principal_axes: directions.map(|d| d.to_array()),
        principal_spread: axes.map_or([0.0; 3], |a| a.spread()),
        extent_along_axis: extent_along(mesh, directions[0]),
        groups: group_reports(mesh),
        auto_attachment: AutoAttachmentSummary::not_computed(),
        unit_warning: unit_warning(bbox.diagonal()),
    })
}

/// Triangle and vertex numbers must fit the `u32` indices used throughout.
fn check_index_range(mesh: &TriMesh) -> Result<()> {
    if mesh.vertices.len() > u32::MAX as usize || mesh.len() > u32::MAX as usize {
        return Err(Error::Limit(format!(
            "the surface has {} vertices and {} triangles; at most {} of each are supported",
            mesh.vertices.len(),
            mesh.len(),
            u32::MAX
        )));
    }
    Ok(())
}

/// The pairs of triangles that intersect, as counted by [`InspectReport::self_intersections`],
/// sorted. O(n log n + p) for p candidate pairs.
pub fn self_intersecting_pairs(mesh: &TriMesh) -> Result<Vec<(u32, u32)>> {
    mesh.validate()
        .map_err(|m| Error::input(format!("cannot test the surface: {m}")))?;
    check_index_range(mesh)?;
    let canonical = canonical_vertices(&mesh.vertices);
    let degenerate = degenerate_flags(mesh, mesh.bounding_box().diagonal());
    self_intersections(mesh, &canonical, &degenerate, &crate::progress::Silent)
}

/// Why a triangle is degenerate, if it is.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
struct Degeneracy {
    /// Corners exactly collinear (no plane): excluded from the adjacent-pair tests.
    collinear: bool,
    /// Area below the relative threshold.
    tiny: bool,
}

impl Degeneracy {
    fn any(self) -> bool {
        self.collinear || self.tiny
    }
}

fn degenerate_flags(mesh: &TriMesh, diagonal: f64) -> Vec<Degeneracy> {
    let min_area = DEGENERATE_RELATIVE_AREA * diagonal * diagonal;
    (0..mesh.len())
        .into_par_iter()
        .map(|t| {
            let c = mesh.corners(t);
            Degeneracy {
                collinear: is_degenerate(&c),
                tiny: triangle::area(c[0], c[1], c[2]) <= min_area,
            }
        })
        .collect()
}

/// Triangles whose set of corner positions repeats an earlier triangle's.
fn count_duplicates(triangles: &[[u32; 3]], canonical: &[u32]) -> usize {
    let mut keys: Vec<[u32; 3]> = triangles
        .par_iter()
        .map(|t| {
            let mut k = t.map(|v| canonical[v as usize]);
            k.sort_unstable();
            k
        })
        .collect();
    keys.par_sort_unstable();
    keys.windows(2).filter(|w| w[0] == w[1]).count()
}

/// The intersecting triangle pairs, sorted.
fn self_intersections(
    mesh: &TriMesh,
    canonical: &[u32],
    degenerate: &[Degeneracy],
    progress: &dyn Progress,
) -> Result<Vec<(u32, u32)>> {
    let boxes: Vec<Aabb> = (0..mesh.len())
        .into_par_iter()
        .map(|t| Aabb::from_points(&mesh.corners(t)))
        .collect();
    let pairs = Bvh::build(&boxes).overlapping_pairs();
    drop(boxes);
    progress.begin("inspect: self-intersections", pairs.len() as u64);
    let mut hits = Vec::new();
    for chunk in pairs.chunks(PAIR_CHUNK) {
        check_cancelled(progress)?;
        hits.par_extend(
            chunk
                .par_iter()
                .filter(|&&(a, b)| pair_intersects(mesh, canonical, degenerate, a, b))
                .copied(),
        );
        progress.advance(chunk.len() as u64);
    }
    progress.end();
    Ok(hits)
}

/// Whether triangles `a` and `b` intersect beyond the corners they share (by position).
fn pair_intersects(
    mesh: &TriMesh,
    canonical: &[u32],
    degenerate: &[Degeneracy],
    a: u32,
    b: u32,
) -> bool {
    let ta = mesh.triangles[a as usize].map(|v| canonical[v as usize]);
    let tb = mesh.triangles[b as usize].map(|v| canonical[v as usize]);
    let pa = mesh.corners(a as usize);
    let pb = mesh.corners(b as usize);
    let mut shared = [(0usize, 0usize); 9];
    let mut n = 0;
    for (i, va) in ta.iter().enumerate() {
        for (j, vb) in tb.iter().enumerate() {
            if va == vb {
                shared[n] = (i, j);
                n += 1;
            }
        }
    }
    let any_collinear = degenerate[a as usize].collinear || degenerate[b as usize].collinear;
    match n {
        0 => triangles_intersect(&pa, &pb),
        _ if any_collinear => false,
        1 => {
            let (i, j) = shared[0];
            overlap_beyond_shared_vertex(
                pa[i],
                [pa[(i + 1) % 3], pa[(i + 2) % 3]],
                [pb[(j + 1) % 3], pb[(j + 2) % 3]],
            )
        }
        2 => {
            let [(i0, j0), (i1, j1)] = [shared[0], shared[1]];
            overlap_beyond_shared_edge(pa[i0], pa[i1], pa[3 - i0 - i1], pb[3 - j0 - j1])
        }
        // Same three positions: a duplicate, counted there.
        _ => false,
    }
}

/// Sum of `f(t)` over triangles, in fixed chunks added in order (deterministic).
fn chunked_sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    let partial: Vec<f64> = (0..n.div_ceil(SUM_CHUNK))
        .into_par_iter()
        .map(|c| (c * SUM_CHUNK..((c + 1) * SUM_CHUNK).min(n)).map(&f).sum())
        .collect();
    partial.iter().sum()
}

/// Signed enclosed volume, about `origin` to limit cancellation.
fn signed_volume(mesh: &TriMesh, origin: DVec3) -> f64 {
    chunked_sum(mesh.len(), |t| {
        let [a, b, c] = mesh.corners(t);
        triangle::signed_volume_from_origin(a - origin, b - origin, c - origin)
    })
}

/// Length of the referenced vertices' projection on `axis`.
fn extent_along(mesh: &TriMesh, axis: DVec3) -> f64 {
    let (lo, hi) = mesh
        .triangles
        .iter()
        .flatten()
        .map(|&v| mesh.vertices[v as usize].dot(axis))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    if hi >= lo {
        hi - lo
    } else {
        0.0
    }
}

fn loop_reports(loops: &[super::topology::BoundaryLoop], positions: &[DVec3]) -> Vec<LoopReport> {
    let mut reports: Vec<LoopReport> = loops
        .iter()
        .map(|l| LoopReport {
            vertices: l.vertices.len(),
            perimeter: l.perimeter(positions),
            centroid: l.centroid(positions).to_array(),
            closed: l.closed,
        })
        .collect();
    reports.sort_by(|a, b| b.perimeter.total_cmp(&a.perimeter));
    reports.truncate(MAX_LISTED_LOOPS);
    reports
}

fn box_report(b: &Aabb) -> BoxReport {
    if b.is_empty() {
        return BoxReport {
            min: [0.0; 3],
            max: [0.0; 3],
            size: [0.0; 3],
        };
    }
    BoxReport {
        min: b.min.to_array(),
        max: b.max.to_array(),
        size: b.extent().to_array(),
    }
}

fn group_reports(mesh: &TriMesh) -> Vec<GroupReport> {
    let mut counts = vec![0usize; mesh.groups.len()];
    for &g in &mesh.face_groups {
        counts[g as usize] += 1;
    }
    mesh.groups
        .iter()
        .zip(counts)
        .map(|(name, triangles)| GroupReport {
            name: name.clone(),
            triangles,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;

    fn v(x: f64, y: f64, z: f64) -> DVec3 {
        DVec3::new(x, y, z)
    }

    fn run(m: &TriMesh) -> InspectReport {
        inspect(m, &Silent).unwrap()
    }

    use crate::test_support::unit_cube as cube;

    #[test]
    fn closed_cube_is_watertight_with_unit_volume() {
        let r = run(&cube());
        assert!(r.watertight && r.closed && r.outward && r.volume_meaningful);
        assert_eq!(
            (r.components, r.boundary_loops, r.self_intersections),
            (1, 0, 0)
        );
        assert_eq!((r.vertices, r.triangles, r.edges), (8, 12, 18));
        assert!((r.volume - 1.0).abs() < 1e-12);
        assert!((r.area - 6.0).abs() < 1e-12);
        assert_eq!(r.bbox.size, [1.0, 1.0, 1.0]);
    }

    #[test]
    fn open_sheet_has_one_loop_with_its_perimeter() {
        // A 3 x 2 rectangle as two triangles.
        let m = TriMesh::new(
            vec![
                v(0.0, 0.0, 0.0),
                v(3.0, 0.0, 0.0),
                v(3.0, 2.0, 0.0),
                v(0.0, 2.0, 0.0),
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        );
        let r = run(&m);
        assert_eq!(r.boundary_loops, 1);
        assert_eq!(r.boundary_edges, 4);
        assert!((r.loops[0].perimeter - 10.0).abs() < 1e-12);
        assert_eq!(r.loops[0].centroid, [1.5, 1.0, 0.0]);
        assert!(!r.closed && !r.watertight && !r.volume_meaningful);
        assert_eq!(r.principal_axis, [1.0, 0.0, 0.0]);
        assert_eq!(r.extent_along_axis, 3.0);
    }

    #[test]
    fn opposite_orientations_make_an_inconsistent_edge() {
        let m = TriMesh::new(
            vec![
                v(0.0, 0.0, 0.0),
                v(1.0, 0.0, 0.0),
                v(0.0, 1.0, 0.0),
                v(1.0, 1.0, 0.0),
            ],
            vec![[0, 1, 2], [1, 2, 3]],
        );
        assert_eq!(run(&m).inconsistent_edges, 1);
        let mut c = cube();
        c.triangles[0].swap(1, 2);
        let r = run(&c);
        assert_eq!(r.inconsistent_edges, 3);
        assert!(r.closed && !r.volume_meaningful && !r.watertight);
    }

    #[test]
    fn three_triangles_on_one_edge_are_non_manifold() {
        let m = TriMesh::new(
            vec![
                v(0.0, 0.0, 0.0),
                v(1.0, 0.0, 0.0),
                v(0.5, 1.0, 0.0),
                v(0.5, -1.0, 0.0),
                v(0.5, 0.0, 1.0),
            ],
            vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]],
        );
        let r = run(&m);
        assert_eq!(r.non_manifold_edges, 1);
        assert!(!r.closed);
    }

    #[test]
    fn degenerate_triangle_is_counted() {
        let mut m = cube();
        // A collinear triangle away from the cube.
        m.vertices.push(v(2.0, 0.0, 0.0));
        m.vertices.push(v(3.0, 0.0, 0.0));
        m.vertices.push(v(4.0, 0.0, 0.0));
        m.triangles.push([8, 9, 10]);
        m.face_groups.push(0);
        let r = run(&m);
        assert_eq!(r.degenerate_triangles, 1);
        assert_eq!(r.components, 2);
    }

    #[test]
    fn duplicated_triangle_is_counted_not_as_intersection() {
        let mut m = cube();
        m.triangles.push([0, 1, 2]);
        m.face_groups.push(0);
        let r = run(&m);
        assert_eq!(r.duplicate_triangles, 1);
        assert_eq!(r.self_intersections, 0);
        assert_eq!(r.non_manifold_edges, 3);
        assert!(!r.watertight);
    }

    #[test]
    fn crossing_triangles_are_a_self_intersection() {
        let m = TriMesh::new(
            vec![
                v(0.0, 0.0, 0.0),
                v(1.0, 0.0, 0.0),
                v(0.0, 1.0, 0.0),
                v(0.2, 0.2, -1.0),
                v(0.3, 0.2, 1.0),
                v(0.2, 0.3, 1.0),
            ],
            vec![[0, 1, 2], [3, 4, 5]],
        );
        let r = run(&m);
        assert_eq!(r.self_intersections, 1);
        assert_eq!(r.self_intersection_examples, vec![[0, 1]]);
        assert_eq!(r.components, 2);
    }

    #[test]
    fn triangles_touching_at_a_shared_vertex_do_not_intersect() {
        let m = TriMesh::new(
            vec![
                v(0.0, 0.0, 0.0),
                v(1.0, 0.0, 0.0),
                v(0.0, 1.0, 0.0),
                v(-1.0, 0.0, 0.3),
                v(0.0, -1.0, 0.3),
            ],
            vec![[0, 1, 2], [0, 3, 4]],
        );
        let r = run(&m);
        assert_eq!(r.self_intersections, 0);
        assert_eq!(r.non_manifold_vertices, 1);
        assert_eq!(r.components, 1);
    }

    #[test]
    fn soup_touching_only_at_shared_positions_does_not_intersect() {
        let c = cube();
        let mut soup = TriMesh::default();
        for t in 0..c.len() {
            let base = soup.vertices.len() as u32;
            soup.vertices.extend(c.corners(t));
            soup.triangles.push([base, base + 1, base + 2]);
            soup.face_groups.push(0);
        }
        soup.groups = c.groups.clone();
        let r = run(&soup);
        assert_eq!(r.self_intersections, 0);
        assert_eq!(r.coincident_vertices, 36 - 8);
        assert_eq!(r.components, 12);
        assert_eq!(r.boundary_loops, 12);
    }

    #[test]
    fn folded_neighbours_intersect() {
        // Two triangles on edge 0-1 folded flat onto each other.
        let m = TriMesh::new(
            vec![
                v(0.0, 0.0, 0.0),
                v(1.0, 0.0, 0.0),
                v(0.5, 1.0, 0.0),
                v(0.4, 0.5, 0.0),
            ],
            vec![[0, 1, 2], [1, 0, 3]],
        );
        assert_eq!(run(&m).self_intersections, 1);
    }

    #[test]
    fn invalid_and_empty_meshes() {
        let bad = TriMesh::new(vec![v(0.0, 0.0, 0.0)], vec![[0, 1, 2]]);
        let e = inspect(&bad, &Silent).unwrap_err().to_string();
        assert!(e.contains("vertex 1"), "{e}");
        let r = run(&TriMesh::default());
        assert_eq!((r.triangles, r.components), (0, 0));
        assert!(!r.watertight);
    }

    #[test]
    fn json_names_the_design_keys() {
        let r = run(&cube());
        let json = serde_json::to_value(&r).unwrap();
        for key in [
            "vertices",
            "triangles",
            "components",
            "boundary_loops",
            "non_manifold_edges",
            "inconsistent_edges",
            "degenerate_triangles",
            "duplicate_triangles",
            "self_intersections",
            "area",
            "volume",
            "watertight",
            "bbox",
            "principal_axis",
        ] {
            assert!(json.get(key).is_some(), "missing {key}");
        }
    }

    #[test]
    fn report_is_identical_for_any_thread_count() {
        let mut m = cube();
        m.append(&{
            let mut c = cube();
            for p in &mut c.vertices {
                *p += v(0.5, 0.5, 0.5);
            }
            c
        });
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let a = one.install(|| run(&m));
        assert_eq!(a, run(&m));
        assert!(a.self_intersections > 0);
    }

    #[test]
    fn sizes_that_look_like_metres_or_micrometres_name_the_scale() {
        let metres = unit_warning(0.25).unwrap();
        assert!(
            metres.contains("metres") && metres.contains("1000"),
            "{metres}"
        );
        let micro = unit_warning(250_000.0).unwrap();
        assert!(
            micro.contains("micrometres") && micro.contains("0.001"),
            "{micro}"
        );
        for mm in [5.0, 40.0, 300.0, 1500.0] {
            assert_eq!(unit_warning(mm), None, "{mm}");
        }
        assert_eq!(unit_warning(0.0), None);
    }
}
