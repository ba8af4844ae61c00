//! `fascicle export FIELD.vtu --to calculix|febio|abaqus|csv|node-csv [--model]`: fiber
//! directions for finite-element models, numbered like the mesh file, or with `--model` a
//! complete model that the solver runs.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, ValueEnum};
use fascicle::export::fe_model::{
    Elements, FeModel, Hold, MaterialFile, MaterialOverride, ModelOptions,
};
use fascicle::export::febio_model::{self, FebioMaterial};
use fascicle::export::{abaqus, calculix, febio, fiber_csv};
use fascicle::field::vtu::read_field_vtu;
use fascicle::io::write_atomic;
use fascicle::options::OptionName;
use serde::Serialize;

use super::Context;

/// The FE formats `export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ExportFormat {
    /// CalculiX input (.inp, for `ccx`): *NODE, *ELEMENT C3D4 or C3D10, node sets, a
    /// per-element *DISTRIBUTION and *ORIENTATION in CalculiX's dialect; with --model a
    /// complete job.
    Calculix,
    /// FEBio (.feb): nodes, tet4 elements, per-element mat_axis (a = fiber), FEBio 3 format;
    /// with --model a complete FEBio 4 job.
    Febio,
    /// Abaqus input (.inp, for Abaqus; CalculiX refuses its orientation cards): *NODE,
    /// *ELEMENT TYPE=C3D4, a *DISTRIBUTION TABLE and *ORIENTATION whose first axis is the fiber.
    Abaqus,
    /// Per-element CSV: element, centroid, fiber, potential.
    Csv,
    /// Per-node CSV: node, position, potential, fiber.
    NodeCsv,
}

impl ExportFormat {
    fn extension(self) -> &'static str {
        match self {
            ExportFormat::Calculix => "inp",
            ExportFormat::Febio => "feb",
            ExportFormat::Abaqus => "inp",
            ExportFormat::Csv => "fibers.csv",
            ExportFormat::NodeCsv => "node-fibers.csv",
        }
    }
}

/// Arguments of `fascicle export`.
#[derive(Debug, Args)]
#[command(after_help = "\
Node and element numbers are those of the mesh file, so the fibers join your own model.
Which solver reads which: --to calculix for CalculiX (ccx), --to abaqus for Abaqus (CalculiX
does not read Abaqus's orientation cards and would silently run the material in global axes),
--to febio for FEBio.

--model writes a complete job instead of the mesh and fibres alone (CalculiX, or FEBio 4
with --to febio, where --febio-material muscle makes the belly FEBio's muscle material): the belly
(element set MUSCLE) and the tendon (TENDON, when `run` found one) as transversely isotropic
linear materials along the fibre, node sets ORIGIN, INSERTION (and ORIGIN_1, ORIGIN_2, ... per
head), SURFACE and one per internal sheet, and a static step that stretches the muscle along
its line of action (the origin's centroid to the insertion's) by --strain: the origin held
along that line only, two of its nodes pinned across it (--hold line; or in every direction,
--hold fixed, which auto picks where the origin runs along the line), the insertion moved. Units: mm, N,
MPa. Default constants (MPa): muscle E along 0.447, across 0.0224 (Morrow et al. 2010);
tendon E along 1200 (Maganaris & Paul 1999), across 10; every Poisson ratio 0.45; the shear
modulus between fibre and cross-plane equal to the cross-plane one unless given. The total
reaction forces of INSERTION and ORIGIN are printed to the job's .dat file.

Examples:
  fascicle export out/field.vtu --to calculix --model -o biceps.inp && ccx -i biceps
  fascicle export out/field.vtu --to calculix --model --elements tet10 --strain 0.05
  fascicle export out/field.vtu --to calculix --model --muscle-material e_fibre=10,e_across=1
  fascicle export out/field.vtu --to febio --model -o biceps.feb && febio4 -i biceps.feb
  fascicle export out/field.vtu --to febio -o biceps.feb
  fascicle export out/field.vtu --to abaqus
  fascicle export out/field.vtu --to csv -o fibers.csv")]
pub struct ExportArgs {
    /// The solved field (field.vtu from `fascicle solve` or `fascicle run`).
    #[arg(value_name = "FIELD.vtu")]
    pub field: PathBuf,
    /// Output format.
    #[arg(long = "to", value_enum, value_name = "FORMAT")]
    pub format: ExportFormat,
    /// Output file (default: the field's name with the format's extension).
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// Write a complete model that the solver runs (calculix, febio): materials, node sets and
    /// a stretch along the line of action.
    #[arg(long)]
    pub model: bool,
    /// Element type: tet4 (the mesh's linear tets) or tet10 (quadratic tets, a node added at
    /// the middle of every edge; calculix, and febio with --model).
    #[arg(long, value_name = "TYPE", value_parser = super::choice::<Elements>(), default_value = "tet4")]
    pub elements: Elements,
    /// How the model holds its origin: line (along the line of action only, two pins against
    /// rigid motion: a uniaxial stretch), fixed (every direction), auto (line where the origin
    /// faces the line of action, as a tendon end does; fixed where it runs along it, as the
    /// aponeuroses of a pennate muscle do).
    #[arg(long, value_name = "HOLD", value_parser = super::choice::<Hold>(), default_value = "auto")]
    pub hold: Hold,
    /// The belly's material in an FEBio model: linear (orthotropic elastic with the
    /// transversely isotropic constants) or muscle (FEBio's muscle material, Blemker 2005,
    /// passive, with the FEBio manual's example constants).
    #[arg(long, value_name = "MATERIAL", value_parser = super::choice::<FebioMaterial>(), default_value = "linear")]
    pub febio_material: FebioMaterial,
    /// The model's stretch along the line of action (0.01 = 1%; negative compresses).
    #[arg(
        long,
        value_name = "STRAIN",
        default_value_t = 0.01,
        allow_negative_numbers = true
    )]
    pub strain: f64,
    /// A TOML file of material constants: [muscle] and [tendon] tables with e_fibre,
    /// e_across, nu_fibre_across, nu_across, g_fibre_across (MPa); unset keys keep defaults.
    #[arg(long, value_name = "FILE.toml")]
    pub material: Option<PathBuf>,
    /// The belly's constants as KEY=VALUE,... (keys as in --material; over the file's).
    #[arg(long, value_name = "KEY=VALUE,...")]
    pub muscle_material: Option<String>,
    /// The tendon's constants as KEY=VALUE,... (keys as in --material; over the file's).
    #[arg(long, value_name = "KEY=VALUE,...")]
    pub tendon_material: Option<String>,
}

/// The model's options from the command line: defaults, then the material file, then the
/// KEY=VALUE lists; checked.
fn model_options(args: &ExportArgs) -> Result<ModelOptions> {
    let mut options = ModelOptions {
        strain: args.strain,
        elements: args.elements,
        hold: args.hold,
        ..ModelOptions::default()
    };
    if let Some(path) = &args.material {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", path.display()))?;
        let file =
            MaterialFile::parse(&text).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        options.muscle = options.muscle.with(&file.muscle);
        options.tendon = options.tendon.with(&file.tendon);
    }
    if let Some(list) = &args.muscle_material {
        options.muscle = options
            .muscle
            .with(&MaterialOverride::parse(list, OptionName::ModelMuscle)?);
    }
    if let Some(list) = &args.tendon_material {
        let given = MaterialOverride::parse(list, OptionName::ModelTendon)?;
        options.tendon = options.tendon.with(&given);
    }
    options.validate()?;
    Ok(options)
}

#[derive(Serialize)]
struct Summary {
    output: String,
    format: ExportFormat,
    #[serde(flatten)]
    written: fascicle::export::fiber_frame::FiberExportSummary,
    /// With --model: the stretch the model applies.
    #[serde(skip_serializing_if = "Option::is_none")]
    model: Option<ModelSummary>,
}

/// What a written model does.
#[derive(Serialize)]
struct ModelSummary {
    elements: Elements,
    /// From the origin's area centroid to the insertion's (mm).
    line_of_action_mm: f64,
    line_of_action_axis: [f64; 3],
    hold: Hold,
    strain: f64,
    insertion_displacement_mm: f64,
}

/// Runs `fascicle export`.
pub fn run(args: ExportArgs, ctx: &Context) -> Result<()> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| args.field.with_extension(args.format.extension()));
    ctx.check_output(&output)?;
    let takes_model = matches!(args.format, ExportFormat::Calculix | ExportFormat::Febio);
    let format_name = args
        .format
        .to_possible_value()
        .map_or("?".into(), |v| v.get_name().to_string());
    if (args.model || args.elements != Elements::Tet4) && !takes_model {
        anyhow::bail!("--model and --elements are written for --to calculix and --to febio, not --to {format_name}");
    }
    if args.format == ExportFormat::Febio && args.elements != Elements::Tet4 && !args.model {
        anyhow::bail!("--elements tet10 with --to febio needs --model");
    }
    if args.febio_material != FebioMaterial::Linear
        && !(args.model && args.format == ExportFormat::Febio)
    {
        anyhow::bail!("--febio-material is for --to febio --model");
    }
    let options = model_options(&args)?;
    let field = read_field_vtu(&args.field)?;
    let model = if takes_model {
        Some(FeModel::new(&field, options.elements)?)
    } else {
        None
    };
    let mut written = None;
    write_atomic(&output, |w| {
        let model = || model.as_ref().expect("built for calculix and febio");
        written = Some(match args.format {
            ExportFormat::Calculix => {
                calculix::write_calculix(w, model(), args.model.then_some(&options))?
            }
            ExportFormat::Febio if args.model => {
                febio_model::write_febio_model(w, model(), &options, args.febio_material)?
            }
            ExportFormat::Febio => febio::write_febio(w, &field)?,
            ExportFormat::Abaqus => abaqus::write_abaqus(w, &field)?,
            ExportFormat::Csv => fiber_csv::write_element_fibers_csv(w, &field)?,
            ExportFormat::NodeCsv => fiber_csv::write_node_fibers_csv(w, &field)?,
        });
        Ok(())
    })?;
    let Some(written) = written else {
        anyhow::bail!("{}: nothing was written", output.display());
    };
    if written.undefined_fibers > 0 && !ctx.quiet {
        eprintln!(
            "warning: {} elements have no fiber direction (zero gradient); they were given the x axis",
            written.undefined_fibers
        );
    }
    let summary = Summary {
        output: output.display().to_string(),
        format: args.format,
        written,
        model: model.filter(|_| args.model).map(|m| ModelSummary {
            elements: options.elements,
            line_of_action_mm: m.line.length,
            line_of_action_axis: m.line.axis.to_array(),
            hold: m.line.hold(options.hold),
            strain: options.strain,
            insertion_displacement_mm: m.displacement(options.strain),
        }),
    };
    ctx.print_summary(&summary, || {
        let mut text = format!(
            "{}: {} nodes, {} elements with fiber directions\n",
            summary.output, written.nodes, written.elements
        );
        if let Some(m) = &summary.model {
            let [x, y, z] = m.line_of_action_axis;
            text += &format!(
                "model: {} elements, stretched by {} along the line of action ({:.1} mm along \
                 ({x:.3}, {y:.3}, {z:.3})): the insertion moves {:.4} mm, the origin held {}\n",
                m.elements,
                m.strain,
                m.line_of_action_mm,
                m.insertion_displacement_mm,
                match m.hold {
                    Hold::Fixed => "in every direction",
                    _ => "along the line, two nodes pinned across it",
                }
            );
        }
        text
    })
}
