//! A run folder read back: where its files are, and what readers of it (`render OUTDIR`,
//! `view`) take from its report.json, as typed values rather than JSON keys.
//!
//! [`ReportDigest`] is the part of [`super::RunReport`] that readers use, with the same field
//! names, each optional or defaulted: a report of an older version, a partial one or one with
//! a `null` (a non-finite number) still reads, and what it lacks is `None`.

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::error::{Error, Result};

/// The name of a run's report in its folder.
pub const REPORT_FILE: &str = "report.json";

/// A folder written by [`super::run`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunFolder {
    dir: PathBuf,
}

impl RunFolder {
    /// The run folder at `dir`: an error unless it is a folder holding a report.json.
    pub fn open(dir: &Path) -> Result<RunFolder> {
        if !dir.is_dir() {
            return Err(Error::input("not a folder").with_path(dir));
        }
        if !dir.join(REPORT_FILE).is_file() {
            return Err(Error::input(format!(
                "not a run folder: it has no {REPORT_FILE} (`fascicle run` writes one last)"
            ))
            .with_path(dir));
        }
        Ok(RunFolder {
            dir: dir.to_path_buf(),
        })
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The path of the run's file `name` (`fascicles.vtp`, `mesh.msh`, ...).
    pub fn file(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Whether the run wrote `name`.
    pub fn has(&self, name: &str) -> bool {
        self.file(name).is_file()
    }

    /// The report's digest; errors name report.json and what is wrong with it.
    pub fn report(&self) -> Result<ReportDigest> {
        let path = self.file(REPORT_FILE);
        let bytes = crate::io::read_file(&path)?;
        ReportDigest::from_json(&bytes).map_err(|e| e.with_path(&path))
    }
}

/// What readers take from a run's report.json (see the module documentation).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default)]
pub struct ReportDigest {
    pub input: InputDigest,
    pub attach: AttachDigest,
    pub mesh: MeshDigest,
    pub fascicles: FasciclesDigest,
    /// Every warning of every stage.
    pub warnings: Vec<String>,
}

impl ReportDigest {
    /// The digest of report.json's text.
    pub fn from_json(bytes: &[u8]) -> Result<ReportDigest> {
        serde_json::from_slice(bytes)
            .map_err(|e| Error::format(None, format!("not a run report: {e}")))
    }
}

/// The report's `input`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default)]
pub struct InputDigest {
    /// The file path, or `phantom:NAME`.
    pub source: String,
    pub scale: Option<f64>,
    /// The command that made the run, word by word.
    pub command_line: Vec<String>,
}

/// The report's `attach`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default)]
pub struct AttachDigest {
    pub origin_faces: Option<u64>,
    pub insertion_faces: Option<u64>,
    /// Each spec as given, with its side.
    pub specs: Vec<SpecDigest>,
}

/// One attachment spec of the report (`attach.specs`).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default)]
pub struct SpecDigest {
    /// `origin` or `insertion`.
    pub side: String,
    /// The spec as given (`auto`, `top:5`, `group:Origin`, ...).
    pub spec: String,
}

/// The report's `mesh`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default)]
pub struct MeshDigest {
    pub tets: Option<u64>,
    pub nodes: Option<u64>,
}

/// The report's `fascicles` (the metrics).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(default)]
pub struct FasciclesDigest {
    pub seeded: Option<u64>,
    pub reached_insertion: Option<u64>,
    pub length_mm: Option<StatDigest>,
    pub muscle_length_mm: Option<StatDigest>,
    pub pennation_deg: Option<StatDigest>,
    pub volume_mm3: Option<f64>,
    pub pcsa_mm2: Option<f64>,
}

/// A mean and standard deviation of the report (`null` when not finite).
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(default)]
pub struct StatDigest {
    pub mean: Option<f64>,
    pub sd: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_partial_report_reads_with_what_it_has() {
        let d = ReportDigest::from_json(
            br#"{"input": {"source": "phantom:cylinder"}, "mesh": {"tets": 12},
                 "fascicles": {"seeded": 3, "length_mm": {"mean": null, "sd": 1.5}},
                 "later_key": [1, 2]}"#,
        )
        .unwrap();
        assert_eq!(d.input.source, "phantom:cylinder");
        assert_eq!(d.mesh.tets, Some(12));
        assert_eq!(d.mesh.nodes, None);
        assert_eq!(d.fascicles.seeded, Some(3));
        let length = d.fascicles.length_mm.unwrap();
        assert_eq!((length.mean, length.sd), (None, Some(1.5)));
        assert!(d.warnings.is_empty() && d.attach.specs.is_empty());
    }

    #[test]
    fn garbage_and_missing_folders_are_errors_naming_them() {
        let e = ReportDigest::from_json(b"\x00\x01 not json").unwrap_err();
        assert!(e.to_string().contains("not a run report"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let e = RunFolder::open(dir.path()).unwrap_err().to_string();
        assert!(e.contains("no report.json"), "{e}");
        let e = RunFolder::open(&dir.path().join("absent"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a folder"), "{e}");
        std::fs::write(dir.path().join(REPORT_FILE), "{").unwrap();
        let folder = RunFolder::open(dir.path()).unwrap();
        let e = folder.report().unwrap_err().to_string();
        assert!(
            e.contains("report.json") && e.contains("not a run report"),
            "{e}"
        );
    }
}
