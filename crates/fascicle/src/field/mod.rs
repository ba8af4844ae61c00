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
pub use crate::geom::incidence;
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

use crate::geom::Label;
use crate::volume::TetMesh;

/// The solved potential on a tet mesh and its gradient.
///
/// `potential[i]` and `gradient[i]` belong to node `i` (`gradient` is the recovered,
/// continuous nodal gradient of the potential); `cell_gradient[t]` is the exact constant
/// gradient of the P1 solution in tet `t`. Fibers run from the origin towards the insertion:
/// along `-gradient` when the origin has the higher potential (the default, 1 and 0), along
/// `gradient` when the origin's potential is below the insertion's ([`Field::fiber_sign`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Field {
    pub mesh: TetMesh,
    pub potential: Vec<f64>,
    pub gradient: Vec<DVec3>,
    pub cell_gradient: Vec<DVec3>,
}

impl Field {
    /// Unit fiber direction in tet `t` (zero where the gradient vanishes): `-gradient` times
    /// `sign` ([`Field::fiber_sign`], computed once by the caller of a loop over tets).
    pub fn cell_fiber(&self, t: usize, sign: f64) -> DVec3 {
        (-sign * self.cell_gradient[t]).normalize_or_zero()
    }

    /// The unit fiber direction of every tet ([`Field::cell_fiber`]).
    pub fn cell_fibers(&self) -> Vec<DVec3> {
        let sign = self.fiber_sign();
        (0..self.cell_gradient.len())
            .map(|t| self.cell_fiber(t, sign))
            .collect()
    }

    /// 1 when the potential falls from the origin to the insertion (fibers along `-gradient`),
    /// -1 when it rises (the origin's potential set below the insertion's): the sign of the
    /// mean potential of the origin's nodes minus the insertion's. 1 when either attachment
    /// has no faces or the means are equal.
    pub fn fiber_sign(&self) -> f64 {
        let mean = |label: Label| {
            let (sum, count) = self
                .mesh
                .faces
                .iter()
                .zip(&self.mesh.face_label)
                .filter(|(_, &l)| l == label)
                .flat_map(|(f, _)| f.iter())
                .filter_map(|&v| self.potential.get(v as usize))
                .fold((0.0, 0usize), |(s, n), &u| (s + u, n + 1));
            (count > 0).then(|| sum / count as f64)
        };
        match (mean(Label::Origin), mean(Label::Insertion)) {
            (Some(o), Some(i)) if o < i => -1.0,
            _ => 1.0,
        }
    }

    /// The field with its potential and gradients negated: the same fibers, with the origin's
    /// potential above the insertion's when it was below ([`Field::fiber_sign`] flips).
    pub fn negated(&self) -> Field {
        Field {
            mesh: self.mesh.clone(),
            potential: self.potential.iter().map(|u| -u).collect(),
            gradient: self.gradient.iter().map(|g| -*g).collect(),
            cell_gradient: self.cell_gradient.iter().map(|g| -*g).collect(),
        }
    }
}
