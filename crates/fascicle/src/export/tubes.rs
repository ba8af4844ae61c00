//! Fascicles thickened into printable tubes (`fibers.stl`), as the paper did for its prints:
//! hexagonal tubes by default.
//!
//! [`tubes`] turns each selected fascicle into a closed, watertight, outward tube (see
//! [`frames`]: rotation-minimizing frames, flat caps, kinks limited), after filtering:
//! incomplete lines (not `ReachedInsertion`) and lines leaving the muscle surface are dropped,
//! `max_fibers` keeps that many well-spread lines ([`select`]), and `fit` shrinks radii so that
//! no tube crosses another or the surface ([`clearance`]), then proves it with exact
//! triangle–triangle tests ([`crate::export::overlap`]), shrinking any offender further.
//!
//! Cost: O(N k) for N polyline points and k sides; `fit` adds O(N log N) clearance queries and
//! an O(T log T) overlap check over the T tube triangles.

pub mod clearance;
pub mod frames;

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::export::overlap::check_shells;
use crate::geom::pseudo_normal::SignedDistance;
use crate::options::OptionName;
use crate::progress::{check_cancelled, Progress};
use crate::surface::TriMesh;
use crate::trace::{Fascicles, Termination};

pub use crate::geom::farthest_point::farthest_point_selection;
pub use clearance::FIT_MARGIN;
pub use frames::{clean_polyline, tube_shell};

/// How `fit` chooses radii.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FitMode {
    /// One radius for every tube: the smallest any tube allows.
    Common,
    /// Each tube as thick as its own clearance allows (at most the requested radius).
    PerFascicle,
}

crate::named_choices!(FitMode, "fit mode", [
    PerFascicle => "per-fascicle": "Each tube as thick as its own clearance allows (at most the tube radius)",
    Common => "common": "One radius for every tube: the smallest any tube allows",
]);

/// Face groups of the tube mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TubeGroups {
    /// All tubes in one group `fibers`.
    Single,
    /// One group per tube, `fascicle:I` with I the input line index.
    PerFascicle,
}

/// Options of [`tubes`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TubeOptions {
    /// Tube radius (the input's units, mm for phantoms); with `fit`, the largest radius.
    pub radius: f64,
    /// Sides of the cross-section polygon (at least 3; the paper's hexagon is 6).
    pub sides: usize,
    /// Keep at most this many well-spread fascicles (the paper printed 49).
    pub max_fibers: Option<usize>,
    /// Drop lines that did not reach the insertion.
    pub complete_only: bool,
    /// Shrink radii so no tube crosses another or the surface (needs the surface for the
    /// latter; without one only the tubes are kept apart).
    pub fit: Option<FitMode>,
    /// With `fit`, drop tubes whose radius would fall below this.
    pub min_radius: f64,
    /// Face groups of the output.
    pub groups: TubeGroups,
}

impl Default for TubeOptions {
    fn default() -> Self {
        TubeOptions {
            radius: 0.5,
            sides: 6,
            max_fibers: None,
            complete_only: true,
            fit: None,
            min_radius: 0.0,
            groups: TubeGroups::Single,
        }
    }
}

impl TubeOptions {
    /// Checks the option values: a positive finite radius, 3 to 1024 sides, at least one fiber
    /// when limited, a non-negative smallest radius.
    pub fn validate(&self) -> Result<()> {
        if !(self.radius.is_finite() && self.radius > 0.0) {
            let problem = format!("must be a positive length, not {}", self.radius);
            return Err(Error::option(OptionName::TubeRadius, problem));
        }
        if !(3..=1024).contains(&self.sides) {
            let problem = format!("must be between 3 and 1024, not {}", self.sides);
            return Err(Error::option(OptionName::TubeSides, problem));
        }
        if self.max_fibers == Some(0) {
            return Err(Error::option(OptionName::MaxFibers, "must be at least 1"));
        }
        if !(self.min_radius.is_finite() && self.min_radius >= 0.0) {
            let problem = format!("must be zero or positive, not {}", self.min_radius);
            return Err(Error::option(OptionName::MinTubeRadius, problem));
        }
        Ok(())
    }
}

/// Minimum, mean and maximum of the radii used.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct RadiusStats {
    pub min: f64,
    pub mean: f64,
    pub max: f64,
}

/// What [`tubes`] did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct TubeReport {
    /// Lines in the input.
    pub input_lines: usize,
    /// Dropped: not `ReachedInsertion` (with `complete_only`).
    pub dropped_incomplete: usize,
    /// Dropped: a point outside the muscle surface.
    pub dropped_outside: usize,
    /// Dropped: fewer than two distinct finite points, or too shallow/short to fit.
    pub dropped_degenerate: usize,
    /// Dropped by `max_fibers`.
    pub dropped_unselected: usize,
    /// Dropped by `fit`: the radius would be below `min_radius`, or the tube could not be
    /// cleared.
    pub dropped_too_thin: usize,
    /// Tubes written.
    pub tubes: usize,
    /// Input line index of each tube, in output order.
    pub fascicles: Vec<usize>,
    /// Radius of each tube, in output order.
    pub radii: Vec<f64>,
    /// Min/mean/max of `radii`.
    pub radius: RadiusStats,
    pub sides: usize,
    pub fit: Option<FitMode>,
    /// With `fit`: rounds of exact verification (1 when the first one was clear).
    pub fit_rounds: usize,
    /// With `fit`: the exact overlap check of the final tubes found nothing.
    pub verified_clear: Option<bool>,
    pub vertices: usize,
    pub triangles: usize,
    pub warnings: Vec<String>,
}

/// Rounds of exact verification and shrinking before offenders are dropped.
const FIT_ROUNDS: usize = 5;
/// Radius factor applied to an offender per round.
const SHRINK: f64 = 0.7;

/// The tubes around `fascicles` and a report. `surface`, the closed muscle surface, is needed
/// to drop lines outside it and to fit inside it. Groups: see [`TubeOptions::groups`].
///
/// Errors: options that [`TubeOptions::validate`] refuses, or cancellation.
pub fn tubes(
    fascicles: &Fascicles,
    surface: Option<&TriMesh>,
    options: &TubeOptions,
    progress: &dyn Progress,
) -> Result<(TriMesh, TubeReport)> {
    options.validate()?;
    let mut report = TubeReport {
        input_lines: fascicles.lines.len(),
        sides: options.sides,
        fit: options.fit,
        ..TubeReport::default()
    };
    let signed = surface.map(SignedDistance::new);
    let r = options.radius;
    progress.begin("tubes", fascicles.lines.len() as u64);
    // 1. Filter and clean every line (parallel, order kept).
    let mut kept = cleaned_lines(fascicles, options, &mut report);
    check_cancelled(progress)?;
    // 2. Inside the surface, and a well-spread selection over the seeds.
    let inside = |points: &[DVec3]| match (&signed, surface) {
        (Some(sd), Some(s)) => polyline_inside(points, sd, 1e-6 * s.bounding_box().diagonal()),
        _ => true,
    };
    let before = kept.len();
    kept = match options.max_fibers {
        Some(n) => select_inside(kept, n, &inside, &mut report),
        None => {
            let keep: Vec<bool> = kept.par_iter().map(|(_, p)| inside(p)).collect();
            let mut keep = keep.into_iter();
            kept.retain(|_| keep.next().unwrap_or(false));
            kept
        }
    };
    report.dropped_outside = before - kept.len() - report.dropped_unselected;
    // 3. Radii.
    let (lines, radii) = match options.fit {
        None => {
            let radii = vec![r; kept.len()];
            (kept, radii)
        }
        Some(mode) => fit_radii(kept, signed.as_ref(), options, mode, &mut report, progress)?,
    };
    // 4. Shells.
    let mut shells: Vec<TriMesh> = lines
        .par_iter()
        .zip(&radii)
        .map(|((_, p), &rk)| tube_shell(p, rk, options.sides))
        .collect();
    let mut radii = radii;
    let mut lines = lines;
    // 5. Verification of fit.
    if options.fit.is_some() {
        let mut round = 0;
        loop {
            round += 1;
            check_cancelled(progress)?;
            let (mesh, shell_of) = combine(&shells, TubeGroups::Single, &[]);
            let overlap = check_shells(&mesh, &shell_of, surface);
            let offenders = overlap.offenders();
            if offenders.is_empty() {
                report.verified_clear = Some(true);
                break;
            }
            if round > FIT_ROUNDS {
                drop_offenders(&offenders, &mut lines, &mut radii, &mut shells, &mut report);
                continue;
            }
            for &o in &offenders {
                let o = o as usize;
                radii[o] *= SHRINK;
                shells[o] = tube_shell(&lines[o].1, radii[o], options.sides);
            }
        }
        report.fit_rounds = round;
        // Shrinking may have pushed tubes below the minimum.
        let thin: Vec<u32> = (0..radii.len() as u32)
            .filter(|&k| radii[k as usize] < options.min_radius)
            .collect();
        if !thin.is_empty() {
            drop_offenders(&thin, &mut lines, &mut radii, &mut shells, &mut report);
        }
    }
    let indices: Vec<usize> = lines.iter().map(|(i, _)| *i).collect();
    let (mesh, _) = combine(&shells, options.groups, &indices);
    report.tubes = shells.len();
    report.fascicles = indices;
    report.radius = stats(&radii);
    report.radii = radii;
    report.vertices = mesh.vertices.len();
    report.triangles = mesh.len();
    if report.tubes == 0 {
        report
            .warnings
            .push("no fascicle could be made into a tube".to_string());
    }
    progress.advance(fascicles.lines.len() as u64);
    progress.end();
    Ok((mesh, report))
}

/// The lines of `fascicles` that can be made into tubes (those that reached the insertion, with
/// `complete_only`), cleaned for a tube of `options.radius`, with their fascicle numbers; the
/// others are counted in `report`.
fn cleaned_lines(fascicles: &Fascicles, options: &TubeOptions, report: &mut TubeReport) -> Lines {
    let r = options.radius;
    let cleaned: Vec<Candidate> = fascicles
        .lines
        .par_iter()
        .map(|line| {
            if options.complete_only && line.termination != Termination::ReachedInsertion {
                return Candidate::Incomplete;
            }
            if line.points.iter().any(|p| !p.is_finite()) {
                return Candidate::Degenerate;
            }
            match clean_polyline(&line.points, r, 0.5 * r) {
                Some(p) => Candidate::Line(p),
                None => Candidate::Degenerate,
            }
        })
        .collect();
    let mut kept: Lines = Vec::new();
    for (i, c) in cleaned.into_iter().enumerate() {
        match c {
            Candidate::Incomplete => report.dropped_incomplete += 1,
            Candidate::Degenerate => report.dropped_degenerate += 1,
            Candidate::Line(p) => kept.push((i, p)),
        }
    }
    kept
}

/// True when no point of `points` lies outside the surface by more than `tol`.
///
/// Only points near the surface need a signed-distance query: with `limit` at least the longest
/// segment, a point with no surface within `limit` whose predecessor is strictly inside is
/// inside too (a crossing on the segment between them would lie within `limit` of it), so
/// bounded queries suffice for all but a few points. O(n log T) for n points.
pub fn polyline_inside(points: &[DVec3], sd: &SignedDistance, tol: f64) -> bool {
    let limit = points
        .windows(2)
        .map(|w| w[0].distance(w[1]))
        .fold(tol.max(f64::MIN_POSITIVE), f64::max);
    let mut previous_inside = false;
    for &p in points {
        let d = match sd.signed_distance_within(p, limit) {
            Some(d) => d,
            None if previous_inside => continue,
            None => match sd.signed_distance(p) {
                Some(d) => d,
                None => return false,
            },
        };
        if d > tol {
            return false;
        }
        previous_inside = d < 0.0;
    }
    !points.is_empty()
}

enum Candidate {
    Incomplete,
    Degenerate,
    Line(Vec<DVec3>),
}

type Lines = Vec<(usize, Vec<DVec3>)>;

/// Selections after which [`select_inside`] checks every remaining line at once.
const LAZY_SELECTIONS: usize = 4;

/// At most `n` of `lines` well spread over their seeds (farthest-point selection, in input
/// order) that are all `inside` the surface. Only the picked lines are checked: a picked line
/// found outside is removed and the selection redone over the rest (a line that is never
/// picked does not change a farthest-point selection but through the first pick), so the
/// signed-distance queries of every other line are saved; after [`LAZY_SELECTIONS`] rounds
/// every remaining line is checked. Sets `dropped_unselected` (the caller counts the lines
/// found outside as the ones neither kept nor unselected).
fn select_inside(
    mut lines: Lines,
    n: usize,
    inside: &(dyn Fn(&[DVec3]) -> bool + Sync),
    report: &mut TubeReport,
) -> Lines {
    let mut verdict: Vec<Option<bool>> = vec![None; lines.len()];
    let mut round = 0;
    let pick = loop {
        round += 1;
        let seeds: Vec<DVec3> = lines.iter().map(|(_, p)| p[0]).collect();
        let mut pick = farthest_point_selection(&seeds, n);
        pick.sort_unstable();
        let unchecked: Vec<usize> = if round > LAZY_SELECTIONS {
            (0..lines.len()).filter(|&j| verdict[j].is_none()).collect()
        } else {
            pick.iter()
                .copied()
                .filter(|&j| verdict[j].is_none())
                .collect()
        };
        let found: Vec<bool> = unchecked.par_iter().map(|&j| inside(&lines[j].1)).collect();
        for (&j, v) in unchecked.iter().zip(found) {
            verdict[j] = Some(v);
        }
        if pick.iter().all(|&j| verdict[j] == Some(true)) {
            break pick;
        }
        let mut keep = verdict.iter().map(|v| *v != Some(false));
        lines.retain(|_| keep.next().unwrap_or(false));
        verdict.retain(|v| *v != Some(false));
    };
    // Lines found outside in the last round are neither picked nor unselected.
    let outside = verdict.iter().filter(|v| **v == Some(false)).count();
    report.dropped_unselected = lines.len() - pick.len() - outside;
    let mut next = pick.iter().peekable();
    lines
        .into_iter()
        .enumerate()
        .filter(|(j, _)| next.next_if_eq(&j).is_some())
        .map(|(_, line)| line)
        .collect()
}

/// Trims the lines to the surface and chooses the radii by clearance (see [`clearance`]).
fn fit_radii(
    kept: Lines,
    signed: Option<&SignedDistance>,
    options: &TubeOptions,
    mode: FitMode,
    report: &mut TubeReport,
    progress: &dyn Progress,
) -> Result<(Lines, Vec<f64>)> {
    let r = options.radius;
    let fitted: Vec<Option<(usize, Vec<DVec3>, f64)>> = kept
        .into_par_iter()
        .map(|(i, p)| match signed {
            None => Some((i, p, r)),
            Some(sd) => {
                // Depths beyond `cap` do not limit the radius; the line is inside (checked
                // above), so a point with no surface within `cap` is at least that deep.
                let cap = 2.0 * FIT_MARGIN * r + r;
                let (t, rk) = clearance::surface_fit(&p, r, |q| {
                    sd.signed_distance_within(q, cap).map_or(cap, |d| -d)
                })?;
                let t = clean_polyline(&t, rk, 0.5 * rk)?;
                Some((i, t, rk))
            }
        })
        .collect();
    check_cancelled(progress)?;
    let mut lines = Vec::new();
    let mut surface_r = Vec::new();
    for f in fitted {
        match f {
            Some((i, p, rk)) => {
                lines.push((i, p));
                surface_r.push(rk);
            }
            None => report.dropped_degenerate += 1,
        }
    }
    // Mutual clearance. Dropping thin tubes only widens the others' gaps, so the radii of the
    // rest stay valid; recomputing lets them grow back a little.
    let mut radii;
    let mut round = 0;
    loop {
        round += 1;
        let polylines: Vec<Vec<DVec3>> = lines.iter().map(|(_, p)| p.clone()).collect();
        let gaps = clearance::gaps_to_other_lines(&polylines, 2.0 * FIT_MARGIN * r);
        radii = surface_r
            .iter()
            .zip(&gaps)
            .map(|(&s, &g)| s.min(g / (2.0 * FIT_MARGIN)))
            .collect::<Vec<f64>>();
        let keep: Vec<bool> = radii
            .iter()
            .map(|&x| x >= options.min_radius && x > 0.0)
            .collect();
        let dropped = keep.iter().filter(|&&k| !k).count();
        if dropped == 0 {
            break;
        }
        report.dropped_too_thin += dropped;
        let mut k = keep.iter();
        lines.retain(|_| *k.next().unwrap_or(&true));
        let mut k = keep.iter();
        surface_r.retain(|_| *k.next().unwrap_or(&true));
        let mut k = keep.iter();
        radii.retain(|_| *k.next().unwrap_or(&true));
        if round >= 3 {
            break;
        }
    }
    if mode == FitMode::Common {
        let common = radii.iter().copied().fold(r, f64::min);
        radii.iter_mut().for_each(|x| *x = common);
    }
    Ok((lines, radii))
}

/// Removes the tubes listed in `offenders` (sorted) and says so in the report.
fn drop_offenders(
    offenders: &[u32],
    lines: &mut Lines,
    radii: &mut Vec<f64>,
    shells: &mut Vec<TriMesh>,
    report: &mut TubeReport,
) {
    for &o in offenders.iter().rev() {
        let o = o as usize;
        if o < lines.len() {
            report.warnings.push(format!(
                "fascicle {}: dropped, its tube could not be cleared of the others and the surface",
                lines[o].0
            ));
            lines.remove(o);
            radii.remove(o);
            shells.remove(o);
            report.dropped_too_thin += 1;
        }
    }
}

/// One mesh from the shells, and the shell index of every triangle.
fn combine(shells: &[TriMesh], groups: TubeGroups, indices: &[usize]) -> (TriMesh, Vec<u32>) {
    let mut mesh = TriMesh {
        groups: Vec::new(),
        ..TriMesh::default()
    };
    let mut shell_of = Vec::new();
    let single = mesh.group_index_or_insert("fibers");
    for (k, s) in shells.iter().enumerate() {
        let offset = mesh.vertices.len() as u32;
        mesh.vertices.extend_from_slice(&s.vertices);
        let g = match groups {
            TubeGroups::Single => single,
            TubeGroups::PerFascicle => {
                let name = format!("fascicle:{}", indices.get(k).copied().unwrap_or(k));
                mesh.groups.push(name);
                (mesh.groups.len() - 1) as u32
            }
        };
        for t in &s.triangles {
            mesh.triangles.push(t.map(|v| v + offset));
            mesh.face_groups.push(g);
            shell_of.push(k as u32);
        }
    }
    if groups == TubeGroups::PerFascicle && !shells.is_empty() {
        // The placeholder "fibers" group is unused: drop it and shift the indices.
        mesh.groups.remove(0);
        mesh.face_groups.iter_mut().for_each(|g| *g -= 1);
    }
    (mesh, shell_of)
}

fn stats(radii: &[f64]) -> RadiusStats {
    if radii.is_empty() {
        return RadiusStats::default();
    }
    RadiusStats {
        min: radii.iter().copied().fold(f64::INFINITY, f64::min),
        mean: radii.iter().sum::<f64>() / radii.len() as f64,
        max: radii.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{
        assert_closed_outward, capped_cylinder, components, fascicle, parallel_fascicles, straight,
    };
    use crate::Silent;

    fn muscle() -> TriMesh {
        capped_cylinder(5.0, 20.0, 48, 10)
    }

    fn shell_meshes(mesh: &TriMesh) -> Vec<TriMesh> {
        // Per-fascicle groups split the mesh back into shells.
        (0..mesh.groups.len() as u32)
            .map(|g| {
                let tris: Vec<[u32; 3]> = mesh
                    .triangles
                    .iter()
                    .zip(&mesh.face_groups)
                    .filter(|(_, &fg)| fg == g)
                    .map(|(t, _)| *t)
                    .collect();
                TriMesh::new(mesh.vertices.clone(), tris)
            })
            .collect()
    }

    #[test]
    fn every_tube_is_a_closed_outward_shell() {
        let mut lines = parallel_fascicles(5.0, 20.0, 1.5, 30);
        // A curved line and a line with duplicate points.
        lines.push(fascicle(
            (0..60)
                .map(|i| {
                    let a = i as f64 / 59.0 * 3.0;
                    DVec3::new(2.0 * a.cos(), 2.0 * a.sin(), 20.0 * i as f64 / 59.0)
                })
                .collect(),
            Termination::ReachedInsertion,
        ));
        let mut dup = straight(DVec3::new(-3.0, 0.5, 0.0), DVec3::new(-3.0, 0.5, 20.0), 10);
        dup.points.insert(3, dup.points[3]);
        dup.potential.insert(3, 0.5);
        dup.arc_length.insert(3, dup.arc_length[3]);
        lines.push(dup);
        let f = Fascicles { lines };
        let opts = TubeOptions {
            radius: 0.3,
            groups: TubeGroups::PerFascicle,
            ..TubeOptions::default()
        };
        let (mesh, rep) = tubes(&f, None, &opts, &Silent).unwrap();
        assert_eq!(rep.tubes, f.lines.len());
        assert_eq!(mesh.groups.len(), rep.tubes);
        assert_eq!(components(&mesh), rep.tubes);
        for (k, s) in shell_meshes(&mesh).iter().enumerate() {
            assert_closed_outward(s, &format!("tube {k}"));
        }
        assert_eq!(rep.radius.min, 0.3);
        assert!(mesh.group_index("fascicle:0").is_some());
    }

    #[test]
    fn incomplete_outside_and_degenerate_lines_are_dropped() {
        let m = muscle();
        let lines = vec![
            straight(DVec3::new(0.0, 0.0, 0.0), DVec3::new(0.0, 0.0, 20.0), 20),
            fascicle(
                vec![DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 5.0)],
                Termination::Stalled,
            ),
            straight(DVec3::new(4.0, 0.0, 1.0), DVec3::new(8.0, 0.0, 19.0), 20),
            straight(DVec3::ONE, DVec3::ONE, 3),
            fascicle(
                vec![DVec3::new(f64::NAN, 0.0, 0.0), DVec3::ONE],
                Termination::ReachedInsertion,
            ),
        ];
        let f = Fascicles { lines };
        let (mesh, rep) = tubes(&f, Some(&m), &TubeOptions::default(), &Silent).unwrap();
        assert_eq!(rep.tubes, 1);
        assert_eq!(rep.fascicles, vec![0]);
        assert_eq!(
            (
                rep.dropped_incomplete,
                rep.dropped_outside,
                rep.dropped_degenerate
            ),
            (1, 1, 2)
        );
        assert_closed_outward(&mesh, "the one tube");
        let keep_all = TubeOptions {
            complete_only: false,
            ..TubeOptions::default()
        };
        let (_, rep) = tubes(&f, Some(&m), &keep_all, &Silent).unwrap();
        assert_eq!(rep.tubes, 2);
    }

    #[test]
    fn selection_never_keeps_a_line_outside_and_counts_every_line() {
        // Inside the cylinder (radius 5, z 0..20): six lines near the axis. Outside: eight
        // lines far apart around it, which a farthest-point selection picks first, so the
        // selection is redone until past the lazy rounds.
        let m = muscle();
        let mut lines: Vec<crate::trace::Fascicle> = (0..6)
            .map(|k| {
                let a = k as f64;
                let p = DVec3::new(0.5 * a.cos(), 0.5 * a.sin(), 1.0);
                straight(p, p + DVec3::new(0.0, 0.0, 18.0), 20)
            })
            .collect();
        let outside: Vec<usize> = (0..8).map(|k| lines.len() + k).collect();
        lines.extend((0..8).map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 8.0;
            let p = DVec3::new(30.0 * a.cos(), 30.0 * a.sin(), 1.0);
            straight(p, p + DVec3::new(0.0, 0.0, 18.0), 20)
        }));
        let f = Fascicles { lines };
        let options = TubeOptions {
            max_fibers: Some(2),
            ..TubeOptions::default()
        };
        let (_, rep) = tubes(&f, Some(&m), &options, &Silent).unwrap();
        assert_eq!(rep.tubes, 2);
        assert!(
            rep.fascicles.iter().all(|i| !outside.contains(i)),
            "{:?}",
            rep.fascicles
        );
        assert_eq!(rep.dropped_outside, 8);
        assert_eq!(rep.dropped_unselected, 4);
        let with_all = TubeOptions {
            max_fibers: None,
            ..TubeOptions::default()
        };
        let (_, all) = tubes(&f, Some(&m), &with_all, &Silent).unwrap();
        assert_eq!((all.tubes, all.dropped_outside), (6, 8));
    }

    #[test]
    fn inside_test_by_continuity_matches_the_pointwise_test() {
        let m = muscle();
        let sd = SignedDistance::new(&m);
        let wavy = |amp: f64| -> Vec<DVec3> {
            (0..200)
                .map(|i| {
                    let z = 20.0 * i as f64 / 199.0;
                    DVec3::new(amp * (z * 0.7).sin(), 0.3, z)
                })
                .collect()
        };
        for amp in [0.0, 2.0, 4.8, 5.2, 7.0] {
            let p = wavy(amp);
            let pointwise = p.iter().all(|&q| sd.signed_distance(q).unwrap() <= 1e-9);
            assert_eq!(polyline_inside(&p, &sd, 1e-9), pointwise, "amplitude {amp}");
        }
        assert!(!polyline_inside(&[], &sd, 1e-9));
    }

    #[test]
    fn max_fibers_keeps_well_spread_lines() {
        let f = Fascicles {
            lines: parallel_fascicles(5.0, 20.0, 0.5, 5),
        };
        let opts = TubeOptions {
            radius: 0.1,
            max_fibers: Some(7),
            ..TubeOptions::default()
        };
        let (_, rep) = tubes(&f, None, &opts, &Silent).unwrap();
        assert_eq!(rep.tubes, 7);
        assert_eq!(rep.dropped_unselected, f.lines.len() - 7);
        let seeds: Vec<DVec3> = rep
            .fascicles
            .iter()
            .map(|&i| f.lines[i].points[0])
            .collect();
        let mut min_d = f64::INFINITY;
        for i in 0..seeds.len() {
            for j in i + 1..seeds.len() {
                min_d = min_d.min(seeds[i].distance(seeds[j]));
            }
        }
        assert!(min_d > 1.5, "seeds too close: {min_d}");
        assert!(rep.fascicles.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn fit_keeps_tubes_apart_and_inside() {
        let m = muscle();
        // Lines 1 mm apart with a requested radius of 1: they must shrink to below 0.5.
        let f = Fascicles {
            lines: parallel_fascicles(5.0, 20.0, 1.0, 25),
        };
        for mode in [FitMode::PerFascicle, FitMode::Common] {
            let opts = TubeOptions {
                radius: 1.0,
                fit: Some(mode),
                groups: TubeGroups::PerFascicle,
                ..TubeOptions::default()
            };
            let (mesh, rep) = tubes(&f, Some(&m), &opts, &Silent).unwrap();
            assert_eq!(rep.verified_clear, Some(true));
            assert_eq!(rep.tubes, f.lines.len(), "{:?}", rep.warnings);
            assert!(
                rep.radius.max < 0.5 && rep.radius.min > 0.2,
                "{:?}",
                rep.radius
            );
            if mode == FitMode::Common {
                assert_eq!(rep.radius.min, rep.radius.max);
            }
            // Independent check: no tube crosses another or the surface, all inside.
            let shell_of: Vec<u32> = mesh.face_groups.clone();
            let overlap = check_shells(&mesh, &shell_of, Some(&m));
            assert!(overlap.is_clear(), "{overlap:?}");
            for s in shell_meshes(&mesh) {
                assert_closed_outward(&s, "fitted tube");
            }
        }
    }

    #[test]
    fn fit_without_margin_would_cross_but_fitted_does_not() {
        // Two lines 0.8 apart with radius 0.5 cross; fit separates them.
        let f = Fascicles {
            lines: vec![
                straight(DVec3::new(0.0, 0.0, 0.0), DVec3::new(0.0, 0.0, 20.0), 21),
                straight(DVec3::new(0.8, 0.0, 0.0), DVec3::new(0.8, 0.0, 20.0), 21),
            ],
        };
        let plain = TubeOptions {
            radius: 0.5,
            groups: TubeGroups::PerFascicle,
            ..TubeOptions::default()
        };
        let (mesh, _) = tubes(&f, None, &plain, &Silent).unwrap();
        assert!(!check_shells(&mesh, &mesh.face_groups.clone(), None).is_clear());
        let fitted = TubeOptions {
            fit: Some(FitMode::PerFascicle),
            ..plain
        };
        let (mesh, rep) = tubes(&f, Some(&muscle()), &fitted, &Silent).unwrap();
        assert!(check_shells(&mesh, &mesh.face_groups.clone(), Some(&muscle())).is_clear());
        assert!(
            (rep.radius.max - 0.8 / (2.0 * FIT_MARGIN)).abs() < 1e-9,
            "{:?}",
            rep.radius
        );
        // The ends were trimmed off the caps.
        assert!(mesh.vertices.iter().all(|v| v.z > 0.5 && v.z < 19.5));
        // A minimum radius above what fits drops both.
        let strict = TubeOptions {
            min_radius: 0.45,
            ..fitted
        };
        let (_, rep) = tubes(&f, Some(&muscle()), &strict, &Silent).unwrap();
        assert_eq!((rep.tubes, rep.dropped_too_thin), (0, 2));
        assert!(!rep.warnings.is_empty());
    }

    #[test]
    fn bad_options_are_refused() {
        let f = Fascicles::default();
        for o in [
            TubeOptions {
                radius: 0.0,
                ..TubeOptions::default()
            },
            TubeOptions {
                radius: f64::NAN,
                ..TubeOptions::default()
            },
            TubeOptions {
                sides: 2,
                ..TubeOptions::default()
            },
            TubeOptions {
                min_radius: -1.0,
                ..TubeOptions::default()
            },
        ] {
            assert!(tubes(&f, None, &o, &Silent).is_err());
        }
        let (m, rep) = tubes(&f, None, &TubeOptions::default(), &Silent).unwrap();
        assert!(m.is_empty() && rep.tubes == 0);
    }

    #[test]
    fn output_is_identical_for_any_thread_count() {
        let f = Fascicles {
            lines: parallel_fascicles(5.0, 20.0, 1.0, 25),
        };
        let opts = TubeOptions {
            radius: 1.0,
            fit: Some(FitMode::PerFascicle),
            ..TubeOptions::default()
        };
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let a = one.install(|| tubes(&f, Some(&muscle()), &opts, &Silent).unwrap());
        let b = tubes(&f, Some(&muscle()), &opts, &Silent).unwrap();
        assert_eq!(a.0, b.0);
        assert_eq!(a.1, b.1);
    }
}
