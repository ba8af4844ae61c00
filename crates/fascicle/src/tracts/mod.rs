//! Fibre tracts from diffusion MRI tractography: the [`Tracts`] type, the readers of the
//! formats users bring (the tract formats registry, [`TractFormat`]), frame changes and the
//! filters by length and curvature.
//!
//! Tracts are an input beside the surface: [`crate::compare`] scores a fibre field against
//! them, and the `tracts:FILE` attachment spec places the attachments where they end.
//!
//! Formats (detected by content first, then by extension):
//! - MRtrix `.tck` (world millimetres; `tck.rs`),
//! - TrackVis `.trk` (voxel millimetres, turned into world millimetres with the header's
//!   `vox_to_ras` as nibabel does; `trk.rs`),
//! - MATLAB v5 `.mat` with `tracts_xyz` (3 x N or N x 3 points) and `fibindex` (M x 2, the
//!   1-based first and last point of each tract), compressed or not (`mat.rs`),
//! - VTK polylines, legacy `.vtk` and XML `.vtp` (`vtk.rs`).

mod mat;
mod tck;
pub use tck::write_tck;
mod trk;
mod vtk;

use std::path::Path;

use glam::{DMat4, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::geom::polyline::polyline_length;
use crate::io::read_file;

/// A set of polylines in millimetres: the points of every tract back to back, and where
/// each ends.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tracts {
    pub points: Vec<DVec3>,
    /// `ends[i]` is one past the last point of tract `i` in `points`.
    pub ends: Vec<usize>,
}

impl Tracts {
    /// Tracts from one point list per tract.
    pub fn from_lines<L: AsRef<[DVec3]>>(lines: impl IntoIterator<Item = L>) -> Self {
        let mut tracts = Tracts::default();
        for line in lines {
            tracts.push(line.as_ref());
        }
        tracts
    }

    /// Appends one tract.
    pub fn push(&mut self, line: &[DVec3]) {
        self.points.extend_from_slice(line);
        self.ends.push(self.points.len());
    }

    /// Number of tracts.
    pub fn len(&self) -> usize {
        self.ends.len()
    }

    /// True when there is no tract.
    pub fn is_empty(&self) -> bool {
        self.ends.is_empty()
    }

    /// The points of tract `i`.
    pub fn tract(&self, i: usize) -> &[DVec3] {
        let start = if i == 0 { 0 } else { self.ends[i - 1] };
        &self.points[start..self.ends[i]]
    }

    /// The tracts in order.
    pub fn iter(&self) -> impl Iterator<Item = &[DVec3]> + '_ {
        (0..self.len()).map(|i| self.tract(i))
    }

    /// The tracts with every point mapped by the affine `m`.
    pub fn transformed(&self, m: DMat4) -> Tracts {
        Tracts {
            points: self.points.iter().map(|&p| m.transform_point3(p)).collect(),
            ends: self.ends.clone(),
        }
    }

    /// The length of every tract (mm).
    pub fn lengths(&self) -> Vec<f64> {
        self.iter().map(polyline_length).collect()
    }

    /// Errors unless there is at least one tract of two points and every point is finite.
    pub fn check(&self) -> Result<()> {
        if self.iter().all(|t| t.len() < 2) {
            return Err(Error::input(
                "the file holds no tract of two or more points",
            ));
        }
        if let Some(i) = self.points.iter().position(|p| !p.is_finite()) {
            let tract = self.ends.partition_point(|&e| e <= i);
            return Err(Error::input(format!(
                "tract {} has a non-finite point ({}, {}, {})",
                tract + 1,
                self.points[i].x,
                self.points[i].y,
                self.points[i].z
            )));
        }
        Ok(())
    }

    /// The tracts `filter` keeps, and what it dropped.
    pub fn filtered(&self, filter: &TractFilter) -> (Tracts, FilterReport) {
        let mut kept = Tracts::default();
        let mut report = FilterReport::default();
        for t in self.iter() {
            let length = polyline_length(t);
            if t.len() < 2 || length < filter.min_length_mm {
                report.too_short += 1;
            } else if mean_turn_deg_per_mm(t) > filter.max_turn_deg_per_mm {
                report.too_curved += 1;
            } else {
                kept.push(t);
            }
        }
        report.kept = kept.len();
        (kept, report)
    }
}

/// The mean curvature of a polyline: the sum of the angles between successive segments
/// (degrees) over its length. 0 for a straight line or fewer than three points.
pub fn mean_turn_deg_per_mm(points: &[DVec3]) -> f64 {
    let length = polyline_length(points);
    if points.len() < 3 || length <= 0.0 {
        return 0.0;
    }
    let turn: f64 = points
        .windows(3)
        .map(|w| {
            let (a, b) = (w[1] - w[0], w[2] - w[1]);
            if a.length_squared() == 0.0 || b.length_squared() == 0.0 {
                0.0
            } else {
                a.angle_between(b).to_degrees()
            }
        })
        .sum();
    turn / length
}

/// Which tracts to keep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TractFilter {
    /// Tracts shorter than this (mm) are dropped.
    pub min_length_mm: f64,
    /// Tracts that turn more than this on average (degrees per mm) are dropped.
    pub max_turn_deg_per_mm: f64,
}

impl Default for TractFilter {
    /// Keeps tracts of 10 mm or more that turn at most 6 degrees per mm on average
    /// (measured DTI tracts of skeletal muscle: 20-60 mm, under 2 degrees per mm).
    fn default() -> Self {
        TractFilter {
            min_length_mm: 10.0,
            max_turn_deg_per_mm: 6.0,
        }
    }
}

/// What [`Tracts::filtered`] kept and dropped.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct FilterReport {
    pub kept: usize,
    pub too_short: usize,
    pub too_curved: usize,
}

/// An affine from 12 or 16 numbers (a 3 x 4 or 4 x 4 matrix, row by row, separated by
/// commas, spaces or new lines), given as text or as the path of a text file that holds
/// them (as MRtrix, FSL and ANTs text matrices are). Errors on another count, a non-finite
/// number, a last row other than 0 0 0 1, or a singular matrix.
pub fn parse_affine(text: &str) -> Result<DMat4> {
    let path = Path::new(text.trim());
    let content = if path.is_file() {
        String::from_utf8_lossy(&read_file(path)?).into_owned()
    } else {
        text.to_string()
    };
    let words: Vec<&str> = content
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|w| !w.is_empty() && !w.starts_with('#'))
        .collect();
    let bad = |why: String| Error::input(format!("transform '{}': {why}", text.trim()));
    let numbers: Vec<f64> = words
        .iter()
        .map(|w| w.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()
        .ok_or_else(|| bad("expected numbers".into()))?;
    let mut rows = match numbers.len() {
        12 | 16 => numbers.clone(),
        n => {
            return Err(bad(format!(
                "expected 12 or 16 numbers (3 x 4 or 4 x 4, row by row), found {n}"
            )))
        }
    };
    if rows.len() == 12 {
        rows.extend([0.0, 0.0, 0.0, 1.0]);
    }
    if rows[12..] != [0.0, 0.0, 0.0, 1.0] {
        return Err(bad("the last row must be 0 0 0 1".into()));
    }
    let m = DMat4::from_cols_array(&rows.try_into().unwrap_or([0.0; 16])).transpose();
    if glam::DMat3::from_mat4(m).determinant().abs() < 1e-12 {
        return Err(bad("the matrix is singular".into()));
    }
    Ok(m)
}

/// The tract formats fascicle reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TractFormat {
    /// MRtrix `.tck`.
    Tck,
    /// TrackVis `.trk`.
    Trk,
    /// MATLAB v5 `.mat`.
    Mat,
    /// VTK legacy `.vtk` polylines.
    Vtk,
    /// VTK XML `.vtp` polylines.
    Vtp,
}

impl TractFormat {
    /// Every format, in the order `--help` lists them.
    pub const ALL: [TractFormat; 5] = [
        TractFormat::Tck,
        TractFormat::Trk,
        TractFormat::Mat,
        TractFormat::Vtk,
        TractFormat::Vtp,
    ];

    /// The format's name as messages give it.
    pub fn name(self) -> &'static str {
        match self {
            TractFormat::Tck => "MRtrix .tck",
            TractFormat::Trk => "TrackVis .trk",
            TractFormat::Mat => "MATLAB .mat",
            TractFormat::Vtk => "VTK legacy .vtk",
            TractFormat::Vtp => "VTK XML .vtp",
        }
    }

    /// The file extension (lower case, without the dot).
    pub fn extension(self) -> &'static str {
        match self {
            TractFormat::Tck => "tck",
            TractFormat::Trk => "trk",
            TractFormat::Mat => "mat",
            TractFormat::Vtk => "vtk",
            TractFormat::Vtp => "vtp",
        }
    }

    /// The format a file's first bytes announce.
    fn from_content(bytes: &[u8]) -> Option<TractFormat> {
        let starts = |magic: &[u8]| bytes.len() >= magic.len() && &bytes[..magic.len()] == magic;
        if starts(b"mrtrix tracks") {
            Some(TractFormat::Tck)
        } else if starts(b"TRACK") {
            Some(TractFormat::Trk)
        } else if starts(b"MATLAB 5.0 MAT-file") {
            Some(TractFormat::Mat)
        } else if starts(b"# vtk DataFile") {
            Some(TractFormat::Vtk)
        } else if bytes.windows(8).take(512).any(|w| w == b"<VTKFile") {
            Some(TractFormat::Vtp)
        } else {
            None
        }
    }

    /// The format of a file: by content, else by extension.
    pub fn detect(bytes: &[u8], path: &Path) -> Result<TractFormat> {
        if bytes.is_empty() {
            return Err(Error::input("the tract file is empty").with_path(path));
        }
        if let Some(f) = TractFormat::from_content(bytes) {
            return Ok(f);
        }
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        TractFormat::ALL
            .into_iter()
            .find(|f| ext.as_deref() == Some(f.extension()))
            .ok_or_else(|| {
                let names: Vec<String> = crate::formats::of_kind(crate::formats::DataKind::Tracts)
                    .map(|f| format!("{} (.{})", f.name, f.extensions[0]))
                    .collect();
                Error::input(format!(
                    "not a tract file fascicle reads (by content or extension: {})",
                    names.join(", ")
                ))
                .with_path(path)
            })
    }
}

/// Reads a tract file of any [`TractFormat`]; the tracts are checked ([`Tracts::check`]).
pub fn read_tracts(path: &Path) -> Result<Tracts> {
    let bytes = read_file(path)?;
    read_tracts_bytes(&bytes, path)
}

/// Reads tracts from the bytes of a file named `path` (the name picks the format when the
/// content does not).
pub fn read_tracts_bytes(bytes: &[u8], path: &Path) -> Result<Tracts> {
    let format = TractFormat::detect(bytes, path)?;
    let tracts = match format {
        TractFormat::Tck => tck::read_tck(bytes),
        TractFormat::Trk => trk::read_trk(bytes),
        TractFormat::Mat => mat::read_mat_tracts(bytes),
        TractFormat::Vtk => vtk::read_vtk_lines(bytes),
        TractFormat::Vtp => vtk::read_vtp_lines(bytes),
    };
    let tracts = tracts.and_then(|t| t.check().map(|_| t));
    tracts.map_err(|e| e.with_path(path))
}

#[cfg(test)]
mod tests;
