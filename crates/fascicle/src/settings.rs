//! The options as front ends give them: flat data, one field per command-line flag, TOML key and
//! Python keyword (`cell_size` is `--cell-size`, `cell-size = 1.5` and `cell_size=1.5`).
//!
//! Each stage's settings have one [`Default`] (taken from the stage's own options, so a default
//! lives in one place), (de)serialise with serde, and convert with `options()` into the checked
//! options the stage takes: parsing the text forms (`--cut 'z<=240'`, `--grid 20x30`,
//! `--size 800x600`, `--max-memory 8G`), applying the rules between options (`--grid` implies
//! grid seeding) and running the stage's `validate()`. The command line copies its flags into
//! these structs, the Python package deserialises its keyword arguments into them
//! ([`RunSettings::from_json`]), and both get the same values and the same errors; an error
//! about an option names its [`OptionName`], which each front end shows its own way
//! ([`keyword`] gives the settings' name).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::export::fascicles_vtp::Precision;
use crate::export::tubes::{FitMode, TubeGroups, TubeOptions};
use crate::export::VtpOptions;
use crate::field::conductivity::RegionKey;
use crate::field::solve::{BoundaryCondition, SolveOptions};
use crate::field::solver::Solver;
use crate::options::OptionName;
use crate::pipeline::{default_print_tubes, default_tubes, parse_memory, RunConfig};
use crate::render::{ColorBy, RenderOptions, View, DEFAULT_MAX_LINES, DEFAULT_VIEWS, MAX_SIDE};
use crate::surface::attach::{AttachOptions, AttachmentSpec};
use crate::surface::cut::HalfSpace;
use crate::surface::repair::{ComponentPolicy, RepairOptions};
use crate::trace::options::{parse_grid, SeedingMethod, TraceOptions};
use crate::trace::tendon::given::TendonSpec;
use crate::trace::tendon::TendonOptions;
use crate::volume::{Grading, MeshOptions, MesherKind};

/// The settings' name of each option that has one: its field below, which is also the TOML key
/// and the Python keyword (the command line's flag is `--` and the name with `-` for `_`, but
/// for a few flags that differ per subcommand).
pub fn keyword(option: OptionName) -> Option<&'static str> {
    use OptionName as O;
    Some(match option {
        O::Scale => "scale",
        O::Cuts => "cut",
        O::Smooth => "smooth",
        O::Components => "components",
        O::Origin => "origin",
        O::Insertion => "insertion",
        O::CellSize => "cell_size",
        O::Resolution => "resolution",
        O::Grading => "grading",
        O::MinCellSize => "min_cell_size",
        O::CellsAcross => "cells_across",
        O::Refine => "refine",
        O::Mesher => "mesher",
        O::Solver => "solver",
        O::Tolerance => "tolerance",
        O::Bc => "bc",
        O::OriginPotential => "origin_potential",
        O::InsertionPotential => "insertion_potential",
        O::Conductivity => "conductivity",
        O::Seeding => "seeding",
        O::Seeds => "seeds",
        O::Grid => "grid",
        O::TraceTolerance => "trace_tolerance",
        O::MaxLength => "max_length",
        O::TraceMemory | O::MaxMemory => "max_memory",
        O::Outputs => "outputs",
        O::TubeRadius => "tube_radius",
        O::TubeSides => "tube_sides",
        O::MaxFibers => "max_fibers",
        O::Fit => "fit",
        O::Width | O::Height => "size",
        O::View => "view",
        O::Force => "force",
        O::Tendon => "tendon",
        O::TendonFraction => "tendon_fraction",
        _ => return None,
    })
}

/// `message` with every option key in backticks replaced by `name(option)`, or by the option's
/// description where that gives none: how a front end shows the library's messages.
pub fn name_options(message: &str, name: impl Fn(OptionName) -> Option<String>) -> String {
    if !message.contains('`') {
        return message.to_string();
    }
    let mut out = message.to_string();
    for &option in OptionName::ALL {
        let key = option.to_string();
        if out.contains(&key) {
            let shown = name(option).unwrap_or_else(|| option.description().to_string());
            out = out.replace(&key, &shown);
        }
    }
    out
}

/// Serde of a [`Choice`] as its name; `true`/`false` read as `on`/`off`.
mod choice {
    use std::str::FromStr;

    use serde::de::{self, Visitor};
    use serde::{Deserializer, Serializer};

    use crate::options::Choice;

    pub fn serialize<T: Choice, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(v.name())
    }

    pub fn deserialize<'de, T, D>(d: D) -> Result<T, D::Error>
    where
        T: Choice + FromStr<Err = crate::Error>,
        D: Deserializer<'de>,
    {
        d.deserialize_any(Named(std::marker::PhantomData))
    }

    pub struct Named<T>(pub std::marker::PhantomData<T>);

    impl<T: Choice + FromStr<Err = crate::Error>> Visitor<'_> for Named<T> {
        type Value = T;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            let names: Vec<&str> = T::ALL.iter().map(|v| v.name()).collect();
            write!(f, "one of {}", names.join(", "))
        }
        fn visit_str<E: de::Error>(self, s: &str) -> Result<T, E> {
            s.parse().map_err(|e: crate::Error| E::custom(e))
        }
        fn visit_bool<E: de::Error>(self, b: bool) -> Result<T, E> {
            self.visit_str(if b { "on" } else { "off" })
        }
    }

    /// An optional choice (`None` for null).
    pub mod option {
        use super::*;

        pub fn serialize<T: Choice, S: Serializer>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
            match v {
                Some(v) => s.serialize_str(v.name()),
                None => s.serialize_none(),
            }
        }

        pub fn deserialize<'de, T, D>(d: D) -> Result<Option<T>, D::Error>
        where
            T: Choice + FromStr<Err = crate::Error>,
            D: Deserializer<'de>,
        {
            let text: Option<serde_json::Value> = serde::Deserialize::deserialize(d)?;
            match text {
                None => Ok(None),
                Some(serde_json::Value::String(s)) => {
                    s.parse().map(Some).map_err(de::Error::custom)
                }
                Some(serde_json::Value::Bool(b)) => {
                    let name = if b { "on" } else { "off" };
                    name.parse().map(Some).map_err(de::Error::custom)
                }
                Some(other) => Err(de::Error::custom(format!("expected a name, not {other}"))),
            }
        }
    }

    /// A list of choices: a list of names, or one text of names separated by commas.
    pub mod list {
        use super::*;

        pub fn serialize<T: Choice, S: Serializer>(v: &[T], s: S) -> Result<S::Ok, S::Error> {
            s.collect_seq(v.iter().map(|v| v.name()))
        }

        pub fn deserialize<'de, T, D>(d: D) -> Result<Vec<T>, D::Error>
        where
            T: Choice + FromStr<Err = crate::Error>,
            D: Deserializer<'de>,
        {
            super::super::texts::deserialize(d)?
                .iter()
                .flat_map(|s| s.split(','))
                .map(|s| s.parse().map_err(de::Error::custom))
                .collect()
        }
    }
}

/// Serde of a list of texts that also takes one text (`origin = "top"`).
mod texts {
    use serde::{Deserialize, Deserializer};

    #[derive(Deserialize)]
    #[serde(untagged)]
    enum OneOrMany {
        One(String),
        Many(Vec<String>),
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<String>, D::Error> {
        Ok(match OneOrMany::deserialize(d)? {
            OneOrMany::One(s) => vec![s],
            OneOrMany::Many(v) => v,
        })
    }

    /// An optional list (`None` for null).
    pub mod option {
        use super::*;

        pub fn deserialize<'de, D: Deserializer<'de>>(
            d: D,
        ) -> Result<Option<Vec<String>>, D::Error> {
            let v: Option<OneOrMany> = Option::deserialize(d)?;
            Ok(v.map(|v| match v {
                OneOrMany::One(s) => vec![s],
                OneOrMany::Many(v) => v,
            }))
        }
    }
}

/// The repair of `fascicle repair` and `run`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RepairSettings {
    /// Half-space cuts (`z<=240`), applied in order.
    #[serde(deserialize_with = "texts::deserialize")]
    pub cut: Vec<String>,
    /// Taubin smoothing iterations.
    pub smooth: usize,
    /// Which connected components are kept.
    #[serde(with = "choice")]
    pub components: ComponentPolicy,
    /// Leave holes open (and do not require a closed surface).
    pub no_fill: bool,
}

impl Default for RepairSettings {
    fn default() -> Self {
        let o = RepairOptions::default();
        RepairSettings {
            cut: Vec::new(),
            smooth: o.smooth.iterations,
            components: o.components,
            no_fill: !o.fill_holes,
        }
    }
}

impl RepairSettings {
    /// The repair options, checked, and the parsed cuts in the order given.
    pub fn options(&self) -> Result<(RepairOptions, Vec<HalfSpace>)> {
        let cuts = self
            .cut
            .iter()
            .map(|c| {
                HalfSpace::parse(c)
                    .map_err(|e| Error::option(OptionName::Cuts, format!("{c:?}: {e}")))
            })
            .collect::<Result<Vec<_>>>()?;
        let mut options = RepairOptions {
            components: self.components,
            fill_holes: !self.no_fill,
            require_closed: !self.no_fill,
            ..RepairOptions::default()
        };
        options.smooth.iterations = self.smooth;
        options.validate()?;
        Ok((options, cuts))
    }
}

/// Where the attachments are: attachment specs (empty for `auto`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AttachSettings {
    #[serde(deserialize_with = "texts::deserialize")]
    pub origin: Vec<String>,
    #[serde(deserialize_with = "texts::deserialize")]
    pub insertion: Vec<String>,
    /// The direction towards the origin for `tracts:` specs (`+z`, `-x`, or three numbers);
    /// `None`: the end of the long axis with more volume.
    pub proximal: Option<String>,
}

/// A direction: `+x`, `x`, `-y`, ... or three numbers separated by commas or spaces.
pub fn parse_direction(text: &str) -> Result<[f64; 3]> {
    let t = text.trim().to_ascii_lowercase();
    let bad = || {
        Error::input(format!(
            "proximal direction '{text}': expected +x, -x, +y, -y, +z, -z or three numbers"
        ))
    };
    let (sign, axis) = match t.strip_prefix('-') {
        Some(rest) => (-1.0, rest),
        None => (1.0, t.strip_prefix('+').unwrap_or(&t)),
    };
    let unit = |k: usize| {
        let mut v = [0.0; 3];
        v[k] = sign;
        v
    };
    match axis {
        "x" => return Ok(unit(0)),
        "y" => return Ok(unit(1)),
        "z" => return Ok(unit(2)),
        _ => {}
    }
    let numbers: Vec<f64> = t
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|w| !w.is_empty())
        .map(|w| w.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(bad)?;
    match numbers.as_slice() {
        &[x, y, z] if x * x + y * y + z * z > 0.0 => Ok([x, y, z]),
        _ => Err(bad()),
    }
}

impl AttachSettings {
    /// The attach stage's options: the proximal direction of `tracts:` specs.
    pub fn options(&self) -> Result<AttachOptions> {
        let mut options = AttachOptions::default();
        options.tracts.proximal = self.proximal.as_deref().map(parse_direction).transpose()?;
        Ok(options)
    }

    /// The parsed origin and insertion specs (empty lists mean `auto`).
    pub fn specs(&self) -> Result<(Vec<AttachmentSpec>, Vec<AttachmentSpec>)> {
        let parse =
            |v: &[String]| -> Result<Vec<AttachmentSpec>> { v.iter().map(|s| s.parse()).collect() };
        Ok((parse(&self.origin)?, parse(&self.insertion)?))
    }
}

/// The mesh size and mesher of `fascicle mesh` and `run`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MeshSettings {
    pub cell_size: Option<f64>,
    #[serde(with = "choice")]
    pub grading: Grading,
    pub min_cell_size: Option<f64>,
    pub cells_across: f64,
    pub resolution: Option<usize>,
    pub refine: usize,
    #[serde(with = "choice")]
    pub mesher: MesherKind,
}

impl Default for MeshSettings {
    fn default() -> Self {
        let o = MeshOptions::default();
        MeshSettings {
            cell_size: o.cell_size,
            grading: o.grading,
            min_cell_size: o.min_cell_size,
            cells_across: o.cells_across,
            resolution: o.resolution,
            refine: o.refine,
            mesher: o.mesher,
        }
    }
}

impl MeshSettings {
    /// The mesher's options, checked.
    pub fn options(&self) -> Result<MeshOptions> {
        if self.cell_size.is_some() && self.resolution.is_some() {
            return Err(Error::option(
                OptionName::CellSize,
                format!("and {} cannot both be given", OptionName::Resolution),
            ));
        }
        let options = MeshOptions {
            cell_size: self.cell_size,
            grading: self.grading,
            min_cell_size: self.min_cell_size,
            cells_across: self.cells_across,
            resolution: self.resolution,
            refine: self.refine,
            mesher: self.mesher,
            ..MeshOptions::default()
        };
        options.validate()?;
        Ok(options)
    }
}

/// The solve of `fascicle solve` and `run`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SolveSettings {
    #[serde(with = "choice")]
    pub solver: Solver,
    pub tolerance: f64,
    #[serde(with = "choice")]
    pub bc: BoundaryCondition,
    pub origin_potential: f64,
    pub insertion_potential: f64,
    /// `GROUP=VALUE` or `TAG=VALUE`, one per region.
    #[serde(deserialize_with = "texts::deserialize")]
    pub conductivity: Vec<String>,
}

impl Default for SolveSettings {
    fn default() -> Self {
        let o = SolveOptions::default();
        SolveSettings {
            solver: o.solver,
            tolerance: o.tolerance,
            bc: o.bc,
            origin_potential: o.origin_potential,
            insertion_potential: o.insertion_potential,
            conductivity: Vec::new(),
        }
    }
}

impl SolveSettings {
    /// The solver's options, checked.
    pub fn options(&self) -> Result<SolveOptions> {
        let mut conductivity = Vec::new();
        for c in &self.conductivity {
            let bad =
                |what: &str| Error::option(OptionName::Conductivity, format!("{c:?}: {what}"));
            let (k, v) = c
                .split_once('=')
                .ok_or_else(|| bad("expected GROUP=VALUE"))?;
            let value: f64 = v
                .trim()
                .parse()
                .map_err(|_| bad("the value must be a number"))?;
            let key = match k.trim().parse::<i32>() {
                Ok(tag) => RegionKey::Tag(tag),
                Err(_) => RegionKey::Name(k.trim().to_string()),
            };
            conductivity.push((key, value));
        }
        let options = SolveOptions {
            solver: self.solver,
            tolerance: self.tolerance,
            bc: self.bc,
            origin_potential: self.origin_potential,
            insertion_potential: self.insertion_potential,
            conductivity,
            ..SolveOptions::default()
        };
        options.validate()?;
        Ok(options)
    }
}

/// The seeding and tracing of `fascicle trace` and `run`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TraceSettings {
    /// Seeds of area, flux and volume seeding (default: the tracer's).
    pub seeds: Option<usize>,
    /// `NXxNY`: grid seeding on that grid.
    pub grid: Option<String>,
    #[serde(with = "choice::option")]
    pub seeding: Option<SeedingMethod>,
    pub trace_tolerance: Option<f64>,
    pub max_length: Option<f64>,
    pub random_seed: u64,
}

impl TraceSettings {
    /// The tracer's options, checked.
    pub fn options(&self) -> Result<TraceOptions> {
        let mut o = TraceOptions {
            random_seed: self.random_seed,
            ..TraceOptions::default()
        };
        if let Some(g) = &self.grid {
            o.grid = parse_grid(g)?;
            o.seeding = SeedingMethod::Grid;
        }
        if let Some(s) = self.seeding {
            o.seeding = s;
        }
        if self.grid.is_some() && o.seeding != SeedingMethod::Grid {
            return Err(Error::option(
                OptionName::Grid,
                format!(
                    "places seeds on a grid: it cannot be combined with {} {}",
                    OptionName::Seeding,
                    o.seeding
                ),
            ));
        }
        if self.seeds.is_some() && self.grid.is_some() {
            return Err(Error::option(
                OptionName::Seeds,
                format!("and {} cannot both be given", OptionName::Grid),
            ));
        }
        if let Some(n) = self.seeds {
            o.seeds = n;
        }
        o.tolerance_mm = self.trace_tolerance;
        o.max_length_mm = self.max_length;
        o.validate()?;
        Ok(o)
    }
}

/// The tubes of fibers.stl (`fascicle tubes`, `print` and `run`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TubeSettings {
    pub tube_radius: f64,
    pub tube_sides: usize,
    /// The most tubes (default: the writer's, 100 in a run).
    pub max_fibers: Option<usize>,
    pub fit: bool,
    #[serde(with = "choice")]
    pub fit_mode: FitMode,
}

impl Default for TubeSettings {
    fn default() -> Self {
        let o = TubeOptions::default();
        TubeSettings {
            tube_radius: o.radius,
            tube_sides: o.sides,
            max_fibers: None,
            fit: false,
            fit_mode: FitMode::PerFascicle,
        }
    }
}

impl TubeSettings {
    /// The tube options (tubes in one face group `fibers`), checked.
    pub fn options(&self) -> Result<TubeOptions> {
        let options = TubeOptions {
            radius: self.tube_radius,
            sides: self.tube_sides,
            max_fibers: self.max_fibers,
            fit: self.fit.then_some(self.fit_mode),
            groups: TubeGroups::Single,
            ..TubeOptions::default()
        };
        options.validate()?;
        Ok(options)
    }
}

/// The picture of `fascicle render` and `run`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RenderSettings {
    /// The views (empty: front and side).
    #[serde(with = "choice::list")]
    pub view: Vec<View>,
    /// `WxH` in pixels (default: by the views).
    pub size: Option<String>,
    #[serde(with = "choice")]
    pub color_by: ColorBy,
    /// The most fascicles drawn (0: all).
    pub max_lines: usize,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            view: Vec::new(),
            size: None,
            color_by: RenderOptions::default().color_by,
            max_lines: DEFAULT_MAX_LINES,
        }
    }
}

/// Parses `WxH` (e.g. `800x600`); [`RenderOptions::validate`] checks the sides.
pub fn parse_size(spec: &str) -> Result<[u32; 2]> {
    let bad = || {
        Error::option(
            OptionName::Width,
            format!(
                "{spec:?}: expected WIDTHxHEIGHT in pixels, each 16 to {MAX_SIDE}, e.g. 800x600"
            ),
        )
    };
    let (w, h) = spec.trim().split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    Ok([w, h])
}

impl RenderSettings {
    /// The renderer's options, checked.
    pub fn options(&self) -> Result<RenderOptions> {
        let size = self.size.as_deref().map(parse_size).transpose()?;
        let views = if self.view.is_empty() {
            DEFAULT_VIEWS.to_vec()
        } else {
            self.view.clone()
        };
        let options = RenderOptions {
            views,
            size,
            color_by: self.color_by,
            max_lines: (self.max_lines > 0).then_some(self.max_lines),
            ..RenderOptions::default()
        };
        options.validate()?;
        Ok(options)
    }
}

/// How fascicles.vtp is written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct VtpSettings {
    #[serde(with = "choice")]
    pub precision: Precision,
    pub compress: bool,
}

impl Default for VtpSettings {
    fn default() -> Self {
        let o = VtpOptions::default();
        VtpSettings {
            precision: o.precision,
            compress: o.compress,
        }
    }
}

impl VtpSettings {
    /// The writer's options.
    pub fn options(&self) -> VtpOptions {
        VtpOptions {
            precision: self.precision,
            compress: self.compress,
        }
    }
}

/// Every option of `fascicle run` (and of Python's `fascicle.run`) but its input and output
/// folder: the stages' settings and which outputs are written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunSettings {
    /// The factor the input's coordinates are multiplied by (1 when not given).
    pub scale: Option<f64>,
    /// Take the surface as it is (no repair).
    pub no_repair: bool,
    #[serde(flatten)]
    pub repair: RepairSettings,
    #[serde(flatten)]
    pub attach: AttachSettings,
    #[serde(flatten)]
    pub mesh: MeshSettings,
    #[serde(flatten)]
    pub solve: SolveSettings,
    #[serde(flatten)]
    pub trace: TraceSettings,
    #[serde(flatten)]
    pub tubes: TubeSettings,
    #[serde(flatten)]
    pub render: RenderSettings,
    #[serde(flatten)]
    pub vtp: VtpSettings,
    /// mesh.msh in binary.
    pub binary: bool,
    /// potential.pos over every tet.
    pub pos_volume: bool,
    pub no_tubes: bool,
    pub no_render: bool,
    pub no_glb: bool,
    /// The printing set in print/.
    pub print: bool,
    /// Only these outputs (names of the outputs table, `print`, `default`).
    #[serde(deserialize_with = "texts::option::deserialize")]
    pub outputs: Option<Vec<String>>,
    /// The memory the run may use (`8G`, `512M`, bytes; default three quarters of the RAM).
    pub max_memory: Option<String>,
    /// Tendon and belly: `auto` (thin ends by cross-section, the default), `off`, or the
    /// tendon's regions: `plane:z>=240,file:PATH` (half-spaces, insides of closed surfaces).
    pub tendon: Option<String>,
    /// The cross-section share under which an end is thin (default 0.1).
    pub tendon_fraction: Option<f64>,
}

impl RunSettings {
    /// The scale factor, checked: positive and finite (1 when not given).
    pub fn scale(&self) -> Result<f64> {
        let scale = self.scale.unwrap_or(1.0);
        if !(scale.is_finite() && scale > 0.0) {
            return Err(Error::option(
                OptionName::Scale,
                format!("must be a positive number, not {scale}"),
            ));
        }
        Ok(scale)
    }

    /// The run's configuration, checked ([`RunConfig::validate`]).
    pub fn config(&self) -> Result<RunConfig> {
        self.scale()?;
        let (repair, cuts) = self.repair.options()?;
        let (origin, insertion) = self.attach.specs()?;
        let mut tubes = self.tubes.options()?;
        if self.tubes.max_fibers.is_none() {
            tubes.max_fibers = default_tubes().max_fibers;
        }
        let mut config = RunConfig {
            repair: (!self.no_repair).then_some(repair),
            cuts,
            origin,
            insertion,
            attach: self.attach.options()?,
            mesh: self.mesh.options()?,
            solve: self.solve.options()?,
            trace: self.trace.options()?,
            ..RunConfig::default()
        };
        let o = &mut config.outputs;
        o.binary_msh = self.binary;
        o.potential_pos_volume = self.pos_volume;
        o.tubes = (!self.no_tubes).then_some(tubes);
        o.render = if self.no_render {
            None
        } else {
            Some(self.render.options()?)
        };
        o.glb = !self.no_glb;
        o.print = self.print.then(default_print_tubes);
        o.vtp = self.vtp.options();
        if let Some(names) = &self.outputs {
            if self.no_tubes || self.no_render || self.no_glb || self.print {
                return Err(Error::option(
                    OptionName::Outputs,
                    "names every output written: it cannot be combined with the switches that \
                     add or drop one",
                ));
            }
            let names: Vec<&str> = names.iter().flat_map(|n| n.split(',')).collect();
            config.outputs.select(&names)?;
        }
        (config.tendon, config.tendon_given) = self.tendon_options()?;
        if let Some(m) = &self.max_memory {
            config.max_memory_bytes = parse_memory(m).ok_or_else(|| {
                Error::option(
                    OptionName::MaxMemory,
                    format!("{m:?}: expected a size such as 8G, 512M or 1000000"),
                )
            })?;
        }
        config.validate()?;
        Ok(config)
    }

    /// The tendon classification: `None` when `off`; with the regions of a given tendon.
    fn tendon_options(&self) -> Result<(Option<TendonOptions>, Vec<TendonSpec>)> {
        tendon_options(self.tendon.as_deref(), self.tendon_fraction)
    }

    /// Settings from a JSON object of names and values (Python's keyword arguments): unknown
    /// names and values of the wrong type are errors that name the option as given; a null
    /// value is the default.
    pub fn from_json(text: &str) -> Result<Self> {
        from_json_object(text)
    }
}

/// The tendon classification of the `tendon` setting (`auto`, the default; `off`, `None`; or
/// the given tendon's regions) and `tendon_fraction` (auto's area fraction), checked: what
/// `run` and `trace` take.
pub fn tendon_options(
    tendon: Option<&str>,
    fraction: Option<f64>,
) -> Result<(Option<TendonOptions>, Vec<TendonSpec>)> {
    let (on, given) = match tendon.map(str::trim) {
        None | Some("auto") => (true, Vec::new()),
        Some("off") => (false, Vec::new()),
        Some(specs) => (true, crate::trace::tendon::given::parse_specs(specs)?),
    };
    if fraction.is_some() && (!on || !given.is_empty()) {
        return Err(Error::option(
            OptionName::TendonFraction,
            format!("needs {} auto", OptionName::Tendon),
        ));
    }
    if !on {
        return Ok((None, given));
    }
    let mut o = TendonOptions::default();
    if let Some(f) = fraction {
        o.area_fraction = f;
    }
    o.validate()?;
    Ok((Some(o), given))
}

/// `T` from a JSON object of its field names and values; each name is checked on its own, so an
/// error names the field it is about (`seeds: expected a whole number ≥ 0, not -5`).
pub fn from_json_object<T>(text: &str) -> Result<T>
where
    T: Default + Serialize + for<'de> Deserialize<'de>,
{
    let given: serde_json::Map<String, serde_json::Value> = serde_json::from_str(text)
        .map_err(|e| Error::input(format!("options are not a JSON object: {e}")))?;
    let known = match serde_json::to_value(T::default()) {
        Ok(serde_json::Value::Object(m)) => m,
        _ => serde_json::Map::new(),
    };
    let mut kept = serde_json::Map::new();
    for (key, value) in given {
        if !known.contains_key(&key) {
            return Err(Error::input(unknown_option(&key, known.keys())));
        }
        if value.is_null() {
            continue;
        }
        let alone = serde_json::Value::Object([(key.clone(), value.clone())].into_iter().collect());
        serde_json::from_value::<T>(alone).map_err(|e| {
            Error::input(format!(
                "{key}: {}",
                plain_serde_message(&e.to_string(), &value)
            ))
        })?;
        kept.insert(key, value);
    }
    serde_json::from_value(serde_json::Value::Object(kept))
        .map_err(|e| Error::input(format!("options: {e}")))
}

/// "unknown option 'sedds' (did you mean 'seeds'?)".
fn unknown_option<'a>(key: &str, known: impl Iterator<Item = &'a String>) -> String {
    let near = known
        .map(|k| (edit_distance(key, k), k))
        .filter(|(d, k)| *d <= 2.max(k.len() / 4))
        .min();
    match near {
        Some((_, k)) => format!("unknown option '{key}' (did you mean '{k}'?)"),
        None => format!("unknown option '{key}'"),
    }
}

/// Levenshtein distance of two short names.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (row[j + 1] + 1)
                .min(row[j] + 1)
                .min(diagonal + usize::from(ca != cb));
            diagonal = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

/// serde's "invalid value: integer `-5`, expected usize" in words a user reads.
fn plain_serde_message(message: &str, value: &serde_json::Value) -> String {
    let expected = message
        .split("expected ")
        .nth(1)
        .map(|e| e.split(" at line").next().unwrap_or(e).trim());
    let wanted = match expected {
        Some(e) if e.starts_with("usize") || e.starts_with("u64") || e.starts_with("u32") => {
            "expected a whole number ≥ 0".to_string()
        }
        Some(e) if e.starts_with("f64") => "expected a number".to_string(),
        Some(e) if e.starts_with("a boolean") => "expected True or False".to_string(),
        Some(e) => format!("expected {e}"),
        None => return message.to_string(),
    };
    format!("{wanted}, not {value}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_stages_defaults() {
        let c = RunSettings::default().config().unwrap();
        let d = RunConfig::default();
        assert_eq!(c.mesh, d.mesh);
        assert_eq!(c.solve, d.solve);
        assert_eq!(c.trace, d.trace);
        assert_eq!(c.repair, d.repair);
        assert_eq!(c.outputs, d.outputs);
        assert_eq!(c.tendon, d.tendon);
    }

    #[test]
    fn tendon_settings_turn_it_off_set_the_fraction_and_refuse_bad_values() {
        let with = |tendon: Option<&str>, fraction: Option<f64>| {
            RunSettings {
                tendon: tendon.map(String::from),
                tendon_fraction: fraction,
                ..RunSettings::default()
            }
            .config()
        };
        assert_eq!(with(Some("off"), None).unwrap().tendon, None);
        let t = with(Some("auto"), Some(0.2)).unwrap().tendon.unwrap();
        assert_eq!(t.area_fraction, 0.2);
        let e = with(Some("maybe"), None).unwrap_err().to_string();
        assert!(e.contains("expected auto") && e.contains("`tendon`"), "{e}");
        let e = with(None, Some(1.5)).unwrap_err().to_string();
        assert!(
            e.contains("between 0 and 1") && e.contains("`tendon.area_fraction`"),
            "{e}"
        );
        let e = with(Some("off"), Some(0.2)).unwrap_err().to_string();
        assert!(e.contains("needs"), "{e}");
    }

    #[test]
    fn json_keywords_build_the_same_config_as_the_fields() {
        let s = RunSettings::from_json(
            r#"{"seeds": 300, "origin": "top", "grading": false, "origin_potential": -1,
                "insertion_potential": 1, "view": "front,side", "outputs": ["fascicles.vtp"],
                "cell_size": null}"#,
        )
        .unwrap();
        assert_eq!(s.trace.seeds, Some(300));
        assert_eq!(s.attach.origin, vec!["top".to_string()]);
        assert_eq!(s.mesh.grading, Grading::Off);
        assert_eq!(s.solve.origin_potential, -1.0);
        assert_eq!(s.render.view, vec![View::Front, View::Side]);
        let c = s.config().unwrap();
        assert_eq!(c.outputs.files, vec!["fascicles.vtp".to_string()]);
        assert_eq!(c.trace.seeds, 300);
        assert!(c.outputs.tubes.is_none());
    }

    #[test]
    fn json_errors_name_the_option_as_given() {
        let e = RunSettings::from_json(r#"{"seeds": -5}"#)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "seeds: expected a whole number ≥ 0, not -5");
        let e = RunSettings::from_json(r#"{"sedds": 5}"#)
            .unwrap_err()
            .to_string();
        assert_eq!(e, "unknown option 'sedds' (did you mean 'seeds'?)");
        let e = RunSettings::from_json(r#"{"solver": "fast"}"#)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("solver: ") && e.contains("amg"), "{e}");
        let e = RunSettings::from_json(r#"{"grading": "maybe"}"#)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("grading: ") && e.contains("off"), "{e}");
    }

    #[test]
    fn checks_between_options_name_both() {
        let s = RunSettings {
            trace: TraceSettings {
                seeds: Some(5),
                grid: Some("4x4".into()),
                ..TraceSettings::default()
            },
            ..RunSettings::default()
        };
        let e = s.config().unwrap_err().to_string();
        assert_eq!(e, "`trace.seeds` and `trace.grid` cannot both be given");
        let named = name_options(&e, |o| keyword(o).map(str::to_string));
        assert_eq!(named, "seeds and grid cannot both be given");
        let bad = RunSettings {
            trace: TraceSettings {
                trace_tolerance: Some(-1.0),
                ..TraceSettings::default()
            },
            ..RunSettings::default()
        };
        let e = name_options(&bad.config().unwrap_err().to_string(), |o| {
            keyword(o).map(str::to_string)
        });
        assert_eq!(e, "trace_tolerance must be a positive length in mm, not -1");
    }

    #[test]
    fn every_keyword_is_a_field_of_the_run_settings() {
        let known = match serde_json::to_value(RunSettings::default()).unwrap() {
            serde_json::Value::Object(m) => m,
            _ => unreachable!(),
        };
        for &o in OptionName::ALL {
            if let Some(k) = keyword(o) {
                assert!(known.contains_key(k) || k == "force", "{o:?}: {k}");
            }
        }
        assert!(known.len() > 40, "{}", known.len());
    }

    #[test]
    fn near_names_are_suggested() {
        assert_eq!(edit_distance("sedds", "seeds"), 1);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("cell_size", "cell_size"), 0);
    }

    #[test]
    fn a_proximal_direction_is_an_axis_or_three_numbers() {
        assert_eq!(parse_direction("+z").unwrap(), [0.0, 0.0, 1.0]);
        assert_eq!(parse_direction(" -X ").unwrap(), [-1.0, 0.0, 0.0]);
        assert_eq!(parse_direction("y").unwrap(), [0.0, 1.0, 0.0]);
        assert_eq!(parse_direction("0.1, -0.2 0.9").unwrap(), [0.1, -0.2, 0.9]);
        for bad in ["up", "0,0,0", "1,2", "nan,0,1"] {
            let e = parse_direction(bad).unwrap_err().to_string();
            assert!(e.contains("proximal direction"), "{bad}: {e}");
        }
        let s = AttachSettings {
            proximal: Some("-z".into()),
            ..AttachSettings::default()
        };
        assert_eq!(s.options().unwrap().tracts.proximal, Some([0.0, 0.0, -1.0]));
    }
}
