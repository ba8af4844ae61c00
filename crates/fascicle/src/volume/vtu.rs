//! The tet mesh as a VTK XML unstructured grid (`.vtu`) for ParaView and meshio.
//!
//! Cells are the tetrahedra and, when asked, the labelled boundary triangles after them. Cell
//! data: `quality` (normalized radius ratio, [`super::quality::radius_ratio`]; 1 for the
//! triangles), `label` (−1 for tets, then 0 free, 1 origin, 2 insertion) and `group` (the
//! physical tag of the cell's group). Point data `node_tag` keeps the mesh file's node numbers.

use std::path::Path;

use super::quality::radius_ratios;
use super::TetMesh;
use crate::error::Result;
use crate::geom::Label;
use crate::io::vtk_xml::{
    write_dataset_file, Cells, DataArray, Dataset, DatasetKind, Values, VTK_TETRA, VTK_TRIANGLE,
};

/// The `label` code of a boundary face.
pub fn label_code(l: Label) -> i32 {
    match l {
        Label::Free => 0,
        Label::Origin => 1,
        Label::Insertion => 2,
    }
}

/// The mesh as an unstructured-grid dataset; `with_boundary` appends the boundary triangles.
pub fn tet_dataset(mesh: &TetMesh, with_boundary: bool) -> Dataset {
    let mut d = Dataset::new(DatasetKind::UnstructuredGrid);
    d.points = mesh.nodes.clone();
    let mut cells = Cells::from_fixed(&mesh.tets);
    let mut types = vec![VTK_TETRA; mesh.tets.len()];
    let mut quality = radius_ratios(mesh);
    let mut label = vec![-1i32; mesh.tets.len()];
    let tag = |g: u32| mesh.groups.get(g as usize).map_or(0, |g| g.tag);
    let mut group: Vec<i32> = mesh.tet_group.iter().map(|&g| tag(g)).collect();
    if with_boundary {
        let faces = Cells::from_fixed(&mesh.faces);
        let base = cells.connectivity.len() as i64;
        cells.connectivity.extend(faces.connectivity);
        cells.offsets.extend(faces.offsets.iter().map(|o| o + base));
        types.extend(std::iter::repeat_n(VTK_TRIANGLE, mesh.faces.len()));
        quality.extend(std::iter::repeat_n(1.0, mesh.faces.len()));
        label.extend(mesh.face_label.iter().map(|&l| label_code(l)));
        group.extend(mesh.face_group.iter().map(|&g| tag(g)));
    }
    d.cells = cells;
    d.cell_types = types;
    d.cell_data = vec![
        DataArray::scalars("quality", quality),
        DataArray {
            name: "label".into(),
            components: 1,
            values: Values::I32(label),
        },
        DataArray {
            name: "group".into(),
            components: 1,
            values: Values::I32(group),
        },
    ];
    d.point_data = vec![DataArray {
        name: "node_tag".into(),
        components: 1,
        values: Values::U64(mesh.node_tags.clone()),
    }];
    d
}

/// Writes the mesh (with its boundary triangles) to a `.vtu` file atomically.
pub fn write_vtu_file(path: &Path, mesh: &TetMesh) -> Result<()> {
    write_dataset_file(path, &tet_dataset(mesh, true))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::vtk_xml::read_dataset_file;
    use crate::volume::structured::box_mesh;
    use glam::DVec3;

    #[test]
    fn vtu_round_trip_has_quality_labels_and_groups() {
        let m = box_mesh(DVec3::ZERO, DVec3::ONE, [2, 2, 2], |c| {
            if c.z > 0.999 {
                Label::Origin
            } else {
                Label::Free
            }
        });
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.vtu");
        write_vtu_file(&p, &m).unwrap();
        let d = read_dataset_file(&p).unwrap();
        assert_eq!(d.points.len(), m.nodes.len());
        assert_eq!(d.cells.len(), m.tets.len() + m.faces.len());
        assert_eq!(d.cell_types.iter().filter(|&&t| t == VTK_TETRA).count(), 48);
        let q = d.cell_array("quality").unwrap().values.to_f64();
        assert!(q[..48].iter().all(|&x| x > 0.5 && x < 1.0), "{q:?}");
        let labels = d.cell_array("label").unwrap().values.to_i64().unwrap();
        assert_eq!(labels.iter().filter(|&&l| l == 1).count(), 8);
        assert_eq!(d.cells.cell(0).len(), 4);
    }
}
