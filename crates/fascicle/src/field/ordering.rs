//! Fill-reducing orderings for the sparse Cholesky factorisation.
//!
//! In 3D the approximate-minimum-degree ordering (faer's default) fills far more than nested
//! dissection, whose separators of a mesh with `n` nodes have `O(n^(2/3))` nodes and give
//! `O(n^(4/3))` factor entries (George 1973; Lipton, Rose & Tarjan 1979). fascicle uses METIS's
//! multilevel nested dissection (`METIS_NodeND`, Karypis & Kumar 1998) through `metis-sys`,
//! which builds its vendored C source. Measured on box meshes (benchmark `solve`): 100k tets
//! (18.6k unknowns) METIS 4.8M factor entries vs AMD 7.5M; 1M tets (171k unknowns) METIS
//! 108.8M entries, 1.16 GB peak, 14 CPU-s vs AMD 214.0M, 1.95 GB, 33 CPU-s. METIS is kept.

use serde::Serialize;

use super::csr::CsrMatrix;
use crate::error::{Error, Result};
use crate::options::OptionName;

/// Which fill-reducing ordering the Cholesky solver uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Ordering {
    /// METIS multilevel nested dissection (the default).
    #[default]
    Metis,
    /// faer's approximate minimum degree.
    Amd,
}

/// A permutation: `forward[new] = old`, `inverse[old] = new`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Permutation {
    pub forward: Vec<usize>,
    pub inverse: Vec<usize>,
}

/// METIS nested-dissection ordering of the symmetric matrix `a` (its off-diagonal pattern is
/// the graph). Deterministic (METIS's fixed default seed). Errors when the graph is too big for
/// 32-bit METIS indices or METIS fails. About O(nnz log n).
pub fn metis_ordering(a: &CsrMatrix) -> Result<Permutation> {
    let n = a.n;
    let too_big = || {
        Error::Limit(format!(
            "the system has {n} unknowns and {} entries, too many for METIS's 32-bit indices; \
             use {} amg",
            a.nnz(),
            OptionName::Solver
        ))
    };
    let mut xadj: Vec<i32> = Vec::with_capacity(n + 1);
    let mut adjncy: Vec<i32> = Vec::with_capacity(a.nnz().saturating_sub(n));
    xadj.push(0);
    for i in 0..n {
        let (cols, _) = a.row(i);
        for &j in cols {
            if j != i {
                adjncy.push(i32::try_from(j).map_err(|_| too_big())?);
            }
        }
        xadj.push(i32::try_from(adjncy.len()).map_err(|_| too_big())?);
    }
    let mut nvtxs = i32::try_from(n).map_err(|_| too_big())?;
    let mut perm = vec![0i32; n];
    let mut iperm = vec![0i32; n];
    if n == 0 {
        return Ok(Permutation {
            forward: Vec::new(),
            inverse: Vec::new(),
        });
    }
    // SAFETY: METIS_NodeND reads `nvtxs`, `xadj` (nvtxs + 1 entries) and `adjncy` (xadj[n]
    // entries, all in 0..nvtxs, as built above from a square CSR matrix), takes null vertex
    // weights and options (defaults), and writes nvtxs entries into `perm` and `iperm`, which
    // have that length. No pointer outlives the call.
    let status = unsafe {
        metis_sys::METIS_NodeND(
            &mut nvtxs,
            xadj.as_mut_ptr(),
            adjncy.as_mut_ptr(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            perm.as_mut_ptr(),
            iperm.as_mut_ptr(),
        )
    };
    if status != metis_sys::rstatus_et_METIS_OK {
        return Err(Error::input(format!(
            "METIS could not order the system (status {status}); use {} amg",
            OptionName::Solver
        )));
    }
    let to_usize = |v: Vec<i32>| -> Result<Vec<usize>> {
        v.into_iter()
            .map(|x| usize::try_from(x).ok().filter(|&x| x < n))
            .collect::<Option<Vec<usize>>>()
            .ok_or_else(|| Error::input("METIS returned an invalid permutation"))
    };
    let p = Permutation {
        forward: to_usize(perm)?,
        inverse: to_usize(iperm)?,
    };
    if p.forward
        .iter()
        .enumerate()
        .any(|(new, &old)| p.inverse[old] != new)
    {
        return Err(Error::input(format!(
            "METIS returned inconsistent permutations; use {} amg",
            OptionName::Solver
        )));
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metis_returns_inverse_permutations() {
        // A 2D 5-point grid Laplacian pattern, 20 x 20.
        let k = 20;
        let mut a = CsrMatrix {
            n: k * k,
            row_ptr: vec![0],
            ..Default::default()
        };
        for i in 0..k {
            for j in 0..k {
                let mut cols = vec![i * k + j];
                if i > 0 {
                    cols.push((i - 1) * k + j);
                }
                if i + 1 < k {
                    cols.push((i + 1) * k + j);
                }
                if j > 0 {
                    cols.push(i * k + j - 1);
                }
                if j + 1 < k {
                    cols.push(i * k + j + 1);
                }
                cols.sort_unstable();
                a.values.extend(cols.iter().map(|_| 1.0));
                a.col_idx.extend(cols);
                a.row_ptr.push(a.col_idx.len());
            }
        }
        let p = metis_ordering(&a).unwrap();
        for (new, &old) in p.forward.iter().enumerate() {
            assert_eq!(p.inverse[old], new);
        }
        assert_eq!(p, metis_ordering(&a).unwrap(), "deterministic");
    }
}
