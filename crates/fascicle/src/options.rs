//! What the stages' options share: the names messages give them ([`OptionName`]) and values
//! chosen by name from a short list ([`Choice`]).

use std::fmt;

use crate::error::{Error, Result};

/// An option of a stage, as messages name it: errors about an option's value carry it
/// ([`Error::Option`]), and messages that advise changing an option write it with `Display`,
/// which gives its key in backticks (`` `mesh.cell_size` ``). The key names the field of the
/// stage's options (`MeshOptions::cell_size`), as report.json's `parameters` do. Front ends
/// show the names their own way: the command line replaces each key with its flag (one table,
/// `fascicle_cli::flags`), so the library never names a flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum OptionName {
    /// The factor the input surface's coordinates are multiplied by (units to millimetres).
    Scale,
    /// The half-space cuts of the prepared surface (`RunConfig::cuts`).
    Cuts,
    /// The distance within which the repair merges vertices.
    WeldTolerance,
    /// The longest hole boundary filled by a minimum-weight triangulation.
    MaxMwtVertices,
    /// The largest fraction of the surface area a filled hole may have.
    MaxHoleArea,
    /// Taubin smoothing iterations of the repair.
    Smooth,
    /// The largest relative volume change smoothing may make.
    SmoothVolumeTolerance,
    /// Taubin's shrinking step.
    SmoothLambda,
    /// Taubin's inflating step.
    SmoothMu,
    /// Which connected components the repair keeps.
    Components,
    /// Where the origin attaches (`RunConfig::origin`, the origin specs of `label_surface`).
    Origin,
    /// Where the insertion attaches.
    Insertion,
    /// The mesher's lattice cell size.
    CellSize,
    /// Lattice cells along the longest extent.
    Resolution,
    /// Graded (octree) or uniform lattice.
    Grading,
    /// The finest cell of a graded lattice.
    MinCellSize,
    /// Cells a graded lattice puts across the thinnest part.
    CellsAcross,
    /// Levels of 1-to-8 refinement after meshing.
    Refine,
    /// Which volume mesher runs.
    Mesher,
    /// The linear solver.
    Solver,
    /// The relative residual the iterative solvers stop at.
    Tolerance,
    /// The iterative solvers' iteration limit.
    MaxIterations,
    /// The boundary condition on the attachments.
    Bc,
    /// The potential of the origin.
    OriginPotential,
    /// The potential of the insertion.
    InsertionPotential,
    /// Conductivity per 3D physical group.
    Conductivity,
    /// How seeds are placed.
    Seeding,
    /// Seeds of area, flux and volume seeding.
    Seeds,
    /// The seed grid of grid seeding.
    Grid,
    /// The local error tolerance of an integration step.
    TraceTolerance,
    /// The largest distance between consecutive fascicle points.
    MaxSegment,
    /// The largest integration step.
    MaxStep,
    /// The length at which a line stops as too long.
    MaxLength,
    /// The step attempts after which a line stops as too long.
    MaxSteps,
    /// The steepest angle at which a line slides along the free surface.
    MaxSlideAngle,
    /// The memory the fascicles may take.
    TraceMemory,
    /// The arc length over which a fascicle's end direction is taken.
    EndWindow,
    /// The radius within which attachment normals are averaged.
    AttachmentRadius,
    /// The tube radius.
    TubeRadius,
    /// Sides of a tube's cross-section.
    TubeSides,
    /// The most fascicles made into tubes.
    MaxFibers,
    /// Shrinking the tubes so that none crosses another or the surface.
    Fit,
    /// With fitting, the radius below which tubes are dropped.
    MinTubeRadius,
    /// The picture's width in pixels.
    Width,
    /// The picture's height in pixels.
    Height,
    /// The picture's views.
    View,
    /// The tessellation density of a phantom.
    PhantomResolution,
    /// Holes punched in a phantom's free surface.
    Holes,
    /// The pennation angle of the sheet-pennate phantom.
    PhantomAngle,
    /// The jitter of a phantom's free surface.
    Noise,
    /// The memory a run may use (`RunConfig::max_memory_bytes`).
    MaxMemory,
    /// The outputs a run writes (`OutputOptions::select`).
    Outputs,
    /// Replacing an existing output folder (the `force` of `pipeline::run`).
    Force,
    /// The tool that wrote a DTI volume (`DtiOptions::convention`).
    DtiConvention,
    /// The frame of a DTI volume's vectors.
    DtiFrame,
    /// The lowest fractional anisotropy of a DTI voxel that is compared.
    MinFa,
    /// How tendon is told from belly (`RunConfig::tendon`).
    Tendon,
    /// The cross-section share under which a muscle's end is thin (`TendonOptions::area_fraction`).
    TendonFraction,
    /// The stretch of an exported FE model (`ModelOptions::strain`).
    ModelStrain,
    /// The element order of an exported FE model.
    ModelElements,
    /// The material file of an exported FE model.
    ModelMaterial,
    /// The belly's constants of an exported FE model.
    ModelMuscle,
    /// The tendon's constants of an exported FE model.
    ModelTendon,
}

impl OptionName {
    /// Every option.
    pub const ALL: &'static [OptionName] = &[
        OptionName::Scale,
        OptionName::Cuts,
        OptionName::WeldTolerance,
        OptionName::MaxMwtVertices,
        OptionName::MaxHoleArea,
        OptionName::Smooth,
        OptionName::SmoothVolumeTolerance,
        OptionName::SmoothLambda,
        OptionName::SmoothMu,
        OptionName::Components,
        OptionName::Origin,
        OptionName::Insertion,
        OptionName::CellSize,
        OptionName::Resolution,
        OptionName::Grading,
        OptionName::MinCellSize,
        OptionName::CellsAcross,
        OptionName::Refine,
        OptionName::Mesher,
        OptionName::Solver,
        OptionName::Tolerance,
        OptionName::MaxIterations,
        OptionName::Bc,
        OptionName::OriginPotential,
        OptionName::InsertionPotential,
        OptionName::Conductivity,
        OptionName::Seeding,
        OptionName::Seeds,
        OptionName::Grid,
        OptionName::TraceTolerance,
        OptionName::MaxSegment,
        OptionName::MaxStep,
        OptionName::MaxLength,
        OptionName::MaxSteps,
        OptionName::MaxSlideAngle,
        OptionName::TraceMemory,
        OptionName::EndWindow,
        OptionName::AttachmentRadius,
        OptionName::TubeRadius,
        OptionName::TubeSides,
        OptionName::MaxFibers,
        OptionName::Fit,
        OptionName::MinTubeRadius,
        OptionName::Width,
        OptionName::Height,
        OptionName::View,
        OptionName::PhantomResolution,
        OptionName::Holes,
        OptionName::PhantomAngle,
        OptionName::Noise,
        OptionName::MaxMemory,
        OptionName::Outputs,
        OptionName::Force,
        OptionName::DtiConvention,
        OptionName::DtiFrame,
        OptionName::MinFa,
        OptionName::Tendon,
        OptionName::TendonFraction,
        OptionName::ModelStrain,
        OptionName::ModelElements,
        OptionName::ModelMaterial,
        OptionName::ModelMuscle,
        OptionName::ModelTendon,
    ];

    /// The key: the options struct and field (`mesh.cell_size`).
    pub fn key(self) -> &'static str {
        match self {
            OptionName::Scale => "scale",
            OptionName::Cuts => "cuts",
            OptionName::WeldTolerance => "repair.weld_tolerance",
            OptionName::MaxMwtVertices => "repair.holes.max_mwt_vertices",
            OptionName::MaxHoleArea => "repair.holes.max_area_fraction",
            OptionName::Smooth => "repair.smooth.iterations",
            OptionName::SmoothVolumeTolerance => "repair.smooth.volume_tolerance",
            OptionName::SmoothLambda => "repair.smooth.lambda",
            OptionName::SmoothMu => "repair.smooth.mu",
            OptionName::Components => "repair.components",
            OptionName::Origin => "origin",
            OptionName::Insertion => "insertion",
            OptionName::CellSize => "mesh.cell_size",
            OptionName::Resolution => "mesh.resolution",
            OptionName::Grading => "mesh.grading",
            OptionName::MinCellSize => "mesh.min_cell_size",
            OptionName::CellsAcross => "mesh.cells_across",
            OptionName::Refine => "mesh.refine",
            OptionName::Mesher => "mesh.mesher",
            OptionName::Solver => "solve.solver",
            OptionName::Tolerance => "solve.tolerance",
            OptionName::MaxIterations => "solve.max_iterations",
            OptionName::Bc => "solve.bc",
            OptionName::OriginPotential => "solve.origin_potential",
            OptionName::InsertionPotential => "solve.insertion_potential",
            OptionName::Conductivity => "solve.conductivity",
            OptionName::Seeding => "trace.seeding",
            OptionName::Seeds => "trace.seeds",
            OptionName::Grid => "trace.grid",
            OptionName::TraceTolerance => "trace.tolerance_mm",
            OptionName::MaxSegment => "trace.max_segment_mm",
            OptionName::MaxStep => "trace.max_step_mm",
            OptionName::MaxLength => "trace.max_length_mm",
            OptionName::MaxSteps => "trace.max_steps",
            OptionName::MaxSlideAngle => "trace.max_slide_angle_deg",
            OptionName::TraceMemory => "trace.memory_limit_bytes",
            OptionName::EndWindow => "metrics.end_window_mm",
            OptionName::AttachmentRadius => "metrics.attachment_radius_mm",
            OptionName::TubeRadius => "tubes.radius",
            OptionName::TubeSides => "tubes.sides",
            OptionName::MaxFibers => "tubes.max_fibers",
            OptionName::Fit => "tubes.fit",
            OptionName::MinTubeRadius => "tubes.min_radius",
            OptionName::Width => "render.width",
            OptionName::Height => "render.height",
            OptionName::View => "render.views",
            OptionName::PhantomResolution => "phantom.resolution",
            OptionName::Holes => "phantom.holes",
            OptionName::PhantomAngle => "phantom.angle",
            OptionName::Noise => "phantom.noise",
            OptionName::MaxMemory => "max_memory_bytes",
            OptionName::Outputs => "outputs.files",
            OptionName::Force => "force",
            OptionName::DtiConvention => "dti.convention",
            OptionName::DtiFrame => "dti.frame",
            OptionName::MinFa => "dti.min_fa",
            OptionName::Tendon => "tendon",
            OptionName::TendonFraction => "tendon.area_fraction",
            OptionName::ModelStrain => "model.strain",
            OptionName::ModelElements => "model.elements",
            OptionName::ModelMaterial => "model.material",
            OptionName::ModelMuscle => "model.muscle",
            OptionName::ModelTendon => "model.tendon",
        }
    }

    /// What the option is, for a front end that has no name of its own for it ("the cell size").
    pub fn description(self) -> &'static str {
        match self {
            OptionName::Scale => "the scale factor of the input",
            OptionName::Cuts => "the cuts",
            OptionName::WeldTolerance => "the weld tolerance",
            OptionName::MaxMwtVertices => "the largest hole triangulated by weight",
            OptionName::MaxHoleArea => "the largest hole area",
            OptionName::Smooth => "the number of smoothing iterations",
            OptionName::SmoothVolumeTolerance => "the smoothing volume tolerance",
            OptionName::SmoothLambda => "the smoothing step lambda",
            OptionName::SmoothMu => "the smoothing step mu",
            OptionName::Components => "the components policy",
            OptionName::Origin => "the origin spec",
            OptionName::Insertion => "the insertion spec",
            OptionName::CellSize => "the cell size",
            OptionName::Resolution => "the lattice resolution",
            OptionName::Grading => "the grading",
            OptionName::MinCellSize => "the finest cell size",
            OptionName::CellsAcross => "the cells across the thinnest part",
            OptionName::Refine => "the refinement levels",
            OptionName::Mesher => "the mesher",
            OptionName::Solver => "the solver",
            OptionName::Tolerance => "the solver tolerance",
            OptionName::MaxIterations => "the iteration limit",
            OptionName::Bc => "the boundary condition",
            OptionName::OriginPotential => "the origin potential",
            OptionName::InsertionPotential => "the insertion potential",
            OptionName::Conductivity => "the conductivities",
            OptionName::Seeding => "the seeding method",
            OptionName::Seeds => "the number of seeds",
            OptionName::Grid => "the seed grid",
            OptionName::TraceTolerance => "the step tolerance",
            OptionName::MaxSegment => "the largest segment length",
            OptionName::MaxStep => "the largest step",
            OptionName::MaxLength => "the length limit",
            OptionName::MaxSteps => "the step limit",
            OptionName::MaxSlideAngle => "the steepest slide angle",
            OptionName::TraceMemory => "the memory limit",
            OptionName::EndWindow => "the end window",
            OptionName::AttachmentRadius => "the attachment radius",
            OptionName::TubeRadius => "the tube radius",
            OptionName::TubeSides => "the number of tube sides",
            OptionName::MaxFibers => "the fiber limit",
            OptionName::Fit => "fitting",
            OptionName::MinTubeRadius => "the smallest tube radius",
            OptionName::Width => "the picture width",
            OptionName::Height => "the picture height",
            OptionName::View => "the views",
            OptionName::PhantomResolution => "the phantom resolution",
            OptionName::Holes => "the number of holes",
            OptionName::PhantomAngle => "the pennation angle",
            OptionName::Noise => "the noise amplitude",
            OptionName::MaxMemory => "the memory limit",
            OptionName::Outputs => "the outputs",
            OptionName::Force => "replacing the existing output",
            OptionName::DtiConvention => "the DTI convention",
            OptionName::DtiFrame => "the DTI vector frame",
            OptionName::MinFa => "the minimum FA",
            OptionName::Tendon => "the tendon classification",
            OptionName::TendonFraction => "the tendon's cross-section fraction",
            OptionName::ModelStrain => "the model's strain",
            OptionName::ModelElements => "the model's element type",
            OptionName::ModelMaterial => "the model's material file",
            OptionName::ModelMuscle => "the model's muscle constants",
            OptionName::ModelTendon => "the model's tendon constants",
        }
    }
}

impl fmt::Display for OptionName {
    /// The key in backticks.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`", self.key())
    }
}

/// An option whose value is one of a few named choices (`solver = amg`): the one list of names
/// that parsing, printing, the command line's help and the reports use. Implemented with
/// [`named_choices!`](crate::named_choices), which also gives the type `FromStr` and `Display`.
pub trait Choice: Copy + PartialEq + 'static {
    /// What the choice is of, as messages name it ("solver").
    const WHAT: &'static str;
    /// Every value, in the order help lists them.
    const ALL: &'static [Self];
    /// The value's name.
    fn name(self) -> &'static str;
    /// One line on what the value does (a phrase for `--help`, without a final full stop).
    fn description(self) -> &'static str;
}

/// The value of `T` named `s` (trimmed, ASCII case-insensitive, `_` and `-` alike); the error
/// lists the names.
pub fn parse_choice<T: Choice>(s: &str) -> Result<T> {
    let wanted = s.trim().replace('_', "-");
    T::ALL
        .iter()
        .copied()
        .find(|v| v.name().eq_ignore_ascii_case(&wanted))
        .ok_or_else(|| {
            let names: Vec<&str> = T::ALL.iter().map(|v| v.name()).collect();
            let list = match names.split_last() {
                Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
                _ => names.join(""),
            };
            Error::input(format!("unknown {} '{s}': expected {list}", T::WHAT))
        })
}

/// Implements [`Choice`], `FromStr` (through [`parse_choice`]) and `Display` (the name) for an
/// enum from one table: `named_choices!(Solver, "solver", [Amg => "amg": "…", …]);`.
#[macro_export]
macro_rules! named_choices {
    ($ty:ident, $what:literal, [$($variant:ident => $name:literal: $description:literal),+ $(,)?]) => {
        impl $crate::options::Choice for $ty {
            const WHAT: &'static str = $what;
            const ALL: &'static [Self] = &[$($ty::$variant),+];
            fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
            fn description(self) -> &'static str {
                match self {
                    $($ty::$variant => $description),+
                }
            }
        }

        impl std::str::FromStr for $ty {
            type Err = $crate::error::Error;
            fn from_str(s: &str) -> $crate::error::Result<Self> {
                $crate::options::parse_choice(s)
            }
        }

        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str($crate::options::Choice::name(*self))
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::tubes::FitMode;
    use crate::field::solver::Solver;
    use crate::field::BoundaryCondition;
    use crate::render::{ColorBy, View};
    use crate::surface::repair::ComponentPolicy;
    use crate::trace::SeedingMethod;
    use crate::volume::MesherKind;

    fn round_trips<T: Choice + std::str::FromStr + std::fmt::Display + std::fmt::Debug>() {
        assert!(!T::ALL.is_empty());
        for &v in T::ALL {
            assert!(!v.description().is_empty(), "{v:?}");
            assert_eq!(v.to_string(), v.name());
            assert!(v.name().parse::<T>().ok() == Some(v), "{v:?}");
            let shouted = format!(" {} ", v.name().to_uppercase());
            assert!(shouted.parse::<T>().ok() == Some(v), "{v:?}");
        }
        let e = parse_choice::<T>("nonsense").err().unwrap().to_string();
        assert!(e.contains(T::WHAT) && e.contains(T::ALL[0].name()), "{e}");
    }

    #[test]
    fn option_names_have_one_key_each_and_errors_lead_with_it() {
        let mut keys: Vec<&str> = OptionName::ALL.iter().map(|o| o.key()).collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), OptionName::ALL.len(), "duplicate keys");
        for o in OptionName::ALL {
            assert!(!o.description().is_empty() && !o.key().contains('`'));
            assert_eq!(o.to_string(), format!("`{}`", o.key()));
        }
        let e = Error::option(OptionName::CellSize, "must be a positive length, not -1");
        assert_eq!(
            e.to_string(),
            "`mesh.cell_size` must be a positive length, not -1"
        );
    }

    /// The flags (`--name`, given as `name`) a line of source names outside comments.
    fn flags_in(line: &str) -> Vec<String> {
        let code = line.split("//").next().unwrap_or("");
        let b = code.as_bytes();
        let mut out = Vec::new();
        for i in 0..b.len().saturating_sub(2) {
            let before = if i == 0 { b' ' } else { b[i - 1] };
            if &b[i..i + 2] == b"--"
                && b[i + 2].is_ascii_lowercase()
                && !before.is_ascii_alphanumeric()
                && before != b'-'
            {
                let end = (i + 2..b.len())
                    .find(|&j| !(b[j].is_ascii_lowercase() || b[j] == b'-'))
                    .unwrap_or(b.len());
                out.push(code[i + 2..end].to_string());
            }
        }
        out
    }

    #[test]
    fn no_library_message_names_a_command_line_flag() {
        // Messages name options through `OptionName`; only the command line knows its flags.
        // The exceptions are arguments passed to external programs: gmsh by the mesher, and
        // PrusaSlicer by the test that slices the 3MF.
        let slicer = [
            "help",
            "export-gcode",
            "nozzle-diameter",
            "filament-diameter",
            "temperature",
            "first-layer-temperature",
            "layer-height",
            "first-layer-height",
            "output",
        ];
        let allowed: Vec<(&str, &str)> = [("volume/gmsh_external.rs", "version")]
            .into_iter()
            .chain(slicer.map(|f| ("export/threemf.rs", f)))
            .collect();
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
        let mut stack = vec![root.clone()];
        let mut found = Vec::new();
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    stack.push(path);
                    continue;
                }
                let name = path.strip_prefix(&root).unwrap().display().to_string();
                let text = std::fs::read_to_string(&path).unwrap();
                for (n, line) in text.lines().enumerate() {
                    for flag in flags_in(line) {
                        if !allowed.contains(&(name.as_str(), flag.as_str())) {
                            found.push(format!("{name}:{}: {flag}", n + 1));
                        }
                    }
                }
            }
        }
        assert!(
            found.is_empty(),
            "flags in library code:\n{}",
            found.join("\n")
        );
        let dashes = "-".repeat(2);
        let line = format!("  \"use {dashes}cell-size\" // {dashes}not-this");
        assert_eq!(flags_in(&line), ["cell-size"]);
    }

    #[test]
    fn every_choice_parses_its_own_names_and_lists_them_when_asked_for_another() {
        round_trips::<ComponentPolicy>();
        round_trips::<MesherKind>();
        round_trips::<Solver>();
        round_trips::<BoundaryCondition>();
        round_trips::<SeedingMethod>();
        round_trips::<FitMode>();
        round_trips::<View>();
        round_trips::<ColorBy>();
        assert_eq!(
            "per_fascicle".parse::<FitMode>().unwrap(),
            FitMode::PerFascicle
        );
        let e = "poisson".parse::<SeedingMethod>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown seeding method 'poisson': expected area, flux, grid or volume"
        );
    }
}
