//! Volumes: the tetrahedral mesh type, the mesher, refinement, quality and mesh files.

pub mod bcc;
pub mod boundary_labels;
pub mod gmsh_external;
pub mod mesher;
pub mod msh;
#[cfg(test)]
mod phantom_tests;
pub mod quality;
pub mod refine;
pub mod structured;
pub mod stuffing;
pub mod tetmesh;
pub mod topology;
pub mod vtu;

pub use mesher::{mesh, MeshOptions, MeshReport, MesherKind};

crate::named_choices!(MesherKind, "mesher", [
    Stuffing => "stuffing": "Built-in isosurface stuffing: bounded dihedral angles, robust to holes and soups",
    Gmsh => "gmsh": "The external `gmsh` program (pip install gmsh): surface-conforming Delaunay",
]);
pub use tetmesh::{tet_signed_volume, PhysicalGroup, TetMesh};
