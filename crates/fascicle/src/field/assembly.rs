//! P1 (linear tetrahedron) finite-element assembly of the Laplace operator
//! `-div(sigma grad u) = 0` into CSR, with Dirichlet rows and columns eliminated symmetrically.
//!
//! The element stiffness of tet `t` is `K_ab = sigma_t |t| grad(l_a) . grad(l_b)` with `l_a`
//! its barycentric coordinates (Zienkiewicz & Taylor, *The Finite Element Method*, vol. 1,
//! ch. 3). Only the free (non-Dirichlet) nodes are unknowns: row `i` of the reduced system is
//! `sum_{j free} K_ij u_j = f_i - sum_{j fixed} K_ij g_j`, which keeps the matrix symmetric
//! positive definite when every mesh component holds a fixed node.
//!
//! Determinism: rows are assembled in parallel, but each row sums its contributions in a fixed
//! order (incident tets ascending, then corners in tet order), so the matrix and right-hand side
//! are the same bytes for any thread count. Cost: O(tets) work, O(nnz) memory.

use glam::DVec3;
use rayon::prelude::*;

use super::csr::{CsrMatrix, CHUNK};
use super::incidence::NodeTets;

/// Marker in [`ReducedSystem::node_to_free`] for a node that is not an unknown.
pub const NOT_FREE: u32 = u32::MAX;

/// Gradients of the four barycentric coordinates of tet `abcd` and its signed volume.
/// The gradients are constant over the tet; `None` when the volume is not positive and finite.
#[inline]
pub fn barycentric_gradients(p: [DVec3; 4]) -> Option<([DVec3; 4], f64)> {
    let e1 = p[1] - p[0];
    let e2 = p[2] - p[0];
    let e3 = p[3] - p[0];
    let vol6 = e1.dot(e2.cross(e3));
    if !(vol6 > 0.0 && vol6.is_finite()) {
        return None;
    }
    let g1 = e2.cross(e3) / vol6;
    let g2 = e3.cross(e1) / vol6;
    let g3 = e1.cross(e2) / vol6;
    Some(([-(g1 + g2 + g3), g1, g2, g3], vol6 / 6.0))
}

/// The linear system over the free nodes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReducedSystem {
    /// Symmetric positive (semi-)definite stiffness over the free nodes, both triangles stored.
    pub matrix: CsrMatrix,
    /// Right-hand side: the nodal loads minus the coupling to the fixed values.
    pub rhs: Vec<f64>,
    /// Free index to node index, ascending.
    pub free: Vec<u32>,
    /// Node index to free index, or [`NOT_FREE`].
    pub node_to_free: Vec<u32>,
}

impl ReducedSystem {
    /// The full nodal vector from a solution over the free nodes and the fixed values
    /// (nodes that are neither get `fill`).
    pub fn expand(&self, x: &[f64], fixed: &[Option<f64>], fill: f64) -> Vec<f64> {
        self.node_to_free
            .iter()
            .zip(fixed)
            .map(|(&k, f)| match (k, f) {
                (NOT_FREE, Some(g)) => *g,
                (NOT_FREE, None) => fill,
                (k, _) => x[k as usize],
            })
            .collect()
    }
}

/// What the assembly needs: the mesh arrays and, per tet, its conductivity.
#[derive(Debug, Clone, Copy)]
pub struct AssemblyInput<'a> {
    pub nodes: &'a [DVec3],
    pub tets: &'a [[u32; 4]],
    pub incidence: &'a NodeTets,
    /// One conductivity per tet (`1.0` for a homogeneous body).
    pub conductivity: &'a [f64],
    /// Per node: `Some(value)` for a Dirichlet node, `None` for an unknown.
    pub fixed: &'a [Option<f64>],
    /// Per node Neumann load `int_Gamma q phi_i` (empty for none).
    pub load: &'a [f64],
}

/// One assembled row: its sorted columns and values and its right-hand side.
struct Row {
    cols: Vec<usize>,
    vals: Vec<f64>,
    rhs: f64,
}

/// Assembles the reduced system. Nodes that belong to no tet are not unknowns (they stay
/// [`NOT_FREE`]); tets must be positively oriented (checked by [`crate::TetMesh::validate`];
/// a degenerate tet contributes nothing). O(tets) work, parallel and deterministic.
pub fn assemble(input: &AssemblyInput) -> ReducedSystem {
    let n = input.nodes.len();
    let mut node_to_free = vec![NOT_FREE; n];
    let mut free = Vec::new();
    for (v, slot) in node_to_free.iter_mut().enumerate() {
        if input.fixed[v].is_none() && !input.incidence.of(v).is_empty() {
            *slot = free.len() as u32;
            free.push(v as u32);
        }
    }
    let chunks: Vec<Vec<Row>> = free
        .par_chunks(CHUNK)
        .map(|vs| {
            vs.iter()
                .map(|&v| assemble_row(input, &node_to_free, v as usize))
                .collect()
        })
        .collect();
    let nnz: usize = chunks.iter().flatten().map(|r| r.cols.len()).sum();
    let mut matrix = CsrMatrix {
        n: free.len(),
        row_ptr: Vec::with_capacity(free.len() + 1),
        col_idx: Vec::with_capacity(nnz),
        values: Vec::with_capacity(nnz),
    };
    let mut rhs = Vec::with_capacity(free.len());
    matrix.row_ptr.push(0);
    for row in chunks.into_iter().flatten() {
        matrix.col_idx.extend_from_slice(&row.cols);
        matrix.values.extend_from_slice(&row.vals);
        matrix.row_ptr.push(matrix.col_idx.len());
        rhs.push(row.rhs);
    }
    ReducedSystem {
        matrix,
        rhs,
        free,
        node_to_free,
    }
}

/// Row of node `v`: columns from the free corners of its tets, values summed in tet order.
fn assemble_row(input: &AssemblyInput, node_to_free: &[u32], v: usize) -> Row {
    let tets = input.incidence.of(v);
    let mut cols: Vec<usize> = Vec::with_capacity(4 * tets.len());
    for &t in tets {
        for &c in &input.tets[t as usize] {
            let k = node_to_free[c as usize];
            if k != NOT_FREE {
                cols.push(k as usize);
            }
        }
    }
    cols.sort_unstable();
    cols.dedup();
    let mut vals = vec![0.0; cols.len()];
    let mut rhs = input.load.get(v).copied().unwrap_or(0.0);
    for &t in tets {
        let tet = input.tets[t as usize];
        let p = tet.map(|c| input.nodes[c as usize]);
        let Some((g, vol)) = barycentric_gradients(p) else {
            continue;
        };
        let Some(a) = tet.iter().position(|&c| c as usize == v) else {
            continue;
        };
        let s = input.conductivity[t as usize] * vol;
        for (b, &c) in tet.iter().enumerate() {
            let kab = s * g[a].dot(g[b]);
            match input.fixed[c as usize] {
                Some(value) => rhs -= kab * value,
                None => {
                    let k = node_to_free[c as usize] as usize;
                    if let Ok(pos) = cols.binary_search(&k) {
                        vals[pos] += kab;
                    }
                }
            }
        }
    }
    Row { cols, vals, rhs }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::geom::Label;
    use crate::volume::structured::box_mesh;
    use crate::volume::TetMesh;

    /// The system of `mesh` with per-tet `conductivity`, the `fixed` nodes and no load.
    pub(crate) fn assemble_unloaded(
        mesh: &TetMesh,
        conductivity: &[f64],
        fixed: &[Option<f64>],
    ) -> ReducedSystem {
        assemble(&AssemblyInput {
            nodes: &mesh.nodes,
            tets: &mesh.tets,
            incidence: &NodeTets::new(mesh.nodes.len(), &mesh.tets),
            conductivity,
            fixed,
            load: &[],
        })
    }

    #[test]
    fn barycentric_gradients_reproduce_linear_functions() {
        let p = [
            DVec3::new(0.1, 0.0, 0.0),
            DVec3::new(1.0, 0.2, 0.0),
            DVec3::new(0.0, 1.0, 0.3),
            DVec3::new(0.2, 0.1, 1.0),
        ];
        let (g, vol) = barycentric_gradients(p).unwrap();
        assert!((vol - crate::volume::tet_signed_volume(p[0], p[1], p[2], p[3])).abs() < 1e-15);
        // grad of f(x) = c . x interpolated exactly is c.
        let c = DVec3::new(0.3, -1.2, 2.5);
        let grad: DVec3 = (0..4).map(|i| g[i] * c.dot(p[i])).sum();
        assert!((grad - c).length() < 1e-13);
        assert!(barycentric_gradients([p[0], p[2], p[1], p[3]]).is_none());
    }

    #[test]
    fn stiffness_rows_sum_to_zero_and_matrix_is_symmetric() {
        let m = box_mesh(DVec3::ZERO, DVec3::new(1.0, 2.0, 1.5), [3, 4, 2], |_| {
            Label::Free
        });
        let sys = assemble_unloaded(&m, &vec![1.0; m.tets.len()], &vec![None; m.nodes.len()]);
        let a = &sys.matrix;
        assert_eq!(a.n, m.nodes.len());
        for i in 0..a.n {
            let (c, v) = a.row(i);
            assert!(
                v.iter().sum::<f64>().abs() < 1e-12,
                "row {i} sums to nonzero"
            );
            for (&j, &x) in c.iter().zip(v) {
                let (cj, vj) = a.row(j);
                let k = cj.binary_search(&i).unwrap();
                assert_eq!(x.to_bits(), vj[k].to_bits(), "asymmetric at {i},{j}");
            }
        }
        // Energy of a linear function u = c.x is |c|^2 * volume.
        let cvec = DVec3::new(1.0, -2.0, 0.5);
        let u: Vec<f64> = m.nodes.iter().map(|p| cvec.dot(*p)).collect();
        let mut au = vec![0.0; a.n];
        a.mul_vec(&u, &mut au);
        let energy: f64 = u.iter().zip(&au).map(|(x, y)| x * y).sum();
        assert!((energy - cvec.length_squared() * 3.0).abs() < 1e-10);
    }

    #[test]
    fn assembly_is_identical_for_any_thread_count() {
        let m = box_mesh(DVec3::ZERO, DVec3::ONE, [12, 12, 12], |_| Label::Free);
        let sigma = vec![2.0; m.tets.len()];
        let fixed: Vec<Option<f64>> = m
            .nodes
            .iter()
            .map(|p| (p.z == 0.0).then_some(p.x))
            .collect();
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| assemble_unloaded(&m, &sigma, &fixed))
        };
        let (a, b) = (run(1), run(3));
        assert_eq!(a, b);
        assert_eq!(a.matrix.n, 13 * 13 * 12);
    }
}
