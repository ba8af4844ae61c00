//! `fascicle compare RUNDIR TRACTS`: how close a run's fibre field is to measured DTI tracts.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use clap::Args;
use fascicle::compare::picture::render_compare;
use fascicle::compare::{compare, write_scores_csv, AngleSummary, CompareOptions, Comparison};
use fascicle::export::read_fascicles_vtp;
use fascicle::field::read_field_vtu;
use fascicle::io::write_atomic;
use fascicle::render::write_png;
use fascicle::tracts::{parse_affine, read_tracts, TractFilter};
use glam::DMat4;

use super::Context;

/// The comparison's file in the output folder.
pub const COMPARE_JSON: &str = "compare.json";
/// Its per-point scores.
pub const COMPARE_CSV: &str = "compare_points.csv";
/// Its picture.
pub const COMPARE_PNG: &str = "compare.png";

/// Arguments of `fascicle compare`.
#[derive(Debug, Args)]
#[command(after_help = "\
Tracts are read from MRtrix .tck, TrackVis .trk (voxel mm turned into world mm with the
header's vox_to_ras, as nibabel does), MATLAB v5 .mat (tracts_xyz 3 x N and fibindex M x 2,
1-based) and VTK polylines (.vtk, .vtp), told apart by content. They must share the
muscle's frame: --scale and --transform move them into it, and most of their points lying
outside the muscle is an error.

What is measured, at every tract point with a neighbour on both sides: the angle between
the tract's tangent (central difference) and the fibre of the tet holding the point, folded
to 0-90 degrees: mean, median, 90th percentile and the shares within 10, 20 and 30 degrees;
the same against the muscle's long axis (the baseline a field must beat); both by region
(thirds along the long axis, superficial and deep halves by depth); tract lengths as given
and extended at both ends along their end tangent to the surface, against the length of the
fascicles that reached the insertion; pennation at the line ends (90 minus the angle to the
surface normal).

Writes compare.json (what --json prints), compare_points.csv (one row per tract point:
tract, point, x, y, z, inside, field_angle_deg, long_axis_angle_deg, depth_mm, along_axis)
and compare.png (the tracts over the muscle, each coloured by its mean angle to the field)
into the run folder (or --output); `fascicle summarize` adds compare.json's numbers to its
table.

Examples:
  fascicle compare out tracts_MG.tck
  fascicle compare out tracts.trk --json
  fascicle compare --field other/field.vtu tracts.mat -o cmp
  fascicle compare out tracts.tck --transform \"1 0 0 -39, 0 1 0 -36, 0 0 1 0\"")]
pub struct CompareArgs {
    /// A run folder (from `fascicle run`: its field.vtu, and fascicles.vtp when present) and
    /// the tract file; with --field, the tract file alone.
    #[arg(value_name = "RUNDIR TRACTS", num_args = 1..=2, required = true)]
    pub paths: Vec<PathBuf>,
    /// A solved field of any origin (field.vtu) instead of a run folder.
    #[arg(long, value_name = "FIELD.vtu")]
    pub field: Option<PathBuf>,
    /// Where to write compare.json and compare_points.csv (default: the run folder, or the
    /// field's folder).
    #[arg(short, long, value_name = "DIR")]
    pub output: Option<PathBuf>,
    /// Multiply the tract coordinates by this factor (e.g. 1000 for tracts in metres).
    #[arg(long, value_name = "FACTOR")]
    pub scale: Option<f64>,
    /// Map the tracts by an affine (after --scale): 12 or 16 numbers, row by row, or a text
    /// file that holds them.
    #[arg(long, value_name = "MATRIX")]
    pub transform: Option<String>,
    /// Leave out tracts shorter than this (mm).
    #[arg(long, value_name = "MM", default_value_t = TractFilter::default().min_length_mm)]
    pub min_tract_length: f64,
    /// Leave out tracts that turn more than this on average (degrees per mm).
    #[arg(long, value_name = "DEG_PER_MM", default_value_t = TractFilter::default().max_turn_deg_per_mm)]
    pub max_tract_turn: f64,
}

/// The run folder or field, the tract file, and the output folder.
struct Inputs {
    field: PathBuf,
    fascicles: Option<PathBuf>,
    tracts: PathBuf,
    output: PathBuf,
}

fn inputs(args: &CompareArgs) -> Result<Inputs> {
    let (field, fascicles, tracts) = match (&args.field, args.paths.as_slice()) {
        (Some(field), [tracts]) => (field.clone(), None, tracts.clone()),
        (Some(_), _) => bail!("with --field, give only the tract file"),
        (None, [run, tracts]) if run.is_dir() => {
            let field = run.join("field.vtu");
            if !field.is_file() {
                bail!(
                    "{} has no field.vtu: give a folder written by `fascicle run`, or --field",
                    run.display()
                );
            }
            let fascicles = Some(run.join("fascicles.vtp")).filter(|p| p.is_file());
            (field, fascicles, tracts.clone())
        }
        (None, [field, tracts]) if field.is_file() => (field.clone(), None, tracts.clone()),
        (None, [missing, _]) => bail!("{}: no such run folder or field file", missing.display()),
        (None, _) => {
            bail!("give a run folder and a tract file (or --field FIELD.vtu and a tract file)")
        }
    };
    let output = args.output.clone().unwrap_or_else(|| {
        field
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
    });
    Ok(Inputs {
        field,
        fascicles,
        tracts,
        output,
    })
}

fn frame(args: &CompareArgs) -> Result<DMat4> {
    let mut m = DMat4::IDENTITY;
    if let Some(s) = args.scale {
        if !(s.is_finite() && s > 0.0) {
            bail!("--scale must be a positive number, not {s}");
        }
        m = DMat4::from_scale(glam::DVec3::splat(s));
    }
    if let Some(t) = &args.transform {
        m = parse_affine(t)? * m;
    }
    Ok(m)
}

fn options(args: &CompareArgs) -> Result<CompareOptions> {
    if !(args.min_tract_length.is_finite() && args.min_tract_length >= 0.0) {
        bail!(
            "--min-tract-length must be a length in mm, 0 or more, not {}",
            args.min_tract_length
        );
    }
    if args.max_tract_turn.is_nan() || args.max_tract_turn <= 0.0 {
        bail!(
            "--max-tract-turn must be a positive number of degrees per mm, not {}",
            args.max_tract_turn
        );
    }
    Ok(CompareOptions {
        filter: TractFilter {
            min_length_mm: args.min_tract_length,
            max_turn_deg_per_mm: args.max_tract_turn,
        },
        ..CompareOptions::default()
    })
}

/// Runs `fascicle compare`.
pub fn run(args: CompareArgs, ctx: &Context) -> Result<()> {
    let inputs = inputs(&args)?;
    let (json_path, csv_path, png_path) = (
        inputs.output.join(COMPARE_JSON),
        inputs.output.join(COMPARE_CSV),
        inputs.output.join(COMPARE_PNG),
    );
    for p in [&json_path, &csv_path, &png_path] {
        ctx.check_output(p)?;
    }
    let options = options(&args)?;
    let tracts = read_tracts(&inputs.tracts)?.transformed(frame(&args)?);
    let field = read_field_vtu(&inputs.field)?;
    let fascicles = inputs
        .fascicles
        .as_deref()
        .map(read_fascicles_vtp)
        .transpose()?;
    let compared = compare(&field, &tracts, fascicles.as_ref(), &options)?;
    std::fs::create_dir_all(&inputs.output)
        .map_err(|e| fascicle::Error::io(&inputs.output, "create", e))?;
    let picture = render_compare(&field, &compared)?;
    write_scores_csv(&csv_path, &compared.scores)?;
    write_png(&png_path, &picture)?;
    let c = &compared.comparison;
    write_atomic(&json_path, |w| {
        serde_json::to_writer_pretty(&mut *w, c)?;
        writeln!(w)
    })?;
    ctx.print_summary(c, || text(c, &inputs, &[&json_path, &csv_path, &png_path]))
}

fn row(name: &str, a: &AngleSummary) -> String {
    format!(
        "  {name:<26} {:>6.1} {:>7.1} {:>6.1} {:>6.0}% {:>5.0}% {:>5.0}%\n",
        a.mean_deg,
        a.median_deg,
        a.p90_deg,
        100.0 * a.within_10,
        100.0 * a.within_20,
        100.0 * a.within_30
    )
}

fn text(c: &Comparison, inputs: &Inputs, written: &[&Path]) -> String {
    let mut s = format!(
        "{}: {} tracts ({} kept: {} too short, {} too curved), {} points, {:.1}% inside the muscle\n",
        inputs.tracts.display(),
        c.tracts_given,
        c.filter.kept,
        c.filter.too_short,
        c.filter.too_curved,
        c.points,
        100.0 * c.inside_share
    );
    s += "  angle to the tracts (deg)    mean  median    p90   <=10   <=20   <=30\n";
    s += &row("field", &c.field);
    s += &row("long axis (baseline)", &c.long_axis);
    for r in &c.regions {
        if let Some(f) = &r.field {
            s += &row(&format!("  {}", r.region), f);
        }
    }
    let l = &c.length_mm;
    if let (Some(t), Some(e)) = (l.tracts, l.tracts_extended) {
        s += &format!(
            "  tract length: {:.1} mm as given, {:.1} mm extended to the surface",
            t.mean, e.mean
        );
        match (l.fascicles, l.ratio) {
            (Some(f), Some(r)) => {
                s += &format!("; fascicles {:.1} mm ({:.2} x the tracts)\n", f.mean, r)
            }
            _ => s += "\n",
        }
    }
    let p = &c.pennation_deg;
    if let Some(t) = p.tracts {
        s += &format!("  pennation at the ends: tracts {:.1} deg", t.mean);
        match p.fascicles {
            Some(f) => s += &format!(", fascicles {:.1} deg\n", f.mean),
            None => s += "\n",
        }
    }
    let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    s += &format!("wrote {}\n", names.join(", "));
    s
}
