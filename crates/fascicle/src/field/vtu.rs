//! The field file `FIELD.vtu` (VTK UnstructuredGrid): what `solve` writes and `trace` reads.
//!
//! Layout, chosen so ParaView shows something sensible and the reader recovers the mesh and
//! labels exactly:
//! - points: the mesh nodes; point data `potential`, `gradient` (recovered nodal gradient),
//!   `node_tag` (the node numbers of the mesh file).
//! - cells: every tet (`VTK_TETRA`, in mesh order), then every boundary face of the mesh
//!   (`VTK_TRIANGLE`, in `mesh.faces` order). The triangles lie on the tets' outer faces and
//!   carry the same point data, so they render identically; threshold `boundary_label` to see
//!   the attachments.
//! - cell data: `fiber` (unit `-grad u`; a triangle takes that of its tet), `quality` (mean
//!   ratio, [`crate::volume::quality::mean_ratio`]), `region` (physical tag of the tet's or face's group),
//!   `element_tag` (element numbers of the mesh file; 0 for the triangles), `boundary_label`
//!   (-1 for tets, 0 free, 1 origin, 2 insertion), `tendon` (1 for a tet in the Tendon group,
//!   0 for the belly's and every tet of an unclassified mesh; a triangle takes its tet's).
//! - field data: `fascicle_version` and `physical_groups` (UTF-8 text, one `dim tag name` line
//!   per group), both as byte arrays.
//!
//! [`read_field_vtu`] rebuilds the [`TetMesh`] from the tets, recomputes the boundary faces
//! with [`boundary_faces`] and gives each the label and group of the stored triangle with the
//! same corners (faces without one are free). The nodal `cell_gradient` is recomputed from the
//! potential, which reproduces the solver's bits exactly.

use std::collections::HashMap;
use std::path::Path;

use foldhash::fast::FixedState;
use glam::DVec3;
use rayon::prelude::*;

use super::gradient::cell_gradients;
use super::Field;
use crate::error::{Error, Result};
use crate::geom::Label;
use crate::io::vtk_xml::{
    read_dataset_file, write_dataset_file, Cells, DataArray, Dataset, DatasetKind, Values,
    VTK_TETRA, VTK_TRIANGLE,
};
use crate::volume::incidence::NodeTets;
use crate::volume::quality::mean_ratio;
use crate::volume::topology::boundary_faces;
use crate::volume::{PhysicalGroup, TetMesh};

/// Code of a label in the `boundary_label` cell array.
fn label_code(l: Label) -> i32 {
    match l {
        Label::Free => 0,
        Label::Origin => 1,
        Label::Insertion => 2,
    }
}

fn sorted(f: [u32; 3]) -> [u32; 3] {
    let mut s = f;
    s.sort_unstable();
    s
}

/// The one tet holding face `f` (its corners among the tets around its first corner), or
/// `None` when no tet or two do (a face inside the mesh) or a corner is no node.
fn only_tet_of_face(incidence: &NodeTets, tets: &[[u32; 4]], f: [u32; 3]) -> Option<usize> {
    if f.iter().any(|&c| c as usize >= incidence.node_count()) {
        return None;
    }
    let mut holding = incidence
        .of(f[0] as usize)
        .iter()
        .filter(|&&t| f.iter().all(|c| tets[t as usize].contains(c)));
    let first = *holding.next()?;
    holding.next().is_none().then_some(first as usize)
}

fn group_tag(mesh: &TetMesh, g: u32) -> i32 {
    mesh.groups.get(g as usize).map(|g| g.tag).unwrap_or(0)
}

/// The dataset of `field` (see the module documentation for the layout). O(tets).
pub fn field_dataset(field: &Field) -> Dataset {
    let mesh = &field.mesh;
    let nt = mesh.tets.len();
    let incidence = NodeTets::new(mesh.nodes.len(), &mesh.tets);
    let face_tet: Vec<Option<usize>> = mesh
        .faces
        .par_iter()
        .map(|f| only_tet_of_face(&incidence, &mesh.tets, *f))
        .collect();
    let sign = field.fiber_sign();
    let tet_fiber: Vec<DVec3> = (0..nt)
        .into_par_iter()
        .map(|t| field.cell_fiber(t, sign))
        .collect();
    let tet_quality: Vec<f64> = (0..nt)
        .into_par_iter()
        .map(|t| mean_ratio(mesh.corners(t)))
        .collect();
    let mut fiber = tet_fiber.clone();
    fiber.extend(
        face_tet
            .iter()
            .map(|t| t.map_or(DVec3::ZERO, |t| tet_fiber[t])),
    );
    let mut quality = tet_quality.clone();
    quality.extend(face_tet.iter().map(|t| t.map_or(0.0, |t| tet_quality[t])));
    let region: Vec<i32> = mesh
        .tet_group
        .iter()
        .chain(&mesh.face_group)
        .map(|&g| group_tag(mesh, g))
        .collect();
    let mut element_tag = mesh.tet_tags.clone();
    element_tag.extend(std::iter::repeat_n(0, mesh.faces.len()));
    let tendon_tet: Vec<u8> = mesh
        .tendon_tets()
        .map_or_else(|| vec![0; nt], |t| t.iter().map(|&x| u8::from(x)).collect());
    let mut tendon = tendon_tet.clone();
    tendon.extend(face_tet.iter().map(|t| t.map_or(0, |t| tendon_tet[t])));
    let mut boundary_label = vec![-1i32; nt];
    boundary_label.extend(mesh.face_label.iter().map(|&l| label_code(l)));

    let mut cells = Cells::from_fixed(&mesh.tets);
    let tri = Cells::from_fixed(&mesh.faces);
    let base = cells.connectivity.len() as i64;
    cells.connectivity.extend(tri.connectivity);
    cells.offsets.extend(tri.offsets.iter().map(|o| o + base));
    let mut cell_types = vec![VTK_TETRA; nt];
    cell_types.extend(std::iter::repeat_n(VTK_TRIANGLE, mesh.faces.len()));

    let groups: String = mesh
        .groups
        .iter()
        .map(|g| format!("{} {} {}\n", g.dim, g.tag, g.name.replace('\n', " ")))
        .collect();
    let mut d = Dataset::new(DatasetKind::UnstructuredGrid);
    d.points = mesh.nodes.clone();
    d.cells = cells;
    d.cell_types = cell_types;
    d.point_data = vec![
        DataArray::scalars("potential", field.potential.clone()),
        DataArray::vectors("gradient", &field.gradient),
        DataArray {
            name: "node_tag".into(),
            components: 1,
            values: Values::U64(mesh.node_tags.clone()),
        },
    ];
    d.cell_data = vec![
        DataArray::vectors("fiber", &fiber),
        DataArray::scalars("quality", quality),
        DataArray {
            name: "region".into(),
            components: 1,
            values: Values::I32(region),
        },
        DataArray {
            name: "element_tag".into(),
            components: 1,
            values: Values::U64(element_tag),
        },
        DataArray {
            name: "boundary_label".into(),
            components: 1,
            values: Values::I32(boundary_label),
        },
        DataArray {
            name: "tendon".into(),
            components: 1,
            values: Values::U8(tendon),
        },
    ];
    d.field_data = vec![
        DataArray {
            name: "fascicle_version".into(),
            components: 1,
            values: Values::U8(crate::VERSION.as_bytes().to_vec()),
        },
        DataArray {
            name: "physical_groups".into(),
            components: 1,
            values: Values::U8(groups.into_bytes()),
        },
    ];
    d
}

/// Writes `field` to `path` atomically as VTU (appended raw binary; deterministic bytes).
pub fn write_field_vtu(path: &Path, field: &Field) -> Result<()> {
    write_dataset_file(path, &field_dataset(field))
}

/// Reads a field file written by [`write_field_vtu`] (or any VTU with tets and point data
/// `potential` and `gradient`). Errors name the file and what is missing or wrong.
pub fn read_field_vtu(path: &Path) -> Result<Field> {
    let d = read_dataset_file(path)?;
    field_from_dataset(&d).map_err(|e| e.with_path(path))
}

fn bad(message: impl Into<String>) -> Error {
    Error::format(None, message)
}

/// A point array with `components` components per point.
fn point_array<'a>(d: &'a Dataset, name: &str, components: usize) -> Result<Option<&'a DataArray>> {
    match d.point_array(name) {
        None => Ok(None),
        Some(a) if a.components == components => Ok(Some(a)),
        Some(a) => Err(bad(format!(
            "point data {name:?} has {} components, expected {components}",
            a.components
        ))),
    }
}

/// Integer cell array values, if present.
fn cell_integers(d: &Dataset, name: &str) -> Result<Option<Vec<i64>>> {
    match d.cell_array(name) {
        None => Ok(None),
        Some(a) if a.components == 1 => a
            .values
            .to_i64()
            .map(Some)
            .ok_or_else(|| bad(format!("cell data {name:?} is not integer"))),
        Some(a) => Err(bad(format!(
            "cell data {name:?} has {} components, expected 1",
            a.components
        ))),
    }
}

/// Parses the `physical_groups` field array, or the standard groups when absent.
fn parse_groups(d: &Dataset) -> Result<Vec<PhysicalGroup>> {
    let Some(a) = d.field_array("physical_groups") else {
        return Ok(TetMesh::with_labels(Vec::new(), Vec::new(), Vec::new(), Vec::new()).groups);
    };
    let Values::U8(bytes) = &a.values else {
        return Err(bad("field data \"physical_groups\" is not a byte array"));
    };
    let text = std::str::from_utf8(bytes)
        .map_err(|_| bad("field data \"physical_groups\" is not UTF-8 text"))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, line)| {
            let mut parts = line.splitn(3, ' ');
            let dim = parts.next().and_then(|s| s.parse::<u8>().ok());
            let tag = parts.next().and_then(|s| s.parse::<i32>().ok());
            match (dim, tag) {
                (Some(dim @ 0..=3), Some(tag)) => Ok(PhysicalGroup {
                    dim,
                    tag,
                    name: parts.next().unwrap_or("").to_string(),
                }),
                _ => Err(bad(format!(
                    "physical group line {} ({line:?}) is not \"dim tag name\"",
                    i + 1
                ))),
            }
        })
        .collect()
}

/// The index of the group of dimension `dim` with `tag`, adding one named `fallback` if none.
fn group_index(groups: &mut Vec<PhysicalGroup>, dim: u8, tag: i32, fallback: &str) -> u32 {
    if let Some(i) = groups.iter().position(|g| g.dim == dim && g.tag == tag) {
        return i as u32;
    }
    groups.push(PhysicalGroup {
        dim,
        tag,
        name: fallback.to_string(),
    });
    (groups.len() - 1) as u32
}

/// The group index for a face with `label` and no stored region: the group named after the
/// label, adding it (with the next free tag) if missing.
fn label_group(groups: &mut Vec<PhysicalGroup>, label: Label) -> u32 {
    let name = label.group_name();
    if let Some(i) = groups.iter().position(|g| g.dim == 2 && g.name == name) {
        return i as u32;
    }
    let tag = groups.iter().map(|g| g.tag).max().unwrap_or(0) + 1;
    group_index(groups, 2, tag, name)
}

/// Checks the array sizes and indices of a dataset built in memory (the VTK reader checks
/// the same for files), so the rebuilding below cannot index out of range.
fn check_consistent(d: &Dataset) -> Result<()> {
    let n = d.points.len();
    let cells = d.cells.len();
    if d.cell_types.len() != cells {
        return Err(bad(format!(
            "{} cell types for {cells} cells",
            d.cell_types.len()
        )));
    }
    let mut prev = 0i64;
    for (i, &o) in d.cells.offsets.iter().enumerate() {
        if o < prev || o as usize > d.cells.connectivity.len() {
            return Err(bad(format!(
                "cell offset {i} ({o}) is out of order or range"
            )));
        }
        prev = o;
    }
    if let Some(i) = d
        .cells
        .connectivity
        .iter()
        .position(|&c| c < 0 || c as usize >= n)
    {
        return Err(bad(format!(
            "connectivity entry {i} refers to a missing point"
        )));
    }
    for (what, arrays, count) in [("point", &d.point_data, n), ("cell", &d.cell_data, cells)] {
        if let Some(a) = arrays.iter().find(|a| a.tuples() != count) {
            return Err(bad(format!(
                "{what} data {:?} has {} tuples, expected {count}",
                a.name,
                a.tuples()
            )));
        }
    }
    Ok(())
}

/// The point data `potential` and `gradient` of a field file, both finite.
fn potential_and_gradient(d: &Dataset) -> Result<(Vec<f64>, Vec<DVec3>)> {
    let potential = point_array(d, "potential", 1)?
        .ok_or_else(|| bad("there is no point data \"potential\" (not a field file?)"))?
        .values
        .to_f64();
    let gradient = point_array(d, "gradient", 3)?
        .ok_or_else(|| bad("there is no point data \"gradient\" (not a field file?)"))?
        .to_vectors()
        .unwrap_or_default();
    if let Some(i) = potential.iter().position(|u| !u.is_finite()) {
        return Err(bad(format!("potential at point {i} is not finite")));
    }
    if let Some(i) = gradient.iter().position(|g| !g.is_finite()) {
        return Err(bad(format!("gradient at point {i} is not finite")));
    }
    Ok((potential, gradient))
}

/// The label of triangle cell `c` from its `boundary_label` (0 or none free, 1 origin, 2
/// insertion).
fn triangle_label(boundary_label: Option<i64>, c: usize) -> Result<Label> {
    match boundary_label {
        Some(1) => Ok(Label::Origin),
        Some(2) => Ok(Label::Insertion),
        Some(0) | None => Ok(Label::Free),
        Some(x) => Err(bad(format!(
            "cell {c}: boundary_label {x} of a triangle is not 0, 1 or 2"
        ))),
    }
}

/// Rebuilds a [`Field`] from a dataset (see [`read_field_vtu`]).
pub fn field_from_dataset(d: &Dataset) -> Result<Field> {
    if d.kind != DatasetKind::UnstructuredGrid {
        return Err(bad("a field file must be a VTK UnstructuredGrid (.vtu)"));
    }
    check_consistent(d)?;
    let n = d.points.len();
    if u32::try_from(n).is_err() {
        return Err(bad(format!(
            "{n} points are more than fascicle supports (2^32)"
        )));
    }
    let (potential, gradient) = potential_and_gradient(d)?;
    let node_tags: Vec<u64> = match point_array(d, "node_tag", 1)? {
        Some(a) => a
            .values
            .to_i64()
            .and_then(|v| v.into_iter().map(|x| u64::try_from(x).ok()).collect())
            .ok_or_else(|| bad("point data \"node_tag\" is not a list of non-negative integers"))?,
        None => (1..=n as u64).collect(),
    };
    let region = cell_integers(d, "region")?;
    let element_tag = cell_integers(d, "element_tag")?;
    let boundary_label = cell_integers(d, "boundary_label")?;
    let mut groups = parse_groups(d)?;

    let mut tets = Vec::new();
    let mut tet_cells = Vec::new();
    let mut stored_faces: HashMap<[u32; 3], (Label, Option<i32>), FixedState> = HashMap::default();
    for c in 0..d.cells.len() {
        let ids = d.cells.cell(c);
        let corner = |k: usize| ids[k] as u32; // in range: checked by the VTK reader
        match d.cell_types.get(c).copied() {
            Some(VTK_TETRA) if ids.len() == 4 => {
                tets.push([corner(0), corner(1), corner(2), corner(3)]);
                tet_cells.push(c);
            }
            Some(VTK_TRIANGLE) if ids.len() == 3 => {
                let label = triangle_label(boundary_label.as_ref().map(|b| b[c]), c)?;
                let tag = region
                    .as_ref()
                    .map(|r| i32::try_from(r[c]).unwrap_or(i32::MAX));
                stored_faces.insert(sorted([corner(0), corner(1), corner(2)]), (label, tag));
            }
            Some(t) => {
                return Err(bad(format!(
                    "cell {c} has VTK type {t} with {} points; a field file holds only tets \
                     (type 10) and boundary triangles (type 5)",
                    ids.len()
                )))
            }
            None => return Err(bad(format!("cell {c} has no type"))),
        }
    }
    if tets.is_empty() {
        return Err(bad("the file has no tetrahedra"));
    }
    let tet_group: Vec<u32> = tet_cells
        .iter()
        .map(|&c| {
            let tag = region
                .as_ref()
                .map_or(crate::volume::tetmesh::BODY_TAG, |r| {
                    i32::try_from(r[c]).unwrap_or(i32::MAX)
                });
            group_index(&mut groups, 3, tag, &format!("Region {tag}"))
        })
        .collect();
    let tet_tags: Vec<u64> = match &element_tag {
        Some(e) => tet_cells
            .iter()
            .map(|&c| u64::try_from(e[c]).ok())
            .collect::<Option<Vec<u64>>>()
            .ok_or_else(|| bad("cell data \"element_tag\" has a negative tag"))?,
        None => (1..=tets.len() as u64).collect(),
    };
    let mut faces = Vec::new();
    let mut face_label = Vec::new();
    let mut face_group = Vec::new();
    for (f, _) in boundary_faces(&tets) {
        let (label, tag) = stored_faces
            .get(&sorted(f))
            .copied()
            .unwrap_or((Label::Free, None));
        let g = match tag {
            Some(tag) => group_index(&mut groups, 2, tag, label.group_name()),
            None => label_group(&mut groups, label),
        };
        faces.push(f);
        face_label.push(label);
        face_group.push(g);
    }
    let mesh = TetMesh {
        nodes: d.points.clone(),
        tets,
        tet_group,
        faces,
        face_group,
        face_label,
        groups,
        node_tags,
        tet_tags,
    };
    mesh.validate()
        .map_err(|m| bad(format!("the tets do not form a valid mesh: {m}")))?;
    let cell_gradient = cell_gradients(&mesh.nodes, &mesh.tets, &potential);
    Ok(Field {
        mesh,
        potential,
        gradient,
        cell_gradient,
    })
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::field::tests::error_of;
    use crate::field::{solve, SolveOptions};
    use crate::io::vtk_xml::write_dataset;
    use crate::volume::structured::box_mesh;
    use crate::Silent;

    pub(crate) fn solved_box() -> Field {
        let m = box_mesh(DVec3::ZERO, DVec3::new(1.0, 1.0, 2.0), [2, 3, 4], |c| {
            if c.z > 2.0 - 1e-9 && c.x < 0.6 {
                Label::Origin
            } else if c.z < 1e-9 {
                Label::Insertion
            } else {
                Label::Free
            }
        });
        solve(m, &SolveOptions::default(), &Silent).unwrap().0
    }

    #[test]
    fn vtu_round_trip_recovers_potential_gradient_and_labels_exactly() {
        let mut f = solved_box();
        // Numbering of a foreign mesh file survives.
        f.mesh.node_tags = (0..f.mesh.nodes.len() as u64)
            .map(|i| 100 + 3 * i)
            .collect();
        f.mesh.tet_tags = (0..f.mesh.tets.len() as u64).map(|i| 7 + 2 * i).collect();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("field.vtu");
        write_field_vtu(&p, &f).unwrap();
        let g = read_field_vtu(&p).unwrap();
        assert_eq!(g, f, "the field read back differs");
        assert_eq!(
            g.mesh.count_label(Label::Origin),
            f.mesh.count_label(Label::Origin)
        );
    }

    #[test]
    fn tendon_groups_round_trip_and_give_the_tendon_array() {
        let mut f = solved_box();
        let tendon: Vec<bool> = (0..f.mesh.tets.len())
            .map(|t| f.mesh.corners(t).iter().all(|p| p.z <= 0.5 + 1e-9))
            .collect();
        let n = tendon.iter().filter(|&&t| t).count();
        assert!(n > 0 && n < tendon.len());
        f.mesh.set_tendon(&tendon);
        let d = field_dataset(&f);
        let array = d.cell_array("tendon").unwrap().values.to_f64();
        let nt = f.mesh.tets.len();
        assert_eq!(array.iter().take(nt).filter(|&&x| x == 1.0).count(), n);
        assert!(array.iter().all(|&x| x == 0.0 || x == 1.0));
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("field.vtu");
        write_field_vtu(&p, &f).unwrap();
        let g = read_field_vtu(&p).unwrap();
        assert_eq!(g.mesh.tendon_tets(), Some(tendon));
        assert_eq!(g, f);
        // Unclassified: all zeros.
        let plain = field_dataset(&solved_box());
        let zeros = plain.cell_array("tendon").unwrap().values.to_f64();
        assert!(zeros.iter().all(|&x| x == 0.0));
    }

    #[test]
    fn vtu_bytes_are_deterministic_and_carry_the_arrays() {
        let f = solved_box();
        let d = field_dataset(&f);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        write_dataset(&mut a, &d).unwrap();
        write_dataset(&mut b, &field_dataset(&f)).unwrap();
        assert_eq!(a, b);
        let nt = f.mesh.tets.len();
        assert_eq!(d.cells.len(), nt + f.mesh.faces.len());
        let fiber = d.cell_array("fiber").unwrap().to_vectors().unwrap();
        assert!(fiber.iter().all(|v| (v.length() - 1.0).abs() < 1e-12));
        let q = d.cell_array("quality").unwrap().values.to_f64();
        assert!(q.iter().all(|&q| q > 0.5 && q <= 1.0));
        let version = d.field_array("fascicle_version").unwrap();
        assert_eq!(
            version.values,
            Values::U8(crate::VERSION.as_bytes().to_vec())
        );
    }

    #[test]
    fn reader_rejects_files_without_potential_or_with_other_cells() {
        let f = solved_box();
        let mut d = field_dataset(&f);
        d.point_data.retain(|a| a.name != "potential");
        let e = error_of(field_from_dataset(&d));
        assert!(e.contains("no point data \"potential\""), "{e}");
        let mut d = field_dataset(&f);
        d.cell_types[0] = 12;
        let e = error_of(field_from_dataset(&d));
        assert!(e.contains("cell 0 has VTK type 12"), "{e}");
        let mut d = field_dataset(&f);
        if let Values::F64(v) = &mut d.point_data[0].values {
            v[3] = f64::NAN;
        }
        assert!(error_of(field_from_dataset(&d)).contains("point 3 is not finite"));
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("junk.vtu");
        std::fs::write(&p, b"\x00\x01garbage").unwrap();
        assert!(error_of(read_field_vtu(&p)).contains("junk.vtu"));
    }
}
