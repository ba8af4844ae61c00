//! The ends of a component without flat caps at both ends: its caps, its tendon tips and,
//! with a single end, the border farthest from it; how they split into two sides, and which
//! side is the origin (the rules of the [module documentation](super)).

use glam::DVec3;
use serde::Serialize;

use super::{fan, tips, weighted_centroid_normal, AutoOptions, Cap, Faces};
use crate::surface::geodesic::SurfaceGraph;
use crate::surface::TriMesh;

/// What kind of end an attachment is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EndKind {
    /// A flat cap (a cut, or a scan cropped at a tendon).
    Cap,
    /// The end of a tendon where the surface tapers ([`tips`]).
    Tendon,
    /// The border farthest from the only other end (a fan's wide origin).
    Border,
}

/// One end of a muscle as `auto` found it: what `inspect` lists and `tip:N` selects.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TipReport {
    /// Its number N for the spec `tip:N` (from 1, over all components).
    pub number: usize,
    /// Cap, tendon tip or border.
    pub kind: EndKind,
    /// Its position: the tip itself, or the centroid of a cap or border.
    pub position: [f64; 3],
    /// The diameter of the muscle where the attachment ends (a cap's: that of a disc of its
    /// area).
    pub cross_section: f64,
    /// The attachment's faces and area.
    pub faces: usize,
    pub area: f64,
    /// A tendon tip's persistence: how far the average geodesic distance falls from it before
    /// it meets a more distant tip's branch, as a fraction of its range.
    pub persistence: Option<f64>,
    /// A tendon tip's attachment length from the tip along the surface.
    pub length: Option<f64>,
    /// "origin" or "insertion".
    pub role: String,
}

/// One end while it is being chosen.
pub(super) struct End {
    pub(super) kind: EndKind,
    pub(super) faces: Vec<u32>,
    pub(super) position: DVec3,
    pub(super) cross_section: f64,
    pub(super) persistence: Option<f64>,
    pub(super) length: Option<f64>,
    /// Graph distance from the end to every node (ends found on the graph only).
    pub(super) distances: Option<Vec<f64>>,
    /// How a border end was found.
    pub(super) found_by: Option<BorderRule>,
}

/// How a fan's border was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum BorderRule {
    /// The faces farthest from the single other end ([`AutoOptions::end_distance`]).
    Farthest,
    /// The border farthest from a narrow end holds every other end.
    FarthestHoldsTheRest,
    /// The faces that face the narrow end ([`fan::border_facing`]) hold every other end.
    Facing,
}

impl BorderRule {
    /// Which rule decided, in words for the summary.
    pub(super) fn words(self) -> &'static str {
        match self {
            BorderRule::Farthest => {
                "a fan: its one end is the insertion, and its origin the border farthest from it"
            }
            BorderRule::FarthestHoldsTheRest => {
                "a fan: its narrow end is the insertion, and its origin the border farthest \
                 from it, which holds every other end found (the corners of the border)"
            }
            BorderRule::Facing => {
                "a fan: its narrow end is the insertion, and its origin the broad border that \
                 faces it (inward rays from there run back to the narrow end), which holds \
                 every other end found"
            }
        }
    }
}

impl End {
    pub(super) fn of_cap(faces: &Faces, cap: &Cap) -> Self {
        let area: f64 = cap.faces.iter().map(|&t| faces.areas[t as usize]).sum();
        End {
            kind: EndKind::Cap,
            faces: cap.faces.clone(),
            position: cap.centroid,
            cross_section: 2.0 * (area / std::f64::consts::PI).sqrt(),
            persistence: None,
            length: None,
            distances: None,
            found_by: None,
        }
    }

    /// The border end over some faces (sorted).
    fn of_border(faces: &Faces, border: Vec<u32>) -> Self {
        let (centroid, _) = weighted_centroid_normal(faces, &border);
        let area: f64 = border.iter().map(|&t| faces.areas[t as usize]).sum();
        End {
            kind: EndKind::Border,
            faces: border,
            position: centroid,
            cross_section: 2.0 * (area / std::f64::consts::PI).sqrt(),
            persistence: None,
            length: None,
            distances: None,
            found_by: None,
        }
    }

    pub(super) fn area(&self, faces: &Faces) -> f64 {
        self.faces.iter().map(|&t| faces.areas[t as usize]).sum()
    }
}

/// Where an end is: along `axis` (by its faces' centroid).
pub(super) fn side_position(faces: &Faces, ends: &[End], side: &[usize], axis: DVec3) -> f64 {
    let all: Vec<u32> = side
        .iter()
        .flat_map(|&e| ends[e].faces.iter().copied())
        .collect();
    weighted_centroid_normal(faces, &all).0.dot(axis)
}

/// True when the ends' outward normals nearly cancel: they flank the muscle from opposite
/// sides, as the lateral insertions of a bipennate muscle do.
fn flanking(faces: &Faces, ends: &[End], side: &[usize]) -> bool {
    if side.len() < 2 {
        return false;
    }
    let (mut sum, mut total) = (DVec3::ZERO, 0.0);
    for &e in side {
        for &t in &ends[e].faces {
            let a = faces.areas[t as usize];
            sum += a * faces.normals[t as usize];
            total += a;
        }
    }
    sum.length() <= FLANKING * total
}

/// Ends whose area-weighted outward normals sum to at most this fraction of their area flank
/// the muscle ([`flanking`]).
const FLANKING: f64 = 0.5;

/// Splits ends found on the graph into two sides: single linkage on their geodesic distances
/// (the longest edge of their minimum spanning tree is cut), so that the heads of one end stay
/// together. Deterministic: pairs are taken in order of distance, then index.
fn split_ends(graph: &SurfaceGraph, mesh: &TriMesh, ends: &[End]) -> (Vec<usize>, Vec<usize>) {
    let nodes: Vec<Vec<u32>> = ends
        .iter()
        .map(|e| graph.nodes_of_faces(mesh, &e.faces))
        .collect();
    let gap = |i: usize, j: usize| -> f64 {
        let from = |a: usize, b: usize| {
            ends[a].distances.as_ref().map_or(f64::INFINITY, |d| {
                nodes[b]
                    .iter()
                    .map(|&n| d[n as usize])
                    .fold(f64::INFINITY, f64::min)
            })
        };
        from(i, j).min(from(j, i))
    };
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for i in 0..ends.len() {
        for j in i + 1..ends.len() {
            pairs.push((gap(i, j), i, j));
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut sets = crate::union_find::UnionFind::new(ends.len());
    let mut count = ends.len();
    for &(_, i, j) in &pairs {
        if count <= 2 {
            break;
        }
        if sets.find(i as u32) != sets.find(j as u32) {
            sets.union(i as u32, j as u32);
            count -= 1;
        }
    }
    let first = sets.find(0);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for e in 0..ends.len() {
        if sets.find(e as u32) == first {
            a.push(e);
        } else {
            b.push(e);
        }
    }
    (a, b)
}

/// The ends of a component without flat caps at both ends: its caps, its tendon tips away from
/// the caps, and with a single end, the border farthest from it.
pub(super) fn ends_on_the_surface(
    mesh: &TriMesh,
    faces: &Faces,
    list: &[u32],
    caps: &[Cap],
    options: &AutoOptions,
) -> (Vec<End>, Vec<usize>, Vec<usize>) {
    let graph = SurfaceGraph::of_faces(mesh, list);
    let mut ends: Vec<End> = caps
        .iter()
        .map(|cap| {
            let mut end = End::of_cap(faces, cap);
            end.distances = Some(graph.distances(&graph.nodes_of_faces(mesh, &cap.faces)));
            end
        })
        .collect();
    for tip in tips::find_tips(mesh, list, &graph, options) {
        // A tip on or beside a cap is the cap's rim: the cap is the end there.
        let near_cap = ends.iter().any(|cap| {
            let d = cap.distances.as_ref().expect("caps have distances");
            d[tip.node as usize] <= 0.5 * tip.persistence * max_finite(d)
        });
        let overlaps = ends
            .iter()
            .any(|e| tip.faces.iter().any(|t| e.faces.binary_search(t).is_ok()));
        if !near_cap && !overlaps {
            ends.push(End {
                kind: EndKind::Tendon,
                faces: tip.faces,
                position: tip.position,
                cross_section: tip.cross_section,
                persistence: Some(tip.persistence),
                length: Some(tip.length),
                distances: Some(tip.distances),
                found_by: None,
            });
        }
    }
    if let Some((c, border, how)) = fan_of(mesh, faces, list, &graph, &ends, options) {
        let tip = ends.swap_remove(c);
        let mut border = End::of_border(faces, border);
        border.found_by = Some(how);
        return (vec![tip, border], vec![0], vec![1]);
    }
    if ends.len() >= 2 {
        let (a, b) = split_ends(&graph, mesh, &ends);
        return (ends, a, b);
    }
    let Some(only) = ends.first() else {
        return (ends, Vec::new(), Vec::new());
    };
    match border_opposite(mesh, &graph, list, only, options) {
        Some(border) => {
            let mut border = End::of_border(faces, border);
            border.found_by = Some(BorderRule::Farthest);
            ends.push(border);
            (ends, vec![0], vec![1])
        }
        None => (ends, vec![0], Vec::new()),
    }
}

/// A fan among the ends: a narrow end and one connected border holding every other end. With
/// three ends or more, the border farthest from an end ([`border_opposite`]) must hold the
/// rest, or else the border that faces it ([`fan::border_facing`]) must pass within
/// [`AutoOptions::end_distance`] of the largest distance of every other end (they are its
/// corners, and join the origin), and it must be long ([`FAN_SPAN`]), else the narrow end and
/// the other are a fusiform muscle's two ends.
/// Narrow ends are tried first. Returns the end, the border and the rule.
fn fan_of(
    mesh: &TriMesh,
    faces: &Faces,
    list: &[u32],
    graph: &SurfaceGraph,
    ends: &[End],
    options: &AutoOptions,
) -> Option<(usize, Vec<u32>, BorderRule)> {
    if ends.len() < 2 {
        return None;
    }
    let holds_the_rest = |c: usize, border: &[u32]| {
        !ends[c]
            .faces
            .iter()
            .any(|t| border.binary_search(t).is_ok())
            && (0..ends.len()).filter(|&e| e != c).all(|e| {
                ends[e]
                    .faces
                    .iter()
                    .any(|t| border.binary_search(t).is_ok())
            })
    };
    if ends.len() >= 3 {
        let farthest = (0..ends.len()).find_map(|c| {
            let border = border_opposite(mesh, graph, list, &ends[c], options)?;
            (holds_the_rest(c, &border) && connected(faces, &border)).then_some((c, border))
        });
        if let Some((c, border)) = farthest {
            return Some((c, border, BorderRule::FarthestHoldsTheRest));
        }
    }
    let mut narrow_first: Vec<usize> = (0..ends.len()).collect();
    narrow_first.sort_by(|&a, &b| {
        ends[a]
            .cross_section
            .total_cmp(&ends[b].cross_section)
            .then(a.cmp(&b))
    });
    narrow_first.into_iter().find_map(|c| {
        let border = fan::border_facing(mesh, faces, list, graph, &ends[c])?;
        let far = max_finite(ends[c].distances.as_ref()?);
        let broad = fan::span(faces, &border) >= FAN_SPAN * far;
        let reach = options.end_distance * far;
        let nodes = graph.nodes_of_faces(mesh, &border);
        let beside = |e: usize| {
            ends[e].distances.as_ref().is_some_and(|d| {
                nodes
                    .iter()
                    .map(|&n| d[n as usize])
                    .fold(f64::INFINITY, f64::min)
                    <= reach
            })
        };
        let clear = !ends[c]
            .faces
            .iter()
            .any(|t| border.binary_search(t).is_ok());
        let holds = (0..ends.len()).filter(|&e| e != c).all(beside);
        if !(broad && clear && holds) {
            return None;
        }
        // The other ends are the border's corners and bumps: part of the origin.
        let mut origin = border;
        for e in (0..ends.len()).filter(|&e| e != c) {
            origin.extend_from_slice(&ends[e].faces);
        }
        origin.sort_unstable();
        origin.dedup();
        let overlaps = ends[c]
            .faces
            .iter()
            .any(|t| origin.binary_search(t).is_ok());
        (!overlaps).then_some((c, origin, BorderRule::Facing))
    })
}

/// A facing border is a fan's when it spans at least this fraction of the largest geodesic
/// distance from the narrow end (a sector of half-angle 15 degrees spans half its radius; the
/// rounded, downward-facing end of a fusiform muscle, such as the gastrocnemius' proximal one,
/// spans a quarter of its length).
const FAN_SPAN: f64 = 0.5;

/// The border farthest from an end: the faces (sorted) whose geodesic distance from it is
/// within [`AutoOptions::end_distance`] of the largest; `None` when there are none.
fn border_opposite(
    mesh: &TriMesh,
    graph: &SurfaceGraph,
    list: &[u32],
    end: &End,
    options: &AutoOptions,
) -> Option<Vec<u32>> {
    let d = end.distances.as_ref()?;
    let far = max_finite(d);
    let mut border: Vec<u32> = list
        .iter()
        .copied()
        .filter(|&t| face_distance(mesh, graph, d, t) >= (1.0 - options.end_distance) * far)
        .collect();
    border.sort_unstable();
    (!border.is_empty()).then_some(border)
}

/// The mean of a face's corners' graph distances `d` (per node of `graph`).
pub(super) fn face_distance(mesh: &TriMesh, graph: &SurfaceGraph, d: &[f64], t: u32) -> f64 {
    mesh.triangles[t as usize]
        .iter()
        .map(|&v| d[graph.node_of_vertex[v as usize] as usize])
        .sum::<f64>()
        / 3.0
}

/// True when the faces (sorted) form one edge-connected region.
pub(super) fn connected(faces: &Faces, set: &[u32]) -> bool {
    let Some(&first) = set.first() else {
        return false;
    };
    let mut seen = vec![false; set.len()];
    let index = |t: u32| set.binary_search(&t).ok();
    let mut stack = vec![first];
    seen[0] = true;
    let mut count = 1;
    while let Some(t) = stack.pop() {
        for &u in faces.neighbours(t as usize) {
            if let Some(i) = index(u) {
                if !seen[i] {
                    seen[i] = true;
                    count += 1;
                    stack.push(u);
                }
            }
        }
    }
    count == set.len()
}

fn max_finite(d: &[f64]) -> f64 {
    d.iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(0.0, f64::max)
}

/// Which of two sides is the origin, why, and whether the choice is uncertain. `a` is the side
/// at the lower end of `axis`.
pub(super) fn origin_rule(
    faces: &Faces,
    ends: &[End],
    a: &[usize],
    b: &[usize],
    options: &AutoOptions,
) -> (bool, String, bool) {
    let area = |side: &[usize]| side.iter().map(|&e| ends[e].area(faces)).sum::<f64>();
    let (area_a, area_b) = (area(a), area(b));
    let kinds = |side: &[usize]| {
        if side.iter().all(|&e| ends[e].kind == EndKind::Cap) {
            "caps"
        } else {
            "ends"
        }
    };
    let all_caps = |side: &[usize]| side.iter().all(|&e| ends[e].kind == EndKind::Cap);
    if all_caps(a)
        && all_caps(b)
        && flanking(faces, ends, a) != flanking(faces, ends, b)
        && a.len().min(b.len()) == 1
    {
        let a_is_origin = flanking(faces, ends, b);
        return (
            a_is_origin,
            "the single end between the two that flank the muscle from opposite sides is the \
             origin (a pennate muscle's central aponeurosis)"
                .to_string(),
            false,
        );
    }
    if a.len() != b.len() {
        let (more, fewer) = (a.len().max(b.len()), a.len().min(b.len()));
        return (
            a.len() > b.len(),
            format!(
                "the side with more {} is the origin ({more} against {fewer}: the heads of a \
                 muscle are proximal)",
                kinds(if a.len() > b.len() { a } else { b })
            ),
            false,
        );
    }
    let (big, small) = (area_a.max(area_b), area_a.min(area_b));
    let uncertain = big <= (1.0 + options.uncertain_margin) * small;
    if big - small <= 0.01 * big {
        (
            false,
            format!(
                "equal attachment areas ({area_b:.4} and {area_a:.4}): the origin is the end \
                 toward +axis"
            ),
            uncertain,
        )
    } else {
        (
            area_a > area_b,
            format!(
                "the origin is the end with the larger attachment area ({big:.4} vs {small:.4})"
            ),
            uncertain,
        )
    }
}
