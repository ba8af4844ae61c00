//! The Laplace field: FEM assembly, solvers, gradient recovery and the field file (the Gmsh
//! views of a field are writers in [`crate::export`]).
//!
//! The stage entry point is [`solve()`]: `TetMesh -> (Field, SolveReport)`.

pub mod amg;
pub mod assembly;
pub mod boundary;
pub mod cholesky;
pub mod components;
pub mod conductivity;
pub mod csr;
pub mod gradient;
pub use crate::volume::incidence;
pub mod jacobi_cg;
pub mod ordering;
pub mod solve;
pub mod solver;
pub mod vtu;

#[cfg(test)]
pub(crate) mod tests;

pub use conductivity::RegionKey;
pub use gradient::Recovery;
pub use solve::{solve, solve_beside, BoundaryCondition, SolveOptions, SolveReport};
pub use solver::Solver;
pub use vtu::{read_field_vtu, write_field_vtu};

use glam::DVec3;

use crate::volume::TetMesh;

/// The solved potential on a tet mesh and its gradient.
///
/// `potential[i]` and `gradient[i]` belong to node `i` (`gradient` is the recovered,
/// continuous nodal gradient of the potential); `cell_gradient[t]` is the exact constant
/// gradient of the P1 solution in tet `t`. Fibers run along `-gradient` (from the origin, at
/// the higher potential, towards the insertion).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Field {
    pub mesh: TetMesh,
    pub potential: Vec<f64>,
    pub gradient: Vec<DVec3>,
    pub cell_gradient: Vec<DVec3>,
}

impl Field {
    /// Unit fiber direction in tet `t` (zero where the gradient vanishes).
    pub fn cell_fiber(&self, t: usize) -> DVec3 {
        (-self.cell_gradient[t]).normalize_or_zero()
    }
}
