//! `fascicle print OUTDIR`: the printing set of a run: muscle and fiber halves that print flat
//! and glue together, and a two-material 3MF (fibers inside a clear muscle).

use std::path::PathBuf;

use anyhow::{bail, Context as _, Result};
use clap::Args;
use fascicle::export::print::{print_set, PrintReport};
use fascicle::export::read_fascicles_vtp;
use fascicle::export::threemf::{write_two_material_3mf, Form};
use fascicle::export::tubes::{tubes, TubeGroups, TubeReport};
use fascicle::surface::io::{read_surface, write_surface};
use serde::Serialize;

use super::tubes::{drop_text, radius_text, TubeArgs};
use super::{in_file, Context, RunFolderInput};

/// Fibers printed when `--max-fibers` is not given: the paper printed 49.
pub const DEFAULT_PRINT_FIBERS: usize = 49;

/// The files of a printing set, in the folder.
pub const PRINT_FILES: [&str; 6] = [
    "muscle_a.stl",
    "muscle_b.stl",
    "fibers_a.stl",
    "fibers_b.stl",
    "muscle_fibers.3mf",
    "muscle_fibers_cura.3mf",
];

/// Arguments of `fascicle print`.
#[derive(Debug, Args)]
#[command(after_help = "\
Thickens up to --max-fibers well-spread fascicles (default 49, as the paper printed) into
tubes fitted inside the muscle and apart from each other (always, as if --fit), then cuts the muscle and the tubes
in two halves along the plane through the long and middle axes; each half is closed by a flat
cap, so it prints lying on it, and the halves glue together (the muscle halves show grooves
where the fiber halves lie). Also writes the two-material model for a dual-extrusion printer:
the muscle with the tubes as cavities on extruder 1 (clear) and the tubes on extruder 2 (red),
one object of two parts. muscle_fibers.3mf is for PrusaSlicer (and OrcaSlicer, Bambu Studio
and core-spec readers, which see the two colours); muscle_fibers_cura.3mf is the same model
for Cura (a group of the two parts with Cura's extruder numbers), since the two slicers read
extruders from different, incompatible metadata.

Writes PRINTDIR/muscle_a.stl, muscle_b.stl, fibers_a.stl, fibers_b.stl, muscle_fibers.3mf,
muscle_fibers_cura.3mf.

Examples:
  fascicle print out
  fascicle print out --max-fibers 25 --tube-radius 1.5 -o print25
  fascicle print --surface clean.stl --fascicles f.vtp -o print")]
pub struct PrintArgs {
    #[command(flatten)]
    pub input: RunFolderInput,
    /// Output folder (default OUTDIR/print).
    #[arg(short, long, value_name = "PRINTDIR")]
    pub output: Option<PathBuf>,
    #[command(flatten)]
    pub tubes: TubeArgs,
}

#[derive(Serialize)]
struct Summary<'a> {
    output: String,
    files: Vec<String>,
    tubes: &'a TubeReport,
    #[serde(flatten)]
    print: &'a PrintReport,
}

/// Runs `fascicle print`.
pub fn run(args: PrintArgs, ctx: &Context) -> Result<()> {
    let (surface_path, fascicles_path) = args.input.paths()?;
    let dir = match (&args.output, &args.input.outdir) {
        (Some(o), _) => o.clone(),
        (None, Some(d)) => d.join("print"),
        (None, None) => bail!("give the output folder with -o PRINTDIR"),
    };
    let files: Vec<PathBuf> = PRINT_FILES.iter().map(|f| dir.join(f)).collect();
    for f in &files {
        ctx.check_output(f)?;
    }
    // The tubes must be fitted: the muscle body has them as cavities.
    let mut options = TubeArgs {
        fit: true,
        ..args.tubes.clone()
    }
    .options()?;
    options.max_fibers = options.max_fibers.or(Some(DEFAULT_PRINT_FIBERS));
    options.groups = TubeGroups::PerFascicle;
    let surface = read_surface(&surface_path)?;
    let fascicles = read_fascicles_vtp(&fascicles_path)?;
    let (fibers, tube_report) = tubes(&fascicles, Some(&surface), &options, &ctx.progress)
        .map_err(in_file(&fascicles_path))?;
    ctx.finish_progress();
    ctx.warn(&tube_report.warnings);
    if fibers.is_empty() {
        bail!(
            "{}: no fascicle could be made into a tube ({})",
            fascicles_path.display(),
            drop_text(&tube_report)
        );
    }
    let set = print_set(&surface, &fibers, &fibers.face_groups).map_err(in_file(&surface_path))?;
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    let halves = [
        &set.muscle_halves[0],
        &set.muscle_halves[1],
        &set.fiber_halves[0],
        &set.fiber_halves[1],
    ];
    for (mesh, path) in halves.into_iter().zip(&files) {
        write_surface(path, mesh)?;
    }
    write_two_material_3mf(&files[4], &set.model, Form::OneObject)?;
    write_two_material_3mf(&files[5], &set.model, Form::Group)?;
    let summary = Summary {
        output: dir.display().to_string(),
        files: files.iter().map(|f| f.display().to_string()).collect(),
        tubes: &tube_report,
        print: &set.report,
    };
    ctx.print_summary(&summary, || {
        let r = &set.report;
        let v = &r.volumes;
        format!(
            "{}: {}\n  {}\n{}  halves: muscle {:.1} + {:.1}, fibers {:.1} + {:.1} mm³\n  \
             3MF: muscle {:.1} + fibers {:.1} = {:.1} mm³ (surface encloses {:.1})\n",
            summary.output,
            PRINT_FILES.join(", "),
            drop_text(&tube_report),
            radius_text(&tube_report),
            r.half_volumes[0],
            r.half_volumes[1],
            r.half_volumes[2],
            r.half_volumes[3],
            v.muscle_volume,
            v.fibers_volume,
            v.muscle_volume + v.fibers_volume,
            v.surface_volume
        )
    })
}
