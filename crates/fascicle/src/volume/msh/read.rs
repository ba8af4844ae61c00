//! Reading MSH 2.2 and 4.1, ASCII or binary, into a [`TetMesh`] (see the documentation of
//! [`crate::volume::msh`] for what is kept); the parsing is [`crate::io::msh`].

use std::path::Path;

use serde::Serialize;

use super::relabel::label_of_group;
use crate::error::{Error, Result};
use crate::geom::Label;
use crate::io::msh::{parse, NodeIndex, Raw};
use crate::io::read_file;
use crate::volume::topology::boundary_faces;
use crate::volume::{tet_signed_volume, PhysicalGroup, TetMesh};

/// What reading found beside the mesh.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct MshReadReport {
    /// "2.2 ascii", "4.1 binary", ...
    pub format: String,
    pub physical_groups: Vec<String>,
    /// Skipped element types and sections.
    pub notes: Vec<String>,
    pub warnings: Vec<String>,
}

/// Reads an MSH file (2.2 or 4.1, ASCII or binary) into a tet mesh; errors name the file.
pub fn read_msh_file(path: &Path) -> Result<(TetMesh, MshReadReport)> {
    let bytes = read_file(path)?;
    read_msh(&bytes).map_err(|e| e.with_path(path))
}

/// Reads MSH bytes (see the module documentation for what is kept).
pub fn read_msh(bytes: &[u8]) -> Result<(TetMesh, MshReadReport)> {
    let raw = parse(bytes)?;
    assemble(raw)
}

/// Builds the tet mesh from what was read.
fn assemble(raw: Raw) -> Result<(TetMesh, MshReadReport)> {
    let mut report = MshReadReport {
        format: raw.format.clone(),
        notes: raw.notes.clone(),
        ..Default::default()
    };
    for (kind, count) in &raw.skipped {
        report
            .notes
            .push(format!("skipped {count} elements of type {kind}"));
    }
    if raw.tets.is_empty() {
        return Err(no_tets_error(&raw));
    }
    let nodes = NodeIndex::new(&raw.node_tags)?;
    let mut groups = GroupTable::new(&raw.names);
    let (tets, tet_group, tet_tags) = oriented_tets(&raw, &nodes, &mut groups)?;
    crate::volume::topology::face_neighbors(&tets).map_err(|e| Error::format(None, e))?;
    // Boundary faces and the triangles tagged on them.
    let boundary = boundary_faces(&tets);
    let face_physical = face_physicals(&raw, &nodes, &boundary, &mut report)?;
    let mut faces = Vec::with_capacity(boundary.len());
    let mut face_group = Vec::with_capacity(boundary.len());
    for ((f, _), p) in boundary.iter().zip(&face_physical) {
        faces.push(*f);
        let g = match p {
            Some(tag) if *tag != 0 => groups.index(2, *tag),
            _ => groups.free(),
        };
        face_group.push(g);
    }
    let groups = groups.groups;
    let face_label = face_group
        .iter()
        .map(|&g| label_of_group(&groups[g as usize].name))
        .collect();
    report.physical_groups = groups
        .iter()
        .map(|g| format!("{} {} \"{}\"", g.dim, g.tag, g.name))
        .collect();
    let mesh = TetMesh {
        nodes: raw.nodes,
        tets,
        tet_group,
        faces,
        face_group,
        face_label,
        groups,
        node_tags: raw.node_tags,
        tet_tags,
    };
    mesh.validate().map_err(|e| Error::format(None, e))?;
    Ok((mesh, report))
}

/// The error for a file without linear tetrahedra.
fn no_tets_error(raw: &Raw) -> Error {
    let what = if raw.higher_order_tets > 0 {
        format!(
            "it has {} higher-order tetrahedra only",
            raw.higher_order_tets
        )
    } else {
        "it has no tetrahedra".to_string()
    };
    Error::format(
        None,
        format!(
            "{what}; fascicle reads linear tetrahedra (element type 4) with triangles \
             (type 2) on physical surfaces (in Gmsh: Mesh.ElementOrder = 1, then mesh in 3D)"
        ),
    )
}

/// The mesh's physical groups, built as elements name them: the file's 3D and 2D physical
/// names first, then each further tag as it is met.
struct GroupTable<'a> {
    names: &'a [(u8, i32, String)],
    groups: Vec<PhysicalGroup>,
}

impl<'a> GroupTable<'a> {
    fn new(names: &'a [(u8, i32, String)]) -> Self {
        let groups = names
            .iter()
            .filter(|(d, _, _)| *d == 2 || *d == 3)
            .map(|(d, t, n)| PhysicalGroup {
                dim: *d,
                tag: *t,
                name: n.clone(),
            })
            .collect();
        Self { names, groups }
    }

    /// The index of the group of physical `tag` in dimension `dim` (a volume's tag 0, no
    /// physical, is stored as 1, "Body"), added with its name, or a made-up one, when new.
    fn index(&mut self, dim: u8, tag: i32) -> u32 {
        let stored = if tag == 0 && dim == 3 { 1 } else { tag };
        if let Some(i) = self
            .groups
            .iter()
            .position(|g| g.dim == dim && g.tag == stored)
        {
            return i as u32;
        }
        let name = self
            .names
            .iter()
            .find(|(d, t, _)| *d == dim && *t == tag)
            .map(|(_, _, n)| n.clone())
            .unwrap_or_else(|| {
                if dim == 3 {
                    if tag == 0 {
                        "Body".to_string()
                    } else {
                        format!("Volume {tag}")
                    }
                } else if tag == 0 {
                    Label::Free.group_name().to_string()
                } else {
                    format!("Surface {tag}")
                }
            });
        self.groups.push(PhysicalGroup {
            dim,
            tag: stored,
            name,
        });
        (self.groups.len() - 1) as u32
    }

    /// The index of the free surface's group, added (with the next free tag) when missing.
    fn free(&mut self) -> u32 {
        if let Some(i) = self
            .groups
            .iter()
            .position(|g| g.dim == 2 && g.name.eq_ignore_ascii_case(Label::Free.group_name()))
        {
            return i as u32;
        }
        let tag = self.groups.iter().map(|g| g.tag).max().unwrap_or(0).max(3) + 1;
        self.groups.push(PhysicalGroup {
            dim: 2,
            tag,
            name: Label::Free.group_name().to_string(),
        });
        (self.groups.len() - 1) as u32
    }
}

/// The tets by node index, each turned to positive volume, with their groups and tags; a
/// flat tet is an error naming its element.
#[allow(clippy::type_complexity)]
fn oriented_tets(
    raw: &Raw,
    nodes: &NodeIndex,
    groups: &mut GroupTable,
) -> Result<(Vec<[u32; 4]>, Vec<u32>, Vec<u64>)> {
    let mut tets = Vec::with_capacity(raw.tets.len());
    let mut tet_group = Vec::with_capacity(raw.tets.len());
    let mut tet_tags = Vec::with_capacity(raw.tets.len());
    for e in &raw.tets {
        let mut t = [0u32; 4];
        for (k, &n) in e.nodes.iter().enumerate() {
            t[k] = nodes.index(n, e.tag)?;
        }
        let [a, b, c, d] = t.map(|n| raw.nodes[n as usize]);
        let v = tet_signed_volume(a, b, c, d);
        if v.is_nan() || v == 0.0 {
            return Err(Error::at_record(
                format!("element {}", e.tag),
                "tetrahedron has zero volume",
            ));
        }
        if v < 0.0 {
            t.swap(2, 3);
        }
        tets.push(t);
        tet_group.push(groups.index(3, e.physical));
        tet_tags.push(e.tag);
    }
    Ok((tets, tet_group, tet_tags))
}

/// Per boundary face, the physical tag of the file's triangle on it (a tagged one over an
/// untagged duplicate), or `None`; triangles off the boundary and untagged faces are warned.
fn face_physicals(
    raw: &Raw,
    nodes: &NodeIndex,
    boundary: &[([u32; 3], u32)],
    report: &mut MshReadReport,
) -> Result<Vec<Option<i32>>> {
    let mut keys: Vec<([u32; 3], usize)> = boundary
        .iter()
        .enumerate()
        .map(|(i, (f, _))| {
            let mut k = *f;
            k.sort_unstable();
            (k, i)
        })
        .collect();
    keys.sort_unstable();
    let mut face_physical: Vec<Option<i32>> = vec![None; boundary.len()];
    let mut off_boundary = 0usize;
    let mut first_off = None;
    for e in &raw.triangles {
        let mut k = [0u32; 3];
        for (j, &n) in e.nodes[..3].iter().enumerate() {
            k[j] = nodes.index(n, e.tag)?;
        }
        k.sort_unstable();
        match keys.binary_search_by_key(&k, |x| x.0) {
            Ok(i) => {
                let f = keys[i].1;
                if face_physical[f].is_none() || e.physical != 0 {
                    face_physical[f] = Some(e.physical);
                }
            }
            Err(_) => {
                off_boundary += 1;
                first_off.get_or_insert(e.tag);
            }
        }
    }
    if off_boundary > 0 {
        report.warnings.push(format!(
            "{off_boundary} triangles are not on the boundary of the tetrahedra and were ignored \
             (first: element {})",
            first_off.unwrap_or(0)
        ));
    }
    let untagged = face_physical.iter().filter(|p| p.is_none()).count();
    if untagged > 0 && !raw.triangles.is_empty() {
        report.warnings.push(format!(
            "{untagged} boundary faces have no tagged triangle and were added to the free \
             surface"
        ));
    }
    Ok(face_physical)
}
