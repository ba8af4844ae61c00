//! One module per subcommand; each turns its arguments into library calls and prints a summary.

pub mod compare;
pub mod export;
pub mod formats;
pub mod inspect;
pub mod mesh;
pub mod phantom;
pub mod print;
pub mod render;
pub mod repair;
pub mod run;
pub mod solve;
pub mod summarize;
pub mod trace;
pub mod tubes;
pub mod view;

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::{anyhow, bail, Result};
use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::Args;
use fascicle::options::Choice;
use serde::Serialize;

use crate::cli::{Command, GlobalArgs};
use crate::flags;
use crate::progress::Bars;

/// The clap value parser of a library [`Choice`]: the possible values, and their descriptions
/// for `--help`, are the library's one list of names.
pub fn choice<T: Choice + Send + Sync>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(
        T::ALL
            .iter()
            .map(|v| PossibleValue::new(v.name()).help(v.description())),
    )
    .map(|name| {
        T::ALL
            .iter()
            .copied()
            .find(|v| v.name() == name)
            .expect("clap accepts only the listed names")
    })
}

/// What every subcommand needs besides its own arguments.
pub struct Context {
    /// The subcommand running: messages show its flags ([`crate::flags::render`]).
    pub command: &'static str,
    pub quiet: bool,
    pub verbose: u8,
    pub json: bool,
    pub force: bool,
    pub progress: Bars,
}

impl Context {
    /// The context of `command` with the global options.
    pub fn new(global: &GlobalArgs, command: &'static str, cancelled: Arc<AtomicBool>) -> Self {
        Context {
            command,
            quiet: global.quiet,
            verbose: global.verbose,
            json: global.json,
            force: global.force,
            progress: Bars::new(global.quiet, cancelled),
        }
    }

    /// Clears any progress bar before an error is printed.
    pub fn finish_progress(&self) {
        fascicle::Progress::end(&self.progress);
    }

    /// Prints a summary: JSON with `--json`, else the human-readable text (nothing with `-q`).
    pub fn print_summary<T: Serialize>(
        &self,
        value: &T,
        text: impl FnOnce() -> String,
    ) -> Result<()> {
        if self.json {
            let mut json = serde_json::to_string_pretty(value)?;
            json.push('\n');
            write_stdout(&json);
        } else if !self.quiet {
            write_stdout(&flags::render(self.command, &text()));
        }
        Ok(())
    }

    /// Prints warnings on stderr (unless `-q`).
    pub fn warn(&self, warnings: &[String]) {
        if !self.quiet {
            for w in warnings {
                eprintln!("warning: {}", flags::render(self.command, w));
            }
        }
    }

    /// Refuses to replace an existing file or folder unless `--force` was given.
    pub fn check_output(&self, path: &Path) -> Result<()> {
        if path.exists() && !self.force {
            bail!(
                "{} already exists; use --force to overwrite it",
                path.display()
            );
        }
        Ok(())
    }
}

/// Writes to stdout; a closed pipe (`fascicle inspect x --json | head`) is not an error.
pub(crate) fn write_stdout(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|()| out.flush());
}

/// The message `fascicle COMMAND` prints for `e` after `error: `: the library's own message
/// (complete: path, record, cause) or the chain of contexts, with the command's flags in place
/// of option keys.
pub fn error_message(command: &str, e: &anyhow::Error) -> String {
    let text = match e.downcast_ref::<fascicle::Error>() {
        Some(lib) => lib.to_string(),
        None => format!("{e:#}"),
    };
    flags::render(command, &text)
}

/// Runs one subcommand.
pub fn run(command: Command, ctx: &Context) -> Result<()> {
    match command {
        Command::Run(a) => run::run_command(*a, ctx),
        Command::Phantom(a) => phantom::run(a, ctx),
        Command::Inspect(a) => inspect::run(a, ctx),
        Command::Export(a) => export::run(a, ctx),
        Command::Mesh(a) => mesh::run(a, ctx),
        Command::Solve(a) => solve::run(a, ctx),
        Command::Repair(a) => repair::run(a, ctx),
        Command::Trace(a) => trace::run(a, ctx),
        Command::Tubes(a) => tubes::run(a, ctx),
        Command::Render(a) => render::run(a, ctx),
        Command::Print(a) => print::run(a, ctx),
        Command::Summarize(a) => summarize::run(a, ctx),
        Command::Compare(a) => compare::run(a, ctx),
        Command::View(a) => view::run(a, ctx),
        Command::Formats(a) => formats::run(a, ctx),
    }
}

/// The help of a surface file argument: the formats the registry says are read.
fn surface_file_help() -> String {
    format!(
        "The surface file ({}; detected by content, then by extension)",
        fascicle::formats::extension_list(
            fascicle::formats::DataKind::Surface,
            fascicle::formats::Capability::Read
        )
    )
}

/// A surface file argument with its unit scale.
#[derive(Debug, Args, Clone)]
pub struct SurfaceInput {
    #[arg(value_name = "SURFACE", help = surface_file_help())]
    pub path: PathBuf,
    /// Multiply coordinates by this factor (e.g. 1000 for a file in metres).
    #[arg(long, value_name = "FACTOR")]
    pub scale: Option<f64>,
}

impl SurfaceInput {
    /// Reads the surface and applies the scale; prints what the reader ignored unless quiet.
    pub fn read(&self, ctx: &Context) -> Result<fascicle::TriMesh> {
        let (mut mesh, warnings) = fascicle::surface::io::read_surface_noted(&self.path)?;
        if !ctx.quiet {
            for w in warnings {
                eprintln!("warning: {}: {w}", self.path.display());
            }
        }
        if let Some(s) = self.scale {
            if !(s.is_finite() && s > 0.0) {
                bail!("--scale must be a positive number, not {s}");
            }
            mesh.scale(s);
        }
        Ok(mesh)
    }
}

/// Where the tendons attach: `--origin SPEC` and `--insertion SPEC`, each repeatable.
#[derive(Debug, Args, Clone, Default)]
pub struct AttachArgs {
    /// Origin attachment (potential 1): auto (groups named origin, else the flat caps or the
    /// tendon tips `inspect` lists), top, bottom, plane:z>=V, group:NAME, file:PATH, cut:N,
    /// tip:N (the N-th end `inspect` lists), tracts:FILE (the proximal ends of DTI tracts;
    /// give the same file to --insertion for their distal ends), inside:PATH (a closed
    /// surface inside the muscle, an aponeurosis: the mesh leaves out its inside and
    /// fascicles end on it from both sides; use --bc flux). Repeat for several regions (one
    /// per head, one per sheet).
    #[arg(long = "origin", value_name = "SPEC")]
    pub origin: Vec<String>,
    /// Insertion attachment (potential 0); same forms as --origin.
    #[arg(long = "insertion", value_name = "SPEC")]
    pub insertion: Vec<String>,
    /// For tracts:FILE specs, the direction towards the origin: +z, -x, ... or three numbers
    /// (default: the end of the long axis with more of the muscle's volume).
    #[arg(long, value_name = "DIRECTION", allow_hyphen_values = true)]
    pub proximal: Option<String>,
}

impl AttachArgs {
    /// The flags as the library's settings.
    pub fn settings(&self) -> fascicle::settings::AttachSettings {
        fascicle::settings::AttachSettings {
            origin: self.origin.clone(),
            insertion: self.insertion.clone(),
            proximal: self.proximal.clone(),
        }
    }

    /// The parsed specs (empty lists mean `auto`).
    pub fn specs(
        &self,
    ) -> Result<(
        Vec<fascicle::surface::attach::AttachmentSpec>,
        Vec<fascicle::surface::attach::AttachmentSpec>,
    )> {
        Ok(self.settings().specs()?)
    }
}

/// Names `path` in a library error that does not already name a file, so the user learns
/// which input could not be processed. Interruption stays [`fascicle::Error::Cancelled`].
pub fn in_file(path: &Path) -> impl Fn(fascicle::Error) -> anyhow::Error + '_ {
    move |e| match e {
        fascicle::Error::Input(m) | fascicle::Error::Limit(m) | fascicle::Error::External(m) => {
            anyhow!("{}: {m}", path.display())
        }
        other => other.with_path(path).into(),
    }
}

/// The inputs of a run folder (`surface.stl`, `fascicles.vtp`) or the files given instead,
/// shared by `render` and `print`.
#[derive(Debug, Args, Clone)]
pub struct RunFolderInput {
    /// A run folder (from `fascicle run`) holding surface.stl and fascicles.vtp.
    #[arg(value_name = "OUTDIR", required_unless_present_all = ["surface", "fascicles"])]
    pub outdir: Option<PathBuf>,
    /// The muscle surface (instead of OUTDIR/surface.stl).
    #[arg(long, value_name = "SURFACE")]
    pub surface: Option<PathBuf>,
    /// The fascicles (instead of OUTDIR/fascicles.vtp).
    #[arg(long, value_name = "FASCICLES.vtp")]
    pub fascicles: Option<PathBuf>,
}

impl RunFolderInput {
    /// The surface and fascicle files: the flags, else the run folder's files.
    pub fn paths(&self) -> Result<(PathBuf, PathBuf)> {
        let from_dir = |name: &str| -> Result<PathBuf> {
            let Some(dir) = &self.outdir else {
                bail!("give a run folder OUTDIR, or both --surface and --fascicles");
            };
            if !dir.is_dir() {
                bail!(
                    "{}: not a folder (expected a run folder with surface.stl and fascicles.vtp)",
                    dir.display()
                );
            }
            let p = dir.join(name);
            if !p.exists() {
                bail!(
                    "{}: missing; the run folder needs surface.stl and fascicles.vtp \
                     (or give --surface and --fascicles)",
                    p.display()
                );
            }
            Ok(p)
        };
        let surface = match &self.surface {
            Some(p) => p.clone(),
            None => from_dir("surface.stl")?,
        };
        let fascicles = match &self.fascicles {
            Some(p) => p.clone(),
            None => from_dir("fascicles.vtp")?,
        };
        Ok((surface, fascicles))
    }
}

#[cfg(test)]
mod tests {
    use clap::{CommandFactory, Parser};

    use super::*;

    /// Every stage's options in one command, as `run` flattens them.
    #[derive(Debug, Parser)]
    struct AllStages {
        #[command(flatten)]
        attach: AttachArgs,
        #[command(flatten)]
        repair: repair::RepairArgs,
        #[command(flatten)]
        size: mesh::MeshSizeArgs,
        #[command(flatten)]
        solve: solve::SolveArgs,
        #[command(flatten)]
        trace: trace::TraceArgs,
        #[command(flatten)]
        tubes: tubes::TubeArgs,
        #[command(flatten)]
        render: render::RenderArgs,
    }

    #[test]
    fn stage_options_flatten_into_one_command_without_clashes() {
        AllStages::command().debug_assert();
        let a = AllStages::try_parse_from([
            "run",
            "--cut",
            "z<=40",
            "--cut",
            "x>=-3",
            "--smooth",
            "4",
            "--components",
            "all",
            "--tolerance",
            "1e-8",
            "--trace-tolerance",
            "0.01",
            "--grid",
            "5x6",
            "--max-length",
            "300",
            "--tube-radius",
            "0.8",
            "--fit",
            "--fit-mode",
            "common",
            "--size",
            "640x480",
            "--view",
            "iso",
            "--color-by",
            "length",
        ])
        .unwrap();
        let (r, cuts) = a.repair.options().unwrap();
        assert_eq!(cuts.len(), 2);
        assert_eq!(cuts[0].normal, [0.0, 0.0, 1.0]);
        assert_eq!(cuts[1].normal, [-1.0, 0.0, 0.0]);
        assert_eq!(r.smooth.iterations, 4);
        assert_eq!(
            r.components,
            fascicle::surface::repair::ComponentPolicy::All
        );
        assert!(r.fill_holes && r.require_closed);
        assert_eq!(a.solve.options().unwrap().tolerance, 1e-8);
        let t = a.trace.options().unwrap();
        assert_eq!(t.tolerance_mm, Some(0.01));
        assert_eq!(t.grid, [5, 6]);
        assert_eq!(t.seeding, fascicle::trace::SeedingMethod::Grid);
        assert_eq!(t.max_length_mm, Some(300.0));
        let tube = a.tubes.options().unwrap();
        assert_eq!(tube.radius, 0.8);
        assert_eq!(tube.fit, Some(fascicle::export::FitMode::Common));
        let p = a.render.options().unwrap();
        assert_eq!(p.size, Some([640, 480]));
        assert_eq!(p.views, [fascicle::render::View::Iso]);
        assert_eq!(p.color_by, fascicle::render::ColorBy::Length);
    }

    #[test]
    fn stage_defaults_match_the_library_defaults() {
        let a = AllStages::try_parse_from(["run"]).unwrap();
        let (r, cuts) = a.repair.options().unwrap();
        assert!(cuts.is_empty());
        assert_eq!(r, fascicle::surface::repair::RepairOptions::default());
        assert_eq!(
            a.trace.options().unwrap(),
            fascicle::trace::TraceOptions::default()
        );
        assert_eq!(
            a.tubes.options().unwrap(),
            fascicle::export::TubeOptions::default()
        );
        assert_eq!(
            a.render.options().unwrap(),
            fascicle::render::RenderOptions::default()
        );
        // The Default impls are the command line's defaults.
        assert_eq!(repair::RepairArgs::default().options().unwrap().0, r);
        assert_eq!(
            trace::TraceArgs::default().options().unwrap(),
            fascicle::trace::TraceOptions::default()
        );
        assert_eq!(
            tubes::TubeArgs::default().options().unwrap(),
            fascicle::export::TubeOptions::default()
        );
        assert_eq!(
            render::RenderArgs::default().options().unwrap(),
            fascicle::render::RenderOptions::default()
        );
    }

    #[test]
    fn choice_flags_take_exactly_the_library_names() {
        fn names<T: Choice>() -> Vec<String> {
            T::ALL.iter().map(|v| v.name().to_string()).collect()
        }
        let cmd = AllStages::command();
        let values = |long: &str| -> Vec<String> {
            let arg = cmd
                .get_arguments()
                .find(|a| a.get_long() == Some(long))
                .unwrap_or_else(|| panic!("no --{long}"));
            arg.get_possible_values()
                .iter()
                .map(|v| v.get_name().to_string())
                .collect()
        };
        use fascicle::{export, field, render, surface, trace, volume};
        assert_eq!(
            values("components"),
            names::<surface::repair::ComponentPolicy>()
        );
        assert_eq!(values("mesher"), names::<volume::MesherKind>());
        assert_eq!(values("grading"), names::<volume::Grading>());
        assert_eq!(values("solver"), names::<field::Solver>());
        assert_eq!(values("bc"), names::<field::BoundaryCondition>());
        assert_eq!(values("seeding"), names::<trace::SeedingMethod>());
        assert_eq!(values("fit-mode"), names::<export::FitMode>());
        assert_eq!(values("view"), names::<render::View>());
        assert_eq!(values("color-by"), names::<render::ColorBy>());
        let a = AllStages::try_parse_from(["run", "--solver", "jacobi", "--bc", "flux"]).unwrap();
        let s = a.solve.options().unwrap();
        assert_eq!(
            (s.solver, s.bc),
            (field::Solver::Jacobi, field::BoundaryCondition::Flux)
        );
    }

    #[test]
    fn bad_stage_options_are_explained() {
        let parse = |args: &[&str]| {
            AllStages::try_parse_from(std::iter::once("run").chain(args.iter().copied())).unwrap()
        };
        // As `run` prints them: the library names options, the command line its flags.
        let text = |e: anyhow::Error| error_message("run", &e);
        let e = text(parse(&["--cut", "q<=1"]).repair.options().unwrap_err());
        assert!(e.contains("--cut"), "{e}");
        let e = text(parse(&["--seeds", "0"]).trace.options().unwrap_err());
        assert_eq!(e, "--seeds must ask for at least 1 fascicle");
        let e = text(
            parse(&["--trace-tolerance=-1"])
                .trace
                .options()
                .unwrap_err(),
        );
        assert_eq!(
            e,
            "--trace-tolerance must be a positive length in mm, not -1"
        );
        let e = parse(&["--grid", "3x3", "--seeding", "flux"])
            .trace
            .options()
            .unwrap_err();
        assert!(text(e).contains("--grid"));
        let e = text(parse(&["--tube-sides", "2"]).tubes.options().unwrap_err());
        assert!(e.starts_with("--tube-sides must be between 3 and"), "{e}");
        for size in ["640", "0x10", "20000x20", "axb"] {
            let e = text(parse(&["--size", size]).render.options().unwrap_err());
            assert!(e.contains("--size"), "{size}: {e}");
        }
    }
}
