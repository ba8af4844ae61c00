//! `fascicle trace FIELD.vtu -o FASCICLES.vtp`: streamlines of the gradient from seeds on the
//! origin, with their metrics.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context as _, Result};
use clap::Args;
use fascicle::export::{
    write_fascicles_csv_file, write_fascicles_vtp_with, write_streamlines_geo_file,
    write_streamlines_pos_file, GeoOptions, Precision, VtpOptions, VtpStream,
};
use fascicle::field::vtu::read_field_vtu;
use fascicle::settings::{tendon_options, TraceSettings, VtpSettings};
use fascicle::trace::metrics::{
    fascicle_metrics_with_belly, FascicleMetrics, MetricsAccumulator, MetricsOptions,
};
use fascicle::trace::options::{SeedingMethod, TraceOptions};
use fascicle::trace::tendon::{tendon_and_belly, TendonReport};
use fascicle::trace::{trace, trace_in_batches, Batch, TraceReport};
use serde::Serialize;

use super::{choice, in_file, Context};

/// Tracing options, shared by `trace` and `run`. (The step tolerance is `--tolerance` of
/// `fascicle trace`; it is `--trace-tolerance` here so that `run` can also have the solver's
/// `--tolerance`.)
#[derive(Debug, Args, Clone, Default)]
pub struct TraceArgs {
    /// Number of fascicles (area, flux and volume seeding; default 1000).
    #[arg(long, value_name = "N", conflicts_with = "grid")]
    pub seeds: Option<usize>,
    /// Regular seed grid NXxNY over the origin (implies --seeding grid).
    #[arg(long, value_name = "NXxNY")]
    pub grid: Option<String>,
    /// How seeds are placed (default flux: equal flux per fascicle; grid with --grid).
    #[arg(long, value_parser = choice::<SeedingMethod>())]
    pub seeding: Option<SeedingMethod>,
    /// Local error tolerance of an integration step, mm (default 1e-3 mean edge lengths).
    #[arg(long = "trace-tolerance", value_name = "MM")]
    pub trace_tolerance: Option<f64>,
    /// Length at which a line stops as too long, mm (default 5 bounding-box diagonals).
    #[arg(long, value_name = "MM")]
    pub max_length: Option<f64>,
    /// Seed of the jitter of the seed placement (same seed, same fascicles).
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub random_seed: u64,
}

impl TraceArgs {
    /// The flags as the library's settings.
    pub fn settings(&self) -> TraceSettings {
        TraceSettings {
            seeds: self.seeds,
            grid: self.grid.clone(),
            seeding: self.seeding,
            trace_tolerance: self.trace_tolerance,
            max_length: self.max_length,
            random_seed: self.random_seed,
        }
    }

    /// The library's options, checked ([`TraceOptions::validate`]).
    pub fn options(&self) -> Result<TraceOptions> {
        Ok(self.settings().options()?)
    }
}

/// Arguments of `fascicle trace`.
#[derive(Debug, Args)]
#[command(mut_arg("trace_tolerance", |a| a.hide(true)))]
#[command(after_help = "\
Each seed on the origin is followed along the gradient of the potential, from tet to
neighbouring tet, by an adaptive Runge-Kutta integrator, until it reaches the insertion (a
complete fascicle), leaves the volume, stalls or grows too long. The summary gives the counts
per reason and the metrics over the complete fascicles: length (mean, sd, min, max), pennation
against the line of action (origin centroid to insertion centroid) and against the insertion
surface, PCSA (volume x cos(pennation) / mean length) and coverage (distance from interior
points to the nearest fascicle).

Tendon and belly (--tendon, auto by default): the thin ends where the cross-section along the
fibres is a cord are tendon, and each fascicle's muscle length is its part in the belly; the
summary says what each end holds and why.

Outputs: FASCICLES.vtp (polylines; point data potential, arc_length; cell data length,
muscle_length when tendon and belly were told apart, termination) for ParaView, and when asked
--csv (fascicle,point,x,y,z,potential,arc_length[,muscle_arc_length]), --geo (Gmsh curves, as
the paper's converter wrote) and --pos (a Gmsh view).

Examples:
  fascicle trace field.vtu -o fascicles.vtp
  fascicle trace field.vtu --seeds 250 --seeding flux --csv f.csv -o fascicles.vtp
  fascicle trace field.vtu --grid 7x7 --geo streamlines.geo -o fascicles.vtp")]
pub struct TraceCmdArgs {
    /// The solved field (field.vtu from `fascicle solve`).
    #[arg(value_name = "FIELD.vtu")]
    pub field: PathBuf,
    /// Output fascicles (.vtp).
    #[arg(short, long, value_name = "FASCICLES.vtp")]
    pub output: PathBuf,
    #[command(flatten)]
    pub trace: TraceArgs,
    /// Local error tolerance of an integration step, mm (default 1e-3 mean edge lengths;
    /// also --trace-tolerance).
    #[arg(long, value_name = "MM", conflicts_with = "trace_tolerance")]
    pub tolerance: Option<f64>,
    /// Also write the fascicles as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// Also write the fascicles as Gmsh curves (.geo).
    #[arg(long, value_name = "FILE.geo")]
    pub geo: Option<PathBuf>,
    /// Also write the fascicles as a Gmsh view (.pos).
    #[arg(long, value_name = "FILE.pos")]
    pub pos: Option<PathBuf>,
    #[command(flatten)]
    pub vtp: VtpArgs,
    /// Tendon and belly, as in `fascicle run`: auto finds the thin ends of the muscle (where
    /// the cross-section along the fibres stays under --tendon-fraction of the belly's over a
    /// cord at least two diameters long, or inside an attachment that wraps the tendon) and
    /// measures each fascicle's muscle length beside its total length (fascicles.vtp
    /// `muscle_length`, --csv `muscle_arc_length`, the summary); off skips it, and then
    /// fascicles.vtp alone is written in batches as they are traced (memory flat in the
    /// number of fascicles). Or give the tendon, comma-separated: plane:z>=240 (that
    /// half-space) and file:TENDON.stl (inside a closed surface).
    #[arg(long, value_name = "auto|off|SPECS")]
    pub tendon: Option<String>,
    /// The share of the belly's cross-section under which an end is thin [default: 0.1].
    #[arg(long, value_name = "SHARE")]
    pub tendon_fraction: Option<f64>,
}

/// How fascicles.vtp is written (shared with `run`).
#[derive(Debug, Clone, Default, Args)]
pub struct VtpArgs {
    /// Floating-point type of fascicles.vtp: f32 (about 2e-5 mm on a 300 mm muscle, 40%
    /// smaller) or f64 (the traced values exactly).
    #[arg(long, value_parser = choice::<Precision>(), default_value = "f32")]
    pub precision: Precision,
    /// zlib-compress fascicles.vtp (ParaView and meshio read it; smaller, slower to write).
    #[arg(long)]
    pub compress: bool,
}

impl VtpArgs {
    /// The library's options.
    pub fn options(&self) -> VtpOptions {
        VtpSettings {
            precision: self.precision,
            compress: self.compress,
        }
        .options()
    }
}

#[derive(Serialize)]
struct Summary<'a> {
    output: String,
    #[serde(flatten)]
    metrics: &'a FascicleMetrics,
    trace: &'a TraceReport,
    /// What tendon and belly were found (absent with `--tendon off`).
    #[serde(skip_serializing_if = "Option::is_none")]
    tendon: Option<&'a TendonReport>,
    /// Seconds per step (read, trace, metrics, write:...) and `total`.
    timings_s: &'a BTreeMap<String, f64>,
}

/// Runs `fascicle trace`.
pub fn run(mut args: TraceCmdArgs, ctx: &Context) -> Result<()> {
    for p in [
        Some(&args.output),
        args.csv.as_ref(),
        args.geo.as_ref(),
        args.pos.as_ref(),
    ]
    .into_iter()
    .flatten()
    {
        ctx.check_output(p)?;
    }
    if args.tolerance.is_some() {
        args.trace.trace_tolerance = args.tolerance;
    }
    let options = args.trace.options()?;
    let (tendon_options, given_tendon) =
        tendon_options(args.tendon.as_deref(), args.tendon_fraction)?;
    let mut clock = Clock::start();
    let field = read_field_vtu(&args.field)?;
    clock.lap("read");
    let only_vtp = args.csv.is_none() && args.geo.is_none() && args.pos.is_none();
    if only_vtp && tendon_options.is_none() {
        return streamed(&args, &field, &options, clock, ctx);
    }
    let (fascicles, report) =
        trace(&field, &options, &ctx.progress).map_err(in_file(&args.field))?;
    ctx.finish_progress();
    ctx.warn(&report.warnings);
    clock.lap("trace");
    let (tendon, belly) = match &tendon_options {
        Some(o) => {
            let (t, belly, notes) = tendon_and_belly(&field, &fascicles, o, &given_tendon)
                .map_err(in_file(&args.field))?;
            ctx.warn(&notes);
            (Some(t.report), Some(belly))
        }
        None => (None, None),
    };
    clock.lap("tendon");
    // The metrics and the file are independent: measured while it is written (writing is
    // mostly waiting on the disk).
    let muscle = belly.as_ref().map(|b| b.muscle_lengths(&fascicles));
    let (metrics, written) = rayon::join(
        || {
            let measured = belly
                .as_ref()
                .zip(tendon.as_ref().map(|t| t.belly_volume_mm3));
            fascicle_metrics_with_belly(&fascicles, &field, &MetricsOptions::default(), measured)
        },
        || write_fascicles_vtp_with(&args.output, &fascicles, muscle, &args.vtp.options()),
    );
    written?;
    let metrics = metrics
        .map_err(in_file(&args.field))
        .context("measuring the fascicles")?;
    clock.lap("metrics+write:vtp");
    if let Some(p) = &args.csv {
        write_fascicles_csv_file(p, &fascicles, belly.as_ref())?;
        clock.lap("write:csv");
    }
    if let Some(p) = &args.geo {
        write_streamlines_geo_file(p, &fascicles, &GeoOptions::default())?;
        clock.lap("write:geo");
    }
    if let Some(p) = &args.pos {
        write_streamlines_pos_file(p, &fascicles)?;
        clock.lap("write:pos");
    }
    print_summary(&args.output, &metrics, &report, tendon.as_ref(), clock, ctx)
}

/// Fascicles traced per batch when only the VTP file is written.
const BATCH: usize = 16384;

/// `fascicle trace` with fascicles.vtp only: traced in batches that are measured and written
/// as they finish ([`trace_in_batches`], [`MetricsAccumulator`], [`VtpStream`]), so memory does
/// not grow with the number of fascicles; the same file and metrics as in memory.
fn streamed(
    args: &TraceCmdArgs,
    field: &fascicle::field::Field,
    options: &TraceOptions,
    mut clock: Clock,
    ctx: &Context,
) -> Result<()> {
    let mut metrics = MetricsAccumulator::new(field, &MetricsOptions::default())
        .map_err(in_file(&args.field))
        .context("measuring the fascicles")?;
    let mut file = VtpStream::create(&args.output, args.vtp.options())?;
    let report = trace_in_batches(
        field,
        options,
        &ctx.progress,
        BATCH,
        &mut |batch| match batch {
            Batch::Pilot(lines) => {
                metrics.prime(&lines);
                Ok(())
            }
            Batch::Lines(lines) => {
                let (measured, written) = rayon::join(|| metrics.add(&lines), || file.push(&lines));
                measured.and(written)
            }
        },
    )
    .map_err(in_file(&args.field))?;
    ctx.finish_progress();
    ctx.warn(&report.warnings);
    clock.lap("trace+metrics");
    file.finish()?;
    clock.lap("write:vtp");
    let metrics = metrics.finish();
    print_summary(&args.output, &metrics, &report, None, clock, ctx)
}

/// Prints the summary of a trace that wrote `output`.
fn print_summary(
    output: &std::path::Path,
    metrics: &FascicleMetrics,
    report: &TraceReport,
    tendon: Option<&TendonReport>,
    clock: Clock,
    ctx: &Context,
) -> Result<()> {
    let timings_s = clock.finish();
    let summary = Summary {
        output: output.display().to_string(),
        metrics,
        trace: report,
        tendon,
        timings_s: &timings_s,
    };
    ctx.print_summary(&summary, || summary_text(&summary, ctx.verbose > 0))
}

/// The summary as text: the output, the metrics table and (verbose) the timings.
fn summary_text(summary: &Summary, verbose: bool) -> String {
    let mut text = format!("{}\n{}", summary.output, metrics_table(summary.metrics));
    if let Some(t) = summary.tendon {
        text.push_str(&tendon_text(t));
    }
    if verbose {
        text.push_str(&format!("time      {}\n", timings_text(summary.timings_s)));
    }
    text
}

/// The tendon lines of the summary: what each end holds and why (shared with `run`).
pub fn tendon_text(t: &TendonReport) -> String {
    let end = |e: &fascicle::trace::tendon::TendonEnd| {
        if e.tendon {
            format!("tendon ({})", e.why)
        } else {
            format!("muscle ({})", e.why)
        }
    };
    // A given tendon measures no cross-section.
    let belly = if t.belly_area_mm2 > 0.0 {
        format!("; belly cross-section {:.0} mm²", t.belly_area_mm2)
    } else {
        String::new()
    };
    format!(
        "tendon    {} tets, {:.1}% of the volume{belly}\n          \
         origin end: {}\n          insertion end: {}\n",
        t.tendon_tets,
        100.0 * t.tendon_volume_share,
        end(&t.origin),
        end(&t.insertion)
    )
}

/// Seconds per step of a command, in the order they ran, and their total.
struct Clock {
    start: Instant,
    last: Instant,
    laps: Vec<(String, f64)>,
}

impl Clock {
    fn start() -> Self {
        let now = Instant::now();
        Clock {
            start: now,
            last: now,
            laps: Vec::new(),
        }
    }

    /// Records the time since the previous lap as `name`.
    fn lap(&mut self, name: &str) {
        let now = Instant::now();
        self.laps
            .push((name.to_string(), (now - self.last).as_secs_f64()));
        self.last = now;
    }

    /// The laps and `total`, keyed by name.
    fn finish(self) -> BTreeMap<String, f64> {
        let mut all: BTreeMap<String, f64> = self.laps.into_iter().collect();
        all.insert("total".into(), self.start.elapsed().as_secs_f64());
        all
    }
}

/// `total T s (name s, ...)`.
fn timings_text(t: &BTreeMap<String, f64>) -> String {
    format!(
        "{:.2} s ({})",
        t.get("total").copied().unwrap_or(f64::NAN),
        t.iter()
            .filter(|(k, _)| *k != "total")
            .map(|(k, v)| format!("{k} {v:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// The metrics as an aligned table (shared with `run`).
pub fn metrics_table(m: &FascicleMetrics) -> String {
    let pct = |n: usize| 100.0 * n as f64 / m.seeded.max(1) as f64;
    let t = &m.terminations;
    let mut out = format!(
        "  seeded                 {}\n  reached insertion      {} ({:.1}%)\n  \
         left volume            {}\n  stalled                {}\n  too long               {}\n",
        m.seeded,
        m.reached_insertion,
        pct(m.reached_insertion),
        t.left_volume,
        t.stalled,
        t.too_long
    );
    let summary = |name: &str, unit: &str, s: &Option<fascicle::trace::metrics::Summary>| match s {
        Some(s) => format!(
            "  {name:<22} mean {:.2} {unit}, sd {:.2}, min {:.2}, max {:.2}\n",
            s.mean, s.sd, s.min, s.max
        ),
        None => format!("  {name:<22} - (no complete fascicle)\n"),
    };
    out.push_str(&summary("length", "mm", &m.length_mm));
    if m.muscle_length_mm.is_some() {
        out.push_str(&summary("muscle length", "mm", &m.muscle_length_mm));
    }
    out.push_str(&summary("pennation", "deg", &m.pennation_deg));
    out.push_str(&summary(
        "pennation at insertion",
        "deg",
        &m.attachment_pennation_deg.insertion,
    ));
    out.push_str(&format!(
        "  volume                 {:.1} mm³\n",
        m.volume_mm3
    ));
    match m.pcsa_mm2 {
        Some(p) => out.push_str(&format!("  PCSA                   {p:.1} mm²\n")),
        None => out.push_str("  PCSA                   -\n"),
    }
    match &m.coverage_mm {
        Some(c) => out.push_str(&format!(
            "  coverage               mean {:.2} mm, 95% {:.2} mm, max {:.2} mm from a fascicle\n",
            c.mean, c.p95, c.max
        )),
        None => out.push_str("  coverage               -\n"),
    }
    out
}
