//! Per-element fiber frames for finite-element exports: the fiber direction of each tet and a
//! deterministic second axis orthonormal to it, plus the summary the exporters return.

use glam::DVec3;
use serde::Serialize;

use crate::field::Field;

/// What an exporter wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct FiberExportSummary {
    pub nodes: usize,
    pub elements: usize,
    /// Elements whose gradient vanishes (a part at constant potential): they are given the
    /// global x axis as fiber so the file stays valid.
    pub undefined_fibers: usize,
}

impl FiberExportSummary {
    /// The summary of a file that holds every node and tet of `mesh`.
    pub fn of_mesh(mesh: &crate::volume::TetMesh, undefined_fibers: usize) -> Self {
        Self {
            nodes: mesh.nodes.len(),
            elements: mesh.tets.len(),
            undefined_fibers,
        }
    }
}

/// A unit vector orthogonal to the unit vector `f`: the coordinate axis least aligned with `f`
/// (lowest index on ties), made orthogonal by Gram–Schmidt. Deterministic.
pub fn orthonormal_to(f: DVec3) -> DVec3 {
    let a = f.abs();
    let axis = if a.x <= a.y && a.x <= a.z {
        DVec3::X
    } else if a.y <= a.z {
        DVec3::Y
    } else {
        DVec3::Z
    };
    (axis - f * f.dot(axis)).normalize()
}

/// The element sets of an FE export: `[("Muscle", every tet)]` for an unclassified mesh, else
/// the belly's tets as Muscle and the tendon's as Tendon (a set without tets left out), each
/// in mesh order.
pub fn element_parts(mesh: &crate::volume::TetMesh) -> Vec<(&'static str, Vec<usize>)> {
    let Some(tendon) = mesh.tendon_tets() else {
        return vec![("Muscle", (0..mesh.tets.len()).collect())];
    };
    let part =
        |want: bool| -> Vec<usize> { (0..tendon.len()).filter(|&t| tendon[t] == want).collect() };
    [("Muscle", part(false)), ("Tendon", part(true))]
        .into_iter()
        .filter(|(_, tets)| !tets.is_empty())
        .collect()
}

/// The unit fiber of every tet (global x where undefined) and the count of undefined ones.
pub fn element_fibers(field: &Field) -> (Vec<DVec3>, usize) {
    defined_or_x(field.cell_fibers())
}

/// The unit fiber at every node from the recovered gradient (global x where undefined).
pub fn node_fibers(field: &Field) -> (Vec<DVec3>, usize) {
    let sign = field.fiber_sign();
    defined_or_x(
        field
            .gradient
            .iter()
            .map(|g| (-sign * *g).normalize_or_zero()),
    )
}

/// The fibers with global x in place of each zero one, and how many were zero.
fn defined_or_x(fibers: impl IntoIterator<Item = DVec3>) -> (Vec<DVec3>, usize) {
    let mut undefined = 0;
    let fibers = fibers
        .into_iter()
        .map(|f| {
            if f == DVec3::ZERO {
                undefined += 1;
                DVec3::X
            } else {
                f
            }
        })
        .collect();
    (fibers, undefined)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn second_axis_is_unit_and_orthogonal() {
        for f in [
            DVec3::X,
            DVec3::NEG_Z,
            DVec3::new(1.0, 2.0, -3.0).normalize(),
            DVec3::new(0.577, 0.577, 0.578).normalize(),
        ] {
            let d = orthonormal_to(f);
            assert!((d.length() - 1.0).abs() < 1e-14);
            assert!(d.dot(f).abs() < 1e-14);
        }
    }
}
