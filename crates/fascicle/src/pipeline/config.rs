//! What a run does: the options of every stage and of the outputs.

use serde::Serialize;

use super::outputs::CORE_FILES;
use crate::error::{Error, Result};
use crate::export::VtpOptions;
use crate::options::OptionName;

use crate::export::tubes::{FitMode, TubeGroups, TubeOptions};
use crate::export::GeoOptions;
use crate::field::solve::SolveOptions;
use crate::render::RenderOptions;
use crate::surface::cut::HalfSpace;
use crate::surface::repair::RepairOptions;
use crate::surface::{AttachOptions, AttachmentSpec};
use crate::trace::metrics::MetricsOptions;
use crate::trace::options::TraceOptions;
use crate::trace::tendon::given::TendonSpec;
use crate::trace::tendon::TendonOptions;
use crate::volume::MeshOptions;

/// Peak memory per tet of the whole chain (mesh, CSR matrix, AMG hierarchy, field, locator),
/// bytes: measured about 380 B/tet for the solve and 45-430 B/tet for the mesher at 1M-5M
/// tets; rounded up so the estimate errs on the safe side.
pub const BYTES_PER_TET: u64 = 1000;

/// Options of [`super::run`]: every stage's options, in the order the stages run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunConfig {
    /// Repair of the input surface (weld, clean, orient, fill holes, components, smoothing);
    /// `None` takes the surface as it is (it must then be closed for cuts and tubes).
    pub repair: Option<RepairOptions>,
    /// Half-space cuts applied after repair; the cap of cut `k` (1-based) is the face group
    /// `cut:k`, usable as an attachment spec.
    pub cuts: Vec<HalfSpace>,
    /// Origin specs (empty: `auto`).
    #[serde(serialize_with = "specs_as_text")]
    pub origin: Vec<AttachmentSpec>,
    /// Insertion specs (empty: `auto`).
    #[serde(serialize_with = "specs_as_text")]
    pub insertion: Vec<AttachmentSpec>,
    pub attach: AttachOptions,
    pub mesh: MeshOptions,
    pub solve: SolveOptions,
    pub trace: TraceOptions,
    pub metrics: MetricsOptions,
    /// Tendon and belly from the traced field's cross-sections; `None` leaves every tet
    /// muscle.
    pub tendon: Option<TendonOptions>,
    /// A tendon the user gives (`--tendon plane:z>=240,file:PATH`): when not empty, its
    /// regions classify the tets instead of the cross-sections (`tendon` must then be on).
    pub tendon_given: Vec<TendonSpec>,
    pub outputs: OutputOptions,
    /// Memory the run may use, bytes: meshes estimated above it (at [`BYTES_PER_TET`]) and
    /// seed counts whose fascicles would exceed it are refused before any work.
    pub max_memory_bytes: u64,
}

fn specs_as_text<S: serde::Serializer>(
    specs: &[AttachmentSpec],
    s: S,
) -> std::result::Result<S::Ok, S::Error> {
    s.collect_seq(specs.iter().map(|spec| spec.to_string()))
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            repair: Some(RepairOptions::default()),
            cuts: Vec::new(),
            origin: Vec::new(),
            insertion: Vec::new(),
            attach: AttachOptions::default(),
            mesh: MeshOptions::default(),
            solve: SolveOptions::default(),
            trace: TraceOptions::default(),
            metrics: MetricsOptions::default(),
            tendon: Some(TendonOptions::default()),
            tendon_given: Vec::new(),
            outputs: OutputOptions::default(),
            max_memory_bytes: default_memory_limit(),
        }
    }
}

/// The optional outputs and how they are written.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputOptions {
    /// The core files to write ([`super::outputs::CORE_FILES`] names, in that order).
    pub files: Vec<String>,
    /// Write mesh.msh in binary (ASCII by default).
    pub binary_msh: bool,
    /// How fascicles.vtp is written (Float32, raw by default).
    pub vtp: VtpOptions,
    /// `potential.pos` over every tet (large: about 300 bytes per tet) instead of over the
    /// boundary faces.
    pub potential_pos_volume: bool,
    /// How streamlines.geo writes its curves.
    pub geo: GeoOptions,
    /// fibers.stl: the tubes, or `None` for none.
    pub tubes: Option<TubeOptions>,
    /// render.png, or `None` for none.
    pub render: Option<RenderOptions>,
    /// fibers.glb (surface and fascicles for any glTF viewer).
    pub glb: bool,
    /// The printing set in `print/` (muscle and fiber halves, two-material 3MF), with the
    /// fitted tubes of these options, or `None` for none.
    pub print: Option<TubeOptions>,
}

impl Default for OutputOptions {
    fn default() -> Self {
        OutputOptions {
            files: CORE_FILES.iter().map(|f| f.to_string()).collect(),
            binary_msh: false,
            vtp: VtpOptions::default(),
            potential_pos_volume: false,
            geo: GeoOptions::default(),
            tubes: Some(default_tubes()),
            render: Some(RenderOptions::default()),
            glb: true,
            print: None,
        }
    }
}

/// The optional outputs `--outputs` names after the core files, in the order they are
/// written.
pub const OPTIONAL_OUTPUTS: [&str; 4] = ["fibers.stl", "render.png", "fibers.glb", "print"];

impl OutputOptions {
    /// Writes only the outputs in `names`: core file names ([`CORE_FILES`]), the optional
    /// ones ([`OPTIONAL_OUTPUTS`]; `print` is the printing folder), `default` for today's set
    /// (every core file, fibers.stl, render.png, fibers.glb) and `report.json` (always
    /// written). An optional output named here keeps its options, or gets the defaults when it
    /// had none. Errors: an unknown name (the error lists the names) or an empty list.
    pub fn select<S: AsRef<str>>(&mut self, names: &[S]) -> Result<()> {
        let mut wanted: Vec<&str> = Vec::new();
        for name in names {
            let name = name.as_ref().trim();
            match name {
                "default" => wanted.extend(CORE_FILES.iter().chain(&OPTIONAL_OUTPUTS[..3])),
                "report.json" => {}
                _ => match CORE_FILES
                    .iter()
                    .chain(&OPTIONAL_OUTPUTS)
                    .find(|n| **n == name)
                {
                    Some(n) => wanted.push(n),
                    None => {
                        return Err(Error::input(format!(
                            "unknown output '{name}' in {}: expected default or any of {}, {}",
                            OptionName::Outputs,
                            CORE_FILES.join(", "),
                            OPTIONAL_OUTPUTS.join(", ")
                        )))
                    }
                },
            }
        }
        if names.is_empty() {
            return Err(Error::input(format!(
                "{} is empty: name the outputs to write, or default",
                OptionName::Outputs
            )));
        }
        let has = |n: &str| wanted.contains(&n);
        self.files = CORE_FILES
            .iter()
            .filter(|n| has(n))
            .map(|n| n.to_string())
            .collect();
        self.tubes = has("fibers.stl").then(|| self.tubes.clone().unwrap_or_else(default_tubes));
        self.render = has("render.png").then(|| self.render.clone().unwrap_or_default());
        self.glb = has("fibers.glb");
        self.print = has("print").then(|| self.print.clone().unwrap_or_else(default_print_tubes));
        Ok(())
    }
}

/// fibers.stl of a run: hexagonal tubes of radius 0.5 around at most 100 well-spread
/// fascicles that reached the insertion (all 1000 default fascicles would make a file of
/// hundreds of megabytes; `--max-fibers` changes it).
pub fn default_tubes() -> TubeOptions {
    TubeOptions {
        max_fibers: Some(100),
        ..TubeOptions::default()
    }
}

/// The tubes of the printing set: the paper's 49 fibers, 1 mm thick, each fitted so that no
/// tube touches another or the muscle surface (the two-material print needs disjoint bodies).
pub fn default_print_tubes() -> TubeOptions {
    TubeOptions {
        radius: 1.0,
        max_fibers: Some(49),
        fit: Some(FitMode::PerFascicle),
        min_radius: 0.1,
        groups: TubeGroups::PerFascicle,
        ..TubeOptions::default()
    }
}

/// Default memory limit: three quarters of the machine's physical memory (from
/// `/proc/meminfo`), or 16 GiB where that cannot be read.
pub fn default_memory_limit() -> u64 {
    physical_memory().map_or(16 << 30, |m| m / 4 * 3)
}

fn physical_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// Parses a memory size: a number of bytes with an optional unit K, M, G or T (powers of
/// 1024, with or without a trailing `B`/`iB`), e.g. `8G`, `512MiB`, `1000000`.
pub fn parse_memory(text: &str) -> Option<u64> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let value: f64 = number.parse().ok()?;
    let unit = unit.trim().to_ascii_uppercase();
    let unit = unit.trim_end_matches('B').trim_end_matches('I');
    let scale = match unit {
        "" => 1u64,
        "K" => 1 << 10,
        "M" => 1 << 20,
        "G" => 1 << 30,
        "T" => 1 << 40,
        _ => return None,
    };
    let bytes = value * scale as f64;
    (bytes.is_finite() && bytes >= 1.0 && bytes < u64::MAX as f64).then_some(bytes as u64)
}

impl RunConfig {
    /// Checks every stage's options (each stage's `validate`), so that a run refuses a bad
    /// value before any work.
    pub fn validate(&self) -> Result<()> {
        if let Some(r) = &self.repair {
            r.validate()?;
        }
        self.mesh.validate()?;
        self.solve.validate()?;
        self.trace.validate()?;
        self.metrics.validate()?;
        if let Some(t) = &self.tendon {
            t.validate()?;
        }
        if self.tendon.is_none() && !self.tendon_given.is_empty() {
            return Err(Error::option(
                OptionName::Tendon,
                "a given tendon needs the classification on, not off",
            ));
        }
        for tubes in [&self.outputs.tubes, &self.outputs.print]
            .into_iter()
            .flatten()
        {
            tubes.validate()?;
        }
        if let Some(r) = &self.outputs.render {
            r.validate()?;
        }
        Ok(())
    }

    /// The mesh options with `max_tets` capped by the memory limit.
    pub fn mesh_options(&self) -> MeshOptions {
        let by_memory = (self.max_memory_bytes / BYTES_PER_TET).max(1);
        MeshOptions {
            max_tets: self.mesh.max_tets.min(by_memory as usize),
            ..self.mesh.clone()
        }
    }

    /// The trace options with the memory limit of the run.
    pub fn trace_options(&self) -> TraceOptions {
        TraceOptions {
            memory_limit_bytes: self.trace.memory_limit_bytes.min(self.max_memory_bytes),
            ..self.trace.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_given_tendon_needs_the_classification_on() {
        let mut config = RunConfig {
            tendon_given: crate::trace::tendon::given::parse_specs("plane:z>=1").unwrap(),
            ..RunConfig::default()
        };
        config.validate().unwrap();
        config.tendon = None;
        let e = config.validate().unwrap_err().to_string();
        assert!(e.contains("`tendon`") && e.contains("given tendon"), "{e}");
    }

    #[test]
    fn outputs_are_selected_by_name() {
        let mut all = OutputOptions::default();
        all.select(&["default"]).unwrap();
        assert_eq!(all, OutputOptions::default());
        let mut some = OutputOptions::default();
        some.select(&["render.png", " fascicles.vtp", "report.json", "print"])
            .unwrap();
        assert_eq!(some.files, ["fascicles.vtp"]);
        assert!(some.tubes.is_none() && !some.glb);
        assert_eq!(some.render, Some(RenderOptions::default()));
        assert_eq!(some.print, Some(default_print_tubes()));
        // A named optional output that had no options gets the defaults.
        let mut none = OutputOptions {
            tubes: None,
            ..OutputOptions::default()
        };
        none.select(&["fibers.stl"]).unwrap();
        assert_eq!(none.tubes, Some(default_tubes()));
        assert!(none.files.is_empty() && none.render.is_none());
        let e = OutputOptions::default().select(&["mesh.vtu"]).unwrap_err();
        assert!(
            e.to_string().contains("mesh.vtu") && e.to_string().contains("mesh.msh"),
            "{e}"
        );
        let empty: [&str; 0] = [];
        assert!(OutputOptions::default().select(&empty).is_err());
    }

    #[test]
    fn memory_sizes_parse_with_binary_units() {
        assert_eq!(parse_memory("8G"), Some(8 << 30));
        assert_eq!(parse_memory("512MiB"), Some(512 << 20));
        assert_eq!(parse_memory("1.5k"), Some(1536));
        assert_eq!(parse_memory("1000000"), Some(1_000_000));
        assert_eq!(parse_memory(" 2 TB"), Some(2 << 40));
        for bad in ["", "G", "-1G", "1X", "nan", "0", "1e400"] {
            assert_eq!(parse_memory(bad), None, "{bad}");
        }
    }

    #[test]
    fn memory_limit_caps_the_mesh_and_the_fascicles() {
        let config = RunConfig {
            max_memory_bytes: 1 << 30,
            ..RunConfig::default()
        };
        assert_eq!(
            config.mesh_options().max_tets,
            ((1u64 << 30) / BYTES_PER_TET) as usize
        );
        assert_eq!(config.trace_options().memory_limit_bytes, 1 << 30);
        assert!(default_memory_limit() >= 1 << 20);
    }
}
