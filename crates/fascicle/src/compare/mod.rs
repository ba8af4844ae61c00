//! How close a fibre field is to measured fibres: DTI tracts against a [`Field`].
//!
//! Definitions (as Bolsterlee et al. 2018 and Handsfield et al. 2017 report them):
//! - at every tract point with a neighbour on both sides, the tract's tangent is the central
//!   difference; its angle to the `fiber` of the tet holding the point (the field's constant
//!   direction there), folded to 0-90 degrees, is one score. Points outside the mesh are
//!   counted (`inside_share`) but not scored.
//! - the baseline is the same angle to the long axis: the eigenvector of the largest
//!   eigenvalue of the covariance of the muscle's volume (its exact second moment). A field no closer to
//!   the tracts than the baseline has found nothing about the muscle's architecture.
//! - regions: thirds of the mesh's extent along the long axis (from its low end), and
//!   superficial or deep (a point's distance to the surface below or above the median of the
//!   scored points).
//! - lengths: each tract extended at both ends along its end tangent (the last segment) to
//!   the surface, against the total length of the fascicles that reached the insertion.
//! - pennation: at each end, 90 minus the angle between the line's end direction and the
//!   normal of the nearest surface face; for the tracts at their extended ends.
//!
//! Cost: O(n log n) to index the mesh, O(points log n) to score; tracts in parallel, the
//! results in tract order (the same for any thread count).

pub mod ends;
pub mod picture;
pub mod stats;
pub mod voxels;

use std::path::Path;

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

pub use ends::{folded_angle_deg, Boundary};
pub use stats::{AngleSummary, Spread};

use crate::error::{Error, Result};
use crate::field::Field;
use crate::geom::polyline::{end_direction, extent_along, median_of_sorted, polyline_length};
use crate::io::write_atomic;
use crate::trace::locate::{Hit, Locator};
use crate::trace::{Fascicles, Termination};
use crate::tracts::{FilterReport, TractFilter, Tracts};

/// Options of [`compare`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CompareOptions {
    pub filter: TractFilter,
    /// Fewer tract points than this share (0-1) inside the mesh is an error: the tracts are
    /// in another frame.
    pub min_inside_share: f64,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            filter: TractFilter::default(),
            min_inside_share: 0.5,
        }
    }
}

/// The scores at one place inside or outside the mesh: what a tract point and a voxel share.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    pub position: DVec3,
    pub inside: bool,
    /// Angle to the field's fibre and to the long axis (degrees, 0-90; NaN outside).
    pub field_deg: f64,
    pub axis_deg: f64,
    /// Distance to the surface (mm; NaN outside).
    pub depth_mm: f64,
    /// Position along the long axis, 0 at the mesh's low end, 1 at its high end.
    pub along_axis: f64,
}

/// One scored tract point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointScore {
    /// Tract (0-based, among the tracts kept by the filter) and point within it.
    pub tract: usize,
    pub point: usize,
    pub score: Score,
}

/// The angles of one region.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RegionAngles {
    pub region: String,
    pub field: Option<AngleSummary>,
    pub long_axis: Option<AngleSummary>,
}

/// Lengths of the tracts and of the fascicles (mm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Lengths {
    /// The tracts as given.
    pub tracts: Option<Spread>,
    /// The tracts extended at both ends to the surface.
    pub tracts_extended: Option<Spread>,
    /// Tracts whose ends could not be extended (no crossing found): left out above.
    pub tracts_not_extended: usize,
    /// The total length of the fascicles that reached the insertion.
    pub fascicles: Option<Spread>,
    /// Mean fascicle length over the mean extended tract length.
    pub ratio: Option<f64>,
}

/// Pennation at the line ends (degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pennation {
    pub tracts: Option<Spread>,
    pub fascicles: Option<Spread>,
}

/// What [`compare`] measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    pub tracts_given: usize,
    pub filter: FilterReport,
    pub options: CompareOptions,
    /// Tract points with a neighbour on both sides, and the share of them inside the mesh.
    pub points: usize,
    pub inside_share: f64,
    pub field: AngleSummary,
    pub long_axis: AngleSummary,
    pub long_axis_direction: [f64; 3],
    pub regions: Vec<RegionAngles>,
    pub length_mm: Lengths,
    pub pennation_deg: Pennation,
}

/// The comparison and its per-point scores.
#[derive(Debug, Clone)]
pub struct Compared {
    pub comparison: Comparison,
    pub scores: Vec<PointScore>,
    /// The tracts the filter kept (what `scores` number).
    pub tracts: Tracts,
}

/// What one tract gives.
struct TractResult {
    scores: Vec<PointScore>,
    extended: Option<f64>,
    pennation: Vec<f64>,
}

pub(crate) struct Context<'a> {
    field: &'a Field,
    pub(crate) locator: Locator<'a>,
    pub(crate) boundary: Boundary<'a>,
    sign: f64,
    pub(crate) axis: DVec3,
    axis_range: (f64, f64),
}

impl<'a> Context<'a> {
    /// What scoring against `field` needs: its point locator, its surface, its long axis.
    pub(crate) fn new(field: &'a Field, surface: &'a crate::geom::TriMesh) -> Result<Self> {
        let axis = field.mesh.long_axis();
        Ok(Context {
            field,
            locator: Locator::new(&field.mesh)?,
            boundary: Boundary::new(surface),
            sign: field.fiber_sign(),
            axis,
            axis_range: extent_along(&field.mesh.nodes, axis),
        })
    }

    /// The scores of `direction` at `p`, whose tet (when inside) is `hit`.
    pub(crate) fn score_at(&self, p: DVec3, direction: DVec3, hit: Option<Hit>) -> Score {
        let (lo, hi) = self.axis_range;
        let along = ((p.dot(self.axis) - lo) / (hi - lo).max(1e-300)).clamp(0.0, 1.0);
        let mut score = Score {
            position: p,
            inside: hit.is_some(),
            field_deg: f64::NAN,
            axis_deg: f64::NAN,
            depth_mm: f64::NAN,
            along_axis: along,
        };
        if let Some(h) = hit {
            let fiber = self.field.cell_fiber(h.tet as usize, self.sign);
            score.field_deg = folded_angle_deg(direction, fiber);
            score.axis_deg = folded_angle_deg(direction, self.axis);
            score.depth_mm = self.boundary.depth(p);
        }
        score
    }

    fn score_tract(&self, k: usize, points: &[DVec3]) -> TractResult {
        let mut scores = Vec::with_capacity(points.len().saturating_sub(2));
        let mut hint = None;
        for i in 1..points.len().saturating_sub(1) {
            let p = points[i];
            let tangent = points[i + 1] - points[i - 1];
            let hit = match hint {
                Some(h) => Some(self.locator.locate(p, h)).filter(|h| h.inside),
                None => self.locator.locate_bvh(p),
            };
            if let Some(h) = hit {
                hint = Some(h.tet);
            }
            scores.push(PointScore {
                tract: k,
                point: i,
                score: self.score_at(p, tangent, hit),
            });
        }
        let (extended, pennation) = self.extend(points);
        TractResult {
            scores,
            extended,
            pennation,
        }
    }

    /// The tract's length extended to the surface at both ends, and the pennation at the
    /// two extended ends.
    fn extend(&self, points: &[DVec3]) -> (Option<f64>, Vec<f64>) {
        let mut length = polyline_length(points);
        let mut pennation = Vec::new();
        for at_start in [true, false] {
            let end = if at_start {
                points[0]
            } else {
                points[points.len() - 1]
            };
            let d = end_direction(points, at_start);
            match self.boundary.extension(&self.locator, end, d) {
                Some((t, landing)) => {
                    length += t;
                    pennation.push(self.boundary.pennation_deg(landing, d));
                }
                None => return (None, pennation),
            }
        }
        (Some(length), pennation)
    }
}

/// Scores `tracts` against `field`, and when given the fascicles' lengths and pennation
/// against the tracts' (see the module documentation). Errors when no tract is left after
/// the filter, or when fewer than `min_inside_share` of the tract points lie inside the mesh
/// (with the two bounding boxes, to see the frame's difference).
pub fn compare(
    field: &Field,
    tracts: &Tracts,
    fascicles: Option<&Fascicles>,
    options: &CompareOptions,
) -> Result<Compared> {
    let (kept, filter) = tracts.filtered(&options.filter);
    if kept.is_empty() {
        return Err(Error::input(format!(
            "no tract is left to compare: of {} tracts, {} are shorter than {} mm and {} turn \
             more than {} degrees per mm",
            tracts.len(),
            filter.too_short,
            options.filter.min_length_mm,
            filter.too_curved,
            options.filter.max_turn_deg_per_mm
        )));
    }
    let (surface, _) = field.mesh.boundary_surface();
    let context = Context::new(field, &surface)?;
    let results: Vec<TractResult> = (0..kept.len())
        .into_par_iter()
        .map(|k| context.score_tract(k, kept.tract(k)))
        .collect();
    let scores: Vec<PointScore> = results.iter().flat_map(|r| r.scores.clone()).collect();
    let plain: Vec<Score> = scores.iter().map(|s| s.score).collect();
    let inside = plain.iter().filter(|s| s.inside).count();
    let inside_share = inside as f64 / plain.len().max(1) as f64;
    if inside_share < options.min_inside_share {
        return Err(frame_error(&kept, &surface, inside_share));
    }
    let Some((field_angles, axis_angles)) = overall(&plain) else {
        return Err(Error::input(
            "no tract point inside the mesh has a neighbour on both sides to score",
        ));
    };
    let comparison = Comparison {
        tracts_given: tracts.len(),
        filter,
        options: *options,
        points: scores.len(),
        inside_share,
        field: field_angles,
        long_axis: axis_angles,
        long_axis_direction: context.axis.to_array(),
        regions: regions(&plain),
        length_mm: lengths(&kept, &results, fascicles),
        pennation_deg: Pennation {
            tracts: Spread::of(results.iter().flat_map(|r| r.pennation.clone())),
            fascicles: fascicles.and_then(|f| fascicle_pennation(f, &context.boundary)),
        },
    };
    Ok(Compared {
        comparison,
        scores,
        tracts: kept,
    })
}

fn frame_error(tracts: &Tracts, surface: &crate::geom::TriMesh, share: f64) -> Error {
    let t = crate::geom::Aabb::from_points(&tracts.points);
    let m = surface.bounding_box();
    let show = |v: DVec3| format!("({:.1}, {:.1}, {:.1})", v.x, v.y, v.z);
    Error::input(format!(
        "only {:.0}% of the tract points lie inside the muscle: the tracts are in another \
         frame (tracts span {} to {}, the muscle {} to {}): scale or transform them into the \
         muscle's",
        100.0 * share,
        show(t.min),
        show(t.max),
        show(m.min),
        show(m.max)
    ))
}

/// The angles to the field and to the long axis of every score inside the mesh.
pub(crate) fn overall(scores: &[Score]) -> Option<(AngleSummary, AngleSummary)> {
    let field = AngleSummary::of(scores.iter().map(|s| s.field_deg))?;
    let axis = AngleSummary::of(scores.iter().map(|s| s.axis_deg))?;
    Some((field, axis))
}

pub(crate) fn regions(scores: &[Score]) -> Vec<RegionAngles> {
    let mut depths: Vec<f64> = scores
        .iter()
        .filter(|s| s.inside)
        .map(|s| s.depth_mm)
        .collect();
    depths.sort_by(f64::total_cmp);
    let median_depth = median_of_sorted(&depths);
    let third = |s: &Score| ((s.along_axis * 3.0) as usize).min(2);
    let mut out = Vec::new();
    let names = [
        "long axis, low third",
        "long axis, middle third",
        "long axis, high third",
    ];
    for (k, name) in names.iter().enumerate() {
        out.push(region(name, scores, |s| third(s) == k));
    }
    out.push(region("superficial", scores, |s| {
        s.depth_mm <= median_depth
    }));
    out.push(region("deep", scores, |s| s.depth_mm > median_depth));
    out
}

fn region(name: &str, scores: &[Score], keep: impl Fn(&Score) -> bool) -> RegionAngles {
    let chosen: Vec<&Score> = scores.iter().filter(|s| s.inside && keep(s)).collect();
    RegionAngles {
        region: name.to_string(),
        field: AngleSummary::of(chosen.iter().map(|s| s.field_deg)),
        long_axis: AngleSummary::of(chosen.iter().map(|s| s.axis_deg)),
    }
}

fn lengths(tracts: &Tracts, results: &[TractResult], fascicles: Option<&Fascicles>) -> Lengths {
    let tract_lengths = Spread::of(tracts.lengths());
    let extended = Spread::of(results.iter().filter_map(|r| r.extended));
    let fascicle_lengths = fascicles.and_then(|f| {
        Spread::of(
            f.lines
                .iter()
                .filter(|l| l.termination == Termination::ReachedInsertion)
                .map(|l| l.length()),
        )
    });
    Lengths {
        tracts: tract_lengths,
        tracts_extended: extended,
        tracts_not_extended: results.iter().filter(|r| r.extended.is_none()).count(),
        fascicles: fascicle_lengths,
        ratio: match (fascicle_lengths, extended) {
            (Some(f), Some(t)) if t.mean > 0.0 => Some(f.mean / t.mean),
            _ => None,
        },
    }
}

fn fascicle_pennation(fascicles: &Fascicles, boundary: &Boundary) -> Option<Spread> {
    let values: Vec<f64> = fascicles
        .lines
        .par_iter()
        .filter(|l| l.termination == Termination::ReachedInsertion && l.points.len() >= 2)
        .flat_map_iter(|l| {
            let (first, last) = (l.points[0], l.points[l.points.len() - 1]);
            [
                boundary.pennation_deg(first, end_direction(&l.points, true)),
                boundary.pennation_deg(last, end_direction(&l.points, false)),
            ]
        })
        .collect();
    Spread::of(values)
}

/// Writes the per-point scores as CSV (one row per scored tract point; angles and depth
/// empty outside the mesh).
pub fn write_scores_csv(path: &Path, scores: &[PointScore]) -> Result<()> {
    write_atomic(path, |w| {
        writeln!(
            w,
            "tract,point,x,y,z,inside,field_angle_deg,long_axis_angle_deg,depth_mm,along_axis"
        )?;
        for p in scores {
            writeln!(w, "{},{},{}", p.tract + 1, p.point, score_columns(&p.score))?;
        }
        Ok(())
    })
}

/// The CSV columns of a score: x, y, z, inside, field_angle_deg, long_axis_angle_deg,
/// depth_mm, along_axis (angles and depth empty outside the mesh).
pub(crate) fn score_columns(s: &Score) -> String {
    let show = |v: f64| {
        if v.is_nan() {
            String::new()
        } else {
            format!("{v:.4}")
        }
    };
    format!(
        "{:.4},{:.4},{:.4},{},{},{},{},{:.4}",
        s.position.x,
        s.position.y,
        s.position.z,
        u8::from(s.inside),
        show(s.field_deg),
        show(s.axis_deg),
        show(s.depth_mm),
        s.along_axis
    )
}

#[cfg(test)]
mod tests;
