//! `fascicle compare RUNDIR TRACTS`: how close a run's fibre field is to measured DTI tracts,
//! or to a DTI volume (NIfTI tensors or principal eigenvectors) voxel by voxel.

use std::path::{Path, PathBuf};

use anyhow::{bail, Result};
use clap::Args;
use fascicle::compare::picture::{render_compare, render_voxel_compare};
use fascicle::compare::voxels::{compare_voxels, write_voxel_scores_csv, VoxelComparison};
use fascicle::compare::{
    compare, write_scores_csv, AngleSummary, CompareOptions, Comparison, RegionAngles,
};
use fascicle::dti::{looks_like_nifti, read_dti_bytes, DtiConvention, DtiFrame, DtiOptions};
use fascicle::export::read_fascicles_vtp;
use fascicle::field::read_field_vtu;
use fascicle::io::read_file;
use fascicle::io::write_atomic;
use fascicle::render::write_png;
use fascicle::tracts::{parse_affine, read_tracts_bytes, TractFilter};
use glam::DMat4;

use super::{choice, Context};

/// The comparison's file in the output folder.
pub const COMPARE_JSON: &str = "compare.json";
/// Its per-point scores.
pub const COMPARE_CSV: &str = "compare_points.csv";
/// The per-voxel scores of a DTI volume.
pub const COMPARE_VOXELS_CSV: &str = "compare_voxels.csv";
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

A DTI volume (NIfTI .nii or .nii.gz, the affine from its sform, else its qform) is compared
voxel by voxel instead: at every voxel centre inside the muscle, the angle between the
voxel's principal direction and the fibre there. It holds per voxel a tensor (6 values on a
4th axis, or on a 5th after an axis of 1), a principal eigenvector (3) or a full matrix (9).
Tools store tensors in different orders and frames: --dti-convention fsl (dtifit: xx xy xz
yy yz zz, along the voxel axes, i negated when the affine's determinant is positive), mrtrix
(dwi2tensor: xx yy zz xy xz yz, world coordinates) or dipy (xx xy yy xz yz zz, along the
voxel axes). Without it a tensor's order is found from the data (the order that makes most
tensors positive definite; an error when that does not decide), and a vector map needs it.
Voxels that are all 0 (the mask) or below --min-fa are left out. Writes compare.json,
compare_voxels.csv (one row per voxel inside the muscle: i, j, k, fa, then the columns above)
and compare.png (a segment along each voxel's direction, coloured by its angle).

Examples:
  fascicle compare out tracts_MG.tck
  fascicle compare out tracts.trk --json
  fascicle compare --field other/field.vtu tracts.mat -o cmp
  fascicle compare out tracts.tck --transform \"1 0 0 -39, 0 1 0 -36, 0 0 1 0\"
  fascicle compare out dti_tensor.nii.gz --dti-convention fsl --min-fa 0.1
  fascicle compare out dti_V1.nii.gz --dti-convention fsl")]
pub struct CompareArgs {
    /// A run folder (from `fascicle run`: its field.vtu, and fascicles.vtp when present) and
    /// the tract file or DTI volume (NIfTI); with --field, the tract file or volume alone.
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
    /// The tool that wrote a DTI volume: its tensor order and vector frame (default: the
    /// order found from the data; needed for vector maps).
    #[arg(long, value_parser = choice::<DtiConvention>())]
    pub dti_convention: Option<DtiConvention>,
    /// The frame of a DTI volume's vectors, over the convention's.
    #[arg(long, value_parser = choice::<DtiFrame>())]
    pub dti_frame: Option<DtiFrame>,
    /// Leave out voxels of a DTI volume whose fractional anisotropy is lower.
    #[arg(long, value_name = "FA", default_value_t = DtiOptions::default().min_fa)]
    pub min_fa: f64,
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
    let bytes = read_file(&inputs.tracts)?;
    if looks_like_nifti(&bytes) {
        return run_volume(&args, ctx, &inputs, &bytes);
    }
    let (json_path, csv_path, png_path) = (
        inputs.output.join(COMPARE_JSON),
        inputs.output.join(COMPARE_CSV),
        inputs.output.join(COMPARE_PNG),
    );
    for p in [&json_path, &csv_path, &png_path] {
        ctx.check_output(p)?;
    }
    let options = options(&args)?;
    let tracts = read_tracts_bytes(&bytes, &inputs.tracts)?.transformed(frame(&args)?);
    let field = read_field_vtu(&inputs.field)?;
    let fascicles = inputs
        .fascicles
        .as_deref()
        .map(read_fascicles_vtp)
        .transpose()?;
    let compared = compare(&field, &tracts, fascicles.as_ref(), &options)?;
    create_output(&inputs.output)?;
    let picture = render_compare(&field, &compared)?;
    write_scores_csv(&csv_path, &compared.scores)?;
    write_png(&png_path, &picture)?;
    let c = &compared.comparison;
    write_json(&json_path, c)?;
    ctx.print_summary(c, || text(c, &inputs, &[&json_path, &csv_path, &png_path]))
}

/// `fascicle compare` of a DTI volume, voxel by voxel.
fn run_volume(args: &CompareArgs, ctx: &Context, inputs: &Inputs, bytes: &[u8]) -> Result<()> {
    let (json_path, csv_path, png_path) = (
        inputs.output.join(COMPARE_JSON),
        inputs.output.join(COMPARE_VOXELS_CSV),
        inputs.output.join(COMPARE_PNG),
    );
    for p in [&json_path, &csv_path, &png_path] {
        ctx.check_output(p)?;
    }
    let options = DtiOptions {
        convention: args.dti_convention,
        frame: args.dti_frame,
        min_fa: args.min_fa,
    };
    let volume = read_dti_bytes(bytes, &options)
        .map_err(|e| e.with_path(&inputs.tracts))?
        .transformed(frame(args)?);
    let field = read_field_vtu(&inputs.field)?;
    let compared = compare_voxels(&field, &volume)?;
    create_output(&inputs.output)?;
    let picture = render_voxel_compare(&field, &compared)?;
    write_voxel_scores_csv(&csv_path, &compared.scores)?;
    write_png(&png_path, &picture)?;
    let c = &compared.comparison;
    write_json(&json_path, c)?;
    ctx.print_summary(c, || {
        volume_text(c, inputs, &[&json_path, &csv_path, &png_path])
    })
}

fn create_output(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| fascicle::Error::io(dir, "create", e))?;
    Ok(())
}

fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    write_atomic(path, |w| {
        serde_json::to_writer_pretty(&mut *w, value)?;
        writeln!(w)
    })?;
    Ok(())
}

/// The angle table: the field, the baseline and the regions.
fn angle_table(field: &AngleSummary, long_axis: &AngleSummary, regions: &[RegionAngles]) -> String {
    let mut s =
        String::from("  angle (deg)                  mean  median    p90   <=10   <=20   <=30\n");
    s += &row("field", field);
    s += &row("long axis (baseline)", long_axis);
    for r in regions {
        if let Some(f) = &r.field {
            s += &row(&format!("  {}", r.region), f);
        }
    }
    s
}

fn volume_text(c: &VoxelComparison, inputs: &Inputs, written: &[&Path]) -> String {
    let v = &c.volume;
    let mut s = format!(
        "{}: {:?} voxels of {:.2} x {:.2} x {:.2} mm ({} affine), {} per voxel{}, frame {}\n",
        inputs.tracts.display(),
        v.dims,
        v.voxel_size_mm[0],
        v.voxel_size_mm[1],
        v.voxel_size_mm[2],
        v.affine_source,
        match v.content {
            fascicle::dti::DtiContent::Tensor => "a tensor",
            fascicle::dti::DtiContent::Vector => "a principal eigenvector",
            fascicle::dti::DtiContent::Matrix => "a matrix",
        },
        v.order
            .map(|o| format!(" in {} order ({})", o, v.order_rule))
            .unwrap_or_default(),
        v.frame
    );
    s += &format!(
        "  {} voxels with a direction ({} empty, {} below the FA limit, {} not positive definite); {} inside the muscle; {:.0}% of the muscle in view\n",
        c.points,
        v.empty,
        v.below_min_fa,
        v.not_positive_definite,
        c.inside,
        100.0 * c.muscle_in_view_share
    );
    s += &angle_table(&c.field, &c.long_axis, &c.regions);
    s += &written_line(written);
    s
}

fn written_line(written: &[&Path]) -> String {
    let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    format!("wrote {}\n", names.join(", "))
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
    s += &angle_table(&c.field, &c.long_axis, &c.regions);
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
    s += &written_line(written);
    s
}
