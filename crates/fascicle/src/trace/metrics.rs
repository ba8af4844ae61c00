//! Fascicle metrics: counts, length, curvature, pennation, physiological cross-section and
//! coverage of the volume, computed from the fascicles, the field's mesh and its attachments.
//!
//! Definitions (all over the *complete* fascicles, those that reached the insertion, unless
//! said otherwise; lengths in mm, angles in degrees):
//! - `length_mm`: polyline length; `sd` is the sample standard deviation (n - 1).
//! - `muscle_length_mm`: the length of the part in the belly, when the tets were classified
//!   into belly and tendon ([`super::tendon`]): the part whose potential lies in the belly's
//!   range. `length_mm` stays the whole line, tendons included.
//! - `curvature_per_mm`: the discrete curvature at an interior vertex is its turning angle
//!   over half the summed lengths of its two segments; `mean` is the mean over fascicles of
//!   their total turning over their length, `max` the largest vertex value.
//! - `pennation_deg`: the angle between a fascicle's chord (first to last point) and the line
//!   of action, the unit vector from the origin's area centroid to the insertion's.
//! - `attachment_pennation_deg`: as DTI studies measure it, 90 minus the angle between the
//!   fascicle's end direction (over the last `end_window_mm`) and the mean outward
//!   normal of the insertion faces within `attachment_radius_mm` of its end point (the nearest
//!   face when none is that close); the same at the origin with the first `end_window_mm`.
//!   The end direction is the derivative of the quadratic through the end vertex and the
//!   vertices about half the window and the window away (second order, so curved fascicles
//!   are measured at their end, not along a lagging chord). It
//!   is the angle between the fascicle and the attachment surface: 90 for a fascicle that
//!   meets it head on (a fusiform muscle's cap), small for a pennate muscle's aponeurosis.
//! - `pcsa_mm2`: volume x cos(mean pennation) / mean fascicle length; with a belly, the
//!   belly's volume over the mean muscle length.
//! - `coverage_mm`: distances from `coverage_samples` points stratified through the volume by
//!   tet volume to the nearest complete fascicle polyline: mean, 95th percentile (nearest
//!   rank) and maximum. Lower is better covered; it falls as seeds are added.
//!
//! Cost: O(points) for the per-line measures. Coverage measures an even subset of at most
//! 2000 fascicles exactly (a BVH over their segments), then streams the segments of the
//! others through a BVH over the sample points, pruned by the distances found so far:
//! O(segments log samples). Every reduction is exact or runs in a fixed order: the same
//! metrics for any thread count.

use std::sync::atomic::{AtomicU64, Ordering};

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::attachment::AttachmentFaces;
use super::locate::mean_edge_length;
use super::seeding::volume_samples;
use super::{Fascicle, Fascicles, Termination, TerminationCounts};
use crate::error::{Error, Result};
use crate::field::Field;
use crate::geom::Label;
use crate::geom::{Aabb, Bvh};
use crate::options::OptionName;
use crate::volume::TetMesh;

/// Options of [`fascicle_metrics`]; `None` lengths default to multiples of the mesh's mean
/// edge `h`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsOptions {
    /// Number of interior points for the coverage distances.
    pub coverage_samples: usize,
    /// Arc length over which a fascicle's end direction is taken, mm (default `2 h`).
    pub end_window_mm: Option<f64>,
    /// Radius around a fascicle's end within which attachment normals are averaged, mm
    /// (default `h`).
    pub attachment_radius_mm: Option<f64>,
    /// Seed of the coverage sample points.
    pub random_seed: u64,
}

impl MetricsOptions {
    /// Checks the option values: the end window and the attachment radius, when given, are
    /// positive finite lengths.
    pub fn validate(&self) -> Result<()> {
        for (option, value) in [
            (OptionName::EndWindow, self.end_window_mm),
            (OptionName::AttachmentRadius, self.attachment_radius_mm),
        ] {
            if let Some(x) = value {
                if !(x.is_finite() && x > 0.0) {
                    let problem = format!("must be a positive length in mm, not {x}");
                    return Err(Error::option(option, problem));
                }
            }
        }
        Ok(())
    }
}

impl Default for MetricsOptions {
    fn default() -> Self {
        MetricsOptions {
            coverage_samples: 4096,
            end_window_mm: None,
            attachment_radius_mm: None,
            random_seed: 0,
        }
    }
}

/// Mean, sample standard deviation, minimum and maximum of some values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Summary {
    pub mean: f64,
    pub sd: f64,
    pub min: f64,
    pub max: f64,
}

impl Summary {
    /// The summary of `values` in their order; `None` when empty.
    pub fn of(values: &[f64]) -> Option<Summary> {
        if values.is_empty() {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let ss: f64 = values.iter().map(|v| (v - mean) * (v - mean)).sum();
        let sd = if values.len() > 1 {
            (ss / (n - 1.0)).sqrt()
        } else {
            0.0
        };
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some(Summary { mean, sd, min, max })
    }
}

/// Mean and largest discrete curvature, 1/mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Curvature {
    pub mean: f64,
    pub max: f64,
}

/// Attachment pennation at both ends.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AttachmentPennation {
    pub insertion: Option<Summary>,
    pub origin: Option<Summary>,
}

/// Distances from interior points to the nearest fascicle, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Coverage {
    pub samples: usize,
    pub mean: f64,
    pub p95: f64,
    pub max: f64,
}

/// The metrics of a set of fascicles (see the module documentation for definitions).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FascicleMetrics {
    /// Number of fascicles (seeds).
    pub seeded: usize,
    pub reached_insertion: usize,
    pub terminations: TerminationCounts,
    pub length_mm: Option<Summary>,
    /// The length inside the belly (absent when the tets were not classified).
    pub muscle_length_mm: Option<Summary>,
    pub curvature_per_mm: Option<Curvature>,
    pub pennation_deg: Option<Summary>,
    pub attachment_pennation_deg: AttachmentPennation,
    /// Unit vector from the origin centroid to the insertion centroid.
    pub line_of_action: [f64; 3],
    pub origin_centroid: [f64; 3],
    pub insertion_centroid: [f64; 3],
    pub volume_mm3: f64,
    pub pcsa_mm2: Option<f64>,
    pub coverage_mm: Option<Coverage>,
}

/// The index of the vertex whose arc length is nearest `s`, among `range`.
fn vertex_near(arc: &[f64], s: f64, range: std::ops::Range<usize>) -> usize {
    range
        .min_by(|&i, &j| (arc[i] - s).abs().total_cmp(&(arc[j] - s).abs()))
        .unwrap_or(0)
}

/// The unit tangent of a line at its last point (`at_end`) or its first, pointing along the
/// line: the derivative of the quadratic through the end vertex and the vertices nearest
/// `window / 2` and `window` of arc length away (second order, one-sided); the chord when
/// the line has two points.
fn end_tangent(line: &Fascicle, window: f64, at_end: bool) -> DVec3 {
    let n = line.points.len();
    let arc = &line.arc_length;
    if n < 3 {
        return (line.points[n - 1] - line.points[0]).normalize_or_zero();
    }
    // Distances from the end, increasing, with their vertices.
    let (i2, i1, i0) = if at_end {
        let len = arc[n - 1];
        let i1 = vertex_near(arc, len - 0.5 * window, 1..n - 1);
        let i0 = vertex_near(arc, len - window, 0..i1);
        (n - 1, i1, i0)
    } else {
        let i1 = vertex_near(arc, 0.5 * window, 1..n - 1);
        let i0 = vertex_near(arc, window, i1 + 1..n);
        (0, i1, i0)
    };
    let (s0, s1, s2) = (arc[i0], arc[i1], arc[i2]);
    let (p0, p1, p2) = (line.points[i0], line.points[i1], line.points[i2]);
    // Derivative at s2 of the quadratic through (s0, p0), (s1, p1), (s2, p2).
    let d = p0 * ((s2 - s1) / ((s0 - s1) * (s0 - s2)))
        + p1 * ((s2 - s0) / ((s1 - s0) * (s1 - s2)))
        + p2 * ((2.0 * s2 - s0 - s1) / ((s2 - s0) * (s2 - s1)));
    if d.is_finite() {
        d.normalize_or_zero()
    } else {
        (line.points[n - 1] - line.points[0]).normalize_or_zero()
    }
}

fn angle_deg(a: DVec3, b: DVec3) -> f64 {
    a.dot(b).clamp(-1.0, 1.0).acos().to_degrees()
}

/// Total turning over interior length, and the largest vertex curvature, of a polyline
/// (zero-length segments skipped).
fn curvature(points: &[DVec3]) -> Option<(f64, f64)> {
    let mut turning = 0.0;
    let mut weight = 0.0;
    let mut max = 0.0f64;
    let mut previous: Option<(DVec3, f64)> = None;
    for w in points.windows(2) {
        let l1 = w[0].distance(w[1]);
        if l1 <= 0.0 {
            continue;
        }
        let d1 = (w[1] - w[0]) / l1;
        if let Some((d0, l0)) = previous {
            let theta = d0.dot(d1).clamp(-1.0, 1.0).acos();
            let half = 0.5 * (l0 + l1);
            turning += theta;
            weight += half;
            max = max.max(theta / half);
        }
        previous = Some((d1, l1));
    }
    (weight > 0.0).then(|| (turning / weight, max))
}

/// Attachment pennation (degrees) of a direction `t` against a normal `n`.
fn attachment_angle(t: DVec3, n: DVec3) -> f64 {
    90.0 - angle_deg(t, n).min(angle_deg(t, -n))
}

/// Segments per BVH primitive of the direct coverage query: short runs keep the boxes of
/// curved lines tight.
const COVERAGE_RUN: usize = 2;

/// Segments per descent of the sample tree when refining.
const REFINE_RUN: usize = 8;

/// At most this many lines are measured directly; the rest refine the bounds they give.
const COVERAGE_DIRECT_LINES: usize = 2000;

/// Squared distances from `samples` to the nearest polyline of `lines`, over a BVH of runs
/// of [`COVERAGE_RUN`] consecutive segments. O((segments + samples) log segments).
fn nearest_squared(lines: &[&Fascicle], samples: &[DVec3]) -> Vec<f64> {
    let mut runs: Vec<(u32, u32, u32)> = Vec::new();
    for (li, l) in lines.iter().enumerate() {
        let n = l.points.len();
        let mut start = 0;
        while start + 1 < n || (n == 1 && start == 0) {
            let end = (start + COVERAGE_RUN).min(n - 1);
            runs.push((li as u32, start as u32, end as u32));
            if end == start {
                break;
            }
            start = end;
        }
    }
    let boxes: Vec<Aabb> = runs
        .iter()
        .map(|&(l, a, b)| Aabb::from_points(&lines[l as usize].points[a as usize..=b as usize]))
        .collect();
    let bvh = Bvh::build(&boxes);
    samples
        .par_iter()
        .map(|&p| {
            bvh.nearest(p, f64::INFINITY, |r| {
                let (l, a, b) = runs[r as usize];
                let pts = &lines[l as usize].points[a as usize..=b as usize];
                if pts.len() == 1 {
                    return pts[0].distance_squared(p);
                }
                pts.windows(2)
                    .map(|w| segment_distance_squared(p, w[0], w[1]))
                    .fold(f64::INFINITY, f64::min)
            })
            .map_or(f64::INFINITY, |(_, d)| d)
        })
        .collect()
}

/// Squared distance between two boxes (0 when they overlap).
fn box_distance_squared(a: &Aabb, b: &Aabb) -> f64 {
    let gap = (a.min - b.max).max(b.min - a.max).max(DVec3::ZERO);
    gap.length_squared()
}

/// Lowers the squared distances `best` of `samples` with every segment of `lines`: each
/// segment descends a BVH over the samples, pruned where a node's box is farther than the
/// largest bound below it. The bounds only fall (an exact atomic minimum), so the result is
/// the true minimum whatever the order of the segments. O(segments x log samples) when the
/// bounds are tight.
fn refine_nearest(lines: &[&Fascicle], samples: &[DVec3], best: &mut [f64]) {
    let boxes: Vec<Aabb> = samples.iter().map(|&p| Aabb { min: p, max: p }).collect();
    let tree = Bvh::build(&boxes);
    // The largest bound in each subtree; children follow their parent in `nodes`.
    let mut node_max = vec![0.0f64; tree.nodes.len()];
    for n in (0..tree.nodes.len()).rev() {
        let node = &tree.nodes[n];
        node_max[n] = if node.is_leaf() {
            tree.leaf_primitives(node)
                .iter()
                .map(|&i| best[i as usize])
                .fold(0.0, f64::max)
        } else {
            node_max[n + 1].max(node_max[node.index as usize])
        };
    }
    let bounds: Vec<AtomicU64> = best.iter().map(|d| AtomicU64::new(d.to_bits())).collect();
    let bound = |i: u32| f64::from_bits(bounds[i as usize].load(Ordering::Relaxed));
    lines.par_iter().for_each(|l| {
        let mut stack: Vec<u32> = Vec::with_capacity(64);
        // Runs of segments share one descent; their segments are measured in the leaves.
        for run in l.points.windows(2).collect::<Vec<_>>().chunks(REFINE_RUN) {
            let run_box = run
                .iter()
                .fold(Aabb::empty(), |b, w| b.union(Aabb::from_points(*w)));
            stack.push(0);
            while let Some(n) = stack.pop() {
                let node = &tree.nodes[n as usize];
                if box_distance_squared(&node.bbox, &run_box) >= node_max[n as usize] {
                    continue;
                }
                if !node.is_leaf() {
                    stack.push(node.index);
                    stack.push(n + 1);
                    continue;
                }
                for &i in tree.leaf_primitives(node) {
                    let p = samples[i as usize];
                    if run_box.distance_squared(p) >= bound(i) {
                        continue;
                    }
                    let d = run
                        .iter()
                        .map(|w| segment_distance_squared(p, w[0], w[1]))
                        .fold(f64::INFINITY, f64::min);
                    // Non-negative floats order like their bits.
                    bounds[i as usize].fetch_min(d.to_bits(), Ordering::Relaxed);
                }
            }
        }
    });
    for (b, a) in best.iter_mut().zip(&bounds) {
        *b = f64::from_bits(a.load(Ordering::Relaxed));
    }
}

/// Lowers the squared distances `best` of `samples` to the nearest polyline of `lines`: while
/// some are unbounded, exact distances to an even subset of at most [`COVERAGE_DIRECT_LINES`]
/// lines first, then lowered by the segments of the others. Exact minima, so any split of the
/// lines gives the same result.
fn lower_nearest(lines: &[&Fascicle], samples: &[DVec3], best: &mut [f64]) {
    if lines.iter().all(|l| l.points.is_empty()) || samples.is_empty() {
        return;
    }
    if best.iter().all(|d| d.is_finite()) {
        // Bounds from earlier lines: refining is enough (and cheapest).
        refine_nearest(lines, samples, best);
        return;
    }
    let stride = lines.len().div_ceil(COVERAGE_DIRECT_LINES).max(1);
    let direct: Vec<&Fascicle> = lines.iter().step_by(stride).copied().collect();
    for (b, d) in best.iter_mut().zip(nearest_squared(&direct, samples)) {
        *b = b.min(d);
    }
    if stride > 1 {
        let rest: Vec<&Fascicle> = lines
            .iter()
            .enumerate()
            .filter(|(i, _)| i % stride != 0)
            .map(|(_, l)| *l)
            .collect();
        refine_nearest(&rest, samples, best);
    }
}

/// The coverage statistics of squared sample distances; `None` without samples.
fn coverage_of(squared: &[f64]) -> Option<Coverage> {
    if squared.is_empty() {
        return None;
    }
    let mut distances: Vec<f64> = squared.iter().map(|d| d.sqrt()).collect();
    let mean = distances.iter().sum::<f64>() / distances.len() as f64;
    distances.sort_by(f64::total_cmp);
    let rank = ((0.95 * distances.len() as f64).ceil() as usize).clamp(1, distances.len());
    Some(Coverage {
        samples: distances.len(),
        mean,
        p95: distances[rank - 1],
        max: *distances.last().unwrap_or(&f64::NAN),
    })
}

/// Distances from `samples` to the nearest polyline of `lines` ([`lower_nearest`] from
/// infinity); `None` without samples or points.
#[cfg(test)]
fn coverage(lines: &[&Fascicle], samples: &[DVec3]) -> Option<Coverage> {
    if lines.iter().all(|l| l.points.is_empty()) {
        return None;
    }
    let mut best = vec![f64::INFINITY; samples.len()];
    lower_nearest(lines, samples, &mut best);
    coverage_of(&best)
}

/// Squared distance from `p` to the segment `ab`.
pub fn segment_distance_squared(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * t).distance_squared(p)
}

/// Pennation of one fascicle, degrees: the angle between its chord (first to last point) and
/// the unit `line_of_action`; NaN for a line of fewer than two points.
pub fn line_pennation_deg(line: &Fascicle, line_of_action: DVec3) -> f64 {
    match (line.points.first(), line.points.last()) {
        (Some(&a), Some(&b)) if line.points.len() >= 2 => {
            angle_deg((b - a).normalize_or_zero(), line_of_action)
        }
        _ => f64::NAN,
    }
}

/// Pennation of every line of `fascicles` against the unit `line_of_action`, degrees, in line
/// order (the per-line values that pictures are coloured by); NaN for a line without a chord
/// (fewer than two points, or its ends equal) and for every line when `line_of_action` is zero.
pub fn line_pennations_deg(fascicles: &Fascicles, line_of_action: DVec3) -> Vec<f64> {
    fascicles
        .lines
        .iter()
        .map(|l| match (l.points.first(), l.points.last()) {
            (Some(a), Some(b)) if a != b && line_of_action != DVec3::ZERO => {
                line_pennation_deg(l, line_of_action)
            }
            _ => f64::NAN,
        })
        .collect()
}

/// The line of action of `mesh`: the unit vector from the area centroid of its origin faces to
/// that of its insertion faces. Errors when either attachment has no faces (or no area).
pub fn line_of_action(mesh: &TetMesh) -> Result<DVec3> {
    let origin = AttachmentFaces::new(mesh, Label::Origin);
    let insertion = AttachmentFaces::new(mesh, Label::Insertion);
    let (o, i) = centroids(&origin, &insertion)?;
    Ok((i - o).normalize_or_zero())
}

/// The area centroids of the origin and insertion faces.
fn centroids(origin: &AttachmentFaces, insertion: &AttachmentFaces) -> Result<(DVec3, DVec3)> {
    let o = origin
        .centroid()
        .ok_or_else(|| Error::input("the mesh has no origin faces: no line of action"))?;
    let i = insertion
        .centroid()
        .ok_or_else(|| Error::input("the mesh has no insertion faces: no line of action"))?;
    Ok((o, i))
}

/// An estimate of the line of action from the fascicles alone, for pictures of lines without
/// their field: the unit vector from the mean first point to the mean last point of the lines
/// that reached the insertion (of every line with two or more points when none did); `None`
/// when there is no such line or the two means coincide.
pub fn estimated_line_of_action(fascicles: &Fascicles) -> Option<DVec3> {
    let with_chord = |l: &&Fascicle| l.points.len() > 1;
    let complete: Vec<&Fascicle> = fascicles
        .lines
        .iter()
        .filter(|l| l.termination == Termination::ReachedInsertion)
        .filter(with_chord)
        .collect();
    let pool: Vec<&Fascicle> = if complete.is_empty() {
        fascicles.lines.iter().filter(with_chord).collect()
    } else {
        complete
    };
    let n = pool.len().max(1) as f64;
    let start: DVec3 = pool.iter().filter_map(|l| l.points.first()).sum::<DVec3>() / n;
    let end: DVec3 = pool.iter().filter_map(|l| l.points.last()).sum::<DVec3>() / n;
    let axis = (end - start).normalize_or_zero();
    (axis != DVec3::ZERO).then_some(axis)
}

/// Measures `fascicles` traced in `field` (see the module documentation). Errors when the
/// mesh is invalid or lacks origin or insertion faces, or a line's arrays disagree in length.
pub fn fascicle_metrics(
    fascicles: &Fascicles,
    field: &Field,
    options: &MetricsOptions,
) -> Result<FascicleMetrics> {
    fascicle_metrics_with_belly(fascicles, field, options, None)
}

/// [`fascicle_metrics`] with the muscle lengths measured as `belly` (the belly and its volume
/// in mm³, from [`super::tendon::tendon_and_belly`]) measures them, when tendon and belly
/// were told apart.
pub fn fascicle_metrics_with_belly(
    fascicles: &Fascicles,
    field: &Field,
    options: &MetricsOptions,
    belly: Option<(&super::tendon::Belly, f64)>,
) -> Result<FascicleMetrics> {
    let mut m = MetricsAccumulator::new(field, options)?;
    if let Some((belly, volume)) = belly {
        m.set_belly(belly.clone(), volume);
    }
    m.add(&fascicles.lines)?;
    Ok(m.finish())
}

/// [`fascicle_metrics`] of fascicles that arrive in batches (from
/// [`super::trace_in_batches`]): per line it keeps a few numbers, never the points, and the
/// coverage distances only fall with each batch (exact minima), so the result is the same for
/// any split of the same fascicles, in the same order.
pub struct MetricsAccumulator<'a> {
    field: &'a Field,
    origin: AttachmentFaces,
    insertion: AttachmentFaces,
    origin_centroid: DVec3,
    insertion_centroid: DVec3,
    action: DVec3,
    window: f64,
    radius: f64,
    /// Lines added so far.
    seen: usize,
    terminations: TerminationCounts,
    lengths: Vec<f64>,
    /// The belly's potential range and volume, when classified.
    belly: Option<(super::tendon::Belly, f64)>,
    muscle_lengths: Vec<f64>,
    pennation: Vec<f64>,
    /// Attachment angles (insertion, origin) per complete line.
    ends: Vec<(f64, f64)>,
    curvatures: Vec<(f64, f64)>,
    samples: Vec<DVec3>,
    /// Squared distance from each sample to the nearest complete line so far.
    nearest: Vec<f64>,
}

impl<'a> MetricsAccumulator<'a> {
    /// Prepares the metrics of fascicles traced in `field`. Errors: invalid options, an
    /// invalid mesh, or no origin or insertion faces.
    pub fn new(field: &'a Field, options: &MetricsOptions) -> Result<Self> {
        options.validate()?;
        let mesh = &field.mesh;
        mesh.validate()
            .map_err(|e| Error::input(format!("the field's mesh is invalid: {e}")))?;
        let origin = AttachmentFaces::new(mesh, Label::Origin);
        let insertion = AttachmentFaces::new(mesh, Label::Insertion);
        let (origin_centroid, insertion_centroid) = centroids(&origin, &insertion)?;
        let h = mean_edge_length(mesh);
        let samples: Vec<DVec3> = volume_samples(
            mesh,
            options.coverage_samples,
            options.random_seed ^ 0xC0FE_57A6_E000_0001,
        )
        .into_iter()
        .map(|(p, _)| p)
        .collect();
        Ok(MetricsAccumulator {
            field,
            origin,
            insertion,
            origin_centroid,
            insertion_centroid,
            action: (insertion_centroid - origin_centroid).normalize_or_zero(),
            window: options.end_window_mm.unwrap_or(2.0 * h),
            radius: options.attachment_radius_mm.unwrap_or(h),
            seen: 0,
            terminations: TerminationCounts::default(),
            lengths: Vec::new(),
            belly: None,
            muscle_lengths: Vec::new(),
            pennation: Vec::new(),
            ends: Vec::new(),
            curvatures: Vec::new(),
            nearest: vec![f64::INFINITY; samples.len()],
            samples,
        })
    }

    /// Measures the muscle length of the lines added from now on as `belly` does, a belly of
    /// `volume` mm³ (see [`super::tendon`]).
    pub fn set_belly(&mut self, belly: super::tendon::Belly, volume: f64) {
        self.belly = Some((belly, volume));
    }

    /// Adds the next `lines`. Errors: a line whose points, potentials and arc lengths differ in
    /// number (named by its index among all lines added).
    pub fn add(&mut self, lines: &[Fascicle]) -> Result<()> {
        for (i, l) in lines.iter().enumerate() {
            if l.arc_length.len() != l.points.len() || l.potential.len() != l.points.len() {
                return Err(Error::input(format!(
                    "fascicle {}: {} points, {} potentials, {} arc lengths",
                    self.seen + i,
                    l.points.len(),
                    l.potential.len(),
                    l.arc_length.len()
                )));
            }
        }
        let base = self.seen;
        self.seen += lines.len();
        for l in lines {
            self.terminations.count(l.termination);
        }
        let complete: Vec<&Fascicle> = lines
            .iter()
            .filter(|l| l.termination == Termination::ReachedInsertion && l.points.len() >= 2)
            .collect();
        let action = self.action;
        self.lengths
            .par_extend(complete.par_iter().map(|l| l.length()));
        if let Some((belly, _)) = &self.belly {
            self.muscle_lengths.par_extend(
                lines
                    .par_iter()
                    .enumerate()
                    .filter(|(_, l)| {
                        l.termination == Termination::ReachedInsertion && l.points.len() >= 2
                    })
                    .map(|(i, l)| belly.muscle_length(base + i, l)),
            );
        }
        self.pennation
            .par_extend(complete.par_iter().map(|l| line_pennation_deg(l, action)));
        let (window, radius) = (self.window, self.radius);
        let (origin, insertion) = (&self.origin, &self.insertion);
        self.ends.par_extend(complete.par_iter().map(|l| {
            let first = l.points[0];
            let last = *l.points.last().unwrap();
            let w = window.min(l.length());
            let t_end = end_tangent(l, w, true);
            let t_start = end_tangent(l, w, false);
            (
                attachment_angle(t_end, insertion.normal_near(last, radius)),
                attachment_angle(t_start, origin.normal_near(first, radius)),
            )
        }));
        self.curvatures
            .par_extend(complete.par_iter().filter_map(|l| curvature(&l.points)));
        lower_nearest(&complete, &self.samples, &mut self.nearest);
        Ok(())
    }

    /// Lowers the coverage bounds with `lines` that are also among the lines added (before or
    /// after): they change nothing but the cost of the later batches ([`super::Batch::Pilot`]).
    pub fn prime(&mut self, lines: &[Fascicle]) {
        let complete: Vec<&Fascicle> = lines
            .iter()
            .filter(|l| l.termination == Termination::ReachedInsertion && l.points.len() >= 2)
            .collect();
        lower_nearest(&complete, &self.samples, &mut self.nearest);
    }

    /// The metrics of every line added.
    pub fn finish(self) -> FascicleMetrics {
        let curvature_per_mm = (!self.curvatures.is_empty()).then(|| Curvature {
            mean: self.curvatures.iter().map(|c| c.0).sum::<f64>() / self.curvatures.len() as f64,
            max: self.curvatures.iter().map(|c| c.1).fold(0.0, f64::max),
        });
        let volume = self.field.mesh.volume();
        let length_mm = Summary::of(&self.lengths);
        let muscle_length_mm = self
            .belly
            .as_ref()
            .and_then(|_| Summary::of(&self.muscle_lengths));
        let pennation_deg = Summary::of(&self.pennation);
        let (fibre_volume, fibre_length) = match (&self.belly, muscle_length_mm) {
            (Some((_, v)), Some(m)) => (*v, Some(m)),
            _ => (volume, length_mm),
        };
        let pcsa_mm2 = match (fibre_length, pennation_deg) {
            (Some(l), Some(p)) if l.mean > 0.0 => {
                Some(fibre_volume * p.mean.to_radians().cos() / l.mean)
            }
            _ => None,
        };
        FascicleMetrics {
            seeded: self.seen,
            reached_insertion: self.terminations.reached_insertion,
            terminations: self.terminations,
            length_mm,
            muscle_length_mm,
            curvature_per_mm,
            pennation_deg,
            attachment_pennation_deg: AttachmentPennation {
                insertion: Summary::of(&self.ends.iter().map(|e| e.0).collect::<Vec<_>>()),
                origin: Summary::of(&self.ends.iter().map(|e| e.1).collect::<Vec<_>>()),
            },
            line_of_action: self.action.to_array(),
            origin_centroid: self.origin_centroid.to_array(),
            insertion_centroid: self.insertion_centroid.to_array(),
            volume_mm3: volume,
            pcsa_mm2,
            coverage_mm: (!self.lengths.is_empty())
                .then(|| coverage_of(&self.nearest))
                .flatten(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;
    use crate::trace::analytic::{bent_sector, linear_box};
    use crate::trace::{trace, SeedingMethod, TraceOptions};

    fn traced(field: &Field, n: usize) -> Fascicles {
        let o = TraceOptions {
            seeding: SeedingMethod::Area,
            seeds: n,
            ..TraceOptions::default()
        };
        trace(field, &o, &Silent).unwrap().0
    }

    #[test]
    fn box_metrics_match_the_analytic_values() {
        let field = linear_box(DVec3::new(20.0, 10.0, 100.0), [4, 2, 20]);
        let f = traced(&field, 200);
        let m = fascicle_metrics(&f, &field, &MetricsOptions::default()).unwrap();
        assert_eq!(m.seeded, 200);
        assert_eq!(m.reached_insertion, 200);
        let l = m.length_mm.unwrap();
        assert!((l.mean - 100.0).abs() < 1e-9 && l.sd < 1e-9);
        assert!((l.min - 100.0).abs() < 1e-9 && (l.max - 100.0).abs() < 1e-9);
        let p = m.pennation_deg.unwrap();
        assert!(p.max < 1e-6, "{p:?}");
        // Straight lines: no curvature.
        assert!(m.curvature_per_mm.unwrap().max < 1e-9);
        // The caps meet the fascicles head on: 90 degrees at both attachments.
        for s in [
            m.attachment_pennation_deg.insertion,
            m.attachment_pennation_deg.origin,
        ] {
            let s = s.unwrap();
            assert!((s.min - 90.0).abs() < 1e-6, "{s:?}");
        }
        // PCSA of a straight box = its cross-section.
        assert!(
            (m.pcsa_mm2.unwrap() - 200.0).abs() < 1e-9,
            "{:?}",
            m.pcsa_mm2
        );
        assert!((m.volume_mm3 - 20_000.0).abs() < 1e-6);
        assert!((DVec3::from_array(m.line_of_action) - DVec3::NEG_Z).length() < 1e-12);
        let c = m.coverage_mm.unwrap();
        assert_eq!(c.samples, 4096);
        assert!(c.mean <= c.p95 && c.p95 <= c.max);
    }

    #[test]
    fn coverage_distance_falls_as_seeds_increase() {
        let field = linear_box(DVec3::new(20.0, 20.0, 40.0), [4, 4, 8]);
        let mut last = f64::INFINITY;
        for n in [4, 16, 64, 256] {
            let m =
                fascicle_metrics(&traced(&field, n), &field, &MetricsOptions::default()).unwrap();
            let c = m.coverage_mm.unwrap();
            assert!(c.mean < 0.75 * last, "{n}: {} after {last}", c.mean);
            last = c.mean;
        }
        // 256 straight lines on a 20 x 20 section: spacing 1.25 mm, mean distance well below.
        assert!(last < 0.6, "{last}");
    }

    #[test]
    fn coverage_matches_brute_force_distances() {
        let field = linear_box(DVec3::new(10.0, 10.0, 20.0), [2, 2, 4]);
        let f = traced(&field, 9);
        let lines: Vec<&Fascicle> = f.lines.iter().collect();
        let samples: Vec<DVec3> = volume_samples(&field.mesh, 300, 1)
            .into_iter()
            .map(|s| s.0)
            .collect();
        let c = coverage(&lines, &samples).unwrap();
        let mut brute: Vec<f64> = samples
            .iter()
            .map(|&p| {
                lines
                    .iter()
                    .flat_map(|l| l.points.windows(2))
                    .map(|w| segment_distance_squared(p, w[0], w[1]).sqrt())
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        let mean = brute.iter().sum::<f64>() / brute.len() as f64;
        brute.sort_by(f64::total_cmp);
        assert!((c.mean - mean).abs() < 1e-12);
        assert_eq!(c.p95, brute[284]);
        assert_eq!(c.max, brute[299]);
    }

    #[test]
    fn refined_coverage_matches_direct_distances() {
        // More lines than the direct subset: the refinement must give the exact minimum.
        let field = linear_box(DVec3::new(20.0, 20.0, 10.0), [4, 4, 2]);
        let f = traced(&field, 4500);
        let lines: Vec<&Fascicle> = f.lines.iter().collect();
        let samples: Vec<DVec3> = volume_samples(&field.mesh, 500, 3)
            .into_iter()
            .map(|s| s.0)
            .collect();
        let direct = nearest_squared(&lines, &samples);
        let c = coverage(&lines, &samples).unwrap();
        let mut d: Vec<f64> = direct.iter().map(|x| x.sqrt()).collect();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        d.sort_by(f64::total_cmp);
        assert_eq!(c.max, d[499]);
        assert_eq!(c.p95, d[474]);
        assert!((c.mean - mean).abs() < 1e-15);
    }

    #[test]
    fn circular_fascicles_have_curvature_one_over_radius() {
        let (r0, r1, angle) = (40.0, 60.0, 1.5);
        let field = bent_sector([r0, r1], angle, 10.0, [4, 40, 2]);
        let f = traced(&field, 100);
        let m = fascicle_metrics(&f, &field, &MetricsOptions::default()).unwrap();
        let mean_inverse_radius: f64 = f
            .lines
            .iter()
            .map(|l| 1.0 / l.points[0].truncate().length())
            .sum::<f64>()
            / 100.0;
        let c = m.curvature_per_mm.unwrap();
        assert!(
            (c.mean - mean_inverse_radius).abs() < 0.01 * mean_inverse_radius,
            "{c:?}"
        );
        // Line of action: the chord of the sector's centre line; pennation of each fascicle
        // is near zero since every chord is parallel to it.
        assert!(m.pennation_deg.unwrap().max < 1.0, "{:?}", m.pennation_deg);
        let insertion = m.attachment_pennation_deg.insertion.unwrap();
        assert!(insertion.min > 89.0, "{insertion:?}");
    }

    #[test]
    fn oblique_fascicles_have_the_analytic_pennation() {
        // Fibres at 20 degrees from the vertical in x-z, origin on the left half of the top of a
        // 40 x 10 x 20 box, insertion the whole bottom: no fibre touches a side wall.
        use crate::trace::analytic::field_from_function;
        use crate::volume::structured::box_mesh;
        let alpha = 20f64.to_radians();
        let mesh = box_mesh(DVec3::ZERO, DVec3::new(40.0, 10.0, 20.0), [16, 4, 8], |c| {
            if c.z > 20.0 - 1e-9 && c.x < 20.0 {
                Label::Origin
            } else if c.z < 1e-9 {
                Label::Insertion
            } else {
                Label::Free
            }
        });
        let g = DVec3::new(-alpha.sin(), 0.0, alpha.cos()) / 20.0;
        let field = field_from_function(mesh, |p| p.dot(g), |_| g);
        // The field is made up and not tangent to the free top: trace it as it is.
        let o = TraceOptions {
            seeds: 100,
            tangential_boundary: false,
            ..TraceOptions::default()
        };
        let f = trace(&field, &o, &Silent).unwrap().0;
        let m = fascicle_metrics(&f, &field, &MetricsOptions::default()).unwrap();
        assert_eq!(m.reached_insertion, 100);
        // Line of action (10, 5, 20) -> (20, 5, 0): atan(1/2) from the vertical.
        let expected = 0.5f64.atan().to_degrees() - 20.0;
        let p = m.pennation_deg.unwrap();
        assert!(
            (p.mean - expected).abs() < 1e-6 && p.sd < 1e-6,
            "{p:?} vs {expected}"
        );
        for s in [
            m.attachment_pennation_deg.insertion,
            m.attachment_pennation_deg.origin,
        ] {
            let s = s.unwrap();
            assert!(
                (s.min - 70.0).abs() < 1e-6 && (s.max - 70.0).abs() < 1e-6,
                "{s:?}"
            );
        }
        let l = m.length_mm.unwrap();
        assert!((l.mean - 20.0 / alpha.cos()).abs() < 1e-9, "{l:?}");
        let cos = expected.to_radians().cos();
        assert!((m.pcsa_mm2.unwrap() - 8000.0 * cos / l.mean).abs() < 1e-6);
    }

    #[test]
    fn line_of_action_and_per_line_pennation_agree_with_the_metrics() {
        let field = linear_box(DVec3::new(20.0, 10.0, 100.0), [4, 2, 20]);
        let f = traced(&field, 20);
        let m = fascicle_metrics(&f, &field, &MetricsOptions::default()).unwrap();
        let action = line_of_action(&field.mesh).unwrap();
        assert_eq!(action.to_array(), m.line_of_action);
        let per_line = line_pennations_deg(&f, action);
        let s = Summary::of(&per_line).unwrap();
        assert_eq!((s.mean, s.max), {
            let p = m.pennation_deg.unwrap();
            (p.mean, p.max)
        });
        // Straight lines from top to bottom: the estimate from the lines alone is the same axis.
        let estimate = estimated_line_of_action(&f).unwrap();
        assert!(
            (estimate - action).length() < 1e-9,
            "{estimate} vs {action}"
        );
        assert_eq!(estimated_line_of_action(&Fascicles::default()), None);
        // A line without a chord, or no line of action, has no pennation.
        let dot = Fascicles {
            lines: vec![crate::test_support::straight(DVec3::ONE, DVec3::ONE, 3)],
        };
        assert!(line_pennations_deg(&dot, action)[0].is_nan());
        assert!(line_pennations_deg(&f, DVec3::ZERO)
            .iter()
            .all(|p| p.is_nan()));
    }

    #[test]
    fn empty_fascicles_give_empty_summaries() {
        let field = linear_box(DVec3::new(10.0, 10.0, 20.0), [2, 2, 4]);
        let m =
            fascicle_metrics(&Fascicles::default(), &field, &MetricsOptions::default()).unwrap();
        assert_eq!(m.seeded, 0);
        assert!(m.length_mm.is_none() && m.pcsa_mm2.is_none() && m.coverage_mm.is_none());
        let json = serde_json::to_string(&m).unwrap();
        assert!(json.contains("\"length_mm\":null"), "{json}");
        let bad = Fascicles {
            lines: vec![Fascicle {
                points: vec![DVec3::ZERO; 2],
                potential: vec![1.0],
                arc_length: vec![0.0, 0.0],
                termination: Termination::ReachedInsertion,
            }],
        };
        let msg = fascicle_metrics(&bad, &field, &MetricsOptions::default())
            .unwrap_err()
            .to_string();
        assert!(msg.contains("fascicle 0"), "{msg}");
        let o = MetricsOptions {
            end_window_mm: Some(f64::NAN),
            ..MetricsOptions::default()
        };
        let msg = fascicle_metrics(&Fascicles::default(), &field, &o)
            .unwrap_err()
            .to_string();
        assert_eq!(
            msg,
            "`metrics.end_window_mm` must be a positive length in mm, not NaN"
        );
    }
}
