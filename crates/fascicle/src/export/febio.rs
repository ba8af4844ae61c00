//! FEBio model fragment (`.feb`) with the mesh and per-element fiber directions.
//!
//! Written as `febio_spec version="3.0"`, which FEBio 3 reads natively and FEBio 4 imports
//! (FEBio 4 reads the 2.5, 3.0 and 4.0 specs):
//! - `<Mesh>`: `<Nodes name="Muscle">` with `<node id="TAG">x,y,z</node>` and
//!   `<Elements type="tet4" name="Muscle">` with `<elem id="TAG">n1,n2,n3,n4</elem>`, the node
//!   and element numbers of the mesh file;
//! - `<MeshData>`: `<ElementData var="mat_axis" elem_set="Muscle">` with, per element,
//!   `<elem lid="k"><a>fiber</a><d>second axis</d></elem>` (`lid` is the 1-based position in
//!   the element set, i.e. the element order).
//!
//! Why `mat_axis` and not a `fiber` vector: FEBio builds the local frame `e1 = a`,
//! `e3 = a x d`, `e2 = e3 x e1`, and every fiber-reinforced material (transversely isotropic
//! Mooney–Rivlin, Holzapfel–Gasser–Ogden, the fiber exponential-power families, ...) takes its
//! fiber along local `e1` by default, so the one `mat_axis` block works for all of them in both
//! FEBio 3 and 4, whereas per-element `fiber` data is material- and version-specific. The user
//! adds `<Material>`, `<MeshDomains>` (`<SolidDomain name="Muscle" mat="...">`), loads and
//! boundary conditions.

use std::io::{self, Write};

use super::fiber_frame::{element_fibers, orthonormal_to, FiberExportSummary};
use crate::field::Field;

fn vector(v: glam::DVec3) -> String {
    format!("{},{},{}", v.x, v.y, v.z)
}

/// Writes the FEBio fragment of `field` to `w` (deterministic text; O(nodes + tets)).
pub fn write_febio(w: &mut dyn Write, field: &Field) -> io::Result<FiberExportSummary> {
    let mesh = &field.mesh;
    let (fibers, undefined) = element_fibers(field);
    writeln!(w, "<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>")?;
    writeln!(
        w,
        "<!-- fascicle {}: mesh and fiber directions (mat_axis: a = fiber); add Material, \
         MeshDomains, loads -->",
        crate::VERSION
    )?;
    writeln!(w, "<febio_spec version=\"3.0\">")?;
    writeln!(w, "\t<Mesh>")?;
    writeln!(w, "\t\t<Nodes name=\"Muscle\">")?;
    for (tag, p) in mesh.node_tags.iter().zip(&mesh.nodes) {
        writeln!(w, "\t\t\t<node id=\"{tag}\">{}</node>", vector(*p))?;
    }
    writeln!(w, "\t\t</Nodes>")?;
    writeln!(w, "\t\t<Elements type=\"tet4\" name=\"Muscle\">")?;
    for (tag, t) in mesh.tet_tags.iter().zip(&mesh.tets) {
        let [a, b, c, d] = t.map(|v| mesh.node_tags[v as usize]);
        writeln!(w, "\t\t\t<elem id=\"{tag}\">{a},{b},{c},{d}</elem>")?;
    }
    writeln!(w, "\t\t</Elements>")?;
    writeln!(w, "\t</Mesh>")?;
    writeln!(w, "\t<MeshData>")?;
    writeln!(w, "\t\t<ElementData var=\"mat_axis\" elem_set=\"Muscle\">")?;
    for (k, f) in fibers.iter().enumerate() {
        writeln!(
            w,
            "\t\t\t<elem lid=\"{}\"><a>{}</a><d>{}</d></elem>",
            k + 1,
            vector(*f),
            vector(orthonormal_to(*f))
        )?;
    }
    writeln!(w, "\t\t</ElementData>")?;
    writeln!(w, "\t</MeshData>")?;
    writeln!(w, "</febio_spec>")?;
    Ok(FiberExportSummary {
        nodes: mesh.nodes.len(),
        elements: mesh.tets.len(),
        undefined_fibers: undefined,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::vtu::tests::solved_box;
    use glam::DVec3;

    fn numbers(s: &str) -> Vec<f64> {
        s.split(',').map(|x| x.parse().unwrap()).collect()
    }

    #[test]
    fn febio_fragment_lists_nodes_elements_and_unit_orthogonal_axes() {
        let mut f = solved_box();
        f.mesh.node_tags = (0..f.mesh.nodes.len() as u64).map(|i| 10 + i).collect();
        f.mesh.tet_tags = (0..f.mesh.tets.len() as u64).map(|i| 500 + i).collect();
        let mut out = Vec::new();
        let s = write_febio(&mut out, &f).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(s.nodes, f.mesh.nodes.len());
        assert_eq!(s.elements, f.mesh.tets.len());
        assert_eq!(s.undefined_fibers, 0);
        assert_eq!(text.matches("<node id=").count(), f.mesh.nodes.len());
        assert_eq!(text.matches("<elem id=").count(), f.mesh.tets.len());
        assert_eq!(text.matches("<elem lid=").count(), f.mesh.tets.len());
        assert!(text.contains("<node id=\"10\">0,0,0</node>"));
        let t0 = f.mesh.tets[0].map(|v| 10 + v as u64);
        assert!(text.contains(&format!(
            "<elem id=\"500\">{},{},{},{}</elem>",
            t0[0], t0[1], t0[2], t0[3]
        )));
        for (k, line) in text
            .lines()
            .filter(|l| l.contains("<elem lid="))
            .enumerate()
        {
            let a = DVec3::from_slice(&numbers(
                line.split("<a>")
                    .nth(1)
                    .unwrap()
                    .split("</a>")
                    .next()
                    .unwrap(),
            ));
            let d = DVec3::from_slice(&numbers(
                line.split("<d>")
                    .nth(1)
                    .unwrap()
                    .split("</d>")
                    .next()
                    .unwrap(),
            ));
            assert!((a.length() - 1.0).abs() < 1e-12 && (d.length() - 1.0).abs() < 1e-12);
            assert!(a.dot(d).abs() < 1e-12);
            assert_eq!(a, f.cell_fiber(k, 1.0));
        }
        // Well-formed XML: every event parses and the tags balance.
        let mut reader = quick_xml::Reader::from_str(&text);
        let mut depth = 0i32;
        loop {
            match reader.read_event().unwrap() {
                quick_xml::events::Event::Start(_) => depth += 1,
                quick_xml::events::Event::End(_) => depth -= 1,
                quick_xml::events::Event::Eof => break,
                _ => {}
            }
        }
        assert_eq!(depth, 0);
    }
}
