//! Abaqus input file (`.inp`) with the mesh and a per-element material orientation along the
//! fibers.
//!
//! Contents: `*NODE` (the mesh file's node numbers), `*ELEMENT, TYPE=C3D4, ELSET=MUSCLE`
//! (its element numbers; on a mesh classified into belly and tendon, the belly's, then
//! `ELSET=TENDON` with the tendon's, and `*ELSET, ELSET=BODY` holding both sets), a `*DISTRIBUTION TABLE` of type `COORD3D, COORD3D`, a
//! `*DISTRIBUTION, LOCATION=ELEMENT` giving for every element the points `a` (the unit fiber)
//! and `b` (a unit vector orthogonal to it, chosen deterministically), and
//! `*ORIENTATION, SYSTEM=RECTANGULAR` using that distribution, so local axis 1 is the fiber.
//! With `SYSTEM=RECTANGULAR` the local 1-axis runs from the origin through `a` and `b` lies in
//! the local 1–2 plane (Abaqus Keywords Reference, *ORIENTATION and *DISTRIBUTION). The user
//! refers to `FIBER_ORIENTATION` from a `*SOLID SECTION, ELSET=MUSCLE, ORIENTATION=...`.

use std::io::{self, Write};

use super::fiber_frame::{element_fibers, element_parts, orthonormal_to, FiberExportSummary};
use crate::field::Field;

/// Writes the Abaqus input of `field` to `w` (deterministic text; O(nodes + tets)).
pub fn write_abaqus(w: &mut dyn Write, field: &Field) -> io::Result<FiberExportSummary> {
    let mesh = &field.mesh;
    let (fibers, undefined) = element_fibers(field);
    writeln!(w, "*HEADING")?;
    writeln!(
        w,
        "fascicle {}: muscle mesh with fiber orientations (local axis 1 = fiber)",
        crate::VERSION
    )?;
    writeln!(w, "*NODE, NSET=MUSCLE_NODES")?;
    for (tag, p) in mesh.node_tags.iter().zip(&mesh.nodes) {
        writeln!(w, "{tag}, {}, {}, {}", p.x, p.y, p.z)?;
    }
    let parts = element_parts(mesh);
    for (name, tets) in &parts {
        writeln!(w, "*ELEMENT, TYPE=C3D4, ELSET={}", name.to_uppercase())?;
        for &t in tets {
            let [a, b, c, d] = mesh.tets[t].map(|v| mesh.node_tags[v as usize]);
            writeln!(w, "{}, {a}, {b}, {c}, {d}", mesh.tet_tags[t])?;
        }
    }
    if parts.len() > 1 {
        writeln!(w, "*ELSET, ELSET=BODY")?;
        let names: Vec<String> = parts.iter().map(|(n, _)| n.to_uppercase()).collect();
        writeln!(w, "{}", names.join(", "))?;
    }
    writeln!(w, "*DISTRIBUTION TABLE, NAME=FIBER_AXES_TABLE")?;
    writeln!(w, "COORD3D, COORD3D")?;
    writeln!(
        w,
        "*DISTRIBUTION, NAME=FIBER_AXES, LOCATION=ELEMENT, TABLE=FIBER_AXES_TABLE"
    )?;
    writeln!(w, ", 1., 0., 0., 0., 1., 0.")?;
    for (tag, f) in mesh.tet_tags.iter().zip(&fibers) {
        let b = orthonormal_to(*f);
        writeln!(
            w,
            "{tag}, {}, {}, {}, {}, {}, {}",
            f.x, f.y, f.z, b.x, b.y, b.z
        )?;
    }
    writeln!(
        w,
        "*ORIENTATION, NAME=FIBER_ORIENTATION, DEFINITION=COORDINATES, SYSTEM=RECTANGULAR"
    )?;
    writeln!(w, "FIBER_AXES")?;
    writeln!(w, "1, 0.")?;
    Ok(FiberExportSummary::of_mesh(mesh, undefined))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::vtu::tests::solved_box;
    use glam::DVec3;

    fn section<'a>(lines: &'a [&'a str], keyword: &str) -> Vec<&'a str> {
        let start = lines.iter().position(|l| l.starts_with(keyword)).unwrap() + 1;
        lines[start..]
            .iter()
            .take_while(|l| !l.starts_with('*'))
            .copied()
            .collect()
    }

    #[test]
    fn abaqus_input_has_nodes_elements_and_one_orthonormal_frame_per_element() {
        let mut f = solved_box();
        f.mesh.tet_tags = (0..f.mesh.tets.len() as u64).map(|i| 77 + i).collect();
        let mut out = Vec::new();
        let s = write_abaqus(&mut out, &f).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(section(&lines, "*NODE").len(), f.mesh.nodes.len());
        let elements = section(&lines, "*ELEMENT, TYPE=C3D4");
        assert_eq!(elements.len(), f.mesh.tets.len());
        assert!(elements[0].starts_with("77, "));
        let dist = section(&lines, "*DISTRIBUTION, NAME=FIBER_AXES");
        assert_eq!(
            dist.len(),
            f.mesh.tets.len() + 1,
            "default line plus one per element"
        );
        assert!(dist[0].starts_with(", "));
        for (k, row) in dist[1..].iter().enumerate() {
            let v: Vec<f64> = row
                .split(", ")
                .skip(1)
                .map(|x| x.parse().unwrap())
                .collect();
            assert!(row.starts_with(&format!("{}, ", 77 + k)));
            let (a, b) = (DVec3::from_slice(&v[..3]), DVec3::from_slice(&v[3..]));
            assert!((a.length() - 1.0).abs() < 1e-12 && (b.length() - 1.0).abs() < 1e-12);
            assert!(a.dot(b).abs() < 1e-12);
        }
        assert_eq!(section(&lines, "*ORIENTATION"), vec!["FIBER_AXES", "1, 0."]);
        assert_eq!(s.elements, f.mesh.tets.len());
        assert!(!text.contains("TENDON") && !text.contains("ELSET=BODY"));
    }

    #[test]
    fn a_classified_mesh_gives_muscle_and_tendon_element_sets_in_body() {
        let mut f = solved_box();
        let tendon: Vec<bool> = (0..f.mesh.tets.len()).map(|t| t % 3 == 0).collect();
        f.mesh.set_tendon(&tendon);
        let mut out = Vec::new();
        write_abaqus(&mut out, &f).unwrap();
        let text = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let n = tendon.iter().filter(|&&t| t).count();
        let tags = |rows: Vec<&str>| -> Vec<u64> {
            rows.iter()
                .map(|r| r.split(',').next().unwrap().parse().unwrap())
                .collect()
        };
        let muscle = tags(section(&lines, "*ELEMENT, TYPE=C3D4, ELSET=MUSCLE"));
        let tendon_tags = tags(section(&lines, "*ELEMENT, TYPE=C3D4, ELSET=TENDON"));
        assert_eq!(
            (muscle.len(), tendon_tags.len()),
            (f.mesh.tets.len() - n, n)
        );
        assert!(tendon_tags.iter().all(|&t| (t - 1) % 3 == 0));
        assert_eq!(
            section(&lines, "*ELSET, ELSET=BODY"),
            vec!["MUSCLE, TENDON"]
        );
        let dist = section(&lines, "*DISTRIBUTION, NAME=FIBER_AXES");
        assert_eq!(dist.len(), f.mesh.tets.len() + 1);
    }
}
