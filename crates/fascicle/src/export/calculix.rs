//! CalculiX input (`.inp`, read by `ccx`): the mesh with one orientation per element along the
//! fibre, and with a model ([`ModelOptions`]) a complete job: materials, sections, node sets,
//! a uniaxial stretch along the line of action and the reactions printed.
//!
//! CalculiX reads Abaqus keywords in its own dialect (CalculiX User's Manual, version 2.20):
//! the per-element frames are a `*DISTRIBUTION` whose data lines are `element, a, b` (`a` the
//! fibre, `b` a unit vector orthogonal to it), named by the data line of
//! `*ORIENTATION, NAME=FIBER_ORIENTATION, SYSTEM=RECTANGULAR`; local axis 1 is the fibre.
//! Abaqus itself wants a `*DISTRIBUTION TABLE` and `DEFINITION=COORDINATES`, which CalculiX
//! refuses (it then runs the material in global axes): that dialect is
//! [`super::abaqus`]'s. Every number is written in at most 20 characters, since CalculiX reads
//! its fields 20 characters wide, and no line is longer than 132.
//!
//! The model's job (see [`super::fe_model`] for the mechanics): `*TRANSFORM` gives the
//! attachments' nodes a frame whose axis 1 is the line of action; the origin is held in that
//! direction, its two pins across it, and the step moves the insertion along it. `*NODE PRINT`
//! writes the total reaction force of the insertion and of the origin to the `.dat` file, in
//! global axes, and `*NODE FILE`/`*EL FILE` the displacements, reactions, stresses and strains
//! to the `.frd` file.

use std::io::{self, Write};

use super::fe_model::{Elements, FeModel, Hold, ModelOptions, TransverselyIsotropic};
use super::fiber_frame::{orthonormal_to, FiberExportSummary};

/// A number in at most 20 characters: the shortest exact form, else 13 significant digits.
fn real(x: f64) -> String {
    real_within(x, 20)
}

/// A number in at most `width` (17-20) characters: the shortest exact form, else as many
/// significant digits as fit.
fn real_within(x: f64, width: usize) -> String {
    let s = format!("{x:e}");
    if s.len() <= width {
        s
    } else {
        format!("{x:.*e}", width - 8)
    }
}

fn vector(v: glam::DVec3) -> String {
    format!("{}, {}, {}", real(v.x), real(v.y), real(v.z))
}

/// A unit vector in numbers of at most 17 characters (11 significant digits), so that an
/// element number and two such vectors fit in a 132-character line.
fn unit_vector(v: glam::DVec3) -> String {
    let r = |x| real_within(x, 17);
    format!("{}, {}, {}", r(v.x), r(v.y), r(v.z))
}

/// Writes numbers eight to a line.
fn write_list(w: &mut dyn Write, items: &[u64]) -> io::Result<()> {
    for chunk in items.chunks(8) {
        let line: Vec<String> = chunk.iter().map(u64::to_string).collect();
        writeln!(w, "{},", line.join(", "))?;
    }
    Ok(())
}

/// Writes the CalculiX input of `model` to `w`: with `job`, a complete model; without, the
/// mesh, node sets and fibre orientations for the user's own job. Deterministic text;
/// O(nodes + tets).
pub fn write_calculix(
    w: &mut dyn Write,
    model: &FeModel,
    job: Option<&ModelOptions>,
) -> io::Result<FiberExportSummary> {
    write_mesh(w, model)?;
    write_orientations(w, model)?;
    if let Some(options) = job {
        write_materials(w, model, options)?;
        write_step(w, model, options)?;
    }
    Ok(FiberExportSummary {
        nodes: model.node_count(),
        elements: model.field.mesh.tets.len(),
        undefined_fibers: model.undefined_fibers,
    })
}

fn write_mesh(w: &mut dyn Write, model: &FeModel) -> io::Result<()> {
    let mesh = &model.field.mesh;
    writeln!(w, "*HEADING")?;
    writeln!(
        w,
        "fascicle {}: muscle with fibre orientations (local axis 1 = fibre); mm, N, MPa",
        crate::VERSION
    )?;
    writeln!(
        w,
        "** Units: lengths in mm, forces in N, stresses and moduli in MPa."
    )?;
    writeln!(w, "*NODE, NSET=NALL")?;
    for (tag, p) in model.nodes() {
        writeln!(w, "{tag}, {}", vector(p))?;
    }
    let kind = match model.elements {
        Elements::Tet4 => "C3D4",
        Elements::Tet10 => "C3D10",
    };
    for (name, tets) in &model.parts {
        writeln!(w, "*ELEMENT, TYPE={kind}, ELSET={}", name.to_uppercase())?;
        for &t in tets {
            let nodes: Vec<String> = model.element_nodes(t).iter().map(u64::to_string).collect();
            writeln!(w, "{}, {}", mesh.tet_tags[t], nodes.join(", "))?;
        }
    }
    writeln!(w, "*ELSET, ELSET=BODY")?;
    let names: Vec<String> = model.parts.iter().map(|(n, _)| n.to_uppercase()).collect();
    writeln!(w, "{}", names.join(", "))?;
    for (name, nodes) in &model.node_sets {
        if nodes.is_empty() {
            continue;
        }
        writeln!(w, "*NSET, NSET={name}")?;
        write_list(w, nodes)?;
    }
    Ok(())
}

fn write_orientations(w: &mut dyn Write, model: &FeModel) -> io::Result<()> {
    let mesh = &model.field.mesh;
    writeln!(
        w,
        "** One frame per element: a = the fibre, b = a unit vector across it."
    )?;
    writeln!(w, "*DISTRIBUTION, NAME=FIBER_AXES")?;
    writeln!(w, ", 1., 0., 0., 0., 1., 0.")?;
    for (tag, f) in mesh.tet_tags.iter().zip(&model.fibers) {
        writeln!(
            w,
            "{tag}, {}, {}",
            unit_vector(*f),
            unit_vector(orthonormal_to(*f))
        )?;
    }
    writeln!(
        w,
        "*ORIENTATION, NAME=FIBER_ORIENTATION, SYSTEM=RECTANGULAR"
    )?;
    writeln!(w, "FIBER_AXES")?;
    Ok(())
}

fn write_material(w: &mut dyn Write, name: &str, m: &TransverselyIsotropic) -> io::Result<()> {
    writeln!(
        w,
        "** {name}: transversely isotropic about the fibre (local axis 1): E1 = {}, E2 = E3 = \
         {} MPa",
        m.e_fibre, m.e_across
    )?;
    writeln!(w, "*MATERIAL, NAME={name}")?;
    writeln!(w, "*ELASTIC, TYPE=ENGINEERING CONSTANTS")?;
    let (g12, g23) = (m.g_fibre(), m.g_across());
    writeln!(
        w,
        "{}, {}, {}, {}, {}, {}, {}, {}",
        real(m.e_fibre),
        real(m.e_across),
        real(m.e_across),
        real(m.nu_fibre_across),
        real(m.nu_fibre_across),
        real(m.nu_across),
        real(g12),
        real(g12)
    )?;
    writeln!(w, "{}, 0.", real(g23))?;
    Ok(())
}

fn write_materials(w: &mut dyn Write, model: &FeModel, options: &ModelOptions) -> io::Result<()> {
    for (name, _) in &model.parts {
        let (material, constants) = match *name {
            crate::volume::tetmesh::TENDON_GROUP => ("TENDON_MATERIAL", &options.tendon),
            _ => ("MUSCLE_MATERIAL", &options.muscle),
        };
        write_material(w, material, constants)?;
        writeln!(
            w,
            "*SOLID SECTION, ELSET={}, MATERIAL={material}, ORIENTATION=FIBER_ORIENTATION",
            name.to_uppercase()
        )?;
    }
    Ok(())
}

fn write_step(w: &mut dyn Write, model: &FeModel, options: &ModelOptions) -> io::Result<()> {
    let line = &model.line;
    writeln!(w, "** The line of action: {} mm", real(line.length))?;
    writeln!(w, "** from the origin's centroid ({})", vector(line.origin))?;
    writeln!(w, "** to the insertion's ({}):", vector(line.insertion))?;
    writeln!(
        w,
        "** the attachments' local axis 1 runs along it, axis 2 towards the turning pin."
    )?;
    for set in ["ORIGIN", "INSERTION"] {
        writeln!(w, "*TRANSFORM, NSET={set}, TYPE=R")?;
        writeln!(w, "{}, {}", vector(line.axis), vector(line.across))?;
    }
    writeln!(w, "*BOUNDARY")?;
    if line.hold(options.hold) == Hold::Line {
        writeln!(
            w,
            "** The origin held along the line of action only (it faces the line: mean |n.L| \
             = {:.2}); the pins remove the rigid motions.",
            line.origin_facing
        )?;
        writeln!(w, "ORIGIN, 1, 1, 0.")?;
        writeln!(w, "PIN_CENTRE, 2, 3, 0.")?;
        writeln!(w, "PIN_TURN, 3, 3, 0.")?;
    } else {
        writeln!(
            w,
            "** The origin held in every direction (mean |n.L| = {:.2}: it runs along the \
             line, which alone would leave the muscle free to turn).",
            line.origin_facing
        )?;
        writeln!(w, "ORIGIN, 1, 3, 0.")?;
    }
    writeln!(
        w,
        "** A stretch of {} (strain) along the line of action: the insertion moves {} mm.",
        options.strain,
        real(model.displacement(options.strain))
    )?;
    writeln!(w, "*STEP")?;
    writeln!(w, "*STATIC")?;
    writeln!(w, "*BOUNDARY")?;
    writeln!(
        w,
        "INSERTION, 1, 1, {}",
        real(model.displacement(options.strain))
    )?;
    writeln!(w, "*NODE FILE")?;
    writeln!(w, "U, RF")?;
    writeln!(w, "*EL FILE")?;
    writeln!(w, "S, E")?;
    for set in ["INSERTION", "ORIGIN"] {
        writeln!(w, "*NODE PRINT, NSET={set}, TOTALS=ONLY, GLOBAL=YES")?;
        writeln!(w, "RF")?;
    }
    writeln!(w, "*END STEP")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::vtu::tests::solved_box;

    #[test]
    fn numbers_fit_calculix_fields() {
        for x in [
            0.0,
            1.0,
            -6.661338147750939e-16,
            std::f64::consts::PI,
            -123456.78901234567,
            1e-300,
        ] {
            let s = real(x);
            assert!(s.len() <= 20, "{s}");
            let back: f64 = s.parse().unwrap();
            assert!((back - x).abs() <= 1e-12 * x.abs(), "{x} -> {s}");
        }
        assert_eq!(real(20.0), "2e1");
        let v = glam::DVec3::new(-0.1234567890123456, -1e-17 / 3.0, 0.9);
        let line = format!("{}, {}, {}", u32::MAX, unit_vector(v), unit_vector(v));
        assert!(line.len() <= 132, "{line}");
    }

    #[test]
    fn the_fragment_has_sets_and_one_frame_per_element_and_short_lines() {
        let f = solved_box();
        let model = FeModel::new(&f, Elements::Tet4).unwrap();
        let mut out = Vec::new();
        let s = write_calculix(&mut out, &model, None).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert_eq!(s.elements, f.mesh.tets.len());
        assert!(text.lines().all(|l| l.len() <= 132));
        assert!(!text.contains("*STEP") && !text.contains("*DISTRIBUTION TABLE"));
        let lines: Vec<&str> = text.lines().collect();
        let start = lines
            .iter()
            .position(|l| l.starts_with("*DISTRIBUTION"))
            .unwrap();
        let rows: Vec<&str> = lines[start + 2..]
            .iter()
            .take_while(|l| !l.starts_with('*'))
            .copied()
            .collect();
        assert_eq!(rows.len(), f.mesh.tets.len());
        for (k, row) in rows.iter().enumerate() {
            let v: Vec<f64> = row.split(", ").map(|x| x.parse().unwrap()).collect();
            assert_eq!(v[0] as u64, f.mesh.tet_tags[k]);
            let a = glam::DVec3::from_slice(&v[1..4]);
            assert!((a - f.cell_fiber(k, f.fiber_sign())).length() < 1e-10);
        }
        for set in [
            "*NSET, NSET=ORIGIN",
            "*NSET, NSET=INSERTION",
            "*NSET, NSET=SURFACE",
        ] {
            assert!(text.contains(set), "{set}");
        }
    }

    #[test]
    fn the_job_stretches_along_the_line_of_action() {
        let f = solved_box();
        let model = FeModel::new(&f, Elements::Tet10).unwrap();
        let options = ModelOptions::default();
        let mut out = Vec::new();
        write_calculix(&mut out, &model, Some(&options)).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.contains("*ELEMENT, TYPE=C3D10, ELSET=MUSCLE"));
        assert!(text.contains("*SOLID SECTION, ELSET=MUSCLE, MATERIAL=MUSCLE_MATERIAL"));
        let d = model.displacement(0.01);
        assert!(text.contains(&format!("INSERTION, 1, 1, {}", real(d))));
        assert!(text.trim_end().ends_with("*END STEP"));
    }
}
