//! Volumes: the tetrahedral mesh type, the mesher, refinement, quality and mesh files.

pub mod bcc;
pub mod boundary_labels;
pub mod conform;
pub mod gmsh_external;
pub mod graded_lattice;
pub mod grading;
pub mod improve;
pub use crate::geom::incidence;
pub mod lattice;
pub mod mesher;
pub mod msh;
pub mod octree;
#[cfg(test)]
mod phantom_tests;
pub mod quality;
pub mod refine;
pub mod structured;
pub mod stuffing;
pub mod swap;
pub use crate::geom::tet_mesh as tetmesh;
pub mod topology;
pub mod vtu;

pub use mesher::{mesh, Grading, MeshOptions, MeshReport, MesherKind};

crate::named_choices!(MesherKind, "mesher", [
    Stuffing => "stuffing": "Built-in isosurface stuffing: bounded dihedral angles, robust to holes and soups",
    Gmsh => "gmsh": "The external `gmsh` program (pip install gmsh): surface-conforming Delaunay",
]);

crate::named_choices!(Grading, "grading", [
    On => "on": "An octree lattice: cells as fine as thin parts need, coarse where the muscle is thick",
    Off => "off": "The uniform BCC lattice of the cell size",
]);
pub use tetmesh::{tet_signed_volume, PhysicalGroup, TetMesh};
