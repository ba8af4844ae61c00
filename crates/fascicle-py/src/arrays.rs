//! Arrays as little-endian bytes (float64 values, int64 indices) both ways, and the meshes,
//! fields and fascicles as such arrays (the Python half makes numpy arrays of them).

use fascicle::surface::Label;
use fascicle::{Fascicles, Field, TetMesh};
use glam::DVec3;
use pyo3::prelude::*;
use pyo3::types::PyBytes;

pub(crate) fn f64s(bytes: &[u8]) -> Vec<f64> {
    bytes
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect()
}

pub(crate) fn i64s(bytes: &[u8]) -> Vec<i64> {
    bytes
        .chunks_exact(8)
        .map(|c| i64::from_le_bytes(c.try_into().expect("8 bytes")))
        .collect()
}

pub(crate) fn points_bytes<'py>(py: Python<'py>, points: &[DVec3]) -> Bound<'py, PyBytes> {
    let mut out = Vec::with_capacity(points.len() * 24);
    for p in points {
        for x in [p.x, p.y, p.z] {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
    PyBytes::new(py, &out)
}

pub(crate) fn float_bytes<'py>(
    py: Python<'py>,
    values: impl Iterator<Item = f64>,
) -> Bound<'py, PyBytes> {
    let out: Vec<u8> = values.flat_map(f64::to_le_bytes).collect();
    PyBytes::new(py, &out)
}

pub(crate) fn index_bytes<'py>(
    py: Python<'py>,
    values: impl Iterator<Item = u64>,
) -> Bound<'py, PyBytes> {
    let out: Vec<u8> = values.flat_map(|v| (v as i64).to_le_bytes()).collect();
    PyBytes::new(py, &out)
}

// ---------------------------------------------------------------------------------------------
// Meshes, fields and fascicles as bytes

pub(crate) type Arrays<'py, const N: usize> = [Bound<'py, PyBytes>; N];
pub(crate) type FascicleArrays<'py> = (Arrays<'py, 4>, Vec<String>);

/// Nodes (3 floats each), tets (4 indices each), boundary faces (3 indices each) and per
/// boundary face its label (0 free, 1 origin, 2 insertion).
pub(crate) fn mesh_arrays<'py>(py: Python<'py>, mesh: &TetMesh) -> Arrays<'py, 4> {
    [
        points_bytes(py, &mesh.nodes),
        index_bytes(py, mesh.tets.iter().flatten().map(|&v| u64::from(v))),
        index_bytes(py, mesh.faces.iter().flatten().map(|&v| u64::from(v))),
        index_bytes(
            py,
            mesh.face_label.iter().map(|l| match l {
                Label::Free => 0,
                Label::Origin => 1,
                Label::Insertion => 2,
            }),
        ),
    ]
}

/// Potential and gradient per node, the tet gradients and fibre directions (unit `-grad u`).
pub(crate) fn field_arrays<'py>(py: Python<'py>, field: &Field) -> Arrays<'py, 4> {
    let fibers = field.cell_fibers();
    [
        float_bytes(py, field.potential.iter().copied()),
        points_bytes(py, &field.gradient),
        points_bytes(py, &field.cell_gradient),
        points_bytes(py, &fibers),
    ]
}

/// Points (3 floats each), potential and arc length per point, offsets (lines + 1 of them),
/// and per line its termination.
pub(crate) fn fascicle_arrays<'py>(py: Python<'py>, fascicles: &Fascicles) -> FascicleArrays<'py> {
    let lines = &fascicles.lines;
    let points: Vec<DVec3> = lines
        .iter()
        .flat_map(|l| l.points.iter().copied())
        .collect();
    let mut offsets = vec![0u64];
    for l in lines {
        offsets.push(offsets.last().copied().unwrap_or(0) + l.points.len() as u64);
    }
    let terminations = lines
        .iter()
        .map(|l| l.termination.name().to_string())
        .collect();
    (
        [
            points_bytes(py, &points),
            float_bytes(py, lines.iter().flat_map(|l| l.potential.iter().copied())),
            float_bytes(py, lines.iter().flat_map(|l| l.arc_length.iter().copied())),
            index_bytes(py, offsets.into_iter()),
        ],
        terminations,
    )
}
