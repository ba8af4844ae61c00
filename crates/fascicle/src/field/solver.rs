//! The linear solvers (`amg`, `cholesky`, `jacobi`), one entry point and one report.

use serde::{Deserialize, Serialize};

use super::amg::{amg_cg, AmgInfo, AmgSettings};
use super::cholesky::{cholesky_solve, CholeskyInfo};
use super::csr::CsrMatrix;
use super::jacobi_cg::jacobi_cg;
use super::ordering::Ordering;
use crate::error::{Error, Result};
use crate::options::{Choice, OptionName};
use crate::progress::Progress;

/// Which linear solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// CG preconditioned by smoothed-aggregation AMG (`algebra_linear`): the default.
    #[default]
    Amg,
    /// Sparse Cholesky (faer) with a METIS ordering: exact, memory grows like `n^(4/3)`.
    Cholesky,
    /// Jacobi-preconditioned CG: no dependency, iterations grow like `1/h`.
    Jacobi,
}

crate::named_choices!(Solver, "solver", [
    Amg => "amg": "Conjugate gradients with smoothed-aggregation algebraic multigrid (fast; default)",
    Cholesky => "cholesky": "Sparse Cholesky with a METIS ordering (exact; memory grows quickly past ~300k nodes)",
    Jacobi => "jacobi": "Jacobi-preconditioned conjugate gradients (no dependency; slow on fine meshes)",
]);

/// Options of the linear solve.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LinearOptions {
    pub solver: Solver,
    /// Relative residual `||b - Ax|| / ||b||` at which the iterative solvers stop.
    pub tolerance: f64,
    pub max_iterations: usize,
    pub amg: AmgSettings,
    pub ordering: Ordering,
}

impl Default for LinearOptions {
    fn default() -> Self {
        LinearOptions {
            solver: Solver::Amg,
            tolerance: 1e-10,
            max_iterations: 10_000,
            amg: AmgSettings::default(),
            ordering: Ordering::Metis,
        }
    }
}

/// What a linear solve did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinearReport {
    pub solver: Solver,
    /// Krylov iterations (0 for Cholesky).
    pub iterations: usize,
    /// The true relative residual `||b - Ax|| / ||b||`, recomputed after solving.
    pub residual: f64,
    /// Preconditioner setup or factorisation seconds, and iteration or triangular-solve seconds.
    pub setup_seconds: f64,
    pub solve_seconds: f64,
    pub unknowns: usize,
    pub nonzeros: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amg: Option<AmgInfo>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cholesky: Option<CholeskyInfo>,
}

/// Solves the SPD system `a x = b` with the chosen solver. Errors when the options are out of
/// range, the solver fails, or an iterative solver does not reach the tolerance.
pub fn solve_system(
    a: &CsrMatrix,
    b: &[f64],
    options: &LinearOptions,
    progress: &dyn Progress,
) -> Result<(Vec<f64>, LinearReport)> {
    if !(options.tolerance.is_finite() && options.tolerance > 0.0 && options.tolerance < 1.0) {
        return Err(Error::input(format!(
            "the solver tolerance must be between 0 and 1, got {}",
            options.tolerance
        )));
    }
    let mut report = LinearReport {
        solver: options.solver,
        iterations: 0,
        residual: 0.0,
        setup_seconds: 0.0,
        solve_seconds: 0.0,
        unknowns: a.n,
        nonzeros: a.nnz(),
        amg: None,
        cholesky: None,
    };
    if a.n == 0 {
        return Ok((Vec::new(), report));
    }
    let t0 = std::time::Instant::now();
    let mut x = vec![0.0; a.n];
    let outcome = match options.solver {
        Solver::Jacobi => Some(jacobi_cg(
            a,
            b,
            &mut x,
            options.tolerance,
            options.max_iterations,
            progress,
        )?),
        Solver::Amg => {
            let (o, info, setup) = amg_cg(
                a,
                b,
                &mut x,
                options.tolerance,
                options.max_iterations,
                options.amg,
            )?;
            report.amg = Some(info);
            report.setup_seconds = setup;
            Some(o)
        }
        Solver::Cholesky => {
            let (sol, info) = cholesky_solve(a, b, options.ordering)?;
            x = sol;
            report.setup_seconds = info.analysis_seconds + info.factor_seconds;
            report.cholesky = Some(info);
            None
        }
    };
    report.solve_seconds = t0.elapsed().as_secs_f64() - report.setup_seconds;
    report.residual = a.relative_residual(&x, b);
    if let Some(o) = outcome {
        report.iterations = o.iterations;
        if !o.converged {
            return Err(Error::input(format!(
                "the {} solver did not reach the tolerance {:e} in {} iterations (relative \
                 residual {:.3e}); raise {}, loosen {} or use {} {}",
                options.solver.name(),
                options.tolerance,
                o.iterations,
                report.residual,
                OptionName::MaxIterations,
                OptionName::Tolerance,
                OptionName::Solver,
                if options.solver == Solver::Amg {
                    "cholesky"
                } else {
                    "amg"
                }
            )));
        }
    }
    if !report.residual.is_finite() {
        return Err(Error::input(
            "the solution is not finite: the mesh has degenerate elements",
        ));
    }
    Ok((x, report))
}
