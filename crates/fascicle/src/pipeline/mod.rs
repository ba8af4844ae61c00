//! The whole chain of `fascicle run`: prepare the surface, attach, mesh, solve, trace,
//! measure, and write every output into a folder that appears complete or not at all.
//!
//! Data flows one way: [`crate::surface::prepare_surface`] → [`crate::surface::label_surface_with`] →
//! [`crate::volume::mesh`] → [`crate::field::solve::solve`] → [`crate::trace::trace`] →
//! [`crate::trace::metrics::fascicle_metrics`] → [`outputs`]. Every output goes into a
//! [`crate::io::StagedDir`]: an existing folder is replaced (with `force`) only once the new
//! results are complete, so a failure midway leaves an earlier result untouched.

pub mod config;
pub mod outputs;
pub mod report;
pub mod run_folder;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

pub use config::{
    default_memory_limit, default_print_tubes, default_tubes, parse_memory, OutputOptions,
    RunConfig, BYTES_PER_TET,
};
pub use report::{read_input, InputInfo, PrintSummary, RunReport, SurfaceSummary};
pub use run_folder::{ReportDigest, RunFolder};

use crate::error::Result;
use crate::field::solve::solve_beside;
use crate::field::Field;
use crate::io::StagedDir;
use crate::progress::{check_cancelled, Progress};
use crate::surface::{inspect, label_surface_with, prepare_surface, PrepareReport, TriMesh};
use crate::trace::locate::LocatorIndex;
use crate::trace::metrics::fascicle_metrics_with_belly;
use crate::trace::tendon::{tendon_and_belly, Belly};
use crate::trace::{trace_indexed, Fascicles};
use crate::volume::mesh;

/// Seconds per stage, in the order they ran.
#[derive(Debug, Default)]
pub(crate) struct Timer {
    seconds: BTreeMap<String, f64>,
}

impl Timer {
    pub(crate) fn time<T>(&mut self, stage: &str, work: impl FnOnce() -> Result<T>) -> Result<T> {
        let start = Instant::now();
        let out = work()?;
        self.record(stage, start.elapsed().as_secs_f64());
        Ok(out)
    }

    /// Records `seconds` for `stage`.
    pub(crate) fn record(&mut self, stage: &str, seconds: f64) {
        self.seconds.insert(stage.to_string(), seconds);
    }
}

/// Everything a run computes before any output is written: the prepared surface, the field,
/// the fascicles, and the report without the outputs' part (its `fascicles` are the metrics,
/// its `parameters` the options). [`write`] writes
/// it into a folder (as often as asked); [`run`] is [`compute`] then [`write`].
pub struct Computed {
    /// The prepared (repaired, cut) surface.
    pub surface: TriMesh,
    /// The mesh, potential and gradients.
    pub field: Field,
    pub fascicles: Fascicles,
    /// The report so far: no outputs, tubes or printing set yet, and the stages' timings.
    pub report: RunReport,
    /// How the muscle lengths were measured (`None` without tendon classification).
    pub belly: Option<Belly>,
    /// Seconds from the start of [`compute`] to its end, reading included.
    seconds: f64,
}

/// Runs the chain's stages on `surface` (described by `input`) with `config`: prepare,
/// inspect, attach, mesh, solve, trace and measure. Errors: options that
/// [`RunConfig::validate`] refuses, every stage's errors (they name the stage's input), and
/// [`crate::Error::Cancelled`] when `progress` asks to stop.
pub fn compute(
    surface: &TriMesh,
    input: InputInfo,
    config: &RunConfig,
    progress: &dyn Progress,
) -> Result<Computed> {
    let start = Instant::now();
    config.validate()?;
    let mut timer = Timer::default();
    timer.record("read", input.read_seconds);
    let mut warnings = Vec::new();
    stage_warnings(&mut warnings, "read", &input.warnings);

    let (prepared, prep) = timer.time("prepare", || {
        prepare_surface(surface, config.repair.as_ref(), &config.cuts, progress)
    })?;
    let PrepareReport {
        repair: repair_report,
        cuts,
    } = prep;
    if let Some(r) = &repair_report {
        stage_warnings(&mut warnings, "repair", &r.warnings);
    }
    let inspected = timer.time("inspect", || inspect(&prepared, progress))?;
    if let Some(w) = &inspected.unit_warning {
        stage_warnings(&mut warnings, "inspect", std::slice::from_ref(w));
    }
    check_cancelled(progress)?;

    let (labelled, attach) = timer.time("attach", || {
        label_surface_with(&prepared, &config.origin, &config.insertion, &config.attach)
    })?;
    stage_warnings(&mut warnings, "attach", &attach.warnings);
    check_cancelled(progress)?;

    let (tets, mesh_report) =
        timer.time("mesh", || mesh(&labelled, &config.mesh_options(), progress))?;
    stage_warnings(&mut warnings, "mesh", &mesh_report.warnings);
    check_cancelled(progress)?;

    // The tracer's point location needs only the mesh: it is built while the solver's serial
    // parts leave a core idle (on a mesh the solver accepts; else the tracer reports).
    let locator_index =
        |m: &crate::volume::TetMesh| m.validate().ok().and_then(|()| LocatorIndex::new(m).ok());
    let (field, solve_report, index) = timer.time("solve", || {
        solve_beside(tets, &config.solve, progress, locator_index)
    })?;
    stage_warnings(&mut warnings, "solve", &solve_report.warnings);
    check_cancelled(progress)?;

    let (fascicles, trace_report) = timer.time("trace", || {
        trace_indexed(&field, index, &config.trace_options(), progress)
    })?;
    stage_warnings(&mut warnings, "trace", &trace_report.warnings);
    let mut field = field;
    let (tendon, belly) = if config.tendon.is_some() {
        timer.time("tendon", || {
            classify(&field, &fascicles, config, &mut warnings)
        })?
    } else {
        (None, None)
    };
    if let Some(t) = &tendon {
        field.mesh.set_tendon(&t.is_tendon);
    }
    let tendon = tendon.map(|t| t.report);
    let measured_belly = belly
        .as_ref()
        .zip(tendon.as_ref().map(|t| t.belly_volume_mm3));
    let metrics = timer.time("metrics", || {
        fascicle_metrics_with_belly(&fascicles, &field, &config.metrics, measured_belly)
    })?;
    check_cancelled(progress)?;

    let report = RunReport {
        fascicle_version: crate::VERSION,
        parameters: config.clone(),
        surface: SurfaceSummary {
            vertices: prepared.vertices.len(),
            triangles: prepared.len(),
            holes_filled: repair_report.as_ref().map_or(0, |r| r.holes_filled),
            watertight: inspected.watertight,
            area: inspected.area,
            volume: inspected.volume,
            repair: repair_report,
            cuts,
            inspect: inspected,
        },
        attach,
        mesh: mesh_report,
        solve: solve_report,
        trace: trace_report,
        fascicles: metrics,
        tendon,
        tubes: None,
        print: None,
        outputs: Vec::new(),
        warnings,
        timings_s: timer.seconds,
        input,
    };
    let seconds = report.input.read_seconds + start.elapsed().as_secs_f64();
    Ok(Computed {
        surface: prepared,
        field,
        fascicles,
        report,
        belly,
        seconds,
    })
}

/// Tendon and belly ([`tendon_and_belly`]) when the configuration asks for them.
fn classify(
    field: &Field,
    fascicles: &Fascicles,
    config: &RunConfig,
    warnings: &mut Vec<String>,
) -> Result<(Option<crate::trace::tendon::Tendon>, Option<Belly>)> {
    let Some(options) = &config.tendon else {
        return Ok((None, None));
    };
    let (t, belly, notes) = tendon_and_belly(field, fascicles, options, &config.tendon_given)?;
    stage_warnings(warnings, "tendon", &notes);
    Ok((Some(t), Some(belly)))
}

/// Writes what [`compute`] computed into the folder `outdir` (replacing an existing one only
/// with `force`, and only once the new files are complete): the outputs its options select
/// and report.json. Returns the completed report and the folder.
///
/// Errors: an existing `outdir` without `force`, an `outdir` that is a file or cannot be
/// created, the writers' errors, and [`crate::Error::Cancelled`]. On error nothing is left
/// behind.
pub fn write(
    computed: &Computed,
    outdir: &Path,
    force: bool,
    progress: &dyn Progress,
) -> Result<(RunReport, PathBuf)> {
    let staged = StagedDir::create(outdir, force)?;
    write_into(staged, computed, progress)
}

/// Runs the whole chain on `surface` (described by `input`) with `config` and writes every
/// output into the folder `outdir` (replacing an existing one only with `force`, and only once
/// the new results are complete). Returns the report also written as `report.json`.
///
/// Errors: options that [`RunConfig::validate`] refuses and an existing `outdir` without
/// `force` (both checked before any work), an `outdir` that is
/// a file or cannot be created, and every stage's errors (they name the stage's input);
/// [`crate::Error::Cancelled`] when `progress` asks to stop. On error nothing is left behind.
pub fn run(
    surface: &TriMesh,
    input: InputInfo,
    config: &RunConfig,
    outdir: &Path,
    force: bool,
    progress: &dyn Progress,
) -> Result<(RunReport, PathBuf)> {
    config.validate()?;
    let staged = StagedDir::create(outdir, force)?;
    let computed = compute(surface, input, config, progress)?;
    write_into(staged, &computed, progress)
}

fn write_into(
    staged: StagedDir,
    computed: &Computed,
    progress: &dyn Progress,
) -> Result<(RunReport, PathBuf)> {
    let start = Instant::now();
    let mut report = computed.report.clone();
    let mut timer = Timer {
        seconds: std::mem::take(&mut report.timings_s),
    };
    let results = outputs::Results {
        surface: &computed.surface,
        field: &computed.field,
        fascicles: &computed.fascicles,
        metrics: &computed.report.fascicles,
        belly: computed.belly.as_ref(),
        source: &computed.report.input.source,
    };
    let written = outputs::write_all(
        &staged,
        &results,
        &computed.report.parameters.outputs,
        &mut timer,
        progress,
    )?;
    timer.record("outputs", start.elapsed().as_secs_f64());
    for (stage, w) in &written.warnings {
        stage_warnings(&mut report.warnings, stage, w);
    }
    report.tubes = written.tubes;
    report.print = written.print;
    report.outputs = written
        .files
        .iter()
        .cloned()
        .chain(["report.json".to_string()])
        .collect();
    report.timings_s = timer.seconds;
    // `total`: reading, the stages and the outputs (report.json and the folder's commit
    // follow, a few milliseconds).
    let total = computed.seconds + start.elapsed().as_secs_f64();
    report.timings_s.insert("total".to_string(), total);
    crate::io::write_bytes_atomic(&staged.file("report.json"), report.to_json().as_bytes())?;
    let target = staged.commit()?;
    Ok((report, target))
}

fn stage_warnings(all: &mut Vec<String>, stage: &str, warnings: &[String]) {
    all.extend(warnings.iter().map(|w| format!("{stage}: {w}")));
}

#[cfg(test)]
mod tests;
