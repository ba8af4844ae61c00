//! `fascicle mesh SURFACE -o MESH.msh`: tetrahedra filling the muscle, boundary faces labelled
//! origin, insertion or free surface.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use fascicle::surface::attach::label_surface_with;
use fascicle::volume::{mesh, msh, vtu, Grading, MeshOptions, MeshReport, MesherKind};

use fascicle::settings::MeshSettings;

use super::{choice, AttachArgs, Context, SurfaceInput};

/// Mesh size and refinement options, shared by `mesh` and `run`.
#[derive(Debug, Args, Clone)]
pub struct MeshSizeArgs {
    /// Lattice cell size in the surface's units (wins over --resolution); with grading, the
    /// coarsest cells (in the thick belly).
    #[arg(long, value_name = "MM")]
    pub cell_size: Option<f64>,
    /// Grade the lattice by the muscle's local thickness (on: fine cells in thin tendons,
    /// coarse in the belly) or keep it uniform (off).
    #[arg(long, value_parser = choice::<Grading>(), default_value = "on")]
    pub grading: Grading,
    /// With grading: the finest cell size (default: an eighth of the cell size).
    #[arg(long, value_name = "MM")]
    pub min_cell_size: Option<f64>,
    /// With grading: cells across the thinnest part of the muscle (down to --min-cell-size).
    #[arg(long, value_name = "N", default_value_t = fascicle::volume::mesher::DEFAULT_CELLS_ACROSS)]
    pub cells_across: f64,
    /// Lattice cells along the longest extent (default: about 200,000 tets).
    #[arg(long, value_name = "N", conflicts_with = "cell_size")]
    pub resolution: Option<usize>,
    /// Split every tet into 8, K times (boundary points projected onto the surface).
    #[arg(long, value_name = "K", default_value_t = 0)]
    pub refine: usize,
    /// The volume mesher.
    #[arg(long, value_parser = choice::<MesherKind>(), default_value = "stuffing")]
    pub mesher: MesherKind,
}

impl MeshSizeArgs {
    /// The flags as the library's settings.
    pub fn settings(&self) -> MeshSettings {
        MeshSettings {
            cell_size: self.cell_size,
            grading: self.grading,
            min_cell_size: self.min_cell_size,
            cells_across: self.cells_across,
            resolution: self.resolution,
            refine: self.refine,
            mesher: self.mesher,
        }
    }

    /// The library's options, checked ([`MeshOptions::validate`]).
    pub fn options(&self) -> Result<MeshOptions> {
        Ok(self.settings().options()?)
    }
}

/// Arguments of `fascicle mesh`.
#[derive(Debug, Args)]
#[command(after_help = "\
Attachment SPEC (repeat a flag for several regions, e.g. the two heads of the biceps):
  auto            groups named origin/insertion if the file has them, else top/bottom of the
                  longest axis
  top, bottom     the flat cap at the max/min of z (top:x, bottom:y for another axis)
  plane:z>=240    faces whose centre lies in the half-space (also <=, any axis)
  group:NAME      a face group of an OBJ/PLY file (case-insensitive)

The output is Gmsh MSH 4.1 (physical groups Body, Origin, Insertion, Surface) or, for a .vtu
name, a VTK unstructured grid with a cell `quality` array.

Examples:
  fascicle mesh biceps.obj -o mesh.msh
  fascicle mesh scan.stl --origin top --insertion bottom --cell-size 2 -o mesh.msh
  fascicle mesh biceps.obj --resolution 16 --refine 2 -o fine.msh")]
pub struct MeshArgs {
    #[command(flatten)]
    pub input: SurfaceInput,
    /// Output mesh: .msh (Gmsh 4.1) or .vtu.
    #[arg(short, long, value_name = "MESH.msh")]
    pub output: PathBuf,
    #[command(flatten)]
    pub attach: AttachArgs,
    #[command(flatten)]
    pub size: MeshSizeArgs,
    /// Write the MSH file in binary.
    #[arg(long)]
    pub binary: bool,
    /// Also write the mesh as VTU (with the cell quality) to this file.
    #[arg(long, value_name = "FILE.vtu")]
    pub vtu: Option<PathBuf>,
}

/// Whether `path` names a VTU tet mesh (else an MSH one); an extension the formats registry
/// does not list for writing tet meshes is an error that lists those it does.
fn is_vtu(path: &Path) -> Result<bool> {
    use fascicle::formats::{by_extension, extension_list, Capability, DataKind};
    match by_extension(DataKind::TetMesh, Capability::Write, path) {
        Some(format) => Ok(format.extensions.contains(&"vtu")),
        None => anyhow::bail!(
            "{}: cannot write a tet mesh in this format; the extension must be one of {}",
            path.display(),
            extension_list(DataKind::TetMesh, Capability::Write)
        ),
    }
}

/// Runs `fascicle mesh`.
pub fn run(args: MeshArgs, ctx: &Context) -> Result<()> {
    ctx.check_output(&args.output)?;
    if let Some(v) = &args.vtu {
        ctx.check_output(v)?;
    }
    let options = args.size.options()?;
    let (origin, insertion) = args.attach.specs()?;
    let output_is_vtu = is_vtu(&args.output)?;
    if let Some(v) = &args.vtu {
        if !is_vtu(v)? {
            anyhow::bail!("{}: --vtu writes a .vtu file", v.display());
        }
    }
    let surface = args.input.read(ctx)?;
    let attach_options = args.attach.settings().options()?;
    let (labelled, attach) = label_surface_with(&surface, &origin, &insertion, &attach_options)?;
    ctx.warn(&attach.warnings);
    let (tets, report) = mesh(&labelled, &options, &ctx.progress)?;
    ctx.finish_progress();
    ctx.warn(&report.warnings);
    if output_is_vtu {
        vtu::write_vtu_file(&args.output, &tets)?;
    } else {
        msh::write_msh_file(&args.output, &tets, args.binary)?;
    }
    if let Some(v) = &args.vtu {
        vtu::write_vtu_file(v, &tets)?;
    }
    ctx.print_summary(&report, || {
        format!(
            "{}: {} nodes, {} tets (cell {:.3})\n\
             dihedral angles {:.1}-{:.1} deg\n\
             volume {:.1} (surface encloses {:.1}; {:+.2}%)\n\
             boundary faces: {} origin, {} insertion, {} free; farthest boundary node {:.3} from the surface\n\
             {}",
            args.output.display(),
            report.nodes,
            report.tets,
            report.cell_size,
            report.min_dihedral_deg,
            report.max_dihedral_deg,
            report.volume,
            report.surface_volume,
            100.0 * (report.volume - report.surface_volume) / report.surface_volume.abs().max(f64::MIN_POSITIVE),
            report.faces.origin,
            report.faces.insertion,
            report.faces.free,
            report.max_boundary_distance,
            grading_text(&report, "graded:"),
        )
    })
}

/// One line on the graded lattice (cells per size, the thinnest part), or nothing.
pub fn grading_text(report: &MeshReport, lead: &str) -> String {
    let Some(g) = &report.grading else {
        return String::new();
    };
    let sizes: Vec<String> = g
        .tets_per_size
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(size, n)| format!("{n} tets of cell {size:.3}"))
        .collect();
    format!(
        "{lead} {}; thinnest part {:.3} across at ({:.1}, {:.1}, {:.1})\n",
        sizes.join(", "),
        g.thinnest,
        g.thinnest_at[0],
        g.thinnest_at[1],
        g.thinnest_at[2]
    )
}
