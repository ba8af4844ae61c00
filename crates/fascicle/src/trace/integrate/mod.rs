//! Integration of one streamline of the fiber field, from a start point to the target
//! attachment.
//!
//! The fiber direction is the continuous recovered nodal gradient `g` (optionally made
//! tangent to the free surface at its nodes, [`super::boundary_gradient`]) interpolated
//! barycentrically in the containing tet, normalised: `dx/ds = ∓g/|g|` (minus downstream,
//! towards the insertion; plus upstream, towards the origin), so the parameter `s` is arc
//! length in mm. It is integrated with the embedded Runge–Kutta pair of Dormand & Prince,
//! "A family of embedded Runge-Kutta formulae" (J. Comp. Appl. Math. 6, 1980), 5th order
//! with a 4th-order error estimate, first same as last; the step is accepted when the
//! estimated local error is below the tolerance (in mm) and resized by the usual
//! `0.9 (tol/err)^(1/5)` rule (Hairer, Nørsett & Wanner, *Solving ODEs I*, II.4).
//!
//! Stage points that fall just outside the mesh use the linear extension of the boundary tet
//! where the point walk stopped, so steps near the boundary stay well defined. A step whose
//! stages were all inside the mesh is inside; any other accepted step is followed as a
//! straight chord through the tets ([`Locator::walk_segment`]), and, when the chord leaves
//! the mesh, as eight chords along its cubic Hermite curve:
//! - a chord that leaves through a face of the target attachment ends the line there, at the
//!   point where the step's cubic Hermite curve crosses the face's plane (found by bisection):
//!   lines end exactly on the insertion;
//! - a chord that leaves elsewhere while the step's curve stays inside (its end and midpoint
//!   are in the mesh: a curved line along a concave wall) is accepted as it is;
//! - a step that does leave through the free surface at a shallow angle (the field is tangent
//!   to the free surface, so these are discretisation effects) *slides*: the rest of the step
//!   is projected onto the exit face, at most the face's size (turning onto the next free
//!   face where it crosses a convex edge of the faceted wall), and the line continues just
//!   inside with a step no longer than the slide; a steep exit, or one through the other
//!   attachment, ends the line as [`Termination::LeftVolume`] at the exit point.
//!
//! Output points are taken from the steps' cubic Hermite interpolants at equal arc-length
//! spacing, so polylines are smooth, evenly sampled and never have a segment longer than the
//! requested maximum, whatever the step sizes were. Cost: O(steps), each step seven field
//! evaluations with an O(1) walk from the step's tet.

use std::borrow::Cow;

use glam::DVec3;

mod crossing;
mod progress;

use crossing::{AfterCrossing, CurveEnd, CurveStep};
use progress::ProgressWatch;

use super::attachment::AttachmentFaces;
use super::boundary_gradient::tangential_boundary_gradient;
use super::locate::{Locator, SegmentEnd};
use super::Termination;
use crate::error::{Error, Result};
use crate::field::Field;
use crate::geom::Label;
use crate::volume::topology::opposite_face;
use crate::volume::TetMesh;

/// Numerical parameters of one streamline, in mm (see [`super::TraceOptions`] for defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepControl {
    /// Largest accepted local error of a step, mm.
    pub tolerance: f64,
    /// Largest step, mm.
    pub max_step: f64,
    /// Smallest step, mm: a step this short is accepted whatever its error estimate.
    pub min_step: f64,
    /// Largest distance between consecutive output points, mm.
    pub max_segment: f64,
    /// Arc length after which the line stops as [`Termination::TooLong`], mm.
    pub max_length: f64,
    /// Number of step attempts after which the line stops as [`Termination::TooLong`].
    pub max_steps: usize,
    /// Sine of the steepest angle (to the face plane) at which a line crossing the free
    /// surface slides along it instead of leaving the volume.
    pub max_slide_sine: f64,
}

/// Which way along the field a line runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Along `-g`, from the origin towards the insertion.
    Downstream,
    /// Along `+g`, towards the origin.
    Upstream,
}

impl Direction {
    fn sign(self) -> f64 {
        match self {
            Direction::Downstream => -1.0,
            Direction::Upstream => 1.0,
        }
    }

    /// The attachment the line runs to.
    pub fn target(self) -> Label {
        match self {
            Direction::Downstream => Label::Insertion,
            Direction::Upstream => Label::Origin,
        }
    }
}

/// Step counts of one or many lines (integers: sums are independent of the order).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct StepStats {
    pub accepted: u64,
    pub rejected: u64,
    /// Steps that crossed the free surface and slid along it.
    pub slides: u64,
}

impl StepStats {
    /// The sum of two counts.
    pub fn plus(self, o: StepStats) -> StepStats {
        StepStats {
            accepted: self.accepted + o.accepted,
            rejected: self.rejected + o.rejected,
            slides: self.slides + o.slides,
        }
    }
}

/// One integrated line: points from the start point to the end, with the potential at each.
#[derive(Debug, Clone, PartialEq)]
pub struct Streamline {
    pub points: Vec<DVec3>,
    pub potential: Vec<f64>,
    pub termination: Termination,
    pub stats: StepStats,
}

// Dormand–Prince 5(4) coefficients.
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// Consecutive steps that advance less than this fraction of the largest step count as
/// making no progress; this many in a row stop the line as stalled.
const IDLE_FRACTION: f64 = 1e-6;
const MAX_IDLE: u32 = 32;

/// A trial step: its 5th-order end point, the error estimate and the velocity at the end.
struct Trial {
    end: DVec3,
    error: f64,
    k7: DVec3,
    /// The tet holding `end` (when `inside`).
    end_tet: u32,
    /// True when every stage point and the end were inside the mesh.
    inside: bool,
}

/// The cubic Hermite curve of a step from `y0` to `y1` with end velocities `f0`, `f1` and
/// parameter `θ` in [0, 1] over a step of length `h`.
#[derive(Debug, Clone, Copy)]
struct Hermite {
    y0: DVec3,
    y1: DVec3,
    f0: DVec3,
    f1: DVec3,
    h: f64,
}

impl Hermite {
    fn at(&self, t: f64) -> DVec3 {
        let t2 = t * t;
        let t3 = t2 * t;
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        self.y0 * h00 + self.f0 * (h10 * self.h) + self.y1 * h01 + self.f1 * (h11 * self.h)
    }

    /// The parameter in `[lo, hi]` where the curve crosses the plane through `q` with normal
    /// `n` from the inside (`n·(y-q) <= 0`) to the outside, by the Illinois variant of
    /// regula falsi (the distance to the plane is a cubic in the parameter: a few iterations
    /// reach rounding level); `fallback` when the ends do not bracket a crossing.
    fn crossing(&self, n: DVec3, q: DVec3, lo: f64, hi: f64, fallback: f64) -> f64 {
        let side = |t: f64| n.dot(self.at(t) - q);
        let (mut a, mut b) = (lo, hi);
        let (mut fa, mut fb) = (side(a), side(b));
        if !(fa <= 0.0 && fb > 0.0) {
            return fallback;
        }
        let mut kept = 0i8;
        for _ in 0..100 {
            let c = (a * fb - b * fa) / (fb - fa);
            if !(c > a && c < b) || b - a <= 1e-15 {
                break;
            }
            let fc = side(c);
            if fc > 0.0 {
                (b, fb) = (c, fc);
                if kept == -1 {
                    fa *= 0.5;
                }
                kept = -1;
            } else {
                (a, fa) = (c, fc);
                if kept == 1 {
                    fb *= 0.5;
                }
                kept = 1;
            }
            if fc == 0.0 {
                return c;
            }
        }
        // The bracket end nearer the plane (the scaled values are not the true ones).
        if side(a).abs() < side(b).abs() {
            a
        } else {
            b
        }
    }
}

/// Integrates streamlines of one field (see the module documentation).
#[derive(Debug, Clone)]
pub struct Integrator<'a> {
    field: &'a Field,
    /// The nodal gradient traced: the field's, or its tangential version at the free
    /// surface.
    gradient: Cow<'a, [DVec3]>,
    /// The one potential of every node of the origin and of the insertion faces, when each
    /// attachment has one (Dirichlet conditions): `[origin, insertion]`.
    attachment_levels: [Option<f64>; 2],
    /// The origin and insertion faces with a BVH each, to land lines that stop next to them.
    landings: [AttachmentFaces; 2],
    /// Largest minus smallest finite potential.
    potential_span: f64,
    locator: &'a Locator<'a>,
    control: StepControl,
    /// Gradients at most this long count as a vanished field.
    gradient_floor: f64,
}

/// The points collected along a line at equal arc-length spacing.
struct Samples {
    points: Vec<DVec3>,
    potential: Vec<f64>,
    /// Arc length of the next sample.
    next: f64,
    spacing: f64,
    /// The last sample is dropped when the end comes closer than this.
    merge: f64,
}

impl Samples {
    fn new(start: DVec3, potential: f64, max_segment: f64) -> Self {
        let mut points = Vec::with_capacity(64);
        let mut values = Vec::with_capacity(64);
        points.push(start);
        values.push(potential);
        Samples {
            points,
            potential: values,
            spacing: max_segment * (1.0 - 1e-3),
            merge: max_segment * 1e-3,
            next: max_segment * (1.0 - 1e-3),
        }
    }
}

impl<'a> Integrator<'a> {
    /// An integrator over `field`, locating points with `locator` (built on `field.mesh`);
    /// with `tangential_boundary` the gradient's normal part is removed at the free surface
    /// first ([`tangential_boundary_gradient`]). Errors when the field's potential or
    /// gradient do not have one value per node, or the locator belongs to a mesh of another
    /// size.
    pub fn new(
        field: &'a Field,
        locator: &'a Locator<'a>,
        control: StepControl,
        tangential_boundary: bool,
    ) -> Result<Self> {
        let n = field.mesh.nodes.len();
        if field.potential.len() != n || field.gradient.len() != n {
            return Err(Error::input(format!(
                "the field has {} potential and {} gradient values for {n} nodes",
                field.potential.len(),
                field.gradient.len()
            )));
        }
        if locator.mesh.tets.len() != field.mesh.tets.len() || locator.mesh.nodes.len() != n {
            return Err(Error::input(
                "the point locator was built on another mesh than the field's",
            ));
        }
        let largest = field
            .gradient
            .iter()
            .map(|g| g.length())
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max);
        let gradient = if tangential_boundary {
            Cow::Owned(tangential_boundary_gradient(&field.mesh, &field.gradient))
        } else {
            Cow::Borrowed(&field.gradient[..])
        };
        let attachment_levels = [Label::Origin, Label::Insertion]
            .map(|label| attachment_level(&field.mesh, &field.potential, label));
        let landings =
            [Label::Origin, Label::Insertion].map(|label| AttachmentFaces::new(&field.mesh, label));
        let (lo, hi) = field
            .potential
            .iter()
            .filter(|u| u.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &u| {
                (lo.min(u), hi.max(u))
            });
        Ok(Integrator {
            field,
            gradient,
            attachment_levels,
            landings,
            potential_span: (hi - lo).max(0.0),
            locator,
            control,
            gradient_floor: largest * 1e-10,
        })
    }

    /// True when the boundary face `local_face` of tet `t` lies on the level set of the
    /// target attachment: all three nodes carry its Dirichlet potential. Such a free face
    /// belongs to the discrete attachment (the lattice mesher rounds the rim of a cap onto
    /// side faces), and the field ends on it as on the attachment itself.
    fn on_target_level(&self, t: u32, local_face: usize, dir: Direction) -> bool {
        let level = match dir {
            Direction::Downstream => self.attachment_levels[1],
            Direction::Upstream => self.attachment_levels[0],
        };
        let Some(level) = level else {
            return false;
        };
        let Some(tet) = self.field.mesh.tets.get(t as usize) else {
            return false;
        };
        opposite_face(*tet, local_face)
            .iter()
            .all(|&v| self.field.potential.get(v as usize) == Some(&level))
    }

    /// The step control in use.
    pub fn control(&self) -> &StepControl {
        &self.control
    }

    /// The recovered gradient interpolated at `p`, located from tet `hint` (extrapolated from
    /// the nearest boundary tet outside the mesh), with the tet used.
    pub fn gradient_at(&self, p: DVec3, hint: u32) -> (DVec3, u32) {
        let hit = self.locator.locate(p, hint);
        let tet = self.field.mesh.tets[hit.tet as usize];
        let g = (0..4)
            .map(|i| self.gradient[tet[i] as usize] * hit.bary[i])
            .sum();
        (g, hit.tet)
    }

    /// The P1 potential at `p`, located from tet `hint` (extrapolated outside the mesh).
    pub fn potential_at(&self, p: DVec3, hint: u32) -> f64 {
        self.potential_hit(p, hint).0
    }

    /// The P1 potential at `p` and the tet used.
    fn potential_hit(&self, p: DVec3, hint: u32) -> (f64, u32) {
        let hit = self.locator.locate(p, hint);
        let tet = self.field.mesh.tets[hit.tet as usize];
        let u = (0..4)
            .map(|i| self.field.potential[tet[i] as usize] * hit.bary[i])
            .sum();
        (u, hit.tet)
    }

    /// The unit fiber direction at `p` for direction `sign`, located from tet `hint`, with
    /// the tet used and whether `p` is inside it; `None` where the field vanishes.
    fn velocity(&self, p: DVec3, hint: u32, sign: f64) -> Option<(DVec3, u32, bool)> {
        let hit = self.locator.locate(p, hint);
        let tet = self.field.mesh.tets[hit.tet as usize];
        let g: DVec3 = (0..4)
            .map(|i| self.gradient[tet[i] as usize] * hit.bary[i])
            .sum();
        let len = g.length();
        (len > self.gradient_floor && len.is_finite())
            .then(|| (g * (sign / len), hit.tet, hit.inside))
    }

    /// One Dormand–Prince step of length `h` from `x` (in tet `tet`) with `k1` the velocity
    /// at `x`; `None` when the field vanishes at a stage. Each stage is located from the tet
    /// of the one before.
    fn step(&self, x: DVec3, tet: u32, k1: DVec3, h: f64, sign: f64) -> Option<Trial> {
        let (k2, t2, i2) = self.velocity(x + k1 * (h * A21), tet, sign)?;
        let (k3, t3, i3) = self.velocity(x + (k1 * A31 + k2 * A32) * h, t2, sign)?;
        let (k4, t4, i4) = self.velocity(x + (k1 * A41 + k2 * A42 + k3 * A43) * h, t3, sign)?;
        let p5 = x + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h;
        let (k5, t5, i5) = self.velocity(p5, t4, sign)?;
        let p6 = x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h;
        let (k6, t6, i6) = self.velocity(p6, t5, sign)?;
        let end = x + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * h;
        let (k7, end_tet, i7) = self.velocity(end, t6, sign)?;
        let error = ((k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h).length();
        Some(Trial {
            end,
            error,
            k7,
            end_tet,
            inside: i2 && i3 && i4 && i5 && i6 && i7,
        })
    }

    /// Adds the samples of a step's curve with arc length below `s0 + h * until`.
    fn sample_curve(&self, out: &mut Samples, curve: &Hermite, s0: f64, until: f64, tet: u32) {
        let end = s0 + curve.h * until;
        let mut hint = tet;
        while out.next < end {
            let p = curve.at((out.next - s0) / curve.h);
            let (u, t) = self.potential_hit(p, hint);
            hint = t;
            out.potential.push(u);
            out.points.push(p);
            out.next += out.spacing;
        }
    }

    /// Adds the samples along the polyline `path` starting at arc length `s0`.
    fn sample_path(&self, out: &mut Samples, path: &[DVec3], s0: f64, tet: u32) {
        let mut s = s0;
        for w in path.windows(2) {
            let len = w[0].distance(w[1]);
            while len > 0.0 && out.next < s + len {
                let p = w[0].lerp(w[1], (out.next - s) / len);
                out.potential.push(self.potential_at(p, tet));
                out.points.push(p);
                out.next += out.spacing;
            }
            s += len;
        }
    }

    /// Closes the line at `end` (in or near tet `tet`).
    fn finish(
        &self,
        mut out: Samples,
        end: DVec3,
        tet: u32,
        termination: Termination,
        stats: StepStats,
    ) -> Streamline {
        if let Some(&last) = out.points.last() {
            if out.points.len() > 1 && last.distance(end) < out.merge {
                out.points.pop();
                out.potential.pop();
            }
        }
        if out.points.last() != Some(&end) {
            out.potential.push(self.potential_at(end, tet));
            out.points.push(end);
        }
        Streamline {
            points: out.points,
            potential: out.potential,
            termination,
            stats,
        }
    }

    /// Integrates the streamline from `start` (inside tet `start_tet`) in direction `dir`
    /// (see the module documentation). The first point is `start`; the last is on the target
    /// attachment for [`Termination::ReachedInsertion`], otherwise where the line stopped.
    ///
    /// A line that stops short (stalled, too long or out through the free surface) within
    /// [`LANDING_EDGES`] mean edges of the target attachment is ended on the attachment's
    /// closest point: the lattice mesher rounds the rim of a cap, and near a rim the discrete
    /// field can turn into the wall for the last fraction of a cell, where the exact field
    /// ends on the attachment. The same holds under the flux condition, where the landed
    /// potential is the field's at that point (its attachments are not equipotential): there
    /// lines arriving along the free wall at the rim stalled within a fraction of a cell of
    /// the insertion (the cut biceps lost 3.7% of its lines so). A line is stopped for landing when it spends a window of
    /// [`PROGRESS_WINDOW`] steps next to the target within [`LANDING_POTENTIAL`] of its
    /// potential, and any line that advances less than a mean edge in [`CRAWL_WINDOWS`] such
    /// windows (crawling along a wall) stops as stalled, so a failing line costs at most a few windows.
    pub fn trace(&self, start: DVec3, start_tet: u32, dir: Direction) -> Streamline {
        let mut line = self.trace_unlanded(start, start_tet, dir);
        if line.termination != Termination::ReachedInsertion {
            self.land(&mut line, dir);
        }
        line
    }

    /// Ends `line` on the target attachment when it stopped next to it (see [`Self::trace`]).
    fn land(&self, line: &mut Streamline, dir: Direction) {
        let Some(&end) = line.points.last() else {
            return;
        };
        let Some((q, level)) = self.landing_point(end, dir) else {
            return;
        };
        if q != end {
            line.points.push(q);
            line.potential.push(level);
        }
        line.termination = Termination::ReachedInsertion;
    }

    /// Index of the target attachment of `dir` in `attachment_levels` and `landings`.
    fn target_side(dir: Direction) -> usize {
        match dir {
            Direction::Downstream => 1,
            Direction::Upstream => 0,
        }
    }

    /// True when potential `u` is within [`LANDING_POTENTIAL`] of the target's level.
    fn at_level(&self, u: f64, dir: Direction) -> bool {
        self.attachment_levels[Self::target_side(dir)]
            .is_some_and(|level| (u - level).abs() <= LANDING_POTENTIAL * self.potential_span)
    }

    /// The closest point of the target attachment to `p` and its potential, when `p` lies
    /// within [`LANDING_EDGES`] mean edges of its faces: the target's level under a Dirichlet
    /// condition, the field's potential there under a flux condition (whose attachments are
    /// not equipotential).
    fn landing_point(&self, p: DVec3, dir: Direction) -> Option<(DVec3, f64)> {
        let side = Self::target_side(dir);
        let reach = LANDING_EDGES * self.locator.edge_length();
        let q = self.landings[side].closest_within(p, reach)?;
        let level = match self.attachment_levels[side] {
            Some(level) => level,
            None => {
                let hit = self.locator.locate_bvh(q)?;
                self.potential_at(q, hit.tet)
            }
        };
        Some((q, level))
    }

    fn trace_unlanded(&self, start: DVec3, start_tet: u32, dir: Direction) -> Streamline {
        let c = self.control;
        let sign = dir.sign();
        let mut stats = StepStats::default();
        let mut out = Samples::new(start, self.potential_at(start, start_tet), c.max_segment);
        let (mut x, mut tet, mut s) = (start, start_tet, 0.0f64);
        let Some((mut k1, _, _)) = self.velocity(x, tet, sign) else {
            return self.finish(out, x, tet, Termination::Stalled, stats);
        };
        let mut h = (0.5 * self.locator.edge_length()).clamp(c.min_step, c.max_step);
        let mut attempts = 0usize;
        let mut idle = 0u32;
        let mut watch = ProgressWatch::default();
        loop {
            if s >= c.max_length || attempts >= c.max_steps {
                return self.finish(out, x, tet, Termination::TooLong, stats);
            }
            if attempts % PROGRESS_WINDOW == 0 && watch.stalled(self, x, tet, s, attempts, dir) {
                return self.finish(out, x, tet, Termination::Stalled, stats);
            }
            attempts += 1;
            let Some(trial) = self.step(x, tet, k1, h, sign) else {
                if h > c.min_step {
                    h = (h * 0.25).max(c.min_step);
                    stats.rejected += 1;
                    continue;
                }
                return self.finish(out, x, tet, Termination::Stalled, stats);
            };
            let ratio = if trial.error > 0.0 {
                0.9 * (c.tolerance / trial.error).powf(0.2)
            } else {
                5.0
            };
            if trial.error > c.tolerance && h > c.min_step {
                h = (h * ratio.clamp(0.2, 1.0)).max(c.min_step);
                stats.rejected += 1;
                continue;
            }
            let next_h = (h * ratio.clamp(0.2, 5.0)).clamp(c.min_step, c.max_step);
            let curve = Hermite {
                y0: x,
                y1: trial.end,
                f0: k1,
                f1: trial.k7,
                h,
            };
            // Away from the boundary every stage was inside: the step is. Otherwise the chord
            // decides, and a chord that leaves the mesh makes the curve be followed closely.
            let end = if trial.inside {
                CurveEnd::Inside { tet: trial.end_tet }
            } else {
                match self.locator.walk_segment(tet, x, trial.end) {
                    SegmentEnd::Inside { tet } => CurveEnd::Inside { tet },
                    SegmentEnd::Crossed { .. } => self.walk_curve(&curve, tet),
                }
            };
            match end {
                CurveEnd::Inside { tet: next_tet } => {
                    self.sample_curve(&mut out, &curve, s, 1.0, tet);
                    stats.accepted += 1;
                    idle = if h < IDLE_FRACTION * c.max_step {
                        idle + 1
                    } else {
                        0
                    };
                    if idle > MAX_IDLE {
                        return self.finish(out, trial.end, next_tet, Termination::Stalled, stats);
                    }
                    (x, tet, s, k1, h) = (trial.end, next_tet, s + h, trial.k7, next_h);
                }
                CurveEnd::Crossed(crossing) => {
                    let step = CurveStep {
                        curve: &curve,
                        s,
                        tet,
                        end: trial.end,
                    };
                    let (next, next_tet, advance) =
                        match self.after_crossing(&mut out, &mut stats, &step, crossing, dir) {
                            AfterCrossing::End {
                                at,
                                tet,
                                termination,
                            } => return self.finish(out, at, tet, termination, stats),
                            AfterCrossing::Slid { next, tet, advance } => (next, tet, advance),
                        };
                    stats.slides += 1;
                    idle = if advance < IDLE_FRACTION * c.max_step {
                        idle + 1
                    } else {
                        0
                    };
                    let Some((v, _, _)) = self.velocity(next, next_tet, sign) else {
                        return self.finish(out, next, next_tet, Termination::Stalled, stats);
                    };
                    if idle > MAX_IDLE {
                        return self.finish(out, next, next_tet, Termination::Stalled, stats);
                    }
                    (x, tet, s, k1) = (next, next_tet, s + advance, v);
                    h = h.min(advance.max(c.min_step));
                }
            }
        }
    }
}

/// The potential shared by every node of the faces labelled `label`, or `None` when they
/// differ (a flux condition) or there are none. O(faces).
fn attachment_level(mesh: &TetMesh, potential: &[f64], label: Label) -> Option<f64> {
    let mut level = None;
    for (f, _) in mesh
        .faces
        .iter()
        .zip(&mesh.face_label)
        .filter(|(_, &l)| l == label)
    {
        for &v in f {
            let u = *potential.get(v as usize)?;
            match level {
                None => level = Some(u),
                Some(l) if l == u => {}
                Some(_) => return None,
            }
        }
    }
    level
}

/// A line may be landed on its target when its potential is within this fraction of the
/// potential span of the target's level (see [`Integrator::trace`]).
pub const LANDING_POTENTIAL: f64 = 0.02;
/// ... and within this many mean edge lengths of the target faces.
pub const LANDING_EDGES: f64 = 1.5;
/// Step attempts between checks that a line still makes progress in potential.
pub const PROGRESS_WINDOW: usize = 64;
/// A line that advances less than a mean edge over this many windows is crawling (stalled):
/// long enough for a line through the finest cells of a graded mesh, where steps are a
/// fraction of a small cell and many are rejected at the wall.
pub const CRAWL_WINDOWS: usize = 4;
