//! VTK XML PolyData surfaces (`.vtp`, OpenSim's geometry files): the triangles of the
//! dataset's polygons and strips, read by [`crate::io::vtk_xml`].

use crate::error::{Error, Result};
use crate::io::vtk_xml::{read_dataset, Dataset, DatasetKind};
use crate::surface::TriMesh;

/// Reads a `.vtp` surface from in-memory bytes (see [`surface_from_polydata`]).
pub fn read_vtp(bytes: &[u8]) -> Result<TriMesh> {
    surface_from_polydata(&read_dataset(bytes)?)
}

/// The triangles of a PolyData dataset as a surface: polygons fan-triangulated, strips
/// unrolled with alternating orientation. Cell data named `label`, `group`, `region` or
/// `face_group` with integer values becomes face groups (named by the number). Errors when the
/// dataset has no polygons.
pub fn surface_from_polydata(d: &Dataset) -> Result<TriMesh> {
    if d.kind != DatasetKind::PolyData {
        return Err(Error::format(
            None,
            "expected PolyData (a .vtp surface), found an UnstructuredGrid",
        ));
    }
    if d.polys.is_empty() && d.strips.is_empty() {
        return Err(Error::format(
            None,
            "the file has no polygons (Polys or Strips): it is not a surface",
        ));
    }
    let labels = ["label", "group", "region", "face_group"]
        .iter()
        .find_map(|n| d.cell_array(n))
        .filter(|a| a.components == 1)
        .and_then(|a| a.values.to_i64());
    let poly_base = d.verts.len() + d.lines.len();
    let strip_base = poly_base + d.polys.len();
    let mut triangles = Vec::new();
    let mut cell_of = Vec::new();
    for i in 0..d.polys.len() {
        let c = d.polys.cell(i);
        for k in 1..c.len().saturating_sub(1) {
            triangles.push([c[0] as u32, c[k] as u32, c[k + 1] as u32]);
            cell_of.push(poly_base + i);
        }
    }
    for i in 0..d.strips.len() {
        let c = d.strips.cell(i);
        for k in 0..c.len().saturating_sub(2) {
            let t = if k % 2 == 0 {
                [c[k], c[k + 1], c[k + 2]]
            } else {
                [c[k + 1], c[k], c[k + 2]]
            };
            triangles.push(t.map(|v| v as u32));
            cell_of.push(strip_base + i);
        }
    }
    let mut mesh = TriMesh::new(d.points.clone(), triangles);
    if let Some(labels) = labels {
        let mut names: Vec<i64> = labels.clone();
        names.sort_unstable();
        names.dedup();
        mesh.groups = names.iter().map(|n| n.to_string()).collect();
        mesh.face_groups = cell_of
            .iter()
            .map(|&c| names.binary_search(&labels[c]).unwrap_or(0) as u32)
            .collect();
    }
    mesh.validate().map_err(|m| Error::format(None, m))?;
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::io::vtk_xml::{write_dataset, Cells, DataArray, Values};
    use crate::test_support::ASCII_VTP;

    #[test]
    fn polydata_round_trips_and_gives_a_surface() {
        let mut d = Dataset::new(DatasetKind::PolyData);
        d.points = vec![DVec3::ZERO, DVec3::X, DVec3::new(1.0, 1.0, 0.0), DVec3::Y];
        d.lines = Cells::from_lists([&[0u32, 1, 2][..]]);
        d.polys = Cells::from_lists([&[0u32, 1, 2, 3][..]]);
        d.cell_data = vec![DataArray {
            name: "label".into(),
            components: 1,
            values: Values::I32(vec![0, 4]),
        }];
        let mut bytes = Vec::new();
        write_dataset(&mut bytes, &d).unwrap();
        assert_eq!(read_dataset(&bytes).unwrap(), d);
        let m = read_vtp(&bytes).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!(m.groups[m.face_groups[0] as usize], "4");
    }

    #[test]
    fn ascii_polydata_with_strips_like_opensim_geometry() {
        let m = read_vtp(ASCII_VTP.as_bytes()).unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [2, 1, 3]]);
        // Both triangles face +z.
        for t in 0..2 {
            let [a, b, c] = m.corners(t);
            assert!((b - a).cross(c - a).z > 0.0);
        }
    }
}
