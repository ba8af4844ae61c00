//! What the default attachment specs (`auto` on both sides) would choose on a surface, as
//! `inspect` reports it: the faces, area and centroid of each side, or why `auto` fails.

use glam::DVec3;
use serde::Serialize;

use super::attach::label_surface;
use super::auto_attach::AutoChoice;
use super::inspect::{inspect, InspectReport};
use super::repair::{repair, RepairOptions};
use super::{Label, TriMesh};
use crate::error::Result;
use crate::geom::triangle;
use crate::progress::{Progress, Silent};

/// One side of what `auto` would choose, as `inspect` shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SideSummary {
    /// Faces selected.
    pub faces: usize,
    /// Their area.
    pub area: f64,
    /// Their area-weighted centroid.
    pub centroid: [f64; 3],
}

/// What the default attachment specs (`auto` on both sides) would choose on a surface: the
/// `auto_attachment` of `inspect`'s report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AutoAttachmentSummary {
    /// What each side's `auto` resolved to (`group:origin`, or the ends along the axis).
    pub resolved: Vec<String>,
    /// The origin, when `auto` succeeded.
    pub origin: Option<SideSummary>,
    /// The insertion, when `auto` succeeded.
    pub insertion: Option<SideSummary>,
    /// The choice per component when the ends along the principal axis were used.
    pub components: Vec<AutoChoice>,
    /// Why `auto` failed (then `mesh` and `run` need explicit specs).
    pub error: Option<String>,
    /// True when the surface was not watertight and `auto` ran on it as `repair` (with its
    /// defaults) makes it, which is what `run` does: an open or non-manifold scan's own faces
    /// would give ends that `run` never sees.
    pub after_repair: bool,
}

impl AutoAttachmentSummary {
    /// The summary of a report that did not run `auto` ([`super::inspect::inspect`]).
    pub fn not_computed() -> Self {
        AutoAttachmentSummary {
            resolved: Vec::new(),
            origin: None,
            insertion: None,
            components: Vec::new(),
            error: Some("not computed".into()),
            after_repair: false,
        }
    }
}

/// [`inspect`] of `mesh` with what `auto` would choose on it as `run` sees it
/// ([`auto_summary_as_run`]): what `fascicle inspect` reports. The inspection itself only
/// reads; the choice repairs a copy first when the surface is not watertight.
pub fn inspect_with_auto(mesh: &TriMesh, progress: &dyn Progress) -> Result<InspectReport> {
    let mut report = inspect(mesh, progress)?;
    report.auto_attachment = auto_summary_as_run(mesh, report.watertight);
    Ok(report)
}

/// What `auto` chooses on `mesh`, repaired first with the default repair options unless
/// `watertight` (see [`AutoAttachmentSummary::after_repair`]). O(n log n).
pub fn auto_summary_as_run(mesh: &TriMesh, watertight: bool) -> AutoAttachmentSummary {
    if watertight {
        return auto_summary(mesh);
    }
    match repair(mesh, &RepairOptions::default(), &Silent) {
        Ok((repaired, _)) => AutoAttachmentSummary {
            after_repair: true,
            ..auto_summary(&repaired)
        },
        Err(e) => AutoAttachmentSummary {
            resolved: Vec::new(),
            origin: None,
            insertion: None,
            components: Vec::new(),
            error: Some(format!("the surface cannot be repaired for it: {e}")),
            after_repair: true,
        },
    }
}

/// Runs the default specs (`auto`, `auto`) through [`label_surface`] and
/// summarises the result or the failure. O(n log n).
pub fn auto_summary(mesh: &TriMesh) -> AutoAttachmentSummary {
    match label_surface(mesh, &[], &[]) {
        Ok((labelled, report)) => {
            let side = |which: Label| {
                let (mut faces, mut area, mut moment) = (0usize, 0.0, DVec3::ZERO);
                for (t, &l) in labelled.labels.iter().enumerate() {
                    if l == which {
                        let [a, b, c] = mesh.corners(t);
                        let w = triangle::area(a, b, c);
                        faces += 1;
                        area += w;
                        moment += w * (a + b + c) / 3.0;
                    }
                }
                SideSummary {
                    faces,
                    area,
                    centroid: (moment / area.max(f64::MIN_POSITIVE)).to_array(),
                }
            };
            AutoAttachmentSummary {
                resolved: report.specs.iter().map(|s| s.resolved.clone()).collect(),
                origin: Some(side(Label::Origin)),
                insertion: Some(side(Label::Insertion)),
                components: report.auto,
                error: None,
                after_repair: false,
            }
        }
        Err(e) => AutoAttachmentSummary {
            resolved: Vec::new(),
            origin: None,
            insertion: None,
            components: Vec::new(),
            error: Some(e.to_string()),
            after_repair: false,
        },
    }
}
