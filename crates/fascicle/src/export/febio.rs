//! FEBio model fragment (`.feb`) with the mesh and per-element fiber directions.
//!
//! Written as `febio_spec version="3.0"`, which FEBio 3 reads natively and FEBio 4 imports
//! (FEBio 4 reads the 2.5, 3.0 and 4.0 specs):
//! - `<Mesh>`: `<Nodes name="Muscle">` with `<node id="TAG">x,y,z</node>` and
//!   `<Elements type="tet4" name="Muscle">` with `<elem id="TAG">n1,n2,n3,n4</elem>`, the node
//!   and element numbers of the mesh file; on a mesh classified into belly and tendon, two
//!   element blocks (domains), `Muscle` (the belly) and `Tendon`;
//! - `<MeshData>`: `<ElementData var="mat_axis" elem_set="Muscle">` (and one for `Tendon`) with, per element,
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

use super::fiber_frame::{element_fibers, element_parts, orthonormal_to, FiberExportSummary};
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
    let parts = element_parts(mesh);
    for (name, tets) in &parts {
        writeln!(w, "\t\t<Elements type=\"tet4\" name=\"{name}\">")?;
        for &t in tets {
            let [a, b, c, d] = mesh.tets[t].map(|v| mesh.node_tags[v as usize]);
            writeln!(
                w,
                "\t\t\t<elem id=\"{}\">{a},{b},{c},{d}</elem>",
                mesh.tet_tags[t]
            )?;
        }
        writeln!(w, "\t\t</Elements>")?;
    }
    writeln!(w, "\t</Mesh>")?;
    writeln!(w, "\t<MeshData>")?;
    for (name, tets) in &parts {
        writeln!(w, "\t\t<ElementData var=\"mat_axis\" elem_set=\"{name}\">")?;
        for (k, &t) in tets.iter().enumerate() {
            writeln!(
                w,
                "\t\t\t<elem lid=\"{}\"><a>{}</a><d>{}</d></elem>",
                k + 1,
                vector(fibers[t]),
                vector(orthonormal_to(fibers[t]))
            )?;
        }
        writeln!(w, "\t\t</ElementData>")?;
    }
    writeln!(w, "\t</MeshData>")?;
    writeln!(w, "</febio_spec>")?;
    Ok(FiberExportSummary::of_mesh(mesh, undefined))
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

    #[test]
    fn a_classified_mesh_gives_two_domains_with_their_own_axes() {
        let mut f = solved_box();
        let tendon: Vec<bool> = (0..f.mesh.tets.len()).map(|t| t % 4 == 1).collect();
        f.mesh.set_tendon(&tendon);
        let mut out = Vec::new();
        write_febio(&mut out, &f).unwrap();
        let text = String::from_utf8(out).unwrap();
        let block = |open: &str| -> usize {
            let start = text.find(open).unwrap();
            let end = start + text[start..].find("</Element").unwrap();
            text[start..end].matches("<elem ").count()
        };
        let n = tendon.iter().filter(|&&t| t).count();
        assert_eq!(block("<Elements type=\"tet4\" name=\"Tendon\">"), n);
        assert_eq!(
            block("<Elements type=\"tet4\" name=\"Muscle\">"),
            f.mesh.tets.len() - n
        );
        assert_eq!(block("elem_set=\"Tendon\">"), n);
        let tendon_axes = text.split("elem_set=\"Tendon\">").nth(1).unwrap();
        let first = tendon_axes.lines().nth(1).unwrap();
        assert!(first.contains("<elem lid=\"1\">"), "{first}");
        let a = numbers(
            first
                .split("<a>")
                .nth(1)
                .unwrap()
                .split("</a>")
                .next()
                .unwrap(),
        );
        assert_eq!(DVec3::from_slice(&a), f.cell_fiber(1, 1.0));
    }
}
