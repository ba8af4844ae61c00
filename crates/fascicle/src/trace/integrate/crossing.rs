//! A step that leaves the mesh: its curve followed as chords through the tets, and what the
//! line does at the exit (ends on the target, leaves the volume, or slides along the free
//! surface; see the parent module's documentation).

use glam::DVec3;

use super::{Direction, Hermite, Integrator, Samples, StepStats};
use crate::geom::Label;
use crate::trace::locate::SegmentEnd;
use crate::trace::Termination;

/// Chords per step when a step's curve is followed through the mesh.
const CURVE_CHORDS: usize = 8;

/// Where a step's curve, followed as [`CURVE_CHORDS`] chords, first leaves the mesh.
#[derive(Debug, Clone, Copy)]
pub(super) enum CurveEnd {
    /// The curve stays inside; `tet` holds its end.
    Inside { tet: u32 },
    /// The curve leaves the mesh.
    Crossed(Crossing),
}

/// Where a curve leaves the mesh: the chord from `a` (curve parameter `lo`) to `b` (parameter
/// `hi`) leaves through local face `local_face` of `tet` at fraction `u` of the chord.
#[derive(Debug, Clone, Copy)]
pub(super) struct Crossing {
    pub(super) tet: u32,
    pub(super) local_face: usize,
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) u: f64,
    pub(super) a: DVec3,
    pub(super) b: DVec3,
}

/// An accepted step along `curve` from arc length `s` in `tet`, whose trial ended at `end`.
pub(super) struct CurveStep<'c> {
    pub(super) curve: &'c Hermite,
    pub(super) s: f64,
    pub(super) tet: u32,
    pub(super) end: DVec3,
}

/// How a line goes on from a step that left the mesh.
pub(super) enum AfterCrossing {
    /// It ends at `at` in `tet`.
    End {
        at: DVec3,
        tet: u32,
        termination: Termination,
    },
    /// It slid along the free surface (or backed off inside) to `next` in `tet`, `advance`
    /// along.
    Slid { next: DVec3, tet: u32, advance: f64 },
}

impl Integrator<'_> {
    /// Follows a step's curve from tet `tet` as [`CURVE_CHORDS`] chords (see [`CurveEnd`]).
    pub(super) fn walk_curve(&self, curve: &Hermite, tet: u32) -> CurveEnd {
        let mut t = tet;
        let mut a = curve.y0;
        for k in 0..CURVE_CHORDS {
            let lo = k as f64 / CURVE_CHORDS as f64;
            let hi = (k + 1) as f64 / CURVE_CHORDS as f64;
            let b = if k + 1 == CURVE_CHORDS {
                curve.y1
            } else {
                curve.at(hi)
            };
            match self.locator.walk_segment(t, a, b) {
                SegmentEnd::Inside { tet } => {
                    t = tet;
                    a = b;
                }
                SegmentEnd::Crossed {
                    tet,
                    local_face,
                    t: u,
                    ..
                } => {
                    return CurveEnd::Crossed(Crossing {
                        tet,
                        local_face: local_face as usize,
                        lo,
                        hi,
                        u,
                        a,
                        b,
                    })
                }
            }
        }
        CurveEnd::Inside { tet: t }
    }

    /// Longest edge of local face `i` of tet `t`.
    pub(super) fn face_size(&self, t: u32, i: usize) -> f64 {
        let f = crate::volume::topology::opposite_face(self.field.mesh.tets[t as usize], i);
        let [a, b, c] = f.map(|v| self.field.mesh.nodes[v as usize]);
        a.distance(b).max(b.distance(c)).max(c.distance(a))
    }

    /// After a step's curve left through the free surface at `exit` (on a face of
    /// `exit_tet` with outward normal `n` and size `reach`), heading for `end`: the rest of
    /// the step projected onto the face (at most `reach` long), nudged inside. Where that
    /// projection leaves the mesh across a convex edge of the free surface, it turns there
    /// onto the next free face ([`Self::turn_at_edge`]), so a line along a faceted wall keeps
    /// moving; only when neither stays in the mesh is it the exit point itself.
    pub(super) fn slide(
        &self,
        exit: DVec3,
        exit_tet: u32,
        end: DVec3,
        n: DVec3,
        reach: f64,
    ) -> Option<(DVec3, u32)> {
        let nudge = n * (1e-6 * self.locator.edge_length());
        let rest = end - exit;
        let mut tangential = rest - n * rest.dot(n);
        let len = tangential.length();
        if len > reach {
            tangential *= reach / len;
        }
        let along = exit + tangential - nudge;
        match self.locator.walk_segment(exit_tet, exit, along) {
            SegmentEnd::Inside { tet } => return Some((along, tet)),
            SegmentEnd::Crossed {
                tet, local_face, t, ..
            } => {
                if let Some(turned) =
                    self.turn_at_edge(exit, exit_tet, tangential, n, tet, local_face, t)
                {
                    return Some(turned);
                }
            }
        }
        let back = exit - nudge;
        match self.locator.walk_segment(exit_tet, exit, back) {
            SegmentEnd::Inside { tet } => Some((back, tet)),
            SegmentEnd::Crossed { .. } => None,
        }
    }

    /// A slide from `exit` along `tangential` (in the plane of a face with normal `n`) that
    /// crossed free face `local_face` of `tet` at parameter `t`: the rest projected onto that
    /// face from the crossing, nudged inside both faces, or the crossing point itself.
    #[allow(clippy::too_many_arguments)]
    fn turn_at_edge(
        &self,
        exit: DVec3,
        exit_tet: u32,
        tangential: DVec3,
        n: DVec3,
        tet: u32,
        local_face: u8,
        t: f64,
    ) -> Option<(DVec3, u32)> {
        let local_face = usize::from(local_face);
        if self.locator.boundary_label(tet, local_face) != Some(Label::Free) {
            return None;
        }
        let (n2, _) = self.locator.face_plane(tet, local_face);
        let inward = -(n + n2).normalize_or_zero() * (1e-6 * self.locator.edge_length());
        let corner = exit + tangential * t;
        let rest = tangential * (1.0 - t);
        let onward = corner + (rest - n2 * rest.dot(n2));
        [onward + inward, corner + inward]
            .into_iter()
            .find_map(|c| match self.locator.walk_segment(exit_tet, exit, c) {
                SegmentEnd::Inside { tet } => Some((c, tet)),
                SegmentEnd::Crossed { .. } => None,
            })
    }

    /// Where a line goes from an accepted step (`step`) whose curve leaves the mesh at
    /// `crossing`: it reaches the target (through its faces or at its level), leaves the
    /// volume (through another attachment, or steeply through the free surface), slides along
    /// the free surface, or backs off to the middle of the curve's inside part.
    pub(super) fn after_crossing(
        &self,
        out: &mut Samples,
        stats: &mut StepStats,
        step: &CurveStep,
        crossing: Crossing,
        dir: Direction,
    ) -> AfterCrossing {
        let Crossing {
            tet: exit_tet,
            local_face,
            lo,
            hi,
            u,
            a,
            b,
        } = crossing;
        let (curve, s, tet) = (step.curve, step.s, step.tet);
        let end = |at: DVec3, tet: u32, termination: Termination| AfterCrossing::End {
            at,
            tet,
            termination,
        };
        let label = self
            .locator
            .boundary_label(exit_tet, local_face)
            .unwrap_or(Label::Free);
        let (n, q) = self.locator.face_plane(exit_tet, local_face);
        let theta_chord = lo + (hi - lo) * u;
        if label == dir.target() {
            let theta = curve.crossing(n, q, lo, hi, theta_chord);
            self.sample_curve(out, curve, s, theta, tet);
            stats.accepted += 1;
            let at = curve.at(theta);
            return end(at, exit_tet, Termination::ReachedInsertion);
        }
        let exit = a.lerp(b, u);
        if self.on_target_level(exit_tet, local_face, dir) {
            self.sample_curve(out, curve, s, theta_chord, tet);
            stats.accepted += 1;
            return end(exit, exit_tet, Termination::ReachedInsertion);
        }
        let steep = (b - a).normalize_or_zero().dot(n) > self.control.max_slide_sine;
        if label != Label::Free || steep {
            self.sample_curve(out, curve, s, theta_chord, tet);
            return end(exit, exit_tet, Termination::LeftVolume);
        }
        let reach = self.face_size(exit_tet, local_face);
        let (next, next_tet, advance) = match self.slide(exit, exit_tet, step.end, n, reach) {
            Some((next, next_tet)) => {
                self.sample_curve(out, curve, s, theta_chord, tet);
                let s_exit = s + theta_chord * curve.h;
                self.sample_path(out, &[exit, next], s_exit, exit_tet);
                (next, next_tet, theta_chord * curve.h + exit.distance(next))
            }
            None => {
                // Back off to the middle of the curve's inside part.
                let half = 0.5 * theta_chord;
                let hit = self.locator.locate(curve.at(half), tet);
                if !hit.inside {
                    self.sample_curve(out, curve, s, theta_chord, tet);
                    return end(exit, exit_tet, Termination::LeftVolume);
                }
                self.sample_curve(out, curve, s, half, tet);
                (curve.at(half), hit.tet, half * curve.h)
            }
        };
        AfterCrossing::Slid {
            next,
            tet: next_tet,
            advance,
        }
    }
}
