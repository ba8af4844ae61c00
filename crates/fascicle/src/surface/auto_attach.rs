//! `auto` attachments: the two ends of a muscle, from its flat caps or its tendon tips.
//!
//! Per connected component (faces sharing an edge, matched by position so soups work):
//!
//! 1. the principal axis: the eigenvector of largest spread of the area-weighted covariance
//!    of the surface ([`crate::geom::symmetric_eigen`]), signed so that its largest component
//!    is positive;
//! 2. the flat caps: edge-connected regions grown across neighbours whose normals differ by
//!    less than [`AutoOptions::crease_degrees`] while staying within
//!    [`AutoOptions::flat_degrees`] of the seed's normal, kept when they are planar (every
//!    vertex within [`AutoOptions::planarity`] of the region's size from its plane), not tiny
//!    ([`AutoOptions::min_cap_area`] of the component, [`AutoOptions::min_cap_faces`] faces)
//!    and bounded by a crease (across [`AutoOptions::rim_fraction`] of their boundary edges the
//!    normal turns by [`AutoOptions::rim_degrees`] or more; the facets of a curved side do not).
//!    A cut or a scan cropped at a tendon leaves exactly such caps, whatever their normal (the
//!    L-bend's caps are at 45 degrees to its axis, the bipennate's aponeuroses parallel to it);
//! 3. with two caps or more, they are split into the two ends at the largest gap of their
//!    centroids along the first principal axis on which that gap is at least
//!    [`AutoOptions::split_gap`] of the extent (then that axis is the one reported; a fan as
//!    wide as long may need its second axis); the two heads of the biceps are one end;
//! 4. otherwise (a whole muscle as segmented, or one cut at one end only) the ends are its caps
//!    and its tendon tips ([`tips`]: maxima of the average geodesic distance, each attached
//!    over the tendon's end), split into two sides by single linkage on their geodesic
//!    distances, so that the heads of one end stay together; with a single end, the other side
//!    is the border farthest from it (a fan), and so it is when the border farthest from one end
//!    (within [`AutoOptions::end_distance`] of the largest distance) is one region that holds
//!    every other tip: those are the corners of a fan's rounded border, not heads (the heads'
//!    ends are apart, with a fork between them); and so it is when the border that faces a
//!    narrow end ([`fan`]: inward rays from it run back to that end) is one long region beside
//!    every other end, as on a fan curved like the deltoid, whose corners are nearer its
//!    insertion than its middle;
//! 5. the rules for which side is the origin, in order: a single end between two that flank
//!    the muscle from opposite sides is the origin (a bipennate muscle's central aponeurosis);
//!    **the side with more ends is the origin** (the heads of the biceps, triceps, quadriceps
//!    are proximal); with as many ends on both sides, the larger attachment area (a fan's wide
//!    origin), and when the areas agree within 1% (a cylinder), the end toward `+axis`; with
//!    a tendon tip and a border, the tip is the insertion. A choice between sides alike
//!    within [`AutoOptions::uncertain_margin`] is marked uncertain, and a warning names the
//!    `tip:N` specs that would swap it.
//!
//! O(n log n) for the adjacency and the caps, O(k n log n) for the tips (k samples).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::adjacency::edge_adjacency;
use super::principal_axes::principal_axes_of;
use super::TriMesh;
use crate::error::{Error, Result};
use crate::geom::{triangle, Aabb};
use crate::options::OptionName;

/// How `auto` finds the ends.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AutoOptions {
    /// A cap's normals stay within this many degrees of its first face's.
    pub flat_degrees: f64,
    /// Neighbouring faces join a cap when their normals differ by less than this.
    pub crease_degrees: f64,
    /// Caps smaller than this fraction of their component's area are ignored.
    pub min_cap_area: f64,
    /// A cap has at least this many faces: one or two are a facet of a coarse curved side
    /// (the narrow end of a spindle is an octagon), not a cut.
    pub min_cap_faces: usize,
    /// A cap's vertices lie within this fraction of its size (box diagonal) from its plane.
    pub planarity: f64,
    /// A cap's rim is a crease: across at least [`AutoOptions::rim_fraction`] of its boundary
    /// edges the normal turns by at least this many degrees (a cut or a cropped tendon turns by about 90; the facets of a
    /// curved side, such as the planar strips of a faceted cylinder, by much less).
    pub rim_degrees: f64,
    /// The fraction of a cap's boundary edges that must be creases (see `rim_degrees`): a
    /// region whose growth stopped at a gentle bend is a patch of a curved side, not a cap.
    pub rim_fraction: f64,
    /// Caps are split into the two ends at the largest gap of their centroids along the axis
    /// when that gap is at least this fraction of the extent; otherwise they are one end.
    pub split_gap: f64,
    /// With a single end (one tendon tip and no cap), the other side is the faces whose
    /// geodesic distance from it is within this fraction of the largest (a fan's border).
    pub end_distance: f64,
    /// Farthest-point samples for the average geodesic distance ([`tips`]).
    pub tip_samples: usize,
    /// A tip's persistence is at least this fraction of the average geodesic distance's range.
    pub tip_persistence: f64,
    /// A tendon tip's attachment ends where the cross-section's perimeter reaches this fraction
    /// of the belly's.
    pub tendon_fraction: f64,
    /// Two sides alike in number of ends and within this fraction in area make an uncertain
    /// choice: a warning names the specs that swap it.
    pub uncertain_margin: f64,
}

impl Default for AutoOptions {
    fn default() -> Self {
        AutoOptions {
            flat_degrees: 5.0,
            crease_degrees: 2.0,
            min_cap_area: 0.002,
            min_cap_faces: 3,
            planarity: 0.01,
            rim_degrees: 30.0,
            rim_fraction: 0.9,
            split_gap: 0.2,
            end_distance: 0.1,
            tip_samples: 16,
            tip_persistence: 0.1,
            tendon_fraction: 0.15,
            uncertain_margin: 0.25,
        }
    }
}

/// One chosen attachment of one component.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AutoRegion {
    /// Faces selected.
    pub faces: usize,
    /// Their area.
    pub area: f64,
    /// Their area-weighted centroid.
    pub centroid: [f64; 3],
    /// Their area-weighted mean unit normal.
    pub normal: [f64; 3],
    /// Flat caps in the region (0 when found by distance from the end).
    pub caps: usize,
}

/// How the ends of a component were found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AutoMethod {
    /// Both ends are flat caps.
    FlatCaps,
    /// The ends are tendon tips (and caps where some are cut), split into two sides.
    Tips,
    /// One tendon tip or cap, and the border farthest from it.
    TipAndBorder,
}

/// What `auto` chose on one component: what `inspect` shows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AutoChoice {
    /// Component number (in order of first face).
    pub component: usize,
    /// Faces of the component.
    pub component_faces: usize,
    /// The principal axis (unit).
    pub axis: [f64; 3],
    /// How the ends were found.
    pub method: AutoMethod,
    /// The origin (potential 1).
    pub origin: AutoRegion,
    /// The insertion (potential 0).
    pub insertion: AutoRegion,
    /// Which rule made which end the origin.
    pub rule: String,
    /// Every end found (caps, tendon tips, border), numbered for `tip:N`.
    pub tips: Vec<TipReport>,
    /// The two sides were alike within [`AutoOptions::uncertain_margin`]: a warning says how
    /// to swap them.
    pub uncertain: bool,
}

/// The faces `auto` selects, per side, and the choice per component.
#[derive(Debug, Clone, PartialEq)]
pub struct AutoSelection {
    /// Per face: selected as origin.
    pub origin: Vec<bool>,
    /// Per face: selected as insertion.
    pub insertion: Vec<bool>,
    /// Per face: its component.
    pub component: Vec<u32>,
    /// One choice per component.
    pub choices: Vec<AutoChoice>,
    /// The faces of every end, in the order of their numbers (`tip:N` is `ends[N - 1]`).
    pub ends: Vec<Vec<u32>>,
    /// Uncertain choices, with the specs that would swap them.
    pub warnings: Vec<String>,
}

impl AutoSelection {
    /// Swaps origin and insertion on component `c`.
    pub fn swap_component(&mut self, c: usize) {
        for (t, &k) in self.component.iter().enumerate() {
            if k as usize == c {
                std::mem::swap(&mut self.origin[t], &mut self.insertion[t]);
            }
        }
        if let Some(choice) = self.choices.get_mut(c) {
            std::mem::swap(&mut choice.origin, &mut choice.insertion);
            for tip in &mut choice.tips {
                tip.role = if tip.role == "origin" {
                    "insertion".into()
                } else {
                    "origin".into()
                };
            }
            choice.rule = format!(
                "swapped to stay clear of the other side's spec ({})",
                choice.rule
            );
        }
    }
}

/// Per-face geometry.
struct Faces {
    normals: Vec<DVec3>,
    centroids: Vec<DVec3>,
    areas: Vec<f64>,
    adjacency: Vec<u32>,
    offsets: Vec<usize>,
}

impl Faces {
    fn new(mesh: &TriMesh) -> Self {
        let (adjacency, offsets) = edge_adjacency(mesh);
        let mut normals = Vec::with_capacity(mesh.len());
        let mut centroids = Vec::with_capacity(mesh.len());
        let mut areas = Vec::with_capacity(mesh.len());
        for t in 0..mesh.len() {
            let [a, b, c] = mesh.corners(t);
            normals.push(triangle::unit_normal(a, b, c));
            centroids.push((a + b + c) / 3.0);
            areas.push(triangle::area(a, b, c));
        }
        Faces {
            normals,
            centroids,
            areas,
            adjacency,
            offsets,
        }
    }

    fn neighbours(&self, t: usize) -> &[u32] {
        &self.adjacency[self.offsets[t]..self.offsets[t + 1]]
    }
}

/// Components of faces sharing an edge (by position): per face its component, and the count.
/// O(n) after the adjacency.
pub fn face_components(mesh: &TriMesh) -> (Vec<u32>, usize) {
    let (adjacency, offsets) = edge_adjacency(mesh);
    components_of(mesh.len(), &adjacency, &offsets)
}

fn components_of(n: usize, adjacency: &[u32], offsets: &[usize]) -> (Vec<u32>, usize) {
    let mut component = vec![u32::MAX; n];
    let mut count = 0u32;
    let mut stack = Vec::new();
    for seed in 0..n {
        if component[seed] != u32::MAX {
            continue;
        }
        component[seed] = count;
        stack.push(seed as u32);
        while let Some(t) = stack.pop() {
            for &u in &adjacency[offsets[t as usize]..offsets[t as usize + 1]] {
                if component[u as usize] == u32::MAX {
                    component[u as usize] = count;
                    stack.push(u);
                }
            }
        }
        count += 1;
    }
    (component, count as usize)
}

/// A flat cap.
struct Cap {
    faces: Vec<u32>,
    centroid: DVec3,
}

/// Chooses the origin and insertion of every component (see the module doc). Fails with
/// [`Error::Input`] when a component has no distinct ends.
pub fn auto_attachments(mesh: &TriMesh, options: &AutoOptions) -> Result<AutoSelection> {
    if mesh.is_empty() {
        return Err(Error::input("the surface has no triangles to attach to"));
    }
    let faces = Faces::new(mesh);
    let (component, count) = components_of(mesh.len(), &faces.adjacency, &faces.offsets);
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); count];
    for (t, &c) in component.iter().enumerate() {
        members[c as usize].push(t as u32);
    }
    let caps = flat_caps(mesh, &faces, &component, count, options);
    let mut selection = AutoSelection {
        origin: vec![false; mesh.len()],
        insertion: vec![false; mesh.len()],
        component,
        choices: Vec::with_capacity(count),
        ends: Vec::new(),
        warnings: Vec::new(),
    };
    for (c, list) in members.iter().enumerate() {
        let choice = choose_component(mesh, &faces, c, list, &caps[c], options, &mut selection)?;
        selection.choices.push(choice);
    }
    Ok(selection)
}

/// The flat caps of every component, in order of their first face.
fn flat_caps(
    mesh: &TriMesh,
    faces: &Faces,
    component: &[u32],
    count: usize,
    options: &AutoOptions,
) -> Vec<Vec<Cap>> {
    let mut component_area = vec![0.0; count];
    for (t, &c) in component.iter().enumerate() {
        component_area[c as usize] += faces.areas[t];
    }
    let cos_crease = options.crease_degrees.to_radians().cos();
    let cos_flat = options.flat_degrees.to_radians().cos();
    let cos_rim = options.rim_degrees.to_radians().cos();
    // Per face, the seed of the region it joined (u32::MAX: none yet).
    let mut owner = vec![u32::MAX; mesh.len()];
    let mut caps: Vec<Vec<Cap>> = (0..count).map(|_| Vec::new()).collect();
    let mut stack = Vec::new();
    for seed in 0..mesh.len() {
        if owner[seed] != u32::MAX || faces.normals[seed] == DVec3::ZERO {
            continue;
        }
        let id = seed as u32;
        let n0 = faces.normals[seed];
        let mut region = vec![id];
        owner[seed] = id;
        stack.push(id);
        while let Some(t) = stack.pop() {
            let nt = faces.normals[t as usize];
            for &u in faces.neighbours(t as usize) {
                let nu = faces.normals[u as usize];
                if owner[u as usize] == u32::MAX
                    && nu.dot(nt) >= cos_crease
                    && nu.dot(n0) >= cos_flat
                {
                    owner[u as usize] = id;
                    region.push(u);
                    stack.push(u);
                }
            }
        }
        let c = component[seed] as usize;
        let area: f64 = region.iter().map(|&t| faces.areas[t as usize]).sum();
        if area < options.min_cap_area * component_area[c]
            || area <= 0.0
            || region.len() < options.min_cap_faces
        {
            continue;
        }
        if !rim_is_a_crease(faces, &region, &owner, id, cos_rim, options.rim_fraction) {
            continue;
        }
        let (centroid, normal) = weighted_centroid_normal(faces, &region);
        let points = region
            .iter()
            .flat_map(|&t| mesh.triangles[t as usize])
            .map(|v| mesh.vertices[v as usize]);
        let bbox = points.clone().fold(Aabb::empty(), Aabb::include_point);
        let worst = points
            .map(|p| (p - centroid).dot(normal).abs())
            .fold(0.0, f64::max);
        if worst <= options.planarity * bbox.diagonal() {
            region.sort_unstable();
            caps[c].push(Cap {
                faces: region,
                centroid,
            });
        }
    }
    caps
}

/// True when across at least `fraction` of the edges leaving `region` (faces owned by `id`) the
/// normal turns by more than the rim angle (`cos_rim` its cosine). A closed region without
/// boundary (a whole flat-sided component) counts as a crease.
fn rim_is_a_crease(
    faces: &Faces,
    region: &[u32],
    owner: &[u32],
    id: u32,
    cos_rim: f64,
    fraction: f64,
) -> bool {
    let (mut rim, mut sharp) = (0usize, 0usize);
    for &t in region {
        let nt = faces.normals[t as usize];
        for &u in faces.neighbours(t as usize) {
            if owner[u as usize] != id {
                rim += 1;
                sharp += usize::from(faces.normals[u as usize].dot(nt) <= cos_rim);
            }
        }
    }
    sharp as f64 >= fraction * rim as f64
}

fn weighted_centroid_normal(faces: &Faces, list: &[u32]) -> (DVec3, DVec3) {
    let mut area = 0.0;
    let mut centroid = DVec3::ZERO;
    let mut normal = DVec3::ZERO;
    for &t in list {
        let a = faces.areas[t as usize];
        area += a;
        centroid += a * faces.centroids[t as usize];
        normal += a * faces.normals[t as usize];
    }
    (
        centroid / area.max(f64::MIN_POSITIVE),
        normal.normalize_or_zero(),
    )
}

fn region_report(faces: &Faces, list: &[u32], caps: usize) -> AutoRegion {
    let (centroid, normal) = weighted_centroid_normal(faces, list);
    AutoRegion {
        faces: list.len(),
        area: list.iter().map(|&t| faces.areas[t as usize]).sum(),
        centroid: centroid.to_array(),
        normal: normal.to_array(),
        caps,
    }
}

/// The principal axes of some faces (largest spread first), each signed so that its largest
/// component is positive (the first of equal ones).
fn signed_principal_axes(mesh: &TriMesh, list: &[u32]) -> [DVec3; 3] {
    let origin = list
        .iter()
        .map(|&t| mesh.vertices[mesh.triangles[t as usize][0] as usize])
        .fold(Aabb::empty(), Aabb::include_point)
        .center();
    let axes = principal_axes_of(mesh, origin, list.len(), |i| list[i] as usize)
        .map_or([DVec3::X, DVec3::Y, DVec3::Z], |a| a.directions());
    axes.map(|a| {
        let big = a.abs().max_element();
        let k = (0..3).find(|&i| a[i].abs() >= big - 1e-12).unwrap_or(0);
        if a[k] < 0.0 {
            -a
        } else {
            a
        }
    })
}

/// The smallest and largest coordinate of the faces' vertices along `axis`.
fn range_along(mesh: &TriMesh, list: &[u32], axis: DVec3) -> (f64, f64) {
    list.iter()
        .flat_map(|&t| mesh.triangles[t as usize])
        .map(|v| mesh.vertices[v as usize].dot(axis))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        })
}

/// The axis the ends lie along and the caps at its lower and upper end.
struct Split {
    axis: DVec3,
    low: Vec<usize>,
    high: Vec<usize>,
}

/// Splits the caps into the two ends: along the first principal axis (then the second, the
/// third) on which the largest gap between consecutive cap centroids is at least
/// [`AutoOptions::split_gap`] of the extent. A fan as wide as it is long may have its width as
/// first axis, on which its two caps coincide; its second axis separates them. When no axis
/// separates the caps (one cap, or all at one end such as two heads of an uncut muscle) they are
/// the end of the first axis nearer to them, and the other end is found by distance.
fn split_caps(mesh: &TriMesh, list: &[u32], caps: &[Cap], options: &AutoOptions) -> Split {
    let axes = signed_principal_axes(mesh, list);
    if caps.len() >= 2 {
        for axis in axes {
            let (lo, hi) = range_along(mesh, list, axis);
            let along = |i: usize| caps[i].centroid.dot(axis);
            let mut order: Vec<usize> = (0..caps.len()).collect();
            order.sort_by(|&i, &j| along(i).total_cmp(&along(j)).then(i.cmp(&j)));
            let (split, gap) = (1..order.len())
                .map(|k| (k, along(order[k]) - along(order[k - 1])))
                .fold(
                    (1, f64::NEG_INFINITY),
                    |best, x| if x.1 > best.1 { x } else { best },
                );
            if gap >= options.split_gap * (hi - lo) && gap > 0.0 {
                return Split {
                    axis,
                    low: order[..split].to_vec(),
                    high: order[split..].to_vec(),
                };
            }
        }
    }
    let axis = axes[0];
    let all: Vec<usize> = (0..caps.len()).collect();
    if all.is_empty() {
        return Split {
            axis,
            low: all.clone(),
            high: all,
        };
    }
    let (lo, hi) = range_along(mesh, list, axis);
    let mean = all.iter().map(|&i| caps[i].centroid.dot(axis)).sum::<f64>() / all.len() as f64;
    if mean - lo < hi - mean {
        Split {
            axis,
            low: all,
            high: Vec::new(),
        }
    } else {
        Split {
            axis,
            low: Vec::new(),
            high: all,
        }
    }
}

/// The ends of one component, split into the side toward -axis (`low`) and the other
/// (`high`): its flat caps when they fall on both sides, else the tips and borders found on
/// its surface.
fn component_ends(
    mesh: &TriMesh,
    faces: &Faces,
    list: &[u32],
    caps: &[Cap],
    options: &AutoOptions,
) -> ComponentEnds {
    let split = split_caps(mesh, list, caps, options);
    let (ends, low, high, axis, method) = if !split.low.is_empty() && !split.high.is_empty() {
        let ends: Vec<End> = caps.iter().map(|cap| End::of_cap(faces, cap)).collect();
        (
            ends,
            split.low,
            split.high,
            split.axis,
            AutoMethod::FlatCaps,
        )
    } else {
        let axis = split.axis;
        let (ends, a, b) = ends_on_the_surface(mesh, faces, list, caps, options);
        let method = if ends.iter().any(|e| e.kind == EndKind::Border) {
            AutoMethod::TipAndBorder
        } else {
            AutoMethod::Tips
        };
        // The side toward -axis first.
        if !a.is_empty()
            && !b.is_empty()
            && side_position(faces, &ends, &a, axis) > side_position(faces, &ends, &b, axis)
        {
            (ends, b, a, axis, method)
        } else {
            (ends, a, b, axis, method)
        }
    };
    ComponentEnds {
        ends,
        low,
        high,
        axis,
        method,
    }
}

/// What [`component_ends`] finds.
struct ComponentEnds {
    ends: Vec<End>,
    low: Vec<usize>,
    high: Vec<usize>,
    axis: DVec3,
    method: AutoMethod,
}

/// A component's name in messages: its number, size and centre.
fn describe_component(mesh: &TriMesh, c: usize, list: &[u32]) -> String {
    let b = list
        .iter()
        .flat_map(|&t| mesh.triangles[t as usize])
        .map(|v| mesh.vertices[v as usize])
        .fold(Aabb::empty(), Aabb::include_point)
        .center();
    format!(
        "component {c} ({} faces around ({:.3}, {:.3}, {:.3}))",
        list.len(),
        b.x,
        b.y,
        b.z
    )
}

/// Records the ends of both sides in `selection` (in order: the origin's, then the
/// insertion's) and reports each.
fn record_ends(
    faces: &Faces,
    ends: &[End],
    origin_ends: &[usize],
    insertion_ends: &[usize],
    selection: &mut AutoSelection,
) -> Vec<TipReport> {
    let mut tips = Vec::new();
    for (role, side) in [("origin", origin_ends), ("insertion", insertion_ends)] {
        for &e in side.iter() {
            let end = &ends[e];
            selection.ends.push(end.faces.clone());
            tips.push(TipReport {
                number: selection.ends.len(),
                kind: end.kind,
                position: end.position.to_array(),
                cross_section: end.cross_section,
                faces: end.faces.len(),
                area: end.area(faces),
                persistence: end.persistence,
                length: end.length,
                role: role.to_string(),
            });
        }
    }
    tips
}

/// Finds the two ends of one component and records them in `selection`.
fn choose_component(
    mesh: &TriMesh,
    faces: &Faces,
    c: usize,
    list: &[u32],
    caps: &[Cap],
    options: &AutoOptions,
    selection: &mut AutoSelection,
) -> Result<AutoChoice> {
    let ComponentEnds {
        ends,
        low,
        high,
        axis,
        method,
    } = component_ends(mesh, faces, list, caps, options);
    let describe = || describe_component(mesh, c, list);
    if low.is_empty() || high.is_empty() {
        return Err(Error::input(format!(
            "auto attachment: {} has no two distinct ends (no flat caps, and at most one tip \
             where it tapers); give {} and {} specs",
            describe(),
            OptionName::Origin,
            OptionName::Insertion
        )));
    }
    let (low_is_origin, rule, uncertain) = if method == AutoMethod::TipAndBorder {
        let tip_is_low = ends[low[0]].kind != EndKind::Border;
        let border = if tip_is_low {
            &ends[high[0]]
        } else {
            &ends[low[0]]
        };
        let rule = border.found_by.unwrap_or(ends::BorderRule::Farthest);
        (!tip_is_low, rule.words().to_string(), false)
    } else {
        origin_rule(faces, &ends, &low, &high, options)
    };
    let (origin_ends, insertion_ends) = if low_is_origin {
        (&low, &high)
    } else {
        (&high, &low)
    };
    let collect = |side: &[usize]| -> Vec<u32> {
        let mut f: Vec<u32> = side
            .iter()
            .flat_map(|&e| ends[e].faces.iter().copied())
            .collect();
        f.sort_unstable();
        f.dedup();
        f
    };
    let (origin, insertion) = (collect(origin_ends), collect(insertion_ends));
    if origin.iter().any(|t| insertion.binary_search(t).is_ok()) {
        return Err(Error::input(format!(
            "auto attachment: the two ends of {} overlap (it is too short); give {} and {} specs",
            describe(),
            OptionName::Origin,
            OptionName::Insertion
        )));
    }
    for &t in &origin {
        selection.origin[t as usize] = true;
    }
    for &t in &insertion {
        selection.insertion[t as usize] = true;
    }
    let count_caps = |side: &[usize]| {
        side.iter()
            .filter(|&&e| ends[e].kind == EndKind::Cap)
            .count()
    };
    let tips = record_ends(faces, &ends, origin_ends, insertion_ends, selection);
    let choice = AutoChoice {
        component: c,
        component_faces: list.len(),
        axis: axis.to_array(),
        method,
        origin: region_report(faces, &origin, count_caps(origin_ends)),
        insertion: region_report(faces, &insertion, count_caps(insertion_ends)),
        rule: format!(
            "{rule}; change with {}/{}",
            OptionName::Origin,
            OptionName::Insertion
        ),
        tips,
        uncertain,
    };
    if uncertain {
        selection
            .warnings
            .push(uncertain_warning(&choice, &describe()));
    }
    Ok(choice)
}

/// The warning for a choice within the margin: the specs that would swap it.
fn uncertain_warning(choice: &AutoChoice, component: &str) -> String {
    let specs = |role: &str, option: OptionName| -> String {
        choice
            .tips
            .iter()
            .filter(|t| t.role != role)
            .map(|t| format!("{option} tip:{}", t.number))
            .collect::<Vec<_>>()
            .join(" ")
    };
    format!(
        "auto attachment on {component} is uncertain: the origin ({:.4}) and the insertion \
         ({:.4}) are alike in area and number of ends; to swap them give {} {}",
        choice.origin.area,
        choice.insertion.area,
        specs("origin", OptionName::Origin),
        specs("insertion", OptionName::Insertion)
    )
}

mod ends;
mod fan;
pub mod tips;

use ends::{ends_on_the_surface, origin_rule, side_position, End};
pub use ends::{EndKind, TipReport};

#[cfg(test)]
mod tests;
