//! Sparse Cholesky factorisation `P A P^T = L L^T` with faer, after a fill-reducing ordering
//! ([`super::ordering`]): the exact reference solver for up to a few hundred thousand unknowns.
//! Factor memory grows like `n^(4/3)` with nested dissection in 3D.
//!
//! Determinism: faer runs sequentially here (`Par::Seq`), so the factor does not depend on the
//! number of threads.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use serde::Serialize;

use super::csr::CsrMatrix;
use super::ordering::{metis_ordering, Ordering};
use crate::error::{Error, Result};
use crate::options::OptionName;

/// What the factorisation cost.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CholeskyInfo {
    pub ordering: Ordering,
    /// Stored entries of `L`.
    pub factor_nonzeros: usize,
    /// Seconds for the ordering and symbolic analysis, and for the numeric factorisation.
    pub analysis_seconds: f64,
    pub factor_seconds: f64,
}

fn faer_error(what: &str, e: impl std::fmt::Debug) -> Error {
    Error::input(format!(
        "the Cholesky solver failed to {what}: {e:?} (the system may be too large; use {} amg)",
        OptionName::Solver
    ))
}

/// The symbolic factorisation of the (symmetric, both triangles stored) `a` under `ordering`.
pub fn analyse(a: &CsrMatrix, ordering: Ordering) -> Result<SymbolicCholesky<usize>> {
    // A symmetric matrix in CSR is the same matrix in CSC.
    let pattern = SymbolicSparseColMatRef::new_checked(a.n, a.n, &a.row_ptr, None, &a.col_idx);
    match ordering {
        Ordering::Amd => factorize_symbolic_cholesky(
            pattern,
            Side::Upper,
            SymmetricOrdering::Amd,
            Default::default(),
        ),
        Ordering::Metis => {
            let p = metis_ordering(a)?;
            let perm = PermRef::new_checked(&p.forward, &p.inverse, a.n);
            factorize_symbolic_cholesky(
                pattern,
                Side::Upper,
                SymmetricOrdering::Custom(perm),
                Default::default(),
            )
        }
    }
    .map_err(|e| faer_error("analyse the matrix", e))
}

/// Solves `A x = b` for SPD `a` (both triangles stored) by sparse Cholesky.
pub fn cholesky_solve(
    a: &CsrMatrix,
    b: &[f64],
    ordering: Ordering,
) -> Result<(Vec<f64>, CholeskyInfo)> {
    let t0 = std::time::Instant::now();
    let symbolic = analyse(a, ordering)?;
    let analysis_seconds = t0.elapsed().as_secs_f64();
    let t1 = std::time::Instant::now();
    let pattern = SymbolicSparseColMatRef::new_checked(a.n, a.n, &a.row_ptr, None, &a.col_idx);
    let matrix = SparseColMatRef::new(pattern, &a.values);
    let len = symbolic.len_val();
    let mut values: Vec<f64> = Vec::new();
    values
        .try_reserve_exact(len)
        .map_err(|_| Error::Limit(format!(
            "the Cholesky factor needs {len} entries ({} MB), more than the memory available; use {} amg",
            len / 131_072,
            OptionName::Solver
        )))?;
    values.resize(len, 0.0);
    let par = Par::Seq;
    let mut mem =
        MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
            .map_err(|e| faer_error("allocate its workspace", e))?;
    symbolic
        .factorize_numeric_llt::<f64>(
            &mut values,
            matrix,
            Side::Upper,
            LltRegularization::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map_err(|e| faer_error("factor the matrix (it is not positive definite)", e))?;
    let factor_seconds = t1.elapsed().as_secs_f64();
    let llt = LltRef::new(&symbolic, &values);
    let mut x = b.to_vec();
    let mut mem = MemBuffer::try_new(symbolic.solve_in_place_scratch::<f64>(1, par))
        .map_err(|e| faer_error("allocate its workspace", e))?;
    llt.solve_in_place_with_conj(
        Conj::No,
        MatMut::from_column_major_slice_mut(&mut x, a.n, 1),
        par,
        MemStack::new(&mut mem),
    );
    Ok((
        x,
        CholeskyInfo {
            ordering,
            factor_nonzeros: len,
            analysis_seconds,
            factor_seconds,
        },
    ))
}
