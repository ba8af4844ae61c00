//! `potential.pos`: a Gmsh post-processing view of the potential, the paper's figure 4: over
//! the tets (one `SS` element per tet with its four nodal values) or, much smaller and what the
//! figure shows, over the boundary faces (one `ST` element per face). Opened alone with
//! `gmsh potential.pos`; the coordinates are inline, so it needs no mesh file.

use std::io::{self, Write};
use std::path::Path;

use super::pos::{write_view, PosElement};
use crate::error::Result;
use crate::field::Field;
use crate::io::write_atomic;

/// Writes the view `potential` of `field` (O(tets), deterministic text).
pub fn write_potential_pos(w: &mut dyn Write, field: &Field) -> io::Result<()> {
    let mesh = &field.mesh;
    write_view(
        w,
        "potential",
        mesh.tets
            .iter()
            .enumerate()
            .map(|(t, tet)| PosElement::ScalarTet {
                corners: mesh.corners(t),
                values: tet.map(|v| field.potential[v as usize]),
            }),
    )
}

/// Writes the view `potential` of `field` over its boundary faces (O(faces)).
pub fn write_potential_surface_pos(w: &mut dyn Write, field: &Field) -> io::Result<()> {
    let mesh = &field.mesh;
    let n = mesh.nodes.len();
    write_view(
        w,
        "potential",
        mesh.faces
            .iter()
            .filter(|f| f.iter().all(|&v| (v as usize) < n))
            .map(|f| PosElement::ScalarTriangle {
                corners: f.map(|v| mesh.nodes[v as usize]),
                values: f.map(|v| field.potential[v as usize]),
            }),
    )
}

/// Writes `potential.pos` to `path` atomically: over the tets with `volume`, else over the
/// boundary faces.
pub fn write_potential_pos_file(path: &Path, field: &Field, volume: bool) -> Result<()> {
    if volume {
        write_atomic(path, |w| write_potential_pos(w, field))
    } else {
        write_atomic(path, |w| write_potential_surface_pos(w, field))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::vtu::tests::solved_box;

    #[test]
    fn pos_view_has_one_scalar_tet_per_tet() {
        let f = solved_box();
        let mut out = Vec::new();
        write_potential_pos(&mut out, &f).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.starts_with("View \"potential\" {\n"));
        assert!(text.ends_with("};\n"));
        assert_eq!(text.matches("SS(").count(), f.mesh.tets.len());
        let first = text.lines().nth(1).unwrap();
        let values = first.split('{').nth(1).unwrap().trim_end_matches("};");
        let want: Vec<String> = f.mesh.tets[0]
            .iter()
            .map(|&v| f.potential[v as usize].to_string())
            .collect();
        assert_eq!(values, want.join(","));
    }

    #[test]
    fn surface_view_has_one_scalar_triangle_per_boundary_face() {
        let f = solved_box();
        let mut out = Vec::new();
        write_potential_surface_pos(&mut out, &f).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(text.matches("ST(").count(), f.mesh.faces.len());
        assert_eq!(text.matches("SS(").count(), 0);
        assert!(f.mesh.faces.len() < f.mesh.tets.len());
    }
}
