//! Writing MSH 4.1, ASCII or binary: `$PhysicalNames`, `$Entities` (one volume entity per 3D
//! physical group with tets, also in Body when the mesh has a Body group besides it; one
//! surface entity per 2D group), `$Nodes` and `$Elements`.

use std::io::{self, Write};
use std::path::Path;

use super::{MSH_TETRA, MSH_TRIANGLE};
use crate::error::Result;
use crate::io::text::write_items;
use crate::io::write_atomic;
use crate::volume::TetMesh;

/// Writes `mesh` as MSH 4.1, ASCII or binary.
pub fn write_msh(w: &mut dyn Write, mesh: &TetMesh, binary: bool) -> io::Result<()> {
    let layout = Layout::of(mesh);
    writeln!(w, "$MeshFormat")?;
    if binary {
        writeln!(w, "4.1 1 8")?;
        w.write_all(&1i32.to_le_bytes())?;
        writeln!(w)?;
    } else {
        writeln!(w, "4.1 0 8")?;
    }
    writeln!(w, "$EndMeshFormat")?;
    writeln!(w, "$PhysicalNames")?;
    writeln!(w, "{}", mesh.groups.len())?;
    for g in &mesh.groups {
        writeln!(w, "{} {} \"{}\"", g.dim, g.tag, g.name.replace('"', "'"))?;
    }
    writeln!(w, "$EndPhysicalNames")?;
    let mut out = Out { w, binary };
    out.entities(mesh, &layout)?;
    out.nodes(mesh, &layout)?;
    out.elements(mesh, &layout)?;
    Ok(())
}

/// Writes `mesh` to `path` atomically as MSH 4.1.
pub fn write_msh_file(path: &Path, mesh: &TetMesh, binary: bool) -> Result<()> {
    write_atomic(path, |w| write_msh(w, mesh, binary))
}

/// Entity numbering: an entity per group that has elements, numbered per dimension from 1.
struct Layout {
    /// `(group index, entity tag)` of the volume entities and of the surface entities.
    volumes: Vec<(usize, i32)>,
    surfaces: Vec<(usize, i32)>,
    bbox: crate::geom::Aabb,
}

impl Layout {
    /// The physical tags of the volume entity of group `g`: its own, then Body's when the
    /// mesh has a Body group that is not `g` (so Body holds every tet, as Muscle and Tendon
    /// split it; readers that keep one group per element take the first).
    fn volume_physicals(mesh: &TetMesh, g: usize) -> Vec<i32> {
        let own = mesh.groups[g].tag;
        let body = mesh
            .groups
            .iter()
            .enumerate()
            .find(|(i, b)| *i != g && b.dim == 3 && b.name == "Body")
            .map(|(_, b)| b.tag);
        std::iter::once(own).chain(body).collect()
    }

    /// The physical tags of the surface entity of group `g`: for an internal sheet's group,
    /// the group of its faces' attachment label first (readers that keep one group per
    /// element take the first, and so the attachment), then its own; else its own.
    fn surface_physicals(mesh: &TetMesh, g: usize) -> Vec<i32> {
        let own = mesh.groups[g].tag;
        if !crate::surface::sheet::is_sheet_group(&mesh.groups[g].name) {
            return vec![own];
        }
        let label = (0..mesh.faces.len())
            .find(|&f| mesh.face_group[f] as usize == g)
            .map(|f| mesh.face_label[f].group_name());
        let attachment = mesh
            .groups
            .iter()
            .find(|h| h.dim == 2 && Some(h.name.as_str()) == label)
            .map(|h| h.tag);
        attachment.into_iter().chain(std::iter::once(own)).collect()
    }

    fn of(mesh: &TetMesh) -> Self {
        let used = |dim: u8, members: &[u32]| -> Vec<(usize, i32)> {
            let mut present = vec![false; mesh.groups.len()];
            for &g in members {
                if let Some(p) = present.get_mut(g as usize) {
                    *p = true;
                }
            }
            mesh.groups
                .iter()
                .enumerate()
                .filter(|(i, g)| g.dim == dim && present[*i])
                .enumerate()
                .map(|(e, (i, _))| (i, e as i32 + 1))
                .collect()
        };
        Layout {
            volumes: used(3, &mesh.tet_group),
            surfaces: used(2, &mesh.face_group),
            bbox: crate::geom::Aabb::from_points(&mesh.nodes),
        }
    }
}

struct Out<'a> {
    w: &'a mut dyn Write,
    binary: bool,
}

impl Out<'_> {
    fn size(&mut self, x: u64) -> io::Result<()> {
        if self.binary {
            self.w.write_all(&x.to_le_bytes())
        } else {
            write!(self.w, "{x}")
        }
    }
    fn int(&mut self, x: i32) -> io::Result<()> {
        if self.binary {
            self.w.write_all(&x.to_le_bytes())
        } else {
            write!(self.w, "{x}")
        }
    }
    fn real(&mut self, x: f64) -> io::Result<()> {
        if self.binary {
            self.w.write_all(&x.to_le_bytes())
        } else {
            write!(self.w, "{x:?}")
        }
    }
    fn sep(&mut self) -> io::Result<()> {
        if self.binary {
            Ok(())
        } else {
            self.w.write_all(b" ")
        }
    }
    fn end_line(&mut self) -> io::Result<()> {
        if self.binary {
            Ok(())
        } else {
            self.w.write_all(b"\n")
        }
    }

    fn entity_header(
        &mut self,
        tag: i32,
        bbox: &crate::geom::Aabb,
        physicals: &[i32],
    ) -> io::Result<()> {
        self.int(tag)?;
        for x in [
            bbox.min.x, bbox.min.y, bbox.min.z, bbox.max.x, bbox.max.y, bbox.max.z,
        ] {
            self.sep()?;
            self.real(x)?;
        }
        self.sep()?;
        self.size(physicals.len() as u64)?;
        for &p in physicals {
            self.sep()?;
            self.int(p)?;
        }
        Ok(())
    }

    fn entities(&mut self, mesh: &TetMesh, layout: &Layout) -> io::Result<()> {
        writeln!(self.w, "$Entities")?;
        for (i, n) in [0, 0, layout.surfaces.len(), layout.volumes.len()]
            .iter()
            .enumerate()
        {
            if i > 0 {
                self.sep()?;
            }
            self.size(*n as u64)?;
        }
        self.end_line()?;
        for &(g, e) in &layout.surfaces {
            self.entity_header(e, &layout.bbox, &Layout::surface_physicals(mesh, g))?;
            self.sep()?;
            self.size(0)?; // no bounding curves
            self.end_line()?;
        }
        for &(g, e) in &layout.volumes {
            self.entity_header(e, &layout.bbox, &Layout::volume_physicals(mesh, g))?;
            self.sep()?;
            self.size(layout.surfaces.len() as u64)?;
            for &(_, s) in &layout.surfaces {
                self.sep()?;
                self.int(s)?;
            }
            self.end_line()?;
        }
        if self.binary {
            writeln!(self.w)?;
        }
        writeln!(self.w, "$EndEntities")
    }

    fn nodes(&mut self, mesh: &TetMesh, layout: &Layout) -> io::Result<()> {
        writeln!(self.w, "$Nodes")?;
        let n = mesh.nodes.len() as u64;
        let min = mesh.node_tags.iter().copied().min().unwrap_or(0);
        let max = mesh.node_tags.iter().copied().max().unwrap_or(0);
        for (i, x) in [1, n, min, max].iter().enumerate() {
            if i > 0 {
                self.sep()?;
            }
            self.size(*x)?;
        }
        self.end_line()?;
        let volume = layout.volumes.first().map_or(1, |v| v.1);
        self.int(3)?;
        self.sep()?;
        self.int(volume)?;
        self.sep()?;
        self.int(0)?;
        self.sep()?;
        self.size(n)?;
        self.end_line()?;
        if self.binary {
            for &t in &mesh.node_tags {
                self.size(t)?;
            }
            for p in &mesh.nodes {
                self.real(p.x)?;
                self.real(p.y)?;
                self.real(p.z)?;
            }
        } else {
            // The bulk of the text, formatted in parallel chunks (see `crate::io::text`).
            write_items(self.w, &mesh.node_tags, |t, _, &tag| {
                t.uint(tag as usize).str("\n");
            })?;
            write_items(self.w, &mesh.nodes, |t, _, &p| {
                t.point(p, " ").str("\n");
            })?;
        }
        if self.binary {
            writeln!(self.w)?;
        }
        writeln!(self.w, "$EndNodes")
    }

    fn elements(&mut self, mesh: &TetMesh, layout: &Layout) -> io::Result<()> {
        writeln!(self.w, "$Elements")?;
        let first_face_tag = mesh.tet_tags.iter().copied().max().unwrap_or(0) + 1;
        let total = (mesh.tets.len() + mesh.faces.len()) as u64;
        let min = mesh
            .tet_tags
            .iter()
            .copied()
            .min()
            .unwrap_or(first_face_tag)
            .min(first_face_tag);
        let max = if mesh.faces.is_empty() {
            first_face_tag - 1
        } else {
            first_face_tag + mesh.faces.len() as u64 - 1
        };
        let blocks = (layout.surfaces.len() + layout.volumes.len()) as u64;
        for (i, x) in [blocks, total, min, max].iter().enumerate() {
            if i > 0 {
                self.sep()?;
            }
            self.size(*x)?;
        }
        self.end_line()?;
        let node_tag = |n: u32| mesh.node_tags[n as usize];
        // Faces first (as Gmsh writes lower dimensions first), then tets.
        let mut face_tag = first_face_tag;
        for &(g, e) in &layout.surfaces {
            let members: Vec<usize> = (0..mesh.faces.len())
                .filter(|&f| mesh.face_group[f] as usize == g)
                .collect();
            self.block_header(2, e, MSH_TRIANGLE, members.len())?;
            let tags = |f: usize| mesh.faces[f].map(node_tag);
            let first = face_tag;
            self.element_block(&members, |i, _| first + i as u64, &tags)?;
            face_tag += members.len() as u64;
        }
        for &(g, e) in &layout.volumes {
            let members: Vec<usize> = (0..mesh.tets.len())
                .filter(|&t| mesh.tet_group[t] as usize == g)
                .collect();
            self.block_header(3, e, MSH_TETRA, members.len())?;
            let tags = |t: usize| mesh.tets[t].map(node_tag);
            self.element_block(&members, |_, t| mesh.tet_tags[t], &tags)?;
        }
        if self.binary {
            writeln!(self.w)?;
        }
        writeln!(self.w, "$EndElements")
    }

    /// The lines of one element block: element `members[i]` with the tag `tag(i, members[i])`,
    /// then its node tags.
    fn element_block<const N: usize>(
        &mut self,
        members: &[usize],
        tag: impl Fn(usize, usize) -> u64 + Sync,
        node_tags: &(dyn Fn(usize) -> [u64; N] + Sync),
    ) -> io::Result<()> {
        if self.binary {
            for (i, &m) in members.iter().enumerate() {
                self.size(tag(i, m))?;
                for n in node_tags(m) {
                    self.size(n)?;
                }
            }
            return Ok(());
        }
        write_items(self.w, members, |t, i, &m| {
            t.uint(tag(i, m) as usize);
            for n in node_tags(m) {
                t.str(" ").uint(n as usize);
            }
            t.str("\n");
        })
    }

    fn block_header(&mut self, dim: i32, entity: i32, kind: i32, n: usize) -> io::Result<()> {
        self.int(dim)?;
        self.sep()?;
        self.int(entity)?;
        self.sep()?;
        self.int(kind)?;
        self.sep()?;
        self.size(n as u64)?;
        self.end_line()
    }
}
