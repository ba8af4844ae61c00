//! Structured tetrahedral meshes of a box: the reference meshes of the solver and tracer tests
//! and of benchmarks that need a mesh without the mesher.

use glam::DVec3;

use super::tetmesh::TetMesh;
use super::topology::boundary_faces;
use crate::geom::kuhn::kuhn_lattice;
use crate::geom::Label;

/// A box `[min, max]` split into `n[0] x n[1] x n[2]` cubes of six tets each (the ground
/// layer's [`kuhn_lattice`]), boundary faces labelled by `label(face centroid)`.
pub fn box_mesh(min: DVec3, max: DVec3, n: [usize; 3], label: impl Fn(DVec3) -> Label) -> TetMesh {
    let (nodes, tets) = kuhn_lattice(min, max, n);
    let (faces, labels): (Vec<[u32; 3]>, Vec<Label>) = boundary_faces(&tets)
        .into_iter()
        .map(|(f, _)| {
            let c = (nodes[f[0] as usize] + nodes[f[1] as usize] + nodes[f[2] as usize]) / 3.0;
            (f, label(c))
        })
        .unzip();
    TetMesh::with_labels(nodes, tets, faces, labels)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_mesh_is_valid_and_fills_the_box() {
        let m = box_mesh(DVec3::ZERO, DVec3::new(2.0, 1.0, 3.0), [4, 2, 6], |c| {
            if c.z > 2.999 {
                Label::Origin
            } else if c.z < 1e-9 {
                Label::Insertion
            } else {
                Label::Free
            }
        });
        m.validate().unwrap();
        assert_eq!(m.tets.len(), 6 * 48);
        assert!((m.volume() - 6.0).abs() < 1e-12);
        // Each square boundary cell has two triangles.
        assert_eq!(m.faces.len(), 2 * 2 * (8 + 24 + 12));
        assert_eq!(m.count_label(Label::Origin), 16);
        assert_eq!(m.count_label(Label::Insertion), 16);
    }
}
