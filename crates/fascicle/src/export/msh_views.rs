//! Gmsh post-processing data of a field in MSH 4.1 syntax: `$NodeData` views `potential` and
//! `gradient` and an `$ElementData` view `fiber`, keyed by the mesh's node and element tags.
//!
//! These sections follow the mesh sections of a `.msh` file (written by the mesher's MSH
//! writer) so that `gmsh mesh.msh` shows the views over the mesh; they can also be merged from
//! a separate file that only holds them. Numbers use Rust's shortest round-trip formatting, so
//! the text is deterministic and exact.
//!
//! Reference: Gmsh reference manual, section "MSH file format" (version 4.1), `$NodeData` /
//! `$ElementData`: string tags (view name), real tags (time), integer tags (time step, number
//! of components, number of entities), then `tag value...` lines.

use std::io::{self, Write};

use crate::field::Field;

/// Writes one data section (`NodeData` or `ElementData`) with `components` values per entity.
fn write_section(
    w: &mut dyn Write,
    section: &str,
    name: &str,
    components: usize,
    rows: impl ExactSizeIterator<Item = (u64, [f64; 3])>,
) -> io::Result<()> {
    let safe: String = name.chars().filter(|c| *c != '"' && *c != '\n').collect();
    writeln!(w, "${section}")?;
    writeln!(w, "1\n\"{safe}\"")?;
    writeln!(w, "1\n0")?;
    writeln!(w, "3\n0\n{components}\n{}", rows.len())?;
    for (tag, v) in rows {
        write!(w, "{tag}")?;
        for x in &v[..components] {
            write!(w, " {x}")?;
        }
        writeln!(w)?;
    }
    writeln!(w, "$End{section}")
}

/// Writes the `potential` and `gradient` node views and the `fiber` element view of `field`,
/// keyed by `field.mesh.node_tags` and `field.mesh.tet_tags`. O(nodes + tets).
pub fn write_msh_views(w: &mut dyn Write, field: &Field) -> io::Result<()> {
    let mesh = &field.mesh;
    write_section(
        w,
        "NodeData",
        "potential",
        1,
        mesh.node_tags
            .iter()
            .zip(&field.potential)
            .map(|(&t, &u)| (t, [u, 0.0, 0.0])),
    )?;
    write_section(
        w,
        "NodeData",
        "gradient",
        3,
        mesh.node_tags
            .iter()
            .zip(&field.gradient)
            .map(|(&t, g)| (t, g.to_array())),
    )?;
    let fibers = field.cell_fibers();
    write_section(
        w,
        "ElementData",
        "fiber",
        3,
        mesh.tet_tags
            .iter()
            .zip(&fibers)
            .map(|(&t, f)| (t, f.to_array())),
    )
}

/// Writes `field` as one ASCII MSH 4.1 file: the mesh (physical groups Body, Origin,
/// Insertion, Surface) followed by its views, so `gmsh FILE` shows the potential over the mesh.
/// (ASCII because the views are text; a binary file would need binary views.)
pub fn write_field_msh_file(path: &std::path::Path, field: &Field) -> crate::Result<()> {
    crate::io::write_atomic(path, |w| {
        crate::volume::msh::write_msh(w, &field.mesh, false)?;
        write_msh_views(w, field)
    })
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;
    use crate::field::vtu::tests::solved_box;

    #[test]
    fn views_have_one_line_per_node_and_element_with_their_tags() {
        let mut f = solved_box();
        f.mesh.tet_tags = (0..f.mesh.tets.len() as u64).map(|i| 1000 + i).collect();
        let mut out = Vec::new();
        write_msh_views(&mut out, &f).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let (nn, nt) = (f.mesh.nodes.len(), f.mesh.tets.len());
        assert_eq!(lines.len(), 3 * 10 + 2 * nn + nt);
        assert_eq!(
            &lines[..9],
            &[
                "$NodeData",
                "1",
                "\"potential\"",
                "1",
                "0",
                "3",
                "0",
                "1",
                &nn.to_string()
            ]
        );
        assert_eq!(lines[9], format!("1 {}", f.potential[0]));
        let fiber_start = lines.iter().position(|l| *l == "\"fiber\"").unwrap() - 2;
        assert_eq!(lines[fiber_start], "$ElementData");
        assert_eq!(lines[fiber_start + 7], "3");
        let first: Vec<f64> = lines[fiber_start + 9]
            .split(' ')
            .skip(1)
            .map(|x| x.parse().unwrap())
            .collect();
        assert!(lines[fiber_start + 9].starts_with("1000 "));
        assert_eq!(DVec3::from_slice(&first), f.cell_fiber(0, 1.0));
        assert_eq!(*lines.last().unwrap(), "$EndElementData");
    }
}
