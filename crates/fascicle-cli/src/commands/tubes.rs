//! `fascicle tubes FASCICLES.vtp -o FIBERS.stl`: every fascicle thickened into a closed tube
//! for printing, as the paper's hexagonal tubes.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;
use fascicle::export::read_fascicles_vtp;
use fascicle::export::tubes::{tubes, FitMode, TubeOptions, TubeReport};
use fascicle::settings::TubeSettings;
use fascicle::surface::io::write_surface;
use serde::Serialize;

use super::{choice, in_file, Context, SurfaceInput};

/// Tube options, shared by `tubes`, `print` and `run`.
#[derive(Debug, Args, Clone)]
pub struct TubeArgs {
    /// Tube radius in the surface's units (mm for phantoms); with --fit, the largest radius.
    #[arg(long, value_name = "MM", default_value_t = 0.5)]
    pub tube_radius: f64,
    /// Sides of the tube's cross-section (6: the paper's hexagon).
    #[arg(long, value_name = "K", default_value_t = 6)]
    pub tube_sides: usize,
    /// Keep at most N well-spread fascicles (farthest-point selection over their seeds; the
    /// paper printed 49).
    #[arg(long, value_name = "N")]
    pub max_fibers: Option<usize>,
    /// Shrink radii so no tube crosses another or the muscle surface (with --surface).
    #[arg(long)]
    pub fit: bool,
    /// How --fit chooses radii.
    #[arg(long, value_parser = choice::<FitMode>(), default_value = "per-fascicle")]
    pub fit_mode: FitMode,
}

impl Default for TubeArgs {
    fn default() -> Self {
        TubeArgs {
            tube_radius: 0.5,
            tube_sides: 6,
            max_fibers: None,
            fit: false,
            fit_mode: FitMode::PerFascicle,
        }
    }
}

impl TubeArgs {
    /// The flags as the library's settings.
    pub fn settings(&self) -> TubeSettings {
        TubeSettings {
            tube_radius: self.tube_radius,
            tube_sides: self.tube_sides,
            max_fibers: self.max_fibers,
            fit: self.fit,
            fit_mode: self.fit_mode,
        }
    }

    /// The library's options (tubes in one face group `fibers`), checked
    /// ([`TubeOptions::validate`]).
    pub fn options(&self) -> Result<TubeOptions> {
        Ok(self.settings().options()?)
    }
}

/// Arguments of `fascicle tubes`.
#[derive(Debug, Args)]
#[command(after_help = "\
Every complete fascicle (one that reached the insertion) becomes a closed, outward tube with
rotation-minimizing frames (no twist) and flat end caps. With --surface, lines leaving the
muscle are dropped and --fit also keeps every tube inside the surface; without it --fit only
keeps the tubes apart. The summary reports how many lines were dropped and why, and the radii
used (min, mean, max).

Examples:
  fascicle tubes fascicles.vtp -o fibers.stl
  fascicle tubes fascicles.vtp --max-fibers 49 --tube-radius 1 --fit --surface surface.stl -o fibers.stl
  fascicle tubes fascicles.vtp --tube-sides 12 -o round.stl")]
pub struct TubesCmdArgs {
    /// The fascicles (fascicles.vtp from `fascicle trace` or `fascicle run`).
    #[arg(value_name = "FASCICLES.vtp")]
    pub fascicles: PathBuf,
    /// Output tubes (.stl, .obj or .ply).
    #[arg(short, long, value_name = "FIBERS.stl")]
    pub output: PathBuf,
    #[command(flatten)]
    pub tubes: TubeArgs,
    /// The closed muscle surface: drop lines outside it, and fit the tubes inside it.
    #[arg(long, value_name = "SURFACE")]
    pub surface: Option<PathBuf>,
    /// Multiply the surface's coordinates by this factor (as the fascicles were traced).
    #[arg(long, value_name = "FACTOR", requires = "surface")]
    pub scale: Option<f64>,
}

#[derive(Serialize)]
struct Summary<'a> {
    output: String,
    #[serde(flatten)]
    report: &'a TubeReport,
}

/// Runs `fascicle tubes`.
pub fn run(args: TubesCmdArgs, ctx: &Context) -> Result<()> {
    ctx.check_output(&args.output)?;
    let options = args.tubes.options()?;
    let fascicles = read_fascicles_vtp(&args.fascicles)?;
    let surface = match &args.surface {
        Some(p) => Some(
            SurfaceInput {
                path: p.clone(),
                scale: args.scale,
            }
            .read(ctx)?,
        ),
        None => None,
    };
    let (mesh, report) = tubes(&fascicles, surface.as_ref(), &options, &ctx.progress)
        .map_err(in_file(&args.fascicles))?;
    ctx.finish_progress();
    ctx.warn(&report.warnings);
    if mesh.is_empty() {
        bail!(
            "{}: no fascicle could be made into a tube ({}); nothing was written",
            args.fascicles.display(),
            drop_text(&report)
        );
    }
    write_surface(&args.output, &mesh)?;
    let summary = Summary {
        output: args.output.display().to_string(),
        report: &report,
    };
    ctx.print_summary(&summary, || {
        format!(
            "{}: {} tubes of {} sides, {} triangles; {}\n{}",
            summary.output,
            report.tubes,
            report.sides,
            report.triangles,
            drop_text(&report),
            radius_text(&report)
        )
    })
}

/// "N of M lines kept; dropped: ..." for a tube report.
pub fn drop_text(r: &TubeReport) -> String {
    let mut parts = Vec::new();
    for (n, why) in [
        (r.dropped_incomplete, "incomplete"),
        (r.dropped_outside, "outside the surface"),
        (r.dropped_degenerate, "too short"),
        (r.dropped_unselected, "not selected"),
        (r.dropped_too_thin, "too thin to fit"),
    ] {
        if n > 0 {
            parts.push(format!("{n} {why}"));
        }
    }
    let dropped = if parts.is_empty() {
        "none dropped".to_string()
    } else {
        format!("dropped {}", parts.join(", "))
    };
    format!("{} of {} lines kept, {dropped}", r.tubes, r.input_lines)
}

/// The radii line of a tube report.
pub fn radius_text(r: &TubeReport) -> String {
    let fit = match (r.fit, r.verified_clear) {
        (None, _) => "not fitted".to_string(),
        (Some(m), Some(true)) => format!("fitted ({m:?}), verified clear"),
        (Some(m), _) => format!("fitted ({m:?}), NOT verified clear"),
    };
    format!(
        "  radius min {:.3}, mean {:.3}, max {:.3}; {fit}\n",
        r.radius.min, r.radius.mean, r.radius.max
    )
}
