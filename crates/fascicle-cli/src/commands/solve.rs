//! `fascicle solve MESH.msh -o FIELD.vtu`: the Laplace potential and its gradient.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use fascicle::field::solve::{solve, BoundaryCondition, SolveOptions};
use fascicle::field::solver::Solver;
use fascicle::volume::msh::{read_msh_file, relabel};

use fascicle::settings::SolveSettings;

use super::{choice, AttachArgs, Context};

/// Solver options shared by `solve` and `run`.
#[derive(Debug, Args, Clone)]
pub struct SolveArgs {
    /// Linear solver.
    #[arg(long, value_parser = choice::<Solver>(), default_value = "amg")]
    pub solver: Solver,
    /// Relative residual the iterative solvers stop at.
    #[arg(long, value_name = "TOL", default_value_t = 1e-10)]
    pub tolerance: f64,
    /// Boundary condition on the attachments.
    #[arg(long, value_parser = choice::<BoundaryCondition>(), default_value = "auto")]
    pub bc: BoundaryCondition,
    /// Potential of the origin.
    #[arg(long, value_name = "V", default_value_t = 1.0)]
    pub origin_potential: f64,
    /// Potential of the insertion.
    #[arg(long, value_name = "V", default_value_t = 0.0)]
    pub insertion_potential: f64,
    /// Conductivity of a 3D physical group, NAME=VALUE or TAG=VALUE (repeatable; others 1).
    #[arg(long, value_name = "GROUP=VALUE")]
    pub conductivity: Vec<String>,
}

impl SolveArgs {
    /// The flags as the library's settings.
    pub fn settings(&self) -> SolveSettings {
        SolveSettings {
            solver: self.solver,
            tolerance: self.tolerance,
            bc: self.bc,
            origin_potential: self.origin_potential,
            insertion_potential: self.insertion_potential,
            conductivity: self.conductivity.clone(),
        }
    }

    /// The library's options, checked ([`SolveOptions::validate`]).
    pub fn options(&self) -> Result<SolveOptions> {
        Ok(self.settings().options()?)
    }
}

/// Arguments of `fascicle solve`.
#[derive(Debug, Args)]
#[command(after_help = "\
The mesh may come from `fascicle mesh` or from Gmsh (MSH 2.2 or 4.1, ASCII or binary,
tetrahedra with physical groups). Its physical surfaces named Origin/Electrode and
Insertion/Ground are the attachments; choose others with --origin group:NAME or group:TAG.

Outputs: FIELD.vtu with point data `potential`, `gradient` and cell data `fiber` (unit vector
from origin towards insertion), `quality`; --msh adds the mesh with NodeData/ElementData views
for Gmsh; --pos a Gmsh view of the potential (the paper's figure 4).

Examples:
  fascicle solve mesh.msh -o field.vtu
  fascicle solve gmsh_mesh.msh --origin group:Electrode --insertion group:Ground -o field.vtu
  fascicle solve mesh.msh --solver cholesky --msh field.msh --pos potential.pos -o field.vtu")]
pub struct SolveCmdArgs {
    /// The tetrahedral mesh (.msh).
    #[arg(value_name = "MESH.msh")]
    pub mesh: PathBuf,
    /// Output field (.vtu).
    #[arg(short, long, value_name = "FIELD.vtu")]
    pub output: PathBuf,
    #[command(flatten)]
    pub attach: AttachArgs,
    #[command(flatten)]
    pub solve: SolveArgs,
    /// Also write the mesh with the field as Gmsh views (MSH 4.1).
    #[arg(long, value_name = "FILE.msh")]
    pub msh: Option<PathBuf>,
    /// Also write the potential as a Gmsh .pos view.
    #[arg(long, value_name = "FILE.pos")]
    pub pos: Option<PathBuf>,
}

/// Runs `fascicle solve`.
pub fn run(args: SolveCmdArgs, ctx: &Context) -> Result<()> {
    for p in [Some(&args.output), args.msh.as_ref(), args.pos.as_ref()]
        .into_iter()
        .flatten()
    {
        ctx.check_output(p)?;
    }
    let options = args.solve.options()?;
    let (mut mesh, read) = read_msh_file(&args.mesh)?;
    ctx.warn(&read.warnings);
    let (origin, insertion) = args.attach.specs()?;
    if !origin.is_empty() || !insertion.is_empty() {
        relabel(&mut mesh, &origin, &insertion)?;
    }
    let (field, report) = solve(mesh, &options, &ctx.progress)?;
    ctx.finish_progress();
    ctx.warn(&report.warnings);
    fascicle::field::vtu::write_field_vtu(&args.output, &field)?;
    if let Some(p) = &args.msh {
        fascicle::export::msh_views::write_field_msh_file(p, &field)?;
    }
    if let Some(p) = &args.pos {
        fascicle::export::potential_pos::write_potential_pos_file(p, &field, true)?;
    }
    ctx.print_summary(&report, || {
        format!(
            "{}: {} nodes, {} tets; {} solver, {} iterations, relative residual {:.2e}\n",
            args.output.display(),
            report.nodes,
            report.tets,
            report.solver,
            report.iterations,
            report.residual
        )
    })
}
