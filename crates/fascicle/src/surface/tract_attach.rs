//! Attachments from DTI tracts (`--origin tracts:FILE --insertion tracts:FILE`): the
//! regions of the surface where measured fibres end.
//!
//! 1. Tracts are filtered ([`TractFilter`]) and oriented alike: each runs from its proximal
//!    end (further along the proximal direction: given, or the end of the long axis with more
//!    of the muscle's volume, where a muscle's belly and its origin usually are) to its
//!    distal end.
//! 2. Each end is extended along its end tangent to the surface (back to it when the end
//!    lies outside): a landing point on a face. Tracts with an end that lands nowhere are
//!    dropped.
//! 3. The landings grow into regions over the surface: every face takes the side (origin for
//!    proximal landings, insertion for distal ones) of the nearest landing by geodesic
//!    distance (Dijkstra over the faces' edge graph, not across creases sharper than 60
//!    degrees: an aponeurosis is one smooth sheet), when that landing is within `reach`:
//!    `reach_factor` times the median spacing of the landings (the distance from each to its
//!    nearest of the same side). Sparser tracts give a longer reach, so half the tracts
//!    cover the same aponeurosis as all of them.
//! 4. Speckle is cleaned: pieces of a region under 2% of its area become free, free holes
//!    enclosed by one region under 5% of its area join it; then the faces of each region that
//!    share a vertex with the other are freed, so a band of free faces separates them.
//!
//! O(n log n) in faces plus O(m²) in landings (a few hundred).

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::principal_axes::principal_axes;
use super::TriMesh;
use crate::error::{Error, Result};
use crate::geom::polyline::{end_direction, extent_along, median_of_sorted};
use crate::geom::winding_number::{FastWindingNumber, DEFAULT_BETA};
use crate::geom::{triangle, SurfaceIndex};
use crate::tracts::{FilterReport, TractFilter, Tracts};

/// Options of [`tract_regions`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TractAttachOptions {
    pub filter: TractFilter,
    /// The direction towards the origin (`None`: the end of the long axis with more volume).
    pub proximal: Option<[f64; 3]>,
    /// How far a landing's side reaches over the surface, in median landing spacings.
    pub reach_factor: f64,
}

impl Default for TractAttachOptions {
    fn default() -> Self {
        TractAttachOptions {
            filter: TractFilter::default(),
            proximal: None,
            reach_factor: 3.0,
        }
    }
}

/// What [`tract_regions`] found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TractAttachReport {
    pub tracts: usize,
    pub filter: FilterReport,
    /// Tracts used, and those dropped because an end landed on no face.
    pub used: usize,
    pub not_landed: usize,
    /// The unit direction towards the origin, and how it was chosen.
    pub proximal: [f64; 3],
    pub proximal_rule: String,
    /// The geodesic reach of a landing (mm).
    pub reach_mm: f64,
    pub origin_faces: usize,
    pub insertion_faces: usize,
    pub origin_area: f64,
    pub insertion_area: f64,
}

/// The origin and insertion faces the tracts give, and the report.
#[derive(Debug, Clone)]
pub struct TractRegions {
    pub origin: Vec<bool>,
    pub insertion: Vec<bool>,
    pub report: TractAttachReport,
}

const ORIGIN: u8 = 1;
const INSERTION: u8 = 2;
const FREE: u8 = 0;

/// Per face of a surface: its edge neighbours (flattened, with offsets), centroid and unit
/// normal (what the attach stage computes once for every selector).
#[derive(Debug, Clone, Copy)]
pub struct FaceGraph<'a> {
    pub adjacency: &'a [u32],
    pub offsets: &'a [usize],
    pub centroids: &'a [DVec3],
    pub normals: &'a [DVec3],
}

impl FaceGraph<'_> {
    fn neighbours(&self, f: usize) -> &[u32] {
        &self.adjacency[self.offsets[f]..self.offsets[f + 1]]
    }
}

/// The regions where `tracts` end on `mesh` (see the module documentation), over the faces'
/// `graph`.
pub fn tract_regions(
    mesh: &TriMesh,
    graph: FaceGraph,
    tracts: &Tracts,
    options: &TractAttachOptions,
) -> Result<TractRegions> {
    let (kept, filter) = tracts.filtered(&options.filter);
    if kept.is_empty() {
        return Err(Error::input(format!(
            "none of the {} tracts is long and straight enough to use ({} shorter than {} mm, \
             {} turning more than {} degrees per mm)",
            tracts.len(),
            filter.too_short,
            options.filter.min_length_mm,
            filter.too_curved,
            options.filter.max_turn_deg_per_mm
        )));
    }
    let index = SurfaceIndex::new(mesh);
    let winding = FastWindingNumber::new(&index, DEFAULT_BETA);
    let (proximal, proximal_rule) = match options.proximal {
        Some(p) => (
            DVec3::from_array(p).normalize_or_zero(),
            "given".to_string(),
        ),
        None => bulkier_end(mesh, &winding)?,
    };
    let reach = 2.0 * mesh.bounding_box().extent().length() + 1.0;
    let mut landings: Vec<(u32, DVec3, u8)> = Vec::new();
    let mut not_landed = 0;
    for t in kept.iter() {
        let forward = t[t.len() - 1].dot(proximal) >= t[0].dot(proximal);
        let (proximal_at_start, ends) = (!forward, [true, false]);
        let mut found = Vec::with_capacity(2);
        for at_start in ends {
            let end = if at_start { t[0] } else { t[t.len() - 1] };
            let d = end_direction(t, at_start);
            let inside = winding.winding_number(end) > 0.5;
            let sign = if inside { 1.0 } else { -1.0 };
            let side = if at_start == proximal_at_start {
                ORIGIN
            } else {
                INSERTION
            };
            if let Some((face, s)) = index.first_hit(end, sign * d, 0.0, reach) {
                found.push((face, end + sign * s * d, side));
            }
        }
        if found.len() == 2 {
            landings.extend(found);
        } else {
            not_landed += 1;
        }
    }
    if landings.is_empty() {
        return Err(Error::input(format!(
            "no tract end reaches the surface along its tangent ({} tracts): the tracts are \
             not in the muscle's frame",
            kept.len()
        )));
    }
    let spacing = median_spacing(&landings);
    let radius = options.reach_factor * spacing;
    let mut side = grow(graph, &landings, radius);
    clean(mesh, graph, &mut side);
    free_band(mesh, &mut side);
    let origin: Vec<bool> = side.iter().map(|&s| s == ORIGIN).collect();
    let insertion: Vec<bool> = side.iter().map(|&s| s == INSERTION).collect();
    let area = |pick: &[bool]| -> f64 {
        (0..mesh.len())
            .filter(|&f| pick[f])
            .map(|f| {
                let [a, b, c] = mesh.corners(f);
                triangle::area(a, b, c)
            })
            .sum()
    };
    let report = TractAttachReport {
        tracts: tracts.len(),
        filter,
        used: landings.len() / 2,
        not_landed,
        proximal: proximal.to_array(),
        proximal_rule,
        reach_mm: radius,
        origin_faces: origin.iter().filter(|&&o| o).count(),
        insertion_faces: insertion.iter().filter(|&&i| i).count(),
        origin_area: area(&origin),
        insertion_area: area(&insertion),
    };
    if report.origin_faces == 0 || report.insertion_faces == 0 {
        return Err(Error::input(format!(
            "the tracts' ends give no separate origin and insertion regions ({} and {} faces \
             after the free band between them)",
            report.origin_faces, report.insertion_faces
        )));
    }
    Ok(TractRegions {
        origin,
        insertion,
        report,
    })
}

/// The end of the surface's long axis with more of its volume (counted on a 32³ grid of
/// points inside by winding number), as a unit vector pointing to it, and the rule's words.
fn bulkier_end(mesh: &TriMesh, winding: &FastWindingNumber) -> Result<(DVec3, String)> {
    let axes =
        principal_axes(mesh).ok_or_else(|| Error::input("the surface has no area to attach to"))?;
    let axis = axes.directions()[0];
    let b = mesh.bounding_box();
    let (lo, hi) = extent_along(&mesh.vertices, axis);
    let middle = 0.5 * (lo + hi);
    const N: usize = 32;
    let step = b.extent() / N as f64;
    let (mut above, mut below) = (0usize, 0usize);
    for i in 0..N {
        for j in 0..N {
            for k in 0..N {
                let p = b.min + step * DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5);
                if winding.winding_number(p) > 0.5 {
                    if p.dot(axis) > middle {
                        above += 1;
                    } else {
                        below += 1;
                    }
                }
            }
        }
    }
    let (direction, share) = if above >= below {
        (axis, above)
    } else {
        (-axis, below)
    };
    let total = (above + below).max(1);
    Ok((
        direction,
        format!(
            "the end of the long axis with more volume ({:.0}% of it)",
            100.0 * share as f64 / total as f64
        ),
    ))
}

/// The median distance from each landing to its nearest landing of the same side.
fn median_spacing(landings: &[(u32, DVec3, u8)]) -> f64 {
    let mut nearest: Vec<f64> = landings
        .iter()
        .enumerate()
        .filter_map(|(i, a)| {
            landings
                .iter()
                .enumerate()
                .filter(|(j, b)| *j != i && b.2 == a.2)
                .map(|(_, b)| a.1.distance(b.1))
                .min_by(f64::total_cmp)
        })
        .collect();
    nearest.sort_by(f64::total_cmp);
    median_of_sorted(&nearest).max(1e-9)
}

/// A heap entry of the face Dijkstra: the smallest distance first, ties by face.
#[derive(PartialEq)]
struct Reached(f64, u32, u8);
impl Eq for Reached {}
impl Ord for Reached {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}
impl PartialOrd for Reached {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Regions do not grow over an edge whose faces' normals differ by more than this (a crease:
/// an aponeurosis is one smooth sheet).
const CREASE_DEGREES: f64 = 60.0;

/// Every face's side: that of its geodesically nearest landing within `radius` (not across
/// creases), else free.
fn grow(graph: FaceGraph, landings: &[(u32, DVec3, u8)], radius: f64) -> Vec<u8> {
    let n = graph.centroids.len();
    let smooth = CREASE_DEGREES.to_radians().cos();
    let mut distance = vec![f64::INFINITY; n];
    let mut side = vec![FREE; n];
    let mut heap = BinaryHeap::new();
    for &(face, point, s) in landings {
        heap.push(Reached(
            point.distance(graph.centroids[face as usize]),
            face,
            s,
        ));
    }
    while let Some(Reached(d, f, s)) = heap.pop() {
        let fi = f as usize;
        if d >= distance[fi] || d > radius {
            continue;
        }
        distance[fi] = d;
        side[fi] = s;
        for &m in graph.neighbours(fi) {
            let m = m as usize;
            if graph.normals[fi].dot(graph.normals[m]) < smooth {
                continue;
            }
            let md = d + graph.centroids[fi].distance(graph.centroids[m]);
            if md < distance[m] && md <= radius {
                heap.push(Reached(md, m as u32, s));
            }
        }
    }
    side
}

/// One edge-connected piece of equal side: its side, area and the sides it borders.
type Piece = (u8, f64, [bool; 3]);

/// Edge-connected pieces of equal side: the piece of each face, and the pieces.
fn pieces(mesh: &TriMesh, graph: FaceGraph, side: &[u8]) -> (Vec<usize>, Vec<Piece>) {
    let mut piece = vec![usize::MAX; side.len()];
    let mut info = Vec::new();
    for start in 0..side.len() {
        if piece[start] != usize::MAX {
            continue;
        }
        let id = info.len();
        let mut entry = (side[start], 0.0, [false; 3]);
        let mut stack = vec![start];
        piece[start] = id;
        while let Some(f) = stack.pop() {
            let [a, b, c] = mesh.corners(f);
            entry.1 += triangle::area(a, b, c);
            for &n in graph.neighbours(f) {
                let n = n as usize;
                if side[n] != side[f] {
                    entry.2[side[n] as usize] = true;
                } else if piece[n] == usize::MAX {
                    piece[n] = id;
                    stack.push(n);
                }
            }
        }
        info.push(entry);
    }
    (piece, info)
}

/// Frees region pieces under 2% of their side's area and fills free holes under 5% of the
/// area of the one side that encloses them.
fn clean(mesh: &TriMesh, graph: FaceGraph, side: &mut [u8]) {
    let (piece, info) = pieces(mesh, graph, side);
    let mut total = [0.0; 3];
    for &(s, a, _) in &info {
        total[s as usize] += a;
    }
    let new_side: Vec<u8> = info
        .iter()
        .map(|&(s, area, borders)| {
            if s != FREE {
                if area < 0.02 * total[s as usize] {
                    FREE
                } else {
                    s
                }
            } else {
                match borders {
                    [_, true, false] if area < 0.05 * total[ORIGIN as usize] => ORIGIN,
                    [_, false, true] if area < 0.05 * total[INSERTION as usize] => INSERTION,
                    _ => FREE,
                }
            }
        })
        .collect();
    for (f, s) in side.iter_mut().enumerate() {
        *s = new_side[piece[f]];
    }
}

/// Frees the faces of each side that share a vertex with the other side.
fn free_band(mesh: &TriMesh, side: &mut [u8]) {
    let mut touches = vec![[false; 3]; mesh.vertices.len()];
    for (f, t) in mesh.triangles.iter().enumerate() {
        for &v in t {
            touches[v as usize][side[f] as usize] = true;
        }
    }
    let original = side.to_vec();
    for (f, t) in mesh.triangles.iter().enumerate() {
        let other = match original[f] {
            ORIGIN => INSERTION,
            INSERTION => ORIGIN,
            _ => continue,
        };
        if t.iter().any(|&v| touches[v as usize][other as usize]) {
            side[f] = FREE;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Label;
    use crate::surface::adjacency::edge_adjacency;
    use crate::volume::structured::box_mesh;

    const W: f64 = 30.0;

    /// A box surface 30 x 20 x 80 mm, finely triangulated.
    fn box_surface() -> TriMesh {
        let tets = box_mesh(
            DVec3::new(0.0, -10.0, 0.0),
            DVec3::new(W, 10.0, 80.0),
            [12, 8, 32],
            |_| Label::Free,
        );
        tets.boundary_surface().0
    }

    /// Unipennate fibres from the wall x = 0 up to the wall x = W at 30 degrees, cut 3 mm
    /// short of both walls (as tracts stop short of the aponeuroses).
    fn unipennate_tracts() -> Tracts {
        let d = DVec3::new(30f64.to_radians().cos(), 0.0, 30f64.to_radians().sin());
        let mut lines = Vec::new();
        for iy in 0..5 {
            for iz in 0..8 {
                let start = DVec3::new(0.0, -8.0 + 4.0 * iy as f64, 10.0 + 5.0 * iz as f64);
                let (a, b) = (3.0 / d.x, (W - 3.0) / d.x);
                let n = 20;
                lines.push(
                    (0..=n)
                        .map(|k| start + (a + (b - a) * k as f64 / n as f64) * d)
                        .collect::<Vec<_>>(),
                );
            }
        }
        Tracts::from_lines(lines)
    }

    fn regions(options: &TractAttachOptions) -> (TriMesh, TractRegions) {
        let mesh = box_surface();
        let (adjacency, offsets) = edge_adjacency(&mesh);
        let centroids: Vec<DVec3> = (0..mesh.len())
            .map(|t| mesh.corners(t).iter().sum::<DVec3>() / 3.0)
            .collect();
        let normals: Vec<DVec3> = (0..mesh.len())
            .map(|t| {
                let [a, b, c] = mesh.corners(t);
                triangle::unit_normal(a, b, c)
            })
            .collect();
        let graph = FaceGraph {
            adjacency: &adjacency,
            offsets: &offsets,
            centroids: &centroids,
            normals: &normals,
        };
        let r = tract_regions(&mesh, graph, &unipennate_tracts(), options).unwrap();
        (mesh, r)
    }

    #[test]
    fn tract_ends_become_the_walls_the_fibres_run_between() {
        let options = TractAttachOptions {
            proximal: Some([0.0, 0.0, 1.0]),
            ..TractAttachOptions::default()
        };
        let (mesh, r) = regions(&options);
        let centroid = |f: usize| mesh.corners(f).iter().sum::<DVec3>() / 3.0;
        // Proximal ends are the upper ones, on the wall x = W: the origin.
        for f in 0..mesh.len() {
            if r.origin[f] {
                assert!(
                    (centroid(f).x - W).abs() < 1e-9,
                    "origin face at {}",
                    centroid(f)
                );
            }
            if r.insertion[f] {
                assert!(
                    centroid(f).x.abs() < 1e-9,
                    "insertion face at {}",
                    centroid(f)
                );
            }
        }
        // The landings span y in [-8, 8] and 35 mm in z: 560 mm² on each wall.
        assert!(r.report.origin_area > 560.0 && r.report.insertion_area > 560.0);
        assert!(r.report.origin_area < 1600.0, "{}", r.report.origin_area);
        assert_eq!((r.report.used, r.report.not_landed), (40, 0));
        assert_eq!(r.report.proximal_rule, "given");
    }

    #[test]
    fn pointing_proximal_the_other_way_swaps_the_sides() {
        let options = TractAttachOptions {
            proximal: Some([0.0, 0.0, -1.0]),
            ..TractAttachOptions::default()
        };
        let (mesh, r) = regions(&options);
        let on_wall_x0 = (0..mesh.len())
            .filter(|&f| r.origin[f])
            .all(|f| mesh.corners(f).iter().all(|p| p.x.abs() < 1e-9));
        assert!(r.report.origin_area > 560.0 && on_wall_x0);
    }
}
