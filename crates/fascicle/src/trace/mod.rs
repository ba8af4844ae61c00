//! Fascicles: seeding on the origin, streamline tracing, metrics.
//!
//! [`trace`] is the stage: a [`Field`](crate::Field) in, [`Fascicles`] and a [`TraceReport`]
//! out; [`fascicle_metrics`] measures the result. One concept per file: `seeding` (where lines
//! start), `locate` (which tet holds a point), `integrate` (one streamline), `tracer` (the
//! stage), `metrics`; `hilbert` and `stratified` (with `crate::random`) are the sampling helpers and
//! `analytic` holds reference fields with known fascicles.

pub mod analytic;
pub mod attachment;
pub mod boundary_gradient;
pub mod hilbert;
pub mod integrate;
pub mod locate;
pub mod metrics;
pub mod options;

pub mod seeding;
pub mod stratified;
pub mod tendon;
pub mod tracer;

use glam::DVec3;
use serde::Serialize;

pub use metrics::{fascicle_metrics, FascicleMetrics, MetricsOptions};
pub use options::{parse_grid, SeedingMethod, TraceOptions};
pub use tracer::{trace, trace_in_batches, trace_indexed, Batch, TraceReport, PILOT_LINES};

/// Why the tracing of a fascicle stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Termination {
    /// It reached the insertion: a complete fascicle.
    ReachedInsertion,
    /// It left the volume through the free surface (or an origin face).
    LeftVolume,
    /// The field vanished or the step size collapsed.
    Stalled,
    /// It exceeded the maximum length or step count.
    TooLong,
}

impl Termination {
    /// Stable code written to files (`termination` cell data).
    pub fn code(self) -> u8 {
        match self {
            Termination::ReachedInsertion => 0,
            Termination::LeftVolume => 1,
            Termination::Stalled => 2,
            Termination::TooLong => 3,
        }
    }

    /// Inverse of [`Termination::code`].
    pub fn from_code(code: u8) -> Option<Self> {
        Some(match code {
            0 => Termination::ReachedInsertion,
            1 => Termination::LeftVolume,
            2 => Termination::Stalled,
            3 => Termination::TooLong,
            _ => return None,
        })
    }

    /// Snake-case name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Termination::ReachedInsertion => "reached_insertion",
            Termination::LeftVolume => "left_volume",
            Termination::Stalled => "stalled",
            Termination::TooLong => "too_long",
        }
    }
}

/// One traced fascicle: a polyline from its seed towards the insertion.
#[derive(Debug, Clone, PartialEq)]
pub struct Fascicle {
    pub points: Vec<DVec3>,
    /// Potential at each point.
    pub potential: Vec<f64>,
    /// Arc length from the first point, at each point.
    pub arc_length: Vec<f64>,
    pub termination: Termination,
}

impl Fascicle {
    /// Total length (last arc length; 0 for an empty line).
    pub fn length(&self) -> f64 {
        self.arc_length.last().copied().unwrap_or(0.0)
    }
}

/// All traced fascicles, in seed order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Fascicles {
    pub lines: Vec<Fascicle>,
}

impl Fascicles {
    /// Number of lines that ended with `t`.
    pub fn count(&self, t: Termination) -> usize {
        self.lines.iter().filter(|l| l.termination == t).count()
    }
}

/// Number of lines per [`Termination`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct TerminationCounts {
    pub reached_insertion: usize,
    pub left_volume: usize,
    pub stalled: usize,
    pub too_long: usize,
}

impl TerminationCounts {
    /// Counts the terminations of `fascicles`.
    pub fn of(fascicles: &Fascicles) -> Self {
        let mut c = TerminationCounts::default();
        for l in &fascicles.lines {
            c.count(l.termination);
        }
        c
    }

    /// Counts one more line that ended with `t`.
    pub fn count(&mut self, t: Termination) {
        match t {
            Termination::ReachedInsertion => self.reached_insertion += 1,
            Termination::LeftVolume => self.left_volume += 1,
            Termination::Stalled => self.stalled += 1,
            Termination::TooLong => self.too_long += 1,
        }
    }
}
