//! Fiber directions as plain CSV, per element or per node, keyed by the mesh file's numbers so
//! users can join them with their own model.
//!
//! Per element: `element,x,y,z,fiber_x,fiber_y,fiber_z,potential` (centroid, unit fiber
//! `-grad u / |grad u|` of the tet, potential at the centroid).
//! Per node: `node,x,y,z,fiber_x,fiber_y,fiber_z,potential` (node position, unit fiber from the
//! recovered nodal gradient, nodal potential).
//! Numbers use Rust's shortest round-trip formatting (exact, deterministic).

use std::io::{self, Write};

use glam::DVec3;

use super::fiber_frame::{element_fibers, node_fibers, FiberExportSummary};
use crate::field::Field;

/// Header of the per-element CSV.
pub const ELEMENT_HEADER: &str = "element,x,y,z,fiber_x,fiber_y,fiber_z,potential";
/// Header of the per-node CSV.
pub const NODE_HEADER: &str = "node,x,y,z,fiber_x,fiber_y,fiber_z,potential";

fn row(w: &mut dyn Write, tag: u64, p: DVec3, f: DVec3, u: f64) -> io::Result<()> {
    writeln!(
        w,
        "{tag},{},{},{},{},{},{},{u}",
        p.x, p.y, p.z, f.x, f.y, f.z
    )
}

/// Writes one row per tet (see the module documentation). O(tets).
pub fn write_element_fibers_csv(
    w: &mut dyn Write,
    field: &Field,
) -> io::Result<FiberExportSummary> {
    let mesh = &field.mesh;
    let (fibers, undefined) = element_fibers(field);
    writeln!(w, "{ELEMENT_HEADER}")?;
    for (t, tet) in mesh.tets.iter().enumerate() {
        let c = mesh.corners(t).iter().sum::<DVec3>() / 4.0;
        let u = tet
            .iter()
            .map(|&v| field.potential[v as usize])
            .sum::<f64>()
            / 4.0;
        row(w, mesh.tet_tags[t], c, fibers[t], u)?;
    }
    Ok(FiberExportSummary::of_mesh(mesh, undefined))
}

/// Writes one row per node (see the module documentation). O(nodes).
pub fn write_node_fibers_csv(w: &mut dyn Write, field: &Field) -> io::Result<FiberExportSummary> {
    let mesh = &field.mesh;
    let (fibers, undefined) = node_fibers(field);
    writeln!(w, "{NODE_HEADER}")?;
    for (v, p) in mesh.nodes.iter().enumerate() {
        row(w, mesh.node_tags[v], *p, fibers[v], field.potential[v])?;
    }
    Ok(FiberExportSummary::of_mesh(mesh, undefined))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::vtu::tests::solved_box;

    fn parse(text: &str) -> Vec<Vec<f64>> {
        text.lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    }

    #[test]
    fn element_csv_has_one_row_per_tet_with_unit_fibers_and_tags() {
        let mut f = solved_box();
        f.mesh.tet_tags = (0..f.mesh.tets.len() as u64).map(|i| 9 + 2 * i).collect();
        let mut out = Vec::new();
        write_element_fibers_csv(&mut out, &f).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.starts_with(ELEMENT_HEADER));
        let rows = parse(&text);
        assert_eq!(rows.len(), f.mesh.tets.len());
        for (t, r) in rows.iter().enumerate() {
            assert_eq!(r[0], (9 + 2 * t) as f64);
            let fiber = DVec3::new(r[4], r[5], r[6]);
            assert!((fiber.length() - 1.0).abs() < 1e-12);
            assert!((0.0..=1.0).contains(&r[7]));
        }
    }

    #[test]
    fn node_csv_has_one_row_per_node() {
        let f = solved_box();
        let mut out = Vec::new();
        write_node_fibers_csv(&mut out, &f).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.starts_with(NODE_HEADER));
        let rows = parse(&text);
        assert_eq!(rows.len(), f.mesh.nodes.len());
        for (v, r) in rows.iter().enumerate() {
            assert_eq!(r[0], f.mesh.node_tags[v] as f64);
            assert_eq!(r[7], f.potential[v]);
            assert!((DVec3::new(r[4], r[5], r[6]).length() - 1.0).abs() < 1e-12);
        }
    }
}
