//! A complete FEBio model (`.feb`, `febio_spec version="4.0"`) of a solved muscle: the same
//! job as the CalculiX model ([`super::fe_model`]), written to FEBio 4's documented sections.
//!
//! Sections, in order: `Module` (solid), `Globals`, `Material` (the belly as
//! `orthotropic elastic` with the transversely isotropic constants, or FEBio's `muscle
//! material` (Blemker et al. 2005) with [`FebioMaterial::Muscle`]; the tendon as `orthotropic
//! elastic`), `Mesh` (`Nodes`, one `Elements` block per element set, tet4 or tet10 in the
//! corner-then-edge order of [`FeModel::element_nodes`], `NodeSet`s as comma-separated lists),
//! `MeshDomains` (one `SolidDomain` per element set), `MeshData` (per-element `mat_axis`, `a`
//! the fibre and `d` across it: FEBio builds `e1 = a`, `e3 = a × d`, `e2 = e3 × e1`, and both
//! materials take the fibre along `e1`), `Boundary` (the origin's hold), `LoadData` (a linear
//! ramp), `Step` (one static step, its `Control` and the insertion's pull) and `Output` (the
//! plot file and a log of the insertion's reaction forces).
//!
//! The boundary conditions: where the line of action runs along a coordinate axis, the
//! origin's hold and the insertion's pull are prescribed displacements of that degree of
//! freedom (prescribed, not zero, so that FEBio logs their reactions), and the pins hold the
//! axes across it; along any other line FEBio has no boundary condition in a rotated frame, so
//! each node's displacement along the line is a `linear constraint` (its largest component
//! depends on the other two, with the pull as the offset), the pins hold the remaining degrees
//! of freedom, and the reaction forces are in the plot file only (`reaction forces`).
//!
//! FEBio's orthotropic elastic is a St Venant-Kirchhoff material: linear in the Green-Lagrange
//! strain, so at the small strains of the default step it is the linear material of the
//! CalculiX model. Its `v31` is `ν31 = ν13 E3 / E1`.

use std::io::{self, Write};

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::fe_model::{Elements, FeModel, Hold, ModelOptions, TransverselyIsotropic};
use super::fiber_frame::{orthonormal_to, FiberExportSummary};

/// The belly's material in an FEBio model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FebioMaterial {
    /// `orthotropic elastic` with the model's transversely isotropic constants.
    #[default]
    Linear,
    /// FEBio's `muscle material` (Blemker, Pinsky & Delp 2005), passive, with the FEBio
    /// manual's example constants in MPa; the constants of `--muscle-material` do not apply.
    Muscle,
}

crate::named_choices!(FebioMaterial, "FEBio material", [
    Linear => "linear": "orthotropic elastic with the transversely isotropic constants",
    Muscle => "muscle": "FEBio's muscle material (Blemker 2005), passive",
]);

fn vector(v: DVec3) -> String {
    format!("{},{},{}", v.x, v.y, v.z)
}

/// Writes the FEBio 4 model of `model` to `w` (deterministic text; O(nodes + tets)).
pub fn write_febio_model(
    w: &mut dyn Write,
    model: &FeModel,
    options: &ModelOptions,
    material: FebioMaterial,
) -> io::Result<FiberExportSummary> {
    writeln!(w, "<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>")?;
    writeln!(
        w,
        "<!-- fascicle {}: a muscle stretched along its line of action; mm, N, MPa -->",
        crate::VERSION
    )?;
    writeln!(w, "<febio_spec version=\"4.0\">")?;
    writeln!(w, "\t<Module type=\"solid\"/>")?;
    writeln!(
        w,
        "\t<Globals>\n\t\t<Constants>\n\t\t\t<T>0</T>\n\t\t\t<R>0</R>\n\t\t\t<Fc>0</Fc>\n\t\t</Constants>\n\t</Globals>"
    )?;
    write_materials(w, model, options, material)?;
    write_mesh(w, model)?;
    writeln!(w, "\t<MeshDomains>")?;
    for (name, _) in &model.parts {
        writeln!(w, "\t\t<SolidDomain name=\"{name}\" mat=\"{name}\"/>")?;
    }
    writeln!(w, "\t</MeshDomains>")?;
    write_axes(w, model)?;
    let bcs = Conditions::of(model, options);
    writeln!(w, "\t<Boundary>")?;
    for bc in &bcs.hold {
        bc.write(w)?;
    }
    writeln!(w, "\t</Boundary>")?;
    writeln!(w, "\t<LoadData>")?;
    writeln!(
        w,
        "\t\t<load_controller id=\"1\" name=\"ramp\" type=\"loadcurve\">\n\t\t\t<interpolate>LINEAR</interpolate>\n\t\t\t<extend>CONSTANT</extend>\n\t\t\t<points>\n\t\t\t\t<pt>0,0</pt>\n\t\t\t\t<pt>1,1</pt>\n\t\t\t</points>\n\t\t</load_controller>"
    )?;
    writeln!(w, "\t</LoadData>")?;
    writeln!(w, "\t<Step>")?;
    writeln!(w, "\t\t<step id=\"1\" name=\"stretch\">")?;
    write_control(w)?;
    writeln!(w, "\t\t\t<Boundary>")?;
    for bc in &bcs.pull {
        bc.write(w)?;
    }
    writeln!(w, "\t\t\t</Boundary>")?;
    writeln!(w, "\t\t</step>")?;
    writeln!(w, "\t</Step>")?;
    writeln!(w, "\t<Output>")?;
    writeln!(w, "\t\t<plotfile type=\"febio\">")?;
    for var in [
        "displacement",
        "stress",
        "Lagrange strain",
        "reaction forces",
    ] {
        writeln!(w, "\t\t\t<var type=\"{var}\"/>")?;
    }
    writeln!(w, "\t\t</plotfile>")?;
    writeln!(w, "\t\t<logfile>")?;
    writeln!(
        w,
        "\t\t\t<node_data data=\"Rx;Ry;Rz\" node_set=\"INSERTION\" name=\"insertion reactions\" delim=\",\"/>"
    )?;
    writeln!(w, "\t\t</logfile>")?;
    writeln!(w, "\t</Output>")?;
    writeln!(w, "</febio_spec>")?;
    Ok(FiberExportSummary {
        nodes: model.node_count(),
        elements: model.field.mesh.tets.len(),
        undefined_fibers: model.undefined_fibers,
    })
}

fn write_orthotropic(
    w: &mut dyn Write,
    id: usize,
    name: &str,
    m: &TransverselyIsotropic,
) -> io::Result<()> {
    writeln!(
        w,
        "\t\t<material id=\"{id}\" name=\"{name}\" type=\"orthotropic elastic\">"
    )?;
    let g12 = m.g_fibre();
    for (key, value) in [
        ("density", 1e-9),
        ("E1", m.e_fibre),
        ("E2", m.e_across),
        ("E3", m.e_across),
        ("v12", m.nu_fibre_across),
        ("v23", m.nu_across),
        ("v31", m.nu_across_fibre()),
        ("G12", g12),
        ("G23", m.g_across()),
        ("G31", g12),
    ] {
        writeln!(w, "\t\t\t<{key}>{value}</{key}>")?;
    }
    writeln!(w, "\t\t</material>")
}

fn write_materials(
    w: &mut dyn Write,
    model: &FeModel,
    options: &ModelOptions,
    material: FebioMaterial,
) -> io::Result<()> {
    writeln!(w, "\t<Material>")?;
    for (k, (name, _)) in model.parts.iter().enumerate() {
        let tendon = *name == crate::volume::tetmesh::TENDON_GROUP;
        if tendon {
            write_orthotropic(w, k + 1, name, &options.tendon)?;
        } else if material == FebioMaterial::Muscle {
            writeln!(
                w,
                "\t\t<material id=\"{}\" name=\"{name}\" type=\"muscle material\">",
                k + 1
            )?;
            // The FEBio manual's example constants (Pa there, MPa here), passive.
            for (key, value) in [
                ("density", "1e-9"),
                ("g1", "5e-4"),
                ("g2", "5e-4"),
                ("p1", "5e-8"),
                ("p2", "6.6"),
                ("smax", "0.3"),
                ("Lofl", "1.07"),
                ("lam_max", "1.4"),
                ("activation", "0"),
                ("k", "1"),
            ] {
                writeln!(w, "\t\t\t<{key}>{value}</{key}>")?;
            }
            writeln!(w, "\t\t\t<fiber type=\"vector\">1,0,0</fiber>")?;
            writeln!(w, "\t\t</material>")?;
        } else {
            write_orthotropic(w, k + 1, name, &options.muscle)?;
        }
    }
    writeln!(w, "\t</Material>")
}

fn write_list(w: &mut dyn Write, items: &[u64]) -> io::Result<()> {
    for (k, chunk) in items.chunks(16).enumerate() {
        let line: Vec<String> = chunk.iter().map(u64::to_string).collect();
        if k > 0 {
            write!(w, ",")?;
        }
        write!(w, "\n\t\t\t{}", line.join(","))?;
    }
    Ok(())
}

fn write_mesh(w: &mut dyn Write, model: &FeModel) -> io::Result<()> {
    let mesh = &model.field.mesh;
    writeln!(w, "\t<Mesh>")?;
    writeln!(w, "\t\t<Nodes name=\"AllNodes\">")?;
    for (tag, p) in model.nodes() {
        writeln!(w, "\t\t\t<node id=\"{tag}\">{}</node>", vector(p))?;
    }
    writeln!(w, "\t\t</Nodes>")?;
    let kind = match model.elements {
        Elements::Tet4 => "tet4",
        Elements::Tet10 => "tet10",
    };
    for (name, tets) in &model.parts {
        writeln!(w, "\t\t<Elements type=\"{kind}\" name=\"{name}\">")?;
        for &t in tets {
            let nodes: Vec<String> = model.element_nodes(t).iter().map(u64::to_string).collect();
            writeln!(
                w,
                "\t\t\t<elem id=\"{}\">{}</elem>",
                mesh.tet_tags[t],
                nodes.join(",")
            )?;
        }
        writeln!(w, "\t\t</Elements>")?;
    }
    for (name, nodes) in model.node_sets.iter().filter(|(_, n)| !n.is_empty()) {
        write!(w, "\t\t<NodeSet name=\"{name}\">")?;
        write_list(w, nodes)?;
        writeln!(w, "\n\t\t</NodeSet>")?;
    }
    writeln!(w, "\t</Mesh>")
}

fn write_axes(w: &mut dyn Write, model: &FeModel) -> io::Result<()> {
    writeln!(w, "\t<MeshData>")?;
    for (name, tets) in &model.parts {
        writeln!(w, "\t\t<ElementData type=\"mat_axis\" elem_set=\"{name}\">")?;
        for (k, &t) in tets.iter().enumerate() {
            let f = model.fibers[t];
            writeln!(
                w,
                "\t\t\t<e lid=\"{}\"><a>{}</a><d>{}</d></e>",
                k + 1,
                vector(f),
                vector(orthonormal_to(f))
            )?;
        }
        writeln!(w, "\t\t</ElementData>")?;
    }
    writeln!(w, "\t</MeshData>")
}

fn write_control(w: &mut dyn Write) -> io::Result<()> {
    writeln!(
        w,
        "\t\t\t<Control>
\t\t\t\t<analysis>STATIC</analysis>
\t\t\t\t<time_steps>10</time_steps>
\t\t\t\t<step_size>0.1</step_size>
\t\t\t\t<plot_level>PLOT_MAJOR_ITRS</plot_level>
\t\t\t\t<output_level>OUTPUT_MAJOR_ITRS</output_level>
\t\t\t\t<solver type=\"solid\">
\t\t\t\t\t<max_refs>15</max_refs>
\t\t\t\t\t<dtol>0.001</dtol>
\t\t\t\t\t<etol>0.01</etol>
\t\t\t\t\t<rtol>0</rtol>
\t\t\t\t\t<lstol>0.9</lstol>
\t\t\t\t\t<qn_method type=\"BFGS\">
\t\t\t\t\t\t<max_ups>10</max_ups>
\t\t\t\t\t</qn_method>
\t\t\t\t</solver>
\t\t\t\t<time_stepper type=\"default\">
\t\t\t\t\t<dtmin>0.01</dtmin>
\t\t\t\t\t<dtmax>0.1</dtmax>
\t\t\t\t\t<max_retries>5</max_retries>
\t\t\t\t\t<opt_iter>10</opt_iter>
\t\t\t\t</time_stepper>
\t\t\t</Control>"
    )
}

/// One boundary condition of the model.
#[derive(Debug, Clone, PartialEq)]
enum Bc {
    /// A prescribed displacement of `dof` (x, y or z) on a node set, ramped by load curve 1.
    Prescribed {
        name: String,
        set: String,
        dof: usize,
        value: f64,
    },
    /// `u[dof] of node = offset + Σ value · u[child dof] of the same node`.
    Linear {
        node: u64,
        dof: usize,
        offset: f64,
        children: Vec<(usize, f64)>,
    },
}

const DOFS: [&str; 3] = ["x", "y", "z"];

impl Bc {
    fn write(&self, w: &mut dyn Write) -> io::Result<()> {
        match self {
            Bc::Prescribed {
                name,
                set,
                dof,
                value,
            } => writeln!(
                w,
                "\t\t<bc name=\"{name}\" type=\"prescribed displacement\" node_set=\"{set}\">\n\t\t\t<dof>{}</dof>\n\t\t\t<value lc=\"1\">{value}</value>\n\t\t\t<relative>0</relative>\n\t\t</bc>",
                DOFS[*dof]
            ),
            Bc::Linear {
                node,
                dof,
                offset,
                children,
            } => {
                writeln!(w, "\t\t<bc type=\"linear constraint\">")?;
                writeln!(
                    w,
                    "\t\t\t<node>{node}</node>\n\t\t\t<dof>{}</dof>\n\t\t\t<offset>{offset}</offset>",
                    DOFS[*dof]
                )?;
                for (child, value) in children {
                    writeln!(
                        w,
                        "\t\t\t<child_dof>\n\t\t\t\t<node>{node}</node>\n\t\t\t\t<dof>{}</dof>\n\t\t\t\t<value>{value}</value>\n\t\t\t</child_dof>",
                        DOFS[*child]
                    )?;
                }
                writeln!(w, "\t\t</bc>")
            }
        }
    }
}

/// The model's boundary conditions: the origin's hold (model-wide) and the insertion's pull
/// (the step's).
struct Conditions {
    hold: Vec<Bc>,
    pull: Vec<Bc>,
}

/// The coordinate axis `v` runs along, if it does (within 1e-9).
fn axis_of(v: DVec3) -> Option<usize> {
    (0..3).find(|&k| v[k].abs() > 1.0 - 1e-9)
}

/// The index of the largest `|v[k]|` among `allowed` (lowest index on ties).
fn largest(v: DVec3, allowed: impl Iterator<Item = usize>) -> usize {
    allowed
        .fold(None, |best: Option<usize>, k| match best {
            Some(b) if v[b].abs() >= v[k].abs() => Some(b),
            _ => Some(k),
        })
        .unwrap_or(0)
}

impl Conditions {
    fn of(model: &FeModel, options: &ModelOptions) -> Self {
        let line = &model.line;
        let l = line.axis;
        let delta = model.displacement(options.strain);
        let hold = line.hold(options.hold);
        let prescribed = |name: &str, set: &str, dof: usize, value: f64| Bc::Prescribed {
            name: name.into(),
            set: set.into(),
            dof,
            value,
        };
        let mut out = Conditions {
            hold: Vec::new(),
            pull: Vec::new(),
        };
        if hold == Hold::Fixed {
            for (dof, name) in DOFS.iter().enumerate() {
                let name = format!("hold origin {name}");
                out.hold.push(prescribed(&name, "ORIGIN", dof, 0.0));
            }
        }
        let turn_axis = l.cross(line.across);
        if let Some(k) = axis_of(l) {
            if hold == Hold::Line {
                out.hold.push(prescribed("hold origin", "ORIGIN", k, 0.0));
                for dof in (0..3).filter(|&d| d != k) {
                    let name = format!("pin centre {}", DOFS[dof]);
                    out.hold.push(prescribed(&name, "PIN_CENTRE", dof, 0.0));
                }
                let m = largest(turn_axis, (0..3).filter(|&d| d != k));
                out.hold.push(prescribed("pin turn", "PIN_TURN", m, 0.0));
            }
            out.pull
                .push(prescribed("pull insertion", "INSERTION", k, delta * l[k]));
            return out;
        }
        // Along any other line: each node's displacement along it by a linear constraint.
        let k = largest(l, 0..3);
        let along = |node: u64, offset: f64| Bc::Linear {
            node,
            dof: k,
            offset: offset / l[k],
            children: (0..3)
                .filter(|&d| d != k)
                .map(|d| (d, -l[d] / l[k]))
                .collect(),
        };
        if hold == Hold::Line {
            for &node in model.node_set("ORIGIN").unwrap_or(&[]) {
                out.hold.push(along(node, 0.0));
            }
            for dof in (0..3).filter(|&d| d != k) {
                let name = format!("pin centre {}", DOFS[dof]);
                out.hold.push(prescribed(&name, "PIN_CENTRE", dof, 0.0));
            }
            let m = largest(turn_axis, (0..3).filter(|&d| d != k));
            out.hold.push(prescribed("pin turn", "PIN_TURN", m, 0.0));
        }
        for &node in model.node_set("INSERTION").unwrap_or(&[]) {
            out.pull.push(along(node, delta));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::vtu::tests::solved_box;
    use quick_xml::events::Event;
    use std::collections::{BTreeMap, BTreeSet};

    /// The parsed file: the top-level sections in order, every element's path with its
    /// attributes and text, checked well-formed.
    struct Parsed {
        sections: Vec<String>,
        elements: Vec<(String, BTreeMap<String, String>, String)>,
    }

    fn attributes(e: &quick_xml::events::BytesStart) -> BTreeMap<String, String> {
        e.attributes()
            .map(|a| {
                let a = a.unwrap();
                (
                    String::from_utf8_lossy(a.key.as_ref()).to_string(),
                    a.unescape_value().unwrap().to_string(),
                )
            })
            .collect()
    }

    fn parse(text: &str) -> Parsed {
        let mut reader = quick_xml::Reader::from_str(text);
        let (mut stack, mut sections, mut elements) = (Vec::<String>::new(), vec![], vec![]);
        loop {
            match reader.read_event().unwrap() {
                Event::Start(e) => {
                    let name = String::from_utf8_lossy(e.name().as_ref()).to_string();
                    if stack.len() == 1 {
                        sections.push(name.clone());
                    }
                    stack.push(name);
                    elements.push((stack.join("/"), attributes(&e), String::new()));
                }
                Event::Empty(e) => {
                    let name = String::from_utf8_lossy(e.name().as_ref()).to_string();
                    if stack.len() == 1 {
                        sections.push(name.clone());
                    }
                    let path = format!("{}/{name}", stack.join("/"));
                    elements.push((path, attributes(&e), String::new()));
                }
                Event::Text(t) => {
                    if let Some(last) = elements.last_mut() {
                        if last.0 == stack.join("/") {
                            last.2.push_str(String::from_utf8_lossy(&t).trim());
                        }
                    }
                }
                Event::End(_) => {
                    stack.pop();
                }
                Event::Eof => break,
                _ => {}
            }
        }
        assert!(stack.is_empty(), "unbalanced tags");
        Parsed { sections, elements }
    }

    fn ids(list: &str) -> Vec<u64> {
        list.split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().unwrap())
            .collect()
    }

    /// Checks `text` against FEBio 4's documented sections: their order, every element with a
    /// mat_axis, every set and reference resolved.
    fn check_structure(text: &str, model: &FeModel) -> Parsed {
        let p = parse(text);
        let order = [
            "Module",
            "Globals",
            "Material",
            "Mesh",
            "MeshDomains",
            "MeshData",
            "Boundary",
            "LoadData",
            "Step",
            "Output",
        ];
        assert_eq!(p.sections, order);
        let find = |path: &'static str| p.elements.iter().filter(move |e| e.0 == path);
        let attr = |e: &(String, BTreeMap<String, String>, String), k: &str| e.1[k].clone();
        let nodes: BTreeSet<u64> = find("febio_spec/Mesh/Nodes/node")
            .map(|e| attr(e, "id").parse().unwrap())
            .collect();
        assert_eq!(nodes.len(), model.node_count());
        let per_element = if model.elements == Elements::Tet10 {
            10
        } else {
            4
        };
        let mut blocks = BTreeMap::new();
        let mut current = String::new();
        for e in &p.elements {
            if e.0 == "febio_spec/Mesh/Elements" {
                current = attr(e, "name");
                assert_eq!(
                    attr(e, "type"),
                    if per_element == 10 { "tet10" } else { "tet4" }
                );
            } else if e.0 == "febio_spec/Mesh/Elements/elem" {
                let n = ids(&e.2);
                assert_eq!(n.len(), per_element);
                assert!(n.iter().all(|k| nodes.contains(k)));
                *blocks.entry(current.clone()).or_insert(0usize) += 1;
            }
        }
        let sets: BTreeMap<String, Vec<u64>> = find("febio_spec/Mesh/NodeSet")
            .map(|e| (attr(e, "name"), ids(&e.2)))
            .collect();
        for (name, members) in &sets {
            assert!(
                !members.is_empty() && members.iter().all(|k| nodes.contains(k)),
                "{name}"
            );
        }
        let materials: BTreeSet<String> = find("febio_spec/Material/material")
            .map(|e| attr(e, "name"))
            .collect();
        let domains: Vec<_> = find("febio_spec/MeshDomains/SolidDomain").collect();
        assert_eq!(domains.len(), blocks.len());
        for d in domains {
            assert!(blocks.contains_key(&attr(d, "name")) && materials.contains(&attr(d, "mat")));
        }
        // Every element of every block has one mat_axis, its a and d unit and orthogonal.
        let mut axes = BTreeMap::new();
        let mut set = String::new();
        let mut count = 0;
        for e in &p.elements {
            match e.0.as_str() {
                "febio_spec/MeshData/ElementData" => {
                    assert_eq!(attr(e, "type"), "mat_axis");
                    set = attr(e, "elem_set");
                    count = 0;
                }
                "febio_spec/MeshData/ElementData/e" => {
                    count += 1;
                    assert_eq!(attr(e, "lid"), count.to_string());
                    axes.insert(set.clone(), count);
                }
                "febio_spec/MeshData/ElementData/e/a" | "febio_spec/MeshData/ElementData/e/d" => {
                    let v: Vec<f64> = e.2.split(',').map(|x| x.parse().unwrap()).collect();
                    assert!((DVec3::from_slice(&v).length() - 1.0).abs() < 1e-12);
                }
                _ => {}
            }
        }
        assert_eq!(axes, blocks);
        // Every boundary condition names an existing set or node and load curve 1.
        for e in p.elements.iter().filter(|e| e.0.ends_with("Boundary/bc")) {
            if let Some(s) = e.1.get("node_set") {
                assert!(sets.contains_key(s), "{s}");
            }
        }
        for e in p.elements.iter().filter(|e| e.0.ends_with("bc/node")) {
            assert!(nodes.contains(&e.2.parse().unwrap()));
        }
        for e in p.elements.iter().filter(|e| e.0.ends_with("bc/value")) {
            assert_eq!(e.1.get("lc").map(String::as_str), Some("1"));
        }
        assert_eq!(find("febio_spec/LoadData/load_controller").count(), 1);
        assert_eq!(
            find("febio_spec/Step/step/Control/analysis")
                .map(|e| e.2.clone())
                .collect::<Vec<_>>(),
            ["STATIC"]
        );
        assert!(find("febio_spec/Output/logfile/node_data")
            .all(|e| sets.contains_key(&attr(e, "node_set"))));
        p
    }

    #[test]
    fn a_model_along_an_axis_is_complete_and_pulls_the_insertion_along_it() {
        let mut f = solved_box();
        // Origin over the whole top: the line of action is -z exactly.
        for (face, label) in f.mesh.faces.iter().zip(f.mesh.face_label.iter_mut()) {
            let z = face.map(|v| f.mesh.nodes[v as usize].z);
            if z.iter().all(|&z| z > 2.0 - 1e-9) {
                *label = crate::geom::Label::Origin;
            }
        }
        f.mesh = crate::volume::TetMesh::with_labels(
            f.mesh.nodes.clone(),
            f.mesh.tets.clone(),
            f.mesh.faces.clone(),
            f.mesh.face_label.clone(),
        );
        for elements in [Elements::Tet4, Elements::Tet10] {
            let model = FeModel::new(&f, elements).unwrap();
            assert_eq!(axis_of(model.line.axis), Some(2));
            let options = ModelOptions::default();
            let mut out = Vec::new();
            write_febio_model(&mut out, &model, &options, FebioMaterial::Linear).unwrap();
            let text = String::from_utf8(out).unwrap();
            let p = check_structure(&text, &model);
            let values: Vec<&str> = p
                .elements
                .iter()
                .filter(|e| e.0 == "febio_spec/Step/step/Boundary/bc/value")
                .map(|e| e.2.as_str())
                .collect();
            // A 2 mm box stretched 1% downwards.
            assert_eq!(values, ["-0.02"]);
            assert!(text.contains("<dof>z</dof>") && !text.contains("linear constraint"));
            let e1 = p
                .elements
                .iter()
                .find(|e| e.0 == "febio_spec/Material/material/E1")
                .unwrap();
            assert_eq!(e1.2, "0.447");
        }
    }

    #[test]
    fn an_oblique_line_holds_each_node_by_a_linear_constraint() {
        let f = solved_box();
        let model = FeModel::new(&f, Elements::Tet4).unwrap();
        assert_eq!(axis_of(model.line.axis), None);
        let mut out = Vec::new();
        write_febio_model(
            &mut out,
            &model,
            &ModelOptions::default(),
            FebioMaterial::Muscle,
        )
        .unwrap();
        let text = String::from_utf8(out).unwrap();
        let p = check_structure(&text, &model);
        let constraints = text.matches("type=\"linear constraint\"").count();
        let origin = model.node_set("ORIGIN").unwrap().len();
        let insertion = model.node_set("INSERTION").unwrap().len();
        assert_eq!(constraints, origin + insertion);
        assert!(text.contains("type=\"muscle material\""));
        // The offsets move every insertion node by strain x length along the line.
        let l = model.line.axis;
        let offsets: Vec<f64> = p
            .elements
            .iter()
            .filter(|e| e.0 == "febio_spec/Step/step/Boundary/bc/offset")
            .map(|e| e.2.parse().unwrap())
            .collect();
        assert_eq!(offsets.len(), insertion);
        let k = largest(l, 0..3);
        for o in offsets {
            // u along the line = l[k] * offset when the other components are zero.
            assert!((o * l[k] - 0.01 * model.line.length).abs() < 1e-12);
        }
    }
}
