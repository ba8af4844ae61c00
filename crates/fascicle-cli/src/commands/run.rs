//! `fascicle run (SURFACE | --phantom NAME) -o OUTDIR`: the whole chain, every output.

use std::path::PathBuf;

use anyhow::{bail, Result};
use clap::Args;
use fascicle::pipeline::{read_input, run, InputInfo, RunConfig, RunReport};
use fascicle::surface::phantom::{phantom, PhantomKind, PhantomOptions, DEFAULT_RESOLUTION};
use fascicle::TriMesh;

use super::mesh::MeshSizeArgs;
use super::render::RenderArgs;
use super::repair::RepairArgs;
use super::solve::SolveArgs;
use super::trace::{metrics_table, TraceArgs, VtpArgs};
use super::tubes::TubeArgs;
use super::{AttachArgs, Context};
use fascicle::settings::{RunSettings, VtpSettings};

/// Arguments of `fascicle run`.
#[derive(Debug, Args)]
#[command(after_help = "\
The chain: repair the surface (weld, clean, orient, fill holes), apply --cut planes, find the
attachments (--origin/--insertion, default auto), fill the muscle with tetrahedra, solve
Laplace's equation (potential 1 on the origin, 0 on the insertion), trace the fascicles from
the origin to the insertion, measure them, and write every output into OUTDIR:

  surface.stl       the prepared, closed surface
  mesh.msh          tets, Gmsh MSH 4.1, physical groups Body, Origin, Insertion, Surface;
                    Muscle and Tendon (two volumes, both in Body) where tendon was found
  field.vtu         potential and gradient per node, fiber direction, quality and tendon
                    (0/1) per tet
  potential.pos     Gmsh view of the potential on the surface (--pos-volume: every tet)
  streamlines.geo   one Gmsh curve per fascicle
  streamlines.pos   Gmsh view of the fascicles coloured by the potential
  fascicles.vtp     polylines for ParaView: potential, arc_length; length, muscle_length,
                    termination
  fascicles.csv     fascicle,point,x,y,z,potential,arc_length,muscle_arc_length
  fibers.stl        closed tubes around up to 100 fascicles (--max-fibers, --no-tubes)
  render.png        front and side views: the attachments painted (a shade per head), the
                    fascicles, a scale bar and the run's numbers (--view, --no-render)
  fibers.glb        surface and fascicles for any glTF viewer or Blender (--no-glb)
  print/            with --print: muscle and fiber halves, and the two-material model
                    (fibres on extruder 2) as muscle_fibers.3mf (PrusaSlicer, OrcaSlicer)
                    and muscle_fibers_cura.3mf (Cura)
  report.json       parameters, counts, quality, residual, metrics (length and muscle
                    length), tendon (what each end holds and why), seconds per stage

OUTDIR appears complete or not at all: an existing OUTDIR is replaced only with --force, and
only once the new results are complete.

Examples:
  fascicle run --phantom biceps -o out
  fascicle run scan.stl --origin top --insertion bottom --seeds 2000 -o out
  fascicle run scan.stl --cut 'z<=240' --origin cut:1 --insertion bottom -o out
  fascicle run biceps.obj --resolution 40 --refine 1 --print -o fine")]
pub struct RunArgs {
    /// The muscle surface (STL, OBJ, PLY, VTK or VTP); or use --phantom.
    #[arg(value_name = "SURFACE", required_unless_present = "phantom")]
    pub input: Option<PathBuf>,
    /// Use a built-in phantom muscle instead of a file: cylinder, spindle, lbend, biceps,
    /// biceps-whole, bipennate, fan or curved-fan.
    #[arg(long, value_name = "NAME", conflicts_with = "input")]
    pub phantom: Option<String>,
    /// Tessellation density of the phantom surface.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_RESOLUTION, requires = "phantom")]
    pub phantom_resolution: usize,
    /// Multiply the input's coordinates by this factor (e.g. 1000 for a file in metres).
    #[arg(long, value_name = "FACTOR")]
    pub scale: Option<f64>,
    /// The output folder.
    #[arg(short, long, value_name = "OUTDIR")]
    pub output: PathBuf,
    #[command(flatten)]
    pub repair: RepairArgs,
    /// Take the surface as it is (no welding, hole filling or orientation).
    #[arg(long)]
    pub no_repair: bool,
    #[command(flatten)]
    pub attach: AttachArgs,
    #[command(flatten)]
    pub size: MeshSizeArgs,
    #[command(flatten)]
    pub solve: SolveArgs,
    #[command(flatten)]
    pub trace: TraceArgs,
    #[command(flatten)]
    pub tubes: TubeArgs,
    #[command(flatten)]
    pub render: RenderArgs,
    /// Write mesh.msh in binary.
    #[arg(long)]
    pub binary: bool,
    /// Write potential.pos over every tet instead of the boundary (large).
    #[arg(long)]
    pub pos_volume: bool,
    /// Do not write fibers.stl.
    #[arg(long)]
    pub no_tubes: bool,
    /// Do not write render.png.
    #[arg(long)]
    pub no_render: bool,
    /// Do not write fibers.glb.
    #[arg(long)]
    pub no_glb: bool,
    /// Also write the printing set into OUTDIR/print (49 fitted fibers, halves, 3MF).
    #[arg(long)]
    pub print: bool,
    /// Write only these outputs, comma-separated: file names of the outputs table
    /// (surface.stl, mesh.msh, field.vtu, potential.pos, streamlines.geo, streamlines.pos,
    /// fascicles.vtp, fascicles.csv, fibers.stl, render.png, fibers.glb), print (the printing
    /// folder) and default (all but print). report.json is always written.
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        conflicts_with_all = ["no_tubes", "no_render", "no_glb", "print"]
    )]
    pub outputs: Option<Vec<String>>,
    #[command(flatten)]
    pub vtp: VtpArgs,
    /// Memory the run may use (e.g. 8G); larger meshes or seed counts are refused up front.
    /// Default: three quarters of the physical memory.
    #[arg(long, value_name = "SIZE")]
    pub max_memory: Option<String>,
    /// Tendon and belly: auto finds the thin ends (where the cross-section along the fibres
    /// stays under --tendon-fraction of the belly's, over a cord at least two diameters
    /// long, or inside an attachment that wraps the tendon) and classifies their tets as
    /// Tendon (mesh.msh groups Muscle and Tendon, field.vtu `tendon`, FE element sets) and
    /// measures each fascicle's muscle length beside its total length; off skips it. Or give
    /// the tendon, comma-separated: plane:z>=240 (that half-space; x, y, z, >= or <=) and
    /// file:TENDON.stl (inside a closed surface); a tet is tendon when its centroid lies in
    /// one, a fascicle's muscle length is its part outside them.
    #[arg(long, value_name = "auto|off|SPECS")]
    pub tendon: Option<String>,
    /// The share of the belly's cross-section under which an end is thin [default: 0.1].
    #[arg(long, value_name = "SHARE")]
    pub tendon_fraction: Option<f64>,
}

impl RunArgs {
    /// The flags as the library's settings.
    pub fn settings(&self) -> RunSettings {
        RunSettings {
            scale: self.scale,
            no_repair: self.no_repair,
            repair: self.repair.settings(),
            attach: self.attach.settings(),
            mesh: self.size.settings(),
            solve: self.solve.settings(),
            trace: self.trace.settings(),
            tubes: self.tubes.settings(),
            render: self.render.settings(),
            vtp: VtpSettings {
                precision: self.vtp.precision,
                compress: self.vtp.compress,
            },
            binary: self.binary,
            pos_volume: self.pos_volume,
            no_tubes: self.no_tubes,
            no_render: self.no_render,
            no_glb: self.no_glb,
            print: self.print,
            outputs: self.outputs.clone(),
            max_memory: self.max_memory.clone(),
            tendon: self.tendon.clone(),
            tendon_fraction: self.tendon_fraction,
        }
    }

    /// The library's configuration, checked ([`RunConfig::validate`]).
    pub fn config(&self) -> Result<RunConfig> {
        Ok(self.settings().config()?)
    }

    /// The input surface and what it is.
    pub fn input(&self) -> Result<(TriMesh, InputInfo)> {
        let scale = self.settings().scale()?;
        let command_line = std::env::args().collect();
        match (&self.phantom, &self.input) {
            (Some(name), _) => {
                let start = std::time::Instant::now();
                let kind: PhantomKind = name.parse()?;
                let options = PhantomOptions {
                    resolution: self.phantom_resolution,
                    ..PhantomOptions::default()
                };
                let mut mesh = phantom(kind, &options)?;
                if scale != 1.0 {
                    mesh.scale(scale);
                }
                let source = format!("phantom:{}", kind.name());
                let mut info = InputInfo::of(&mesh, source, "phantom", scale, command_line);
                info.read_seconds = start.elapsed().as_secs_f64();
                Ok((mesh, info))
            }
            (None, Some(path)) => Ok(read_input(path, scale, command_line)?),
            (None, None) => bail!("give a SURFACE file or --phantom NAME"),
        }
    }
}

/// Runs `fascicle run`.
pub fn run_command(args: RunArgs, ctx: &Context) -> Result<()> {
    let config = args.config()?;
    if args.output.exists() && !ctx.force {
        bail!(
            "{} already exists; use --force to replace it (it is kept until the new results are complete)",
            args.output.display()
        );
    }
    let (surface, info) = args.input()?;
    let (report, target) = run(
        &surface,
        info,
        &config,
        &args.output,
        ctx.force,
        &ctx.progress,
    )?;
    ctx.finish_progress();
    ctx.warn(&report.warnings);
    ctx.print_summary(&report, || summary_text(&report, &target, ctx.verbose > 0))
}

/// `x` with three significant digits and no exponent (0.0005 for a tube radius in metres, not
/// 0.00).
fn three_digits(x: f64) -> String {
    if !x.is_finite() || x == 0.0 {
        return format!("{x}");
    }
    let decimals = (2 - x.abs().log10().floor() as i32).clamp(0, 12) as usize;
    format!("{x:.decimals$}")
}

/// The boundary condition and why: `flux (given)`, or the auto rule's words.
fn bc_text(s: &fascicle::field::SolveReport) -> String {
    use fascicle::options::Choice;
    if s.bc_rule == "given" {
        format!("{} (given)", s.bc.name())
    } else {
        s.bc_rule.clone()
    }
}

/// Which rule made `auto`'s choice, one line per component ("" without `auto`).
fn auto_rule_text(a: &fascicle::surface::AttachReport) -> String {
    let several = a.auto.len() > 1;
    a.auto
        .iter()
        .map(|c| {
            let which = if several {
                format!(" (component {})", c.component)
            } else {
                String::new()
            };
            format!(
                "          auto{which}: {}\n",
                crate::flags::render("run", &c.rule)
            )
        })
        .collect()
}

fn summary_text(r: &RunReport, target: &std::path::Path, verbose: bool) -> String {
    let s = &r.surface;
    let m = &r.mesh;
    let mut out = format!(
        "{} -> {}\n\
         surface   {} triangles, {} holes filled, {}watertight, volume {:.1}\n\
         attach    origin {} faces ({:.1} mm²), insertion {} faces ({:.1} mm²)\n\
         {}\
         mesh      {} nodes, {} tets, dihedral {:.1}-{:.1} deg, volume {:+.2}% vs surface\n\
         {}\
         solve     {} in {} iterations, residual {:.1e}; {}\n\
         fascicles\n{}",
        r.input.source,
        target.display(),
        s.triangles,
        s.holes_filled,
        if s.watertight { "" } else { "NOT " },
        s.volume,
        r.attach.origin_faces,
        r.attach.origin_area,
        r.attach.insertion_faces,
        r.attach.insertion_area,
        auto_rule_text(&r.attach),
        m.nodes,
        m.tets,
        m.min_dihedral_deg,
        m.max_dihedral_deg,
        100.0 * (m.volume - m.surface_volume) / m.surface_volume.abs().max(f64::MIN_POSITIVE),
        super::mesh::grading_text(m, "          graded:"),
        r.solve.solver,
        r.solve.iterations,
        r.solve.residual,
        bc_text(&r.solve),
        metrics_table(&r.fascicles),
    );
    if let Some(t) = &r.tendon {
        out.push_str(&super::trace::tendon_text(t));
    }
    if let Some(t) = &r.tubes {
        out.push_str(&format!(
            "tubes     {} tubes of radius {} in fibers.stl\n",
            t.tubes,
            three_digits(t.radius.max)
        ));
    }
    out.push_str(&format!(
        "time      {:.2} s ({})\n",
        r.timings_s.get("total").copied().unwrap_or(f64::NAN),
        r.timings_s
            .iter()
            .filter(|(k, _)| *k != "total" && (verbose || !k.starts_with("write:")))
            .map(|(k, v)| format!("{k} {v:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    out.push_str(&format!("outputs   {}\n", r.outputs.join(" ")));
    out
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::{three_digits, RunArgs};
    use fascicle::settings::RunSettings;

    #[derive(Parser)]
    struct Words {
        #[command(flatten)]
        args: RunArgs,
    }

    #[test]
    fn the_flags_defaults_are_the_librarys() {
        // One default per option: the flags of `run` (and so of `mesh`, `solve`, `trace`,
        // `tubes`, `render`, which share their groups) given nothing are the settings'
        // defaults, which the stages' own options give.
        let w = Words::try_parse_from(["run", "--phantom", "cylinder", "-o", "out"]).unwrap();
        assert_eq!(w.args.settings(), RunSettings::default());
    }

    #[test]
    fn radii_print_with_three_significant_digits() {
        assert_eq!(three_digits(0.5), "0.500");
        assert_eq!(three_digits(0.0005), "0.000500");
        assert_eq!(three_digits(12.345), "12.3");
        assert_eq!(three_digits(1500.0), "1500");
        assert_eq!(three_digits(0.0), "0");
    }
}
