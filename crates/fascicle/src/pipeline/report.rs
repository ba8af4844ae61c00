//! report.json: what a run was given, what every stage did, and how long it took.

use std::collections::BTreeMap;

use serde::Serialize;

use super::RunConfig;
use crate::export::print::PrintReport;
use crate::export::tubes::TubeReport;
use crate::field::solve::SolveReport;
use crate::surface::cut::CutReport;
use crate::surface::repair::RepairReport;
use crate::surface::{AttachReport, InspectReport};
use crate::trace::metrics::FascicleMetrics;
use crate::trace::tendon::TendonReport;
use crate::trace::tracer::TraceReport;
use crate::volume::MeshReport;

/// Where the surface came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct InputInfo {
    /// The file path, or `phantom:NAME`.
    pub source: String,
    /// The file format, or `phantom`.
    pub format: String,
    pub vertices: usize,
    pub triangles: usize,
    /// Scale applied to the coordinates on reading (1 for none).
    pub scale: f64,
    /// The command that asked for the run, word by word (the CLI's arguments, or the Python
    /// call's options as flags), so that a run folder says how to make it again.
    pub command_line: Vec<String>,
    /// What the reader read past or ignored (absent when nothing).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    /// Seconds spent reading (or making) the surface before the run: `read` in the timings.
    #[serde(skip)]
    pub read_seconds: f64,
}

impl InputInfo {
    /// What `mesh` is: read from `source` in `format` and multiplied by `scale`, asked for by
    /// `command_line`.
    pub fn of(
        mesh: &crate::TriMesh,
        source: impl Into<String>,
        format: impl Into<String>,
        scale: f64,
        command_line: Vec<String>,
    ) -> Self {
        InputInfo {
            source: source.into(),
            format: format.into(),
            vertices: mesh.vertices.len(),
            triangles: mesh.len(),
            scale,
            command_line,
            warnings: Vec::new(),
            read_seconds: 0.0,
        }
    }
}

/// The surface in the file at `path` (any surface format, detected from its content), its
/// coordinates multiplied by `scale`, and what it is; `read_seconds` is the time it took.
pub fn read_input(
    path: &std::path::Path,
    scale: f64,
    command_line: Vec<String>,
) -> crate::Result<(crate::TriMesh, InputInfo)> {
    let start = std::time::Instant::now();
    let bytes = crate::io::read_file(path)?;
    let format = crate::surface::io::detect_format(&bytes, path)?;
    let (mut mesh, warnings) = crate::surface::io::read_surface_bytes_noted(&bytes, path)?;
    if scale != 1.0 {
        mesh.scale(scale);
    }
    let mut info = InputInfo::of(
        &mesh,
        path.display().to_string(),
        format!("{format:?}"),
        scale,
        command_line,
    );
    info.read_seconds = start.elapsed().as_secs_f64();
    info.warnings = warnings;
    Ok((mesh, info))
}

/// The prepared surface (after repair and cuts), as `surface.stl` holds it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurfaceSummary {
    pub vertices: usize,
    pub triangles: usize,
    pub holes_filled: usize,
    pub watertight: bool,
    pub area: f64,
    pub volume: f64,
    /// What repair did (absent when repair was off).
    pub repair: Option<RepairReport>,
    /// One report per cut, in order.
    pub cuts: Vec<CutReport>,
    /// The full inspection of the prepared surface.
    pub inspect: InspectReport,
}

/// Everything a run did; written as report.json and returned to the caller.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport {
    pub fascicle_version: &'static str,
    pub input: InputInfo,
    pub parameters: RunConfig,
    pub surface: SurfaceSummary,
    pub attach: AttachReport,
    pub mesh: MeshReport,
    pub solve: SolveReport,
    pub trace: TraceReport,
    /// The fascicle metrics (seeded, reached_insertion, length_mm, pennation_deg, ...).
    pub fascicles: FascicleMetrics,
    /// Tendon and belly (absent when the classification was off).
    pub tendon: Option<TendonReport>,
    /// fibers.stl, when written.
    pub tubes: Option<TubeReport>,
    /// The printing set, when written.
    pub print: Option<PrintSummary>,
    /// Output files, relative to the output folder, in the order they were written.
    pub outputs: Vec<String>,
    /// Every warning of every stage, prefixed by the stage.
    pub warnings: Vec<String>,
    /// Wall-clock seconds per stage.
    pub timings_s: BTreeMap<String, f64>,
}

/// The printing set: its tubes and its halves.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PrintSummary {
    pub tubes: TubeReport,
    pub set: PrintReport,
}

impl RunReport {
    /// The report as pretty JSON text (non-finite numbers become `null`).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}
