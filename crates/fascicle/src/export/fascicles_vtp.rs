//! `fascicles.vtp`: the fascicles as VTK PolyData polylines, and reading them back (the tube
//! and picture stages start from this file).
//!
//! One polyline cell per fascicle, in order, over points numbered consecutively. Point data:
//! `potential`, `arc_length` (Float64). Cell data: `length` (Float64, mm), `termination`
//! (UInt8, [`Termination::code`]), `seed` (Int32, the fascicle's seed index, which is its
//! position). Field data: `fascicle_version`. Written through [`crate::io::vtk_xml`]
//! (appended raw Float64): reading the file back gives exactly the same [`Fascicles`].
//!
//! The reader also takes polylines written by other tools: a missing `arc_length` is
//! computed from the points, a missing `potential` is NaN (unknown), a missing `termination`
//! counts every line as complete. O(points) both ways.

use std::path::Path;

use glam::DVec3;

use crate::error::{Error, Result};
use crate::geom::polyline::arc_lengths;
use crate::io::vtk_xml::{
    read_dataset_file, write_dataset_file, Cells, DataArray, Dataset, DatasetKind, Values,
};
use crate::trace::{Fascicle, Fascicles, Termination};

/// The PolyData dataset of `fascicles` (see the module documentation).
pub fn fascicles_dataset(fascicles: &Fascicles) -> Dataset {
    let total: usize = fascicles.lines.iter().map(|l| l.points.len()).sum();
    let mut d = Dataset::new(DatasetKind::PolyData);
    d.points.reserve(total);
    let mut potential = Vec::with_capacity(total);
    let mut arc = Vec::with_capacity(total);
    let mut lines = Cells::default();
    lines.connectivity.reserve(total);
    for l in &fascicles.lines {
        let base = d.points.len() as i64;
        d.points.extend_from_slice(&l.points);
        potential.extend_from_slice(&l.potential);
        arc.extend_from_slice(&l.arc_length);
        lines
            .connectivity
            .extend((0..l.points.len() as i64).map(|i| base + i));
        lines.offsets.push(lines.connectivity.len() as i64);
    }
    d.lines = lines;
    d.point_data = vec![
        DataArray::scalars("potential", potential),
        DataArray::scalars("arc_length", arc),
    ];
    d.cell_data = vec![
        DataArray::scalars(
            "length",
            fascicles.lines.iter().map(|l| l.length()).collect(),
        ),
        DataArray {
            name: "termination".into(),
            components: 1,
            values: Values::U8(
                fascicles
                    .lines
                    .iter()
                    .map(|l| l.termination.code())
                    .collect(),
            ),
        },
        DataArray {
            name: "seed".into(),
            components: 1,
            values: Values::I32((0..fascicles.lines.len() as i32).collect()),
        },
    ];
    d.field_data = vec![DataArray {
        name: "fascicle_version".into(),
        components: 1,
        values: Values::U8(crate::VERSION.as_bytes().to_vec()),
    }];
    d
}

/// Writes `fascicles.vtp` to `path` atomically.
pub fn write_fascicles_vtp(path: &Path, fascicles: &Fascicles) -> Result<()> {
    write_dataset_file(path, &fascicles_dataset(fascicles))
}

/// A point-data array of one component per point, as f64, if present.
fn point_scalars(d: &Dataset, name: &str) -> Result<Option<Vec<f64>>> {
    let Some(a) = d.point_array(name) else {
        return Ok(None);
    };
    if a.components != 1 || a.values.len() != d.points.len() {
        return Err(Error::format(
            None,
            format!(
                "point data '{name}' has {} values in {} components for {} points; expected one \
                 value per point",
                a.values.len(),
                a.components,
                d.points.len()
            ),
        ));
    }
    Ok(Some(a.values.to_f64()))
}

/// The termination of every line from the cell data, if present (cell data runs over
/// verts first, then lines).
fn terminations(d: &Dataset) -> Result<Option<Vec<Termination>>> {
    let Some(a) = d.cell_array("termination") else {
        return Ok(None);
    };
    if a.components != 1 || a.values.len() != d.cell_count() {
        return Err(Error::format(
            None,
            format!(
                "cell data 'termination' has {} values for {} cells",
                a.values.len(),
                d.cell_count()
            ),
        ));
    }
    let codes = a
        .values
        .to_i64()
        .ok_or_else(|| Error::format(None, "cell data 'termination' is not integer"))?;
    let first = d.verts.len();
    codes[first..first + d.lines.len()]
        .iter()
        .enumerate()
        .map(|(i, &c)| {
            u8::try_from(c)
                .ok()
                .and_then(Termination::from_code)
                .ok_or_else(|| {
                    Error::at_record(
                        format!("fascicle {i}"),
                        format!("termination code {c} is not one of 0 (reached insertion), 1 (left volume), 2 (stalled), 3 (too long)"),
                    )
                })
        })
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

/// The fascicles of a PolyData dataset's polylines (see the module documentation).
pub fn fascicles_from_dataset(d: &Dataset) -> Result<Fascicles> {
    if d.kind != DatasetKind::PolyData {
        return Err(Error::format(
            None,
            "the file holds an UnstructuredGrid; fascicles are PolyData polylines (.vtp)",
        ));
    }
    if let Some(i) = d.points.iter().position(|p| !p.is_finite()) {
        return Err(Error::at_record(
            format!("point {i}"),
            "coordinates are not finite",
        ));
    }
    check_lines(&d.lines, d.points.len())?;
    let potential = point_scalars(d, "potential")?;
    let arc = point_scalars(d, "arc_length")?;
    let terminations = terminations(d)?;
    let mut lines = Vec::with_capacity(d.lines.len());
    for i in 0..d.lines.len() {
        let ids: Vec<usize> = d.lines.cell(i).iter().map(|&v| v as usize).collect();
        let points: Vec<DVec3> = ids.iter().map(|&v| d.points[v]).collect();
        let potential = match &potential {
            Some(u) => ids.iter().map(|&v| u[v]).collect(),
            None => vec![f64::NAN; ids.len()],
        };
        let arc_length = match &arc {
            Some(s) => ids.iter().map(|&v| s[v]).collect(),
            None => arc_lengths(&points),
        };
        let termination = terminations
            .as_ref()
            .map_or(Termination::ReachedInsertion, |t| t[i]);
        lines.push(Fascicle {
            points,
            potential,
            arc_length,
            termination,
        });
    }
    Ok(Fascicles { lines })
}

/// Checks that the line offsets increase within the connectivity and that every index names
/// a point (datasets built in memory have not been through the reader's checks).
fn check_lines(lines: &Cells, n_points: usize) -> Result<()> {
    let mut previous = 0i64;
    for (i, &o) in lines.offsets.iter().enumerate() {
        if o < previous || o as u64 > lines.connectivity.len() as u64 {
            return Err(Error::at_record(
                format!("line {i}"),
                format!("offset {o} is out of order or past the connectivity"),
            ));
        }
        previous = o;
    }
    if let Some(i) = lines
        .connectivity
        .iter()
        .position(|&v| v < 0 || v as u64 >= n_points as u64)
    {
        return Err(Error::at_record(
            format!("connectivity entry {i}"),
            format!(
                "point {} does not exist ({n_points} points)",
                lines.connectivity[i]
            ),
        ));
    }
    Ok(())
}

/// Reads the fascicles of a `.vtp` file; errors name the file and what is wrong.
pub fn read_fascicles_vtp(path: &Path) -> Result<Fascicles> {
    let d = read_dataset_file(path)?;
    fascicles_from_dataset(&d).map_err(|e| e.with_path(path))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::streamlines_geo::tests::sample;
    use crate::io::vtk_xml::write_dataset;

    #[test]
    fn vtp_round_trip_is_exact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fascicles.vtp");
        let mut f = sample();
        f.lines[0].potential = vec![1.0, 0.1 + 0.2, 1e-300];
        write_fascicles_vtp(&path, &f).unwrap();
        let back = read_fascicles_vtp(&path).unwrap();
        assert_eq!(back, f);
        let d = read_dataset_file(&path).unwrap();
        assert_eq!(d.lines.len(), 4);
        assert_eq!(d.points.len(), 3 + 1 + 2 + 4);
        let lengths = d.cell_array("length").unwrap().values.to_f64();
        assert_eq!(lengths[0], f.lines[0].length());
        assert_eq!(
            d.cell_array("seed").unwrap().values,
            Values::I32(vec![0, 1, 2, 3])
        );
        assert_eq!(
            d.cell_array("termination").unwrap().values,
            Values::U8(vec![0, 2, 0, 1])
        );
    }

    #[test]
    fn empty_fascicles_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("empty.vtp");
        write_fascicles_vtp(&path, &Fascicles::default()).unwrap();
        assert_eq!(read_fascicles_vtp(&path).unwrap(), Fascicles::default());
    }

    #[test]
    fn foreign_polylines_without_arrays_are_read() {
        let mut d = Dataset::new(DatasetKind::PolyData);
        d.points = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 2.0, 0.0)];
        d.lines = Cells::from_lists([&[0u32, 1, 2][..], &[2u32, 0][..]]);
        let f = fascicles_from_dataset(&d).unwrap();
        assert_eq!(f.lines.len(), 2);
        assert_eq!(f.lines[0].arc_length, vec![0.0, 1.0, 3.0]);
        assert!(f.lines[1].potential.iter().all(|u| u.is_nan()));
        assert_eq!(f.lines[1].termination, Termination::ReachedInsertion);
    }

    #[test]
    fn bad_files_are_reported_with_what_is_wrong() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.vtp");
        let mut d = fascicles_dataset(&sample());
        d.cell_data[1].values = Values::U8(vec![0, 9, 0, 0]);
        let mut bytes = Vec::new();
        write_dataset(&mut bytes, &d).unwrap();
        std::fs::write(&path, &bytes).unwrap();
        let msg = read_fascicles_vtp(&path).unwrap_err().to_string();
        assert!(
            msg.contains("bad.vtp") && msg.contains("fascicle 1") && msg.contains("9"),
            "{msg}"
        );

        let mut d = fascicles_dataset(&sample());
        d.point_data[0].values = Values::F64(vec![0.0; 3]);
        let e = fascicles_from_dataset(&d).unwrap_err();
        assert!(e.to_string().contains("potential"), "{e}");
        let mut bytes = Vec::new();
        write_dataset(&mut bytes, &d).unwrap();
        std::fs::write(&path, &bytes).unwrap();
        let msg = read_fascicles_vtp(&path).unwrap_err().to_string();
        assert!(
            msg.contains("bad.vtp") && msg.contains("potential"),
            "{msg}"
        );
        let mut d = fascicles_dataset(&sample());
        d.cell_data[1].values = Values::F64(vec![0.5; 4]);
        assert!(fascicles_from_dataset(&d)
            .unwrap_err()
            .to_string()
            .contains("not integer"));
        let mut grid = fascicles_dataset(&sample());
        grid.kind = DatasetKind::UnstructuredGrid;
        assert!(fascicles_from_dataset(&grid)
            .unwrap_err()
            .to_string()
            .contains("PolyData"));

        let mut d = fascicles_dataset(&sample());
        d.lines.connectivity[4] = 99;
        assert!(fascicles_from_dataset(&d)
            .unwrap_err()
            .to_string()
            .contains("point 99"));
        d.lines.offsets[1] = 1000;
        assert!(fascicles_from_dataset(&d)
            .unwrap_err()
            .to_string()
            .contains("line 1"));

        let mut d = fascicles_dataset(&sample());
        d.points[2].x = f64::NAN;
        assert!(fascicles_from_dataset(&d)
            .unwrap_err()
            .to_string()
            .contains("point 2"));

        std::fs::write(&path, b"\x00\x01garbage").unwrap();
        assert!(read_fascicles_vtp(&path)
            .unwrap_err()
            .to_string()
            .contains("bad.vtp"));
        let mut good = Vec::new();
        write_dataset(&mut good, &fascicles_dataset(&sample())).unwrap();
        std::fs::write(&path, &good[..good.len() / 2]).unwrap();
        assert!(read_fascicles_vtp(&path).is_err());
        let missing = read_fascicles_vtp(&dir.path().join("none.vtp")).unwrap_err();
        assert!(missing.to_string().contains("none.vtp"));
    }
}
