//! Cutting a closed surface with a plane and closing the section with flat caps.
//!
//! [`cut_and_cap`] keeps the part of a closed, oriented surface on one side of a plane and
//! closes every section loop with a flat triangulated cap welded to the cut, so the result is
//! again closed and outward. It serves the printing halves and attachment cuts such
//! as `--cut 'z<=40'`, whose caps become attachment regions: the cap faces go into a
//! named face group.
//!
//! Algorithm:
//! 1. Signed distances `d` to the plane; a vertex is kept when `d <= 0`.
//! 2. Every triangle with kept and removed corners is clipped (Sutherland–Hodgman against the
//!    half-space). The section point of an edge is computed once per undirected edge, from its
//!    lower-indexed end, so neighbours share it. Vertices within [`SNAP`] mean edge lengths of
//!    the plane are first moved onto it and kept, and are then their own section points: no
//!    slivers where the plane grazes a vertex, a flat cap, and one consistent geometry.
//! 3. The boundary of the kept triangles is the section: directed edges without an opposite.
//!    They are chained into closed loops; a loop's signed area in the plane tells an outer
//!    boundary from a hole (nesting).
//! 4. The loops are triangulated together by a constrained Delaunay triangulation in the plane
//!    (`spade`); a triangle is inside when a walk from the convex hull crosses an odd number
//!    of loop edges (even–odd nesting, any number of nested loops). Cap triangles face the
//!    removed side (outward) and use the loop vertices themselves, so the cap is welded.
//! 5. The result is checked: every edge used twice in opposite directions.
//!
//! Complexity O(n log n) in the triangles plus O(m log m) in the section vertices.

use std::collections::{BTreeMap, HashMap, HashSet};

use glam::{DVec2, DVec3};
use std::fmt;

use serde::Serialize;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use crate::error::{Error, Result};
use crate::surface::TriMesh;

/// Vertices closer to the plane than this fraction of the mean edge length are moved onto it.
pub const SNAP: f64 = 1e-6;

/// The face group given to caps by default.
pub const DEFAULT_CAP_GROUP: &str = "cut:1";

/// The face group of the cap of the `number`-th cut (1-based): `cut:N`, which the attachment
/// spec `cut:N` selects.
pub fn cut_group(number: usize) -> String {
    format!("cut:{number}")
}

/// A half-space `{x : (x - point) · normal <= 0}`: what a cut keeps. `normal` is unit length
/// and points to the removed side.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HalfSpace {
    pub point: [f64; 3],
    pub normal: [f64; 3],
}

impl HalfSpace {
    /// The half-space behind the plane through `point` with normal `normal` (any nonzero
    /// length; normalised).
    pub fn new(point: DVec3, normal: DVec3) -> Result<Self> {
        let n = normal.normalize_or_zero();
        if n == DVec3::ZERO || !n.is_finite() || !point.is_finite() {
            return Err(Error::input(format!(
                "a cutting plane needs a finite point and a nonzero normal, got point {point} and normal {normal}"
            )));
        }
        Ok(HalfSpace {
            point: point.to_array(),
            normal: n.to_array(),
        })
    }

    /// Parses `AXIS<=VALUE` or `AXIS>=VALUE` with AXIS one of x, y, z (e.g. `z<=40`), the
    /// syntax of `--cut` and of `plane:` attachment specs.
    pub fn parse(spec: &str) -> Result<Self> {
        let s: String = spec.chars().filter(|c| !c.is_whitespace()).collect();
        let bad = || {
            Error::input(format!(
                "cannot read the plane '{spec}': expected AXIS<=VALUE or AXIS>=VALUE with AXIS x, y or z, e.g. 'z<=40'"
            ))
        };
        let (axis, rest) = s.split_at_checked(1).ok_or_else(bad)?;
        let e = match axis {
            "x" | "X" => DVec3::X,
            "y" | "Y" => DVec3::Y,
            "z" | "Z" => DVec3::Z,
            _ => return Err(bad()),
        };
        let (sign, value) = if let Some(v) = rest.strip_prefix("<=") {
            (1.0, v)
        } else if let Some(v) = rest.strip_prefix(">=") {
            (-1.0, v)
        } else {
            return Err(bad());
        };
        let c: f64 = value.parse().map_err(|_| bad())?;
        if !c.is_finite() {
            return Err(bad());
        }
        HalfSpace::new(e * c, e * sign)
    }

    /// The complementary half-space (same plane, the other side).
    pub fn flipped(&self) -> Self {
        HalfSpace {
            point: self.point,
            normal: (-self.normal()).to_array(),
        }
    }

    /// The unit normal, pointing to the removed side.
    pub fn normal(&self) -> DVec3 {
        DVec3::from_array(self.normal)
    }

    /// A point of the plane.
    pub fn origin(&self) -> DVec3 {
        DVec3::from_array(self.point)
    }

    /// Signed distance of `p` (negative on the kept side).
    #[inline]
    pub fn signed_distance(&self, p: DVec3) -> f64 {
        (p - self.origin()).dot(self.normal())
    }
}

impl fmt::Display for HalfSpace {
    /// `z<=40` for a half-space bounded by an axis plane (the `--cut` syntax), else the plane's
    /// point and normal.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.normal;
        let axis =
            (0..3).find(|&a| n[a].abs() == 1.0 && n.iter().filter(|c| **c != 0.0).count() == 1);
        match axis {
            Some(a) => {
                let op = if n[a] > 0.0 { "<=" } else { ">=" };
                write!(f, "{}{op}{}", ["x", "y", "z"][a], self.point[a])
            }
            None => write!(
                f,
                "the side of the plane through ({}, {}, {}) away from its normal ({}, {}, {})",
                self.point[0], self.point[1], self.point[2], n[0], n[1], n[2]
            ),
        }
    }
}

/// What a cut did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct CutReport {
    /// Closed section loops.
    pub loops: usize,
    /// Loops that bound a cap region from outside.
    pub outer_loops: usize,
    /// Loops that bound a hole of a cap region.
    pub holes: usize,
    /// Triangles of the caps.
    pub cap_triangles: usize,
    /// Total cap area (units²).
    pub cap_area: f64,
    /// Triangles kept from the input (whole or clipped).
    pub kept_triangles: usize,
}

/// Keeps the part of the closed, outward-oriented `mesh` inside `keep` and closes the section
/// with flat caps in the face group `cap_group` (created when missing). Returns the closed
/// part and a report; the part is empty (no triangles) when nothing of the surface lies on the
/// kept side, and is the unchanged surface when nothing lies on the removed side.
///
/// Errors: an open or inconsistently oriented input (repair it first), or a section that is not
/// a set of simple loops (a self-intersecting surface).
pub fn cut_and_cap(
    mesh: &TriMesh,
    keep: &HalfSpace,
    cap_group: &str,
) -> Result<(TriMesh, CutReport)> {
    mesh.validate()
        .map_err(|e| Error::input(format!("cannot cut an invalid surface: {e}")))?;
    check_closed(&mesh.triangles).map_err(|e| {
        Error::input(format!(
            "cannot cut the surface: {e}; cutting needs a closed, consistently oriented surface (repair it first)"
        ))
    })?;
    let tolerance = 1e-9 * mesh.bounding_box().diagonal();
    if !mesh
        .vertices
        .iter()
        .any(|&p| keep.signed_distance(p) < -tolerance)
    {
        // Nothing strictly on the kept side (at most a face lying in the plane).
        let empty = TriMesh {
            groups: mesh.groups.clone(),
            ..TriMesh::default()
        };
        return Ok((empty, CutReport::default()));
    }
    let mut clip = clip_triangles(mesh, keep);
    let boundary = boundary_edges(&clip.triangles);
    let cap_group_index = {
        let mut groups = mesh.groups.clone();
        let idx = if boundary.is_empty() {
            None
        } else {
            let i = groups
                .iter()
                .position(|g| g == cap_group)
                .unwrap_or_else(|| {
                    groups.push(cap_group.to_string());
                    groups.len() - 1
                });
            Some(i as u32)
        };
        clip.groups = groups;
        idx
    };
    let mut report = CutReport {
        kept_triangles: clip.kept_from_input,
        ..CutReport::default()
    };
    if let Some(group) = cap_group_index {
        let loops = chain_loops(&boundary)?;
        let frame = PlaneFrame::new(keep, &clip.vertices, &loops);
        for l in &loops {
            let area = frame.cap_signed_area(&clip.vertices, l);
            if area >= 0.0 {
                report.outer_loops += 1;
            } else {
                report.holes += 1;
            }
        }
        report.loops = loops.len();
        let cap = triangulate_cap(&clip.vertices, &boundary, &frame)?;
        report.cap_triangles = cap.len();
        report.cap_area = cap
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| clip.vertices[v as usize]);
                crate::geom::triangle::area(a, b, c)
            })
            .sum();
        clip.triangles.extend_from_slice(&cap);
        clip.face_groups
            .extend(std::iter::repeat_n(group, cap.len()));
    }
    check_closed(&clip.triangles).map_err(|e| {
        Error::input(format!(
            "the cap of the cut could not be welded to the surface ({e}); the section is probably self-intersecting"
        ))
    })?;
    let out = compact(TriMesh {
        vertices: clip.vertices,
        triangles: clip.triangles,
        face_groups: clip.face_groups,
        groups: clip.groups,
    });
    Ok((out, report))
}

/// Cuts the closed `mesh` along the plane of `plane` into the part inside `plane` and the part
/// outside it, each closed by its cap (face group [`DEFAULT_CAP_GROUP`]).
pub fn split_in_halves(mesh: &TriMesh, plane: &HalfSpace) -> Result<(TriMesh, TriMesh)> {
    let (a, _) = cut_and_cap(mesh, plane, DEFAULT_CAP_GROUP)?;
    let (b, _) = cut_and_cap(mesh, &plane.flipped(), DEFAULT_CAP_GROUP)?;
    Ok((a, b))
}

/// The kept triangles after clipping, over the input vertices plus the section points.
struct Clipped {
    vertices: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    face_groups: Vec<u32>,
    groups: Vec<String>,
    kept_from_input: usize,
}

/// Step 2: clips every triangle against the half-space.
fn clip_triangles(mesh: &TriMesh, keep: &HalfSpace) -> Clipped {
    let mut d: Vec<f64> = mesh
        .vertices
        .iter()
        .map(|&p| keep.signed_distance(p))
        .collect();
    let mut vertices = mesh.vertices.clone();
    // Vertices within SNAP mean edge lengths of the plane move onto it (d = 0, kept): all later
    // interpolation sees the final positions, so the geometry stays consistent.
    let tau = SNAP * mean_edge_length(mesh);
    let n = keep.normal();
    for (v, dv) in vertices.iter_mut().zip(d.iter_mut()) {
        if dv.abs() <= tau {
            *v -= *dv * n;
            *dv = 0.0;
        }
    }
    let mut section: HashMap<(u32, u32), u32> = HashMap::new();

    let mut triangles = Vec::with_capacity(mesh.len());
    let mut face_groups = Vec::with_capacity(mesh.len());
    let mut kept_from_input = 0;
    for (t, &g) in mesh.triangles.iter().zip(&mesh.face_groups) {
        let kept = t.map(|v| d[v as usize] <= 0.0);
        if kept.iter().all(|&k| k) {
            triangles.push(*t);
            face_groups.push(g);
            kept_from_input += 1;
            continue;
        }
        if !kept.iter().any(|&k| k) {
            continue;
        }
        let mut polygon: Vec<u32> = Vec::with_capacity(4);
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let (ka, kb) = (kept[k], kept[(k + 1) % 3]);
            if ka {
                polygon.push(a);
            }
            if ka != kb {
                let p = section_point(a, b, &d, &mut vertices, &mut section);
                polygon.push(p);
            }
        }
        polygon.dedup();
        while polygon.len() > 1 && polygon.first() == polygon.last() {
            polygon.pop();
        }
        if polygon.len() < 3 {
            continue;
        }
        kept_from_input += 1;
        for i in 1..polygon.len() - 1 {
            triangles.push([polygon[0], polygon[i], polygon[i + 1]]);
            face_groups.push(g);
        }
    }
    Clipped {
        vertices,
        triangles,
        face_groups,
        groups: mesh.groups.clone(),
        kept_from_input,
    }
}

/// The vertex where edge `ab` meets the plane: computed once per undirected edge from its
/// lower-indexed end; an end on the plane is its own section point.
fn section_point(
    a: u32,
    b: u32,
    d: &[f64],
    vertices: &mut Vec<DVec3>,
    section: &mut HashMap<(u32, u32), u32>,
) -> u32 {
    let (lo, hi) = (a.min(b), a.max(b));
    if let Some(&p) = section.get(&(lo, hi)) {
        return p;
    }
    let (dl, dh) = (d[lo as usize], d[hi as usize]);
    // The kept end lies on the plane (snapped): it is the section point itself.
    let p = if dl == 0.0 {
        lo
    } else if dh == 0.0 {
        hi
    } else {
        let t = dl / (dl - dh);
        let (pl, ph) = (vertices[lo as usize], vertices[hi as usize]);
        vertices.push(pl + (ph - pl) * t);
        (vertices.len() - 1) as u32
    };
    section.insert((lo, hi), p);
    p
}

/// Mean edge length (each triangle's three edges; 0 for no triangles).
fn mean_edge_length(mesh: &TriMesh) -> f64 {
    let total: f64 = (0..mesh.len())
        .map(|t| {
            let [a, b, c] = mesh.corners(t);
            a.distance(b) + b.distance(c) + c.distance(a)
        })
        .sum();
    if mesh.is_empty() {
        0.0
    } else {
        total / (3 * mesh.len()) as f64
    }
}

/// Directed edges without an opposite edge, sorted.
fn boundary_edges(triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let directed: HashSet<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .collect();
    let mut out: Vec<(u32, u32)> = directed
        .iter()
        .filter(|&&(a, b)| !directed.contains(&(b, a)))
        .copied()
        .collect();
    out.sort_unstable();
    out
}

/// Ok when every directed edge occurs once and its opposite once.
fn check_closed(triangles: &[[u32; 3]]) -> std::result::Result<(), String> {
    let mut edges: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .collect();
    edges.sort_unstable();
    if let Some(w) = edges.windows(2).find(|w| w[0] == w[1]) {
        return Err(format!(
            "edge {}-{} is used twice in the same direction",
            w[0].0, w[0].1
        ));
    }
    for &(a, b) in &edges {
        if edges.binary_search(&(b, a)).is_err() {
            return Err(format!(
                "edge {a}-{b} has no opposite edge (an open boundary)"
            ));
        }
    }
    Ok(())
}

/// Step 3: chains the boundary edges into closed loops (vertex lists). Where a loop touches
/// itself at a vertex, the lowest outgoing edge is taken first: any choice gives the same
/// cap, the loops only count.
fn chain_loops(boundary: &[(u32, u32)]) -> Result<Vec<Vec<u32>>> {
    let mut outgoing: BTreeMap<u32, Vec<u32>> = BTreeMap::new();
    for &(a, b) in boundary {
        outgoing.entry(a).or_default().push(b);
    }
    for v in outgoing.values_mut() {
        v.sort_unstable();
        v.reverse(); // pop() takes the lowest first
    }
    let mut loops = Vec::new();
    while let Some((&start, _)) = outgoing.iter().find(|(_, v)| !v.is_empty()) {
        let mut l = vec![start];
        let mut at = start;
        loop {
            let next = outgoing.get_mut(&at).and_then(|v| v.pop()).ok_or_else(|| {
                Error::input("the section of the cut is not a set of closed loops")
            })?;
            if next == start {
                break;
            }
            l.push(next);
            at = next;
        }
        loops.push(l);
    }
    Ok(loops)
}

/// Coordinates in the cutting plane: `e1 × e2 = normal`, about the centroid of the section.
struct PlaneFrame {
    origin: DVec3,
    e1: DVec3,
    e2: DVec3,
}

impl PlaneFrame {
    fn new(keep: &HalfSpace, vertices: &[DVec3], loops: &[Vec<u32>]) -> Self {
        let n = keep.normal();
        let e1 = n.any_orthonormal_vector();
        let e2 = n.cross(e1);
        let count = loops.iter().map(Vec::len).sum::<usize>().max(1);
        let origin = loops
            .iter()
            .flatten()
            .fold(DVec3::ZERO, |s, &v| s + vertices[v as usize])
            / count as f64;
        PlaneFrame { origin, e1, e2 }
    }

    fn project(&self, p: DVec3) -> DVec2 {
        let q = p - self.origin;
        DVec2::new(q.dot(self.e1), q.dot(self.e2))
    }

    /// Signed area of a boundary loop as the cap traverses it (reversed): positive for an
    /// outer boundary, negative for a hole.
    fn cap_signed_area(&self, vertices: &[DVec3], l: &[u32]) -> f64 {
        let p: Vec<DVec2> = l
            .iter()
            .map(|&v| self.project(vertices[v as usize]))
            .collect();
        let mut s = 0.0;
        for i in 0..p.len() {
            let (a, b) = (p[i], p[(i + 1) % p.len()]);
            s += a.perp_dot(b);
        }
        -0.5 * s
    }
}

/// Step 4: constrained Delaunay triangulation of the section, triangles inside by even–odd
/// crossing parity from the convex hull, oriented to face `+normal` (the removed side).
fn triangulate_cap(
    vertices: &[DVec3],
    boundary: &[(u32, u32)],
    frame: &PlaneFrame,
) -> Result<Vec<[u32; 3]>> {
    let mut ids: Vec<u32> = boundary.iter().flat_map(|&(a, b)| [a, b]).collect();
    ids.sort_unstable();
    ids.dedup();
    let points: Vec<Point2<f64>> = ids
        .iter()
        .map(|&v| {
            let q = frame.project(vertices[v as usize]);
            Point2::new(q.x, q.y)
        })
        .collect();
    let local = |v: u32| ids.binary_search(&v).unwrap_or(0);
    let edges: Vec<[usize; 2]> = boundary
        .iter()
        .map(|&(a, b)| [local(a), local(b)])
        .collect();
    let mut conflicts = 0usize;
    let cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::try_bulk_load_cdt(points, edges, |_| conflicts += 1)
            .map_err(|e| Error::input(format!("cannot triangulate the cap of the cut: {e:?}")))?;
    if conflicts > 0 || cdt.num_vertices() != ids.len() {
        return Err(Error::input(format!(
            "cannot triangulate the cap of the cut: the section crosses or touches itself ({conflicts} crossing edges, {} coincident points)",
            ids.len() - cdt.num_vertices().min(ids.len())
        )));
    }
    let inside = inside_faces(&cdt);
    let mut cap = Vec::new();
    for face in cdt.inner_faces() {
        if inside[face.fix().index()] {
            let [a, b, c] = face.vertices().map(|v| ids[v.fix().index()]);
            cap.push([a, b, c]);
        }
    }
    Ok(cap)
}

/// Per face index (outer face included), whether it lies inside an odd number of loops:
/// breadth-first from the faces on the convex hull, flipping at every constraint edge.
fn inside_faces(cdt: &ConstrainedDelaunayTriangulation<Point2<f64>>) -> Vec<bool> {
    let n = cdt.num_all_faces();
    let mut parity: Vec<Option<bool>> = vec![None; n];
    let mut queue = std::collections::VecDeque::new();
    for face in cdt.inner_faces() {
        for e in face.adjacent_edges() {
            if e.rev().face().is_outer() {
                let p = e.is_constraint_edge();
                let i = face.fix().index();
                if parity[i].is_none() {
                    parity[i] = Some(p);
                    queue.push_back(face.fix());
                }
            }
        }
    }
    while let Some(f) = queue.pop_front() {
        let face = cdt.face(f);
        let p = parity[f.index()].unwrap_or(false);
        for e in face.adjacent_edges() {
            if let Some(g) = e.rev().face().as_inner() {
                let j = g.fix().index();
                if parity[j].is_none() {
                    parity[j] = Some(p ^ e.is_constraint_edge());
                    queue.push_back(g.fix());
                }
            }
        }
    }
    parity.into_iter().map(|p| p.unwrap_or(false)).collect()
}

/// Drops unreferenced vertices, keeping the order of the rest.
fn compact(mut mesh: TriMesh) -> TriMesh {
    let mut map = vec![u32::MAX; mesh.vertices.len()];
    for t in &mesh.triangles {
        for &v in t {
            map[v as usize] = 0;
        }
    }
    let mut vertices = Vec::new();
    for (i, m) in map.iter_mut().enumerate() {
        if *m == 0 {
            *m = vertices.len() as u32;
            vertices.push(mesh.vertices[i]);
        }
    }
    for t in &mut mesh.triangles {
        *t = t.map(|v| map[v as usize]);
    }
    mesh.vertices = vertices;
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{assert_closed_outward, capped_cylinder, revolve, sphere, torus};
    use std::f64::consts::PI;

    fn cap_faces(m: &TriMesh, group: &str) -> usize {
        let g = m.group_index(group).unwrap();
        m.face_groups.iter().filter(|&&x| x == g).count()
    }

    #[test]
    fn sphere_cut_through_centre_gives_closed_hemisphere_with_disc_cap() {
        let s = sphere(10.0, 48, 24);
        let (h, rep) = cut_and_cap(&s, &HalfSpace::parse("z<=0.3").unwrap(), "cut:1").unwrap();
        assert_closed_outward(&h, "hemisphere");
        assert_eq!(rep.loops, 1);
        assert_eq!(rep.outer_loops, 1);
        assert_eq!(rep.holes, 0);
        let r2 = 100.0 - 0.09;
        assert!(
            (rep.cap_area - PI * r2).abs() / (PI * r2) < 0.01,
            "{}",
            rep.cap_area
        );
        assert_eq!(cap_faces(&h, "cut:1"), rep.cap_triangles);
        assert!(h.vertices.iter().all(|v| v.z <= 0.3 + 1e-9));
        // The cap lies in the plane.
        let g = h.group_index("cut:1").unwrap();
        for (t, &fg) in h.triangles.iter().zip(&h.face_groups) {
            if fg == g {
                for &v in t {
                    assert!((h.vertices[v as usize].z - 0.3).abs() < 1e-9);
                }
            }
        }
    }

    #[test]
    fn halves_volumes_add_up_to_the_whole() {
        let s = sphere(5.0, 32, 16);
        let plane = HalfSpace::new(DVec3::new(0.4, -0.2, 0.1), DVec3::new(1.0, 2.0, 0.5)).unwrap();
        let (a, b) = split_in_halves(&s, &plane).unwrap();
        assert_closed_outward(&a, "half a");
        assert_closed_outward(&b, "half b");
        let total = s.signed_volume();
        assert!((a.signed_volume() + b.signed_volume() - total).abs() < 1e-9 * total);
    }

    #[test]
    fn plane_through_vertices_is_handled_without_slivers() {
        // The cylinder has rings exactly at z = 2.5, 5, ...: the plane passes through vertices.
        let c = capped_cylinder(3.0, 10.0, 24, 4);
        let (h, rep) = cut_and_cap(&c, &HalfSpace::parse("z <= 5").unwrap(), "cap").unwrap();
        assert_closed_outward(&h, "half cylinder");
        assert_eq!(rep.loops, 1);
        let full = c.signed_volume();
        assert!((h.signed_volume() - full / 2.0).abs() < 1e-9 * full);
        // The ring at z = 5 is reused: no new vertices beyond the input's kept ones.
        assert!(h.vertices.len() <= c.vertices.len());
    }

    #[test]
    fn annulus_section_has_an_outer_loop_and_a_hole() {
        let t = torus(10.0, 3.0, 40, 20);
        // A plane containing the z axis cuts the torus in two discs; z = 0.7 gives an annulus.
        let (h, rep) = cut_and_cap(&t, &HalfSpace::parse("z<=0.7").unwrap(), "cut:1").unwrap();
        assert_closed_outward(&h, "half torus");
        assert_eq!((rep.loops, rep.outer_loops, rep.holes), (2, 1, 1));
        let (a, b) = split_in_halves(&t, &HalfSpace::parse("x>=0.5").unwrap()).unwrap();
        assert_closed_outward(&a, "torus x half a");
        assert_closed_outward(&b, "torus x half b");
        let (_, rep) = cut_and_cap(&t, &HalfSpace::parse("x<=0.5").unwrap(), "c").unwrap();
        assert_eq!((rep.loops, rep.outer_loops, rep.holes), (2, 2, 0));
    }

    #[test]
    fn nested_shells_give_nested_caps() {
        // A thick spherical shell: outer sphere outward, inner sphere inward (a cavity).
        let mut shell = sphere(10.0, 40, 20);
        let mut inner = sphere(6.0, 30, 15);
        inner.flip();
        shell.append(&inner);
        let (h, rep) = cut_and_cap(&shell, &HalfSpace::parse("y<=0.2").unwrap(), "cut:1").unwrap();
        assert_closed_outward(&h, "half shell");
        assert_eq!((rep.outer_loops, rep.holes), (1, 1));
        let expected = PI * (100.0 - 36.0);
        assert!(
            (rep.cap_area - expected).abs() / expected < 0.02,
            "{}",
            rep.cap_area
        );
        let v = h.signed_volume();
        let whole = shell.signed_volume();
        assert!((v - whole / 2.0).abs() < 0.02 * whole, "{v} vs {whole}");
    }

    #[test]
    fn plane_missing_the_surface_keeps_all_or_nothing() {
        let s = sphere(2.0, 12, 6);
        let (all, rep) = cut_and_cap(&s, &HalfSpace::parse("z<=5").unwrap(), "c").unwrap();
        assert_eq!(all.len(), s.len());
        assert_eq!(rep.loops, 0);
        assert!(all.group_index("c").is_none());
        let (none, _) = cut_and_cap(&s, &HalfSpace::parse("z>=5").unwrap(), "c").unwrap();
        assert!(none.is_empty() && none.vertices.is_empty());
        // A face lying in the plane is no solid: nothing is kept, not a zero-volume sheet.
        let c = capped_cylinder(1.0, 2.0, 8, 2);
        let (sheet, _) = cut_and_cap(&c, &HalfSpace::parse("z>=2").unwrap(), "c").unwrap();
        assert!(sheet.is_empty());
        let (whole, rep) = cut_and_cap(&c, &HalfSpace::parse("z<=2").unwrap(), "c").unwrap();
        assert_eq!((whole.len(), rep.loops), (c.len(), 0));
    }

    #[test]
    fn open_surface_is_refused_with_a_message() {
        let mut s = sphere(2.0, 12, 6);
        s.triangles.pop();
        s.face_groups.pop();
        let e = cut_and_cap(&s, &HalfSpace::parse("z<=0").unwrap(), "c").unwrap_err();
        assert!(e.to_string().contains("closed"), "{e}");
    }

    #[test]
    fn plane_specs_parse_and_reject_garbage() {
        let h = HalfSpace::parse("z>=-2.5").unwrap();
        assert_eq!(h.normal(), -DVec3::Z);
        assert!(h.signed_distance(DVec3::new(0.0, 0.0, 0.0)) < 0.0);
        for bad in ["", "z", "w<=1", "z<1", "z<=abc", "z<=nan", "z<=inf", "ζ<=1"] {
            assert!(HalfSpace::parse(bad).is_err(), "{bad}");
        }
        assert!(HalfSpace::new(DVec3::ZERO, DVec3::ZERO).is_err());
        for spec in ["z<=40", "x>=-2.5", "y<=0"] {
            assert_eq!(HalfSpace::parse(spec).unwrap().to_string(), spec);
        }
        assert_eq!(
            HalfSpace::parse("z<=40").unwrap().flipped().to_string(),
            "z>=40"
        );
    }

    #[test]
    fn cut_through_a_revolved_profile_with_a_waist() {
        // An hourglass cut lengthwise: one cap of one loop per half.
        let profile = [(0.0, 0.0), (4.0, 0.0), (1.5, 5.0), (4.0, 10.0), (0.0, 10.0)];
        let m = revolve(&profile, 30);
        let (a, b) = split_in_halves(&m, &HalfSpace::parse("x<=0.01").unwrap()).unwrap();
        assert_closed_outward(&a, "hourglass half a");
        assert_closed_outward(&b, "hourglass half b");
    }
}
