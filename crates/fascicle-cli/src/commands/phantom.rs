//! `fascicle phantom NAME -o FILE`: synthetic muscles, the project's test data.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use clap::Args;
use fascicle::geom::TriMesh;
use fascicle::surface::io::write_surface;
use fascicle::surface::phantom::sheet_pennate::{self, DEFAULT_ANGLE, WALL_X};
use fascicle::surface::phantom::{
    phantom, PhantomKind, PhantomOptions, DEFAULT_RESOLUTION, SHEET_PENNATE,
};
use serde::Serialize;

use super::Context;

/// Arguments of `fascicle phantom`.
#[derive(Debug, Args)]
#[command(after_help = "\
Shapes (millimetres; caps flat, stored as face groups `origin` and `insertion` in OBJ and PLY):
  cylinder   radius 20, length 100 along z, an exact prism (planar side facets); origin the
             top cap, insertion the bottom: the potential is exactly linear
  spindle    a fusiform belly narrowing to two small caps
  lbend      an L-shaped bent tube (the paper's figure 3)
  biceps     two heads with separate proximal caps merging into one belly and a distal cap
  bipennate  a central origin strip and two lateral insertions: pennate fibers
  fan        a convergent muscle: wide origin, narrow insertion
Without caps (the attachments are face groups in OBJ and PLY; from an STL `auto` finds them):
  biceps-whole  the biceps uncut: two heads in flat tendons, the belly in a round one
  curved-fan    a fan curved over a sphere like a deltoid, 6-14 mm thick, a ragged broad
                border (origin) and a round tendon (insertion at its tip)
Two surfaces:
  sheet-pennate  a bipennate muscle (walls 10 mm from a central aponeurosis) and the
                 aponeurosis, a 1.5 mm sheet inside it that pierces its top, as a second file
                 (--sheet); with the walls as origin, the sheet as insertion and the flux
                 condition the fibres are straight, cross at --angle and are 10/sin(angle) mm
                 long. The summary prints the run command.

Examples:
  fascicle phantom biceps -o biceps.obj
  fascicle phantom cylinder --holes 3 --noise 0.3 --seed 7 -o scan.stl
  fascicle phantom sheet-pennate --angle 35 -o pennate.stl   (and pennate-sheet.stl)")]
pub struct PhantomArgs {
    /// The shape: cylinder, spindle, lbend, biceps, biceps-whole (uncut, with tendons),
    /// bipennate, fan, curved-fan (a deltoid-like fan over a sphere, with a tendon) or
    /// sheet-pennate (a muscle and its internal aponeurosis, two files).
    #[arg(value_name = "NAME")]
    pub name: String,
    /// Output surface file (.stl, .obj or .ply; groups are kept in OBJ and PLY).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// Tessellation density: about N edges across the muscle's belly.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_RESOLUTION)]
    pub resolution: usize,
    /// Punch K small holes in the free surface, like the holes of a CT scan.
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub holes: usize,
    /// Jitter the free-surface vertices by up to A millimetres (caps stay flat).
    #[arg(long, value_name = "A", default_value_t = 0.0)]
    pub noise: f64,
    /// Write unwelded triangles (a soup), as many scanners do.
    #[arg(long)]
    pub soup: bool,
    /// Seed of the randomness of --holes and --noise.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// sheet-pennate only: the fibres' angle to the sheet, in degrees (10-80) [default: 20].
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub angle: Option<f64>,
    /// sheet-pennate only: where the sheet goes [default: OUTPUT's name with -sheet].
    #[arg(long, value_name = "FILE")]
    pub sheet: Option<PathBuf>,
}

#[derive(Serialize)]
struct Summary<'a> {
    phantom: &'a str,
    output: String,
    vertices: usize,
    triangles: usize,
    groups: Vec<(String, usize)>,
    area: f64,
    volume: f64,
    /// sheet-pennate: the sheet's file, the built angle and fibre length, the run command.
    #[serde(skip_serializing_if = "Option::is_none")]
    sheet: Option<SheetSummary>,
}

#[derive(Serialize)]
struct SheetSummary {
    output: String,
    triangles: usize,
    angle_deg: f64,
    fibre_length_mm: f64,
    run: String,
}

/// Runs `fascicle phantom`.
pub fn run(args: PhantomArgs, ctx: &Context) -> Result<()> {
    if args.name.trim().eq_ignore_ascii_case(SHEET_PENNATE) {
        return run_sheet_pennate(args, ctx);
    }
    if args.angle.is_some() || args.sheet.is_some() {
        bail!("--angle and --sheet are options of the {SHEET_PENNATE} phantom only");
    }
    let kind: PhantomKind = args.name.parse()?;
    ctx.check_output(&args.output)?;
    let options = PhantomOptions {
        resolution: args.resolution,
        holes: args.holes,
        noise: args.noise,
        soup: args.soup,
        seed: args.seed,
    };
    let mesh = phantom(kind, &options)?;
    write_surface(&args.output, &mesh)?;
    print(summary(kind.name(), &args.output, &mesh, None), ctx)
}

/// `fascicle phantom sheet-pennate`: the muscle at OUTPUT, the sheet beside it.
fn run_sheet_pennate(args: PhantomArgs, ctx: &Context) -> Result<()> {
    if args.holes > 0 || args.noise != 0.0 || args.soup {
        bail!(
            "the {SHEET_PENNATE} phantom takes no --holes, --noise or --soup (it checks the \
             internal attachment; the defects are the other phantoms')"
        );
    }
    let angle = args.angle.unwrap_or(DEFAULT_ANGLE);
    let sheet_path = args
        .sheet
        .clone()
        .unwrap_or_else(|| sheet_beside(&args.output));
    if sheet_path == args.output {
        bail!("--sheet and --output are the same file");
    }
    ctx.check_output(&args.output)?;
    ctx.check_output(&sheet_path)?;
    let (muscle, sheet) = sheet_pennate::phantom(angle, args.resolution)?;
    write_surface(&args.output, &muscle)?;
    write_surface(&sheet_path, &sheet)?;
    let run = format!(
        "fascicle run {} --origin 'plane:x>={x}' --origin 'plane:x<=-{x}' --insertion \
         inside:{} --bc flux -o out",
        args.output.display(),
        sheet_path.display(),
        x = WALL_X - 0.05,
    );
    let sheet_summary = SheetSummary {
        output: sheet_path.display().to_string(),
        triangles: sheet.triangles.len(),
        angle_deg: angle,
        fibre_length_mm: sheet_pennate::fibre_length(angle),
        run,
    };
    print(
        summary(SHEET_PENNATE, &args.output, &muscle, Some(sheet_summary)),
        ctx,
    )
}

/// `dir/name-sheet.ext` for `dir/name.ext`.
fn sheet_beside(output: &Path) -> PathBuf {
    let stem = output.file_stem().unwrap_or_default().to_string_lossy();
    let name = match output.extension() {
        Some(ext) => format!("{stem}-sheet.{}", ext.to_string_lossy()),
        None => format!("{stem}-sheet"),
    };
    output.with_file_name(name)
}

fn summary<'a>(
    phantom: &'a str,
    output: &Path,
    mesh: &TriMesh,
    sheet: Option<SheetSummary>,
) -> Summary<'a> {
    let groups = mesh
        .groups
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let n = mesh
                .face_groups
                .iter()
                .filter(|&&x| x as usize == i)
                .count();
            (g.clone(), n)
        })
        .collect();
    Summary {
        phantom,
        output: output.display().to_string(),
        vertices: mesh.vertices.len(),
        triangles: mesh.triangles.len(),
        groups,
        area: mesh.area(),
        volume: mesh.signed_volume(),
        sheet,
    }
}

fn print(summary: Summary, ctx: &Context) -> Result<()> {
    ctx.print_summary(&summary, || {
        let mut text = format!(
            "{}: {} phantom, {} vertices, {} triangles, area {:.1} mm², volume {:.1} mm³\n",
            summary.output,
            summary.phantom,
            summary.vertices,
            summary.triangles,
            summary.area,
            summary.volume
        );
        if ctx.verbose > 0 {
            for (name, n) in &summary.groups {
                text.push_str(&format!("  group {name:<10} {n} triangles\n"));
            }
        }
        if let Some(s) = &summary.sheet {
            text.push_str(&format!(
                "{}: the aponeurosis sheet, {} triangles; fibres built at {} degrees to it, \
                 {:.2} mm long\nrun: {}\n",
                s.output, s.triangles, s.angle_deg, s.fibre_length_mm, s.run
            ));
        }
        text
    })
}
