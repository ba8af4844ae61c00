//! Boundary conditions from the face labels: Dirichlet values on the attachment nodes, or the
//! uniform-flux loads of Choi & Blemker (PLOS ONE 2013).
//!
//! *Dirichlet* (the paper's electrostatics, the default): every node of an origin face has the
//! origin potential, every node of an insertion face the insertion potential; free faces have
//! zero normal flux.
//!
//! *Flux*: a uniform inflow flux density over the origin faces of each mesh component and the
//! balancing uniform outflow over its insertion faces (total flux 1 in and 1 out), zero flux
//! elsewhere: a pure Neumann problem, compatible by construction, whose solution is fixed up to
//! a constant per component (see [`super::solve`] for how the constant is fixed).

use serde::Serialize;

use super::components::{Components, NO_COMPONENT};
use crate::error::{Error, Result};
use crate::geom::Label;
use crate::options::OptionName;
use crate::volume::TetMesh;

/// Area of the boundary triangle `f`.
fn face_area(mesh: &TetMesh, f: [u32; 3]) -> f64 {
    let [a, b, c] = f.map(|v| mesh.nodes[v as usize]);
    0.5 * (b - a).cross(c - a).length()
}

fn require_faces(mesh: &TetMesh) -> Result<()> {
    for (label, what) in [(Label::Origin, "origin"), (Label::Insertion, "insertion")] {
        if mesh.count_label(label) == 0 {
            return Err(Error::input(format!(
                "the mesh has no {what} faces (boundary faces in the {:?} group): label the \
                 {what} attachment when meshing (--{what} SPEC), or name a 2D physical group \
                 {:?} in the .msh file",
                label.group_name(),
                label.group_name()
            )));
        }
    }
    Ok(())
}

/// Per node: the origin value on nodes of origin faces, the insertion value on nodes of
/// insertion faces, `None` elsewhere. Errors when the mesh has no origin or no insertion faces,
/// or when nodes lie on both with different values (naming how many). O(faces).
pub fn dirichlet_values(mesh: &TetMesh, origin: f64, insertion: f64) -> Result<Vec<Option<f64>>> {
    require_faces(mesh)?;
    if !(origin.is_finite() && insertion.is_finite()) {
        return Err(Error::input(format!(
            "the attachment potentials must be finite numbers (origin {origin}, insertion {insertion})"
        )));
    }
    let mut fixed: Vec<Option<f64>> = vec![None; mesh.nodes.len()];
    let mut on_origin = vec![false; mesh.nodes.len()];
    for (f, l) in mesh.faces.iter().zip(&mesh.face_label) {
        if *l == Label::Origin {
            for &v in f {
                on_origin[v as usize] = true;
                fixed[v as usize] = Some(origin);
            }
        }
    }
    let mut both = vec![false; mesh.nodes.len()];
    for (f, l) in mesh.faces.iter().zip(&mesh.face_label) {
        if *l == Label::Insertion {
            for &v in f {
                if on_origin[v as usize] {
                    both[v as usize] = true;
                }
                fixed[v as usize] = Some(insertion);
            }
        }
    }
    let conflicts = both.iter().filter(|&&b| b).count();
    if conflicts > 0 && origin != insertion {
        return Err(Error::input(format!(
            "{conflicts} nodes lie on both origin and insertion faces, which fix them to \
             different potentials ({origin} and {insertion}): the attachments touch; leave at \
             least one band of free faces between them"
        )));
    }
    Ok(fixed)
}

/// The flux loads of one component.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComponentFlux {
    /// Total area of the origin and insertion faces of the component.
    pub origin_area: f64,
    pub insertion_area: f64,
}

/// Nodal loads of the uniform-flux condition and the per-component attachment areas.
#[derive(Debug, Clone, PartialEq)]
pub struct FluxLoads {
    /// `int q phi_i` per node: `+area/3 / A_origin` per origin face corner,
    /// `-area/3 / A_insertion` per insertion face corner (per component).
    pub load: Vec<f64>,
    pub components: Vec<ComponentFlux>,
    /// Largest `|sum of loads| / sum |loads|` over the components (the compatibility check;
    /// round-off only).
    pub imbalance: f64,
}

/// The uniform-flux loads. Errors when the mesh has no origin or insertion faces, or when a
/// component lacks either (its flux could not balance). O(faces).
pub fn flux_loads(mesh: &TetMesh, comps: &Components) -> Result<FluxLoads> {
    require_faces(mesh)?;
    let nc = comps.components.len();
    let mut areas = vec![[0.0f64; 2]; nc];
    let comp_of = |f: [u32; 3]| comps.node_component[f[0] as usize];
    for (f, l) in mesh.faces.iter().zip(&mesh.face_label) {
        let c = comp_of(*f);
        if c == NO_COMPONENT {
            continue;
        }
        match l {
            Label::Origin => areas[c as usize][0] += face_area(mesh, *f),
            Label::Insertion => areas[c as usize][1] += face_area(mesh, *f),
            Label::Free => {}
        }
    }
    for (c, a) in areas.iter().enumerate() {
        if !(a[0] > 0.0 && a[1] > 0.0) {
            let comp = &comps.components[c];
            return Err(Error::input(format!(
                "with {} flux every mesh part needs both origin and insertion faces, but part \
                 {} ({} tets, {} nodes, centred at {:.4?}) has {}",
                OptionName::Bc,
                c + 1,
                comp.tets,
                comp.nodes,
                comp.bounds.center().to_array(),
                match (a[0] > 0.0, a[1] > 0.0) {
                    (false, false) => "neither",
                    (false, true) => "no origin faces",
                    _ => "no insertion faces",
                }
            )));
        }
    }
    let mut load = vec![0.0; mesh.nodes.len()];
    for (f, l) in mesh.faces.iter().zip(&mesh.face_label) {
        let c = comp_of(*f);
        if c == NO_COMPONENT || *l == Label::Free {
            continue;
        }
        let a = areas[c as usize];
        let q = match l {
            Label::Origin => 1.0 / a[0],
            _ => -1.0 / a[1],
        };
        let share = q * face_area(mesh, *f) / 3.0;
        for &v in f {
            load[v as usize] += share;
        }
    }
    let mut sums = vec![[0.0f64; 2]; nc];
    for (v, &x) in load.iter().enumerate() {
        let c = comps.node_component[v];
        if c != NO_COMPONENT {
            sums[c as usize][0] += x;
            sums[c as usize][1] += x.abs();
        }
    }
    let imbalance = sums
        .iter()
        .map(|s| if s[1] > 0.0 { s[0].abs() / s[1] } else { 0.0 })
        .fold(0.0, f64::max);
    Ok(FluxLoads {
        load,
        components: areas
            .iter()
            .map(|a| ComponentFlux {
                origin_area: a[0],
                insertion_area: a[1],
            })
            .collect(),
        imbalance,
    })
}

/// Area-weighted mean of the nodal `u` over the faces labelled `label` of each component:
/// `(sum, area)` per component.
pub fn attachment_means(
    mesh: &TetMesh,
    comps: &Components,
    u: &[f64],
    label: Label,
) -> Vec<(f64, f64)> {
    let mut out = vec![(0.0, 0.0); comps.components.len()];
    for (f, l) in mesh.faces.iter().zip(&mesh.face_label) {
        let c = comps.node_component[f[0] as usize];
        if *l != label || c == NO_COMPONENT {
            continue;
        }
        let a = face_area(mesh, *f);
        let mean = f.iter().map(|&v| u[v as usize]).sum::<f64>() / 3.0;
        out[c as usize].0 += a * mean;
        out[c as usize].1 += a;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::components::mesh_components;
    use crate::volume::structured::box_mesh;
    use glam::DVec3;

    fn z_box(top: Label, bottom: Label) -> TetMesh {
        box_mesh(
            DVec3::ZERO,
            DVec3::new(1.0, 1.0, 2.0),
            [2, 2, 4],
            move |c| {
                if c.z > 2.0 - 1e-9 {
                    top
                } else if c.z < 1e-9 {
                    bottom
                } else {
                    Label::Free
                }
            },
        )
    }

    #[test]
    fn dirichlet_nodes_are_the_attachment_face_nodes() {
        let m = z_box(Label::Origin, Label::Insertion);
        let fixed = dirichlet_values(&m, 1.0, 0.0).unwrap();
        for (p, f) in m.nodes.iter().zip(&fixed) {
            let expect = if p.z == 2.0 {
                Some(1.0)
            } else if p.z == 0.0 {
                Some(0.0)
            } else {
                None
            };
            assert_eq!(*f, expect);
        }
    }

    #[test]
    fn missing_insertion_is_an_error_naming_it() {
        let m = z_box(Label::Origin, Label::Free);
        let e = dirichlet_values(&m, 1.0, 0.0).unwrap_err().to_string();
        assert!(e.contains("no insertion faces"), "{e}");
    }

    #[test]
    fn touching_attachments_report_the_shared_node_count() {
        // Origin on the top and on x = 1, insertion on the bottom and on x = 0: the
        // attachments meet along two edges (2 x 5 nodes) of the box.
        let m = box_mesh(DVec3::ZERO, DVec3::new(1.0, 1.0, 2.0), [2, 2, 4], |c| {
            if c.z > 2.0 - 1e-9 || c.x > 1.0 - 1e-9 {
                Label::Origin
            } else if c.z < 1e-9 || c.x < 1e-9 {
                Label::Insertion
            } else {
                Label::Free
            }
        });
        let e = dirichlet_values(&m, 1.0, 0.0).unwrap_err().to_string();
        // Shared: the edges x=1,z=0 and x=0,z=2 (3 nodes each along y).
        assert!(e.starts_with("6 nodes lie on both"), "{e}");
    }

    #[test]
    fn flux_loads_balance_per_component() {
        let m = z_box(Label::Origin, Label::Insertion);
        let comps = mesh_components(&m.nodes, &m.tets);
        let f = flux_loads(&m, &comps).unwrap();
        assert!(f.imbalance < 1e-14);
        assert!((f.components[0].origin_area - 1.0).abs() < 1e-14);
        let inflow: f64 = f.load.iter().filter(|&&x| x > 0.0).sum();
        assert!((inflow - 1.0).abs() < 1e-14);
    }
}
