//! Tracts as VTK polylines: the `LINES` of a legacy `.vtk` POLYDATA file or the `<Lines>` of
//! an XML `.vtp` file (as 3D Slicer, DSI Studio and fascicle's own fascicles.vtp write them).

use glam::DVec3;

use super::Tracts;
use crate::error::{Error, Result};
use crate::io::vtk_xml::{read_dataset, DatasetKind};
use crate::surface::io::vtk_legacy::read_vtk_legacy_lines;

fn no_lines() -> Error {
    Error::input("the VTK file holds no lines (polylines); tracts are read from its LINES")
}

/// Tracts from a legacy VTK file's `LINES`.
pub fn read_vtk_lines(bytes: &[u8]) -> Result<Tracts> {
    let (points, lines) = read_vtk_legacy_lines(bytes)?;
    if lines.is_empty() {
        return Err(no_lines());
    }
    Ok(Tracts::from_lines(lines.iter().map(|line| {
        line.iter()
            .map(|&v| points[v as usize])
            .collect::<Vec<DVec3>>()
    })))
}

/// Tracts from a `.vtp` file's `<Lines>`.
pub fn read_vtp_lines(bytes: &[u8]) -> Result<Tracts> {
    let d = read_dataset(bytes)?;
    if d.kind != DatasetKind::PolyData {
        return Err(Error::input(
            "the VTK XML file is not PolyData (.vtp): tracts are read from polylines",
        ));
    }
    if d.lines.is_empty() {
        return Err(no_lines());
    }
    let n = d.points.len();
    let mut tracts = Tracts::default();
    for i in 0..d.lines.len() {
        let cell = d.lines.cell(i);
        if let Some(v) = cell.iter().find(|&&v| v < 0 || v as usize >= n) {
            return Err(Error::format(
                None,
                format!("line {i} refers to point {v} but there are {n} points"),
            ));
        }
        let line: Vec<DVec3> = cell.iter().map(|&v| d.points[v as usize]).collect();
        tracts.push(&line);
    }
    Ok(tracts)
}
