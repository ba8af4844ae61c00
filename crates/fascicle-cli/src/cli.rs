//! Command-line definitions (clap).

use std::path::PathBuf;

use clap::{Args, CommandFactory, Parser, Subcommand};

use crate::commands;

const ABOUT: &str = "Muscle fascicle arrangements from surface meshes.";

const LONG_ABOUT: &str = "\
fascicle computes the fascicle (fiber) arrangement of a skeletal muscle from its 3D surface \
mesh. It fills the muscle with tetrahedra, solves Laplace's equation between the two tendon \
attachments (potential 1 on the origin, 0 on the insertion, no flux through the rest of the \
surface) and traces the streamlines of the gradient: those are the fascicles.";

/// The long description with the surface formats the registry lists.
fn long_about() -> String {
    format!(
        "{LONG_ABOUT}\n\nSurfaces are read from {} files in their own units (phantoms are in \
         millimetres); `fascicle formats` lists every format read and written.",
        fascicle::formats::extension_list(
            fascicle::formats::DataKind::Surface,
            fascicle::formats::Capability::Read
        )
    )
}

const EXAMPLES: &str = "\
Examples:
  fascicle run --phantom biceps -o out         the whole chain on a built-in muscle
  fascicle run scan.stl -o out                 ... on a scan: every output in out/
  fascicle phantom biceps -o biceps.obj        write a synthetic two-headed muscle
  fascicle inspect biceps.obj                  check a surface: holes, orientation, volume
  fascicle repair scan.stl -o clean.stl        weld, orient, fill holes; --cut 'z<=40' cuts flat
  fascicle mesh clean.stl -o mesh.msh          tetrahedra with origin/insertion faces
  fascicle solve mesh.msh -o field.vtu         the Laplace potential and its gradient
  fascicle trace field.vtu -o fascicles.vtp    the fascicles, their lengths and pennation
  fascicle tubes fascicles.vtp -o fibers.stl   printable tubes around the fascicles
  fascicle render out -o render.png            a picture of a run folder
  fascicle print out                           printable halves and a two-material 3MF
  fascicle export field.vtu --to calculix     FE fibres; --model: a job ccx runs
  fascicle view out                            the run in the browser; paint attachments
  fascicle formats                             every file format read and written

Every option can also be set in a TOML file given with --config (keys are the long option \
names; a [SUBCOMMAND] table applies to one subcommand); options on the command line win.
Exit codes: 0 success, 1 the input could not be processed, 2 usage error.";

/// The `fascicle` command line as clap parses it: [`Cli`] with negative numbers taken as values
/// wherever an option takes one (`--origin-potential -1`, `--trace-tolerance -1`, so that the
/// value reaches the check that names the option).
pub fn command() -> clap::Command {
    fn allow_negative(arg: clap::Arg) -> clap::Arg {
        if arg.get_action().takes_values() {
            arg.allow_negative_numbers(true)
        } else {
            arg
        }
    }
    Cli::command()
        .mut_args(allow_negative)
        .mut_subcommands(|sub| sub.mut_args(allow_negative))
}

/// The `fascicle` command line.
#[derive(Debug, Parser)]
#[command(name = "fascicle", version, about = ABOUT, long_about = long_about(), after_help = EXAMPLES, args_override_self = true)]
pub struct Cli {
    #[command(flatten)]
    pub global: GlobalArgs,
    #[command(subcommand)]
    pub command: Command,
}

/// Options shared by every subcommand.
#[derive(Debug, Args, Clone)]
pub struct GlobalArgs {
    /// Read options from a TOML file (keys are long option names; flags given here win).
    #[arg(long, global = true, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Number of worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true, value_name = "N")]
    pub threads: Option<usize>,
    /// Print more detail (warnings in full, timings).
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
    /// Print nothing but errors; no progress bars.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Print a machine-readable JSON summary on stdout instead of the table.
    #[arg(long, global = true)]
    pub json: bool,
    /// Overwrite existing outputs.
    #[arg(long, global = true)]
    pub force: bool,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// The whole chain: repair, attach, mesh, solve, trace, measure; writes every output.
    Run(Box<commands::run::RunArgs>),
    /// Write a synthetic muscle surface (cylinder, spindle, lbend, biceps, biceps-whole, ...).
    Phantom(commands::phantom::PhantomArgs),
    /// Check a surface: components, holes, orientation, self-intersections, volume, axes.
    Inspect(commands::inspect::InspectArgs),
    /// Repair a surface: weld, drop bad triangles, orient outward, fill holes; cut flat.
    Repair(commands::repair::RepairCmdArgs),
    /// Fill a surface with tetrahedra whose boundary faces are labelled origin/insertion/free.
    Mesh(commands::mesh::MeshArgs),
    /// Solve the Laplace potential on a tet mesh (ours or Gmsh's) and its gradient.
    Solve(commands::solve::SolveCmdArgs),
    /// Trace the fascicles (streamlines of the gradient) of a solved field, with metrics.
    Trace(commands::trace::TraceCmdArgs),
    /// Thicken fascicles into closed tubes for 3D printing.
    Tubes(commands::tubes::TubesCmdArgs),
    /// Draw a run's surface and fascicles into a PNG picture (headless).
    Render(commands::render::RenderCmdArgs),
    /// Write the printing set of a run: muscle and fiber halves, and a two-material 3MF.
    Print(commands::print::PrintArgs),
    /// Write fiber directions for FE models (CalculiX, FEBio, Abaqus, CSV), numbered like the
    /// mesh, or with --model a complete model that CalculiX or FEBio runs.
    Export(commands::export::ExportArgs),
    /// One CSV row per run folder (attachments, tets, residual, terminations, metrics,
    /// warnings): a cohort's table.
    Summarize(commands::summarize::SummarizeArgs),
    /// Score a run's fibre field against measured DTI tracts (.tck, .trk, .mat, .vtk,
    /// .vtp): angles, lengths, pennation, by region.
    Compare(commands::compare::CompareArgs),
    /// Look at a run (or a surface) in the browser, paint the attachments, save and run.
    View(commands::view::ViewArgs),
    /// List the file formats fascicle reads and writes, by kind of data.
    Formats(commands::formats::FormatsArgs),
}

impl Command {
    /// The subcommand's name, as typed (`run`, `mesh`, ...).
    pub fn name(&self) -> &'static str {
        match self {
            Command::Run(_) => "run",
            Command::Phantom(_) => "phantom",
            Command::Inspect(_) => "inspect",
            Command::Repair(_) => "repair",
            Command::Mesh(_) => "mesh",
            Command::Solve(_) => "solve",
            Command::Trace(_) => "trace",
            Command::Tubes(_) => "tubes",
            Command::Render(_) => "render",
            Command::Print(_) => "print",
            Command::Export(_) => "export",
            Command::Summarize(_) => "summarize",
            Command::Compare(_) => "compare",
            Command::View(_) => "view",
            Command::Formats(_) => "formats",
        }
    }
}
