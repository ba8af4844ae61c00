//! Fairing of a hole patch: its new vertices are moved so that the patch continues the shape
//! of the surrounding surface, after Liepa 2003, section 3.3.
//!
//! With the scale-dependent umbrella operator `U(x)_v = Σ_{u ∈ N(v)} w_vu x_u − x_v`, weights
//! `w_vu ∝ 1/|x_u − x_v|` summing to 1 (from the positions before fairing), over the surface
//! neighbours `N(v)` (patch and surrounding surface together), the patch's new vertices
//! minimise `Σ_v |U(x)_v|²` over the new vertices (harmonic: a membrane) or over the new and
//! the loop vertices (biharmonic: a thin plate, whose loop rows reach into the surrounding
//! surface, so the patch meets it with matching slope and follows its curvature). The loop and
//! the surface stay fixed. The normal equations are symmetric positive definite, solved per
//! coordinate by conjugate gradients (`algebra_linear`), so fairing is O(k^1.5)-ish for k new
//! vertices.

use std::collections::BTreeMap;

use algebra_linear::sparse::amgcl::{
    amg_setup, krylov_solve, AmgParams, KrylovMethod, SolverParams,
};
use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::patch::Patch;

/// How hole patches are faired.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Fairing {
    /// Leave the refined patch as triangulated.
    None,
    /// Minimise the umbrella operator at the new vertices (a membrane).
    Harmonic,
    /// Minimise it at the new and the loop vertices (a thin plate, Liepa's choice).
    #[default]
    Biharmonic,
}

/// A surface neighbour of a loop vertex: another loop vertex, or a fixed point of the
/// surrounding surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Neighbour {
    /// Loop vertex (local index).
    Loop(u32),
    /// A surface vertex that is not on the loop.
    Fixed(DVec3),
}

/// Systems up to this size are solved by plain CG; larger ones with an AMG preconditioner.
const PLAIN_CG_LIMIT: usize = 2000;

/// Fairs the new vertices of `patch` (see the module doc). `surface[i]` lists the surface
/// neighbours of loop vertex `i` (outside the patch). Returns an error message when the solver
/// fails; the patch is then unchanged.
pub fn fair_patch(
    patch: &mut Patch,
    surface: &[Vec<Neighbour>],
    fairing: Fairing,
) -> Result<(), String> {
    let nb = patch.boundary;
    let k = patch.interior_vertices();
    if k == 0 || fairing == Fairing::None {
        return Ok(());
    }
    let neighbours = neighbour_lists(patch, surface);
    let rows: Vec<usize> = match fairing {
        Fairing::Biharmonic => (0..patch.positions.len()).collect(),
        _ => (nb..patch.positions.len()).collect(),
    };
    // Normal equations A x = b of the least-squares rows.
    let mut matrix: BTreeMap<(usize, usize), f64> = BTreeMap::new();
    let mut rhs = vec![DVec3::ZERO; k];
    for &r in &rows {
        let list = &neighbours[r];
        if list.is_empty() {
            continue;
        }
        // Scale-dependent umbrella weights 1/|e|, normalised (Liepa's choice; robust to
        // uneven edge lengths), from the positions before fairing.
        let here = patch.positions[r];
        let inverse: Vec<f64> = list
            .iter()
            .map(|n| {
                let p = match *n {
                    Neighbour::Loop(v) => patch.positions[v as usize],
                    Neighbour::Fixed(p) => p,
                };
                1.0 / here.distance(p).max(f64::MIN_POSITIVE)
            })
            .collect();
        let total: f64 = inverse.iter().sum();
        let mut unknown: Vec<(usize, f64)> = Vec::new();
        let mut fixed = DVec3::ZERO;
        let mut add = |v: usize, c: f64, fixed: &mut DVec3| {
            if v >= nb {
                unknown.push((v - nb, c));
            } else {
                *fixed += c * patch.positions[v];
            }
        };
        add(r, -1.0, &mut fixed);
        for (n, w) in list.iter().zip(&inverse) {
            let w = w / total;
            match *n {
                Neighbour::Loop(v) => add(v as usize, w, &mut fixed),
                Neighbour::Fixed(p) => fixed += w * p,
            }
        }
        for &(i, ci) in &unknown {
            for &(j, cj) in &unknown {
                *matrix.entry((i, j)).or_insert(0.0) += ci * cj;
            }
            rhs[i] -= ci * fixed;
        }
    }
    let solved = solve(k, &matrix, &rhs, &patch.positions[nb..])?;
    patch.positions[nb..].copy_from_slice(&solved);
    Ok(())
}

/// Per patch vertex, its neighbours: patch neighbours as `Loop(local)` (new vertices too),
/// plus the surface neighbours of loop vertices; sorted, without repeats.
fn neighbour_lists(patch: &Patch, surface: &[Vec<Neighbour>]) -> Vec<Vec<Neighbour>> {
    let mut local: Vec<Vec<u32>> = vec![Vec::new(); patch.positions.len()];
    for t in &patch.triangles {
        for r in 0..3 {
            let (a, b) = (t[r], t[(r + 1) % 3]);
            local[a as usize].push(b);
            local[b as usize].push(a);
        }
    }
    local
        .into_iter()
        .enumerate()
        .map(|(v, mut list)| {
            let mut fixed = Vec::new();
            if let Some(extra) = surface.get(v).filter(|_| v < patch.boundary) {
                for n in extra {
                    match *n {
                        Neighbour::Loop(u) => list.push(u),
                        Neighbour::Fixed(p) => fixed.push(Neighbour::Fixed(p)),
                    }
                }
            }
            list.sort_unstable();
            list.dedup();
            let mut out: Vec<Neighbour> = list.into_iter().map(Neighbour::Loop).collect();
            out.extend(fixed);
            out
        })
        .collect()
}

/// Solves the SPD system per coordinate from the initial guess `start`.
fn solve(
    k: usize,
    matrix: &BTreeMap<(usize, usize), f64>,
    rhs: &[DVec3],
    start: &[DVec3],
) -> Result<Vec<DVec3>, String> {
    let mut row_ptr = vec![0usize; k + 1];
    let mut col_idx = Vec::with_capacity(matrix.len());
    let mut values = Vec::with_capacity(matrix.len());
    for (&(i, j), &v) in matrix {
        row_ptr[i + 1] += 1;
        col_idx.push(j);
        values.push(v);
    }
    for i in 0..k {
        row_ptr[i + 1] += row_ptr[i];
    }
    let params = (k > PLAIN_CG_LIMIT).then(AmgParams::default);
    let mut amg = amg_setup(&row_ptr, &col_idx, &values, params)
        .map_err(|e| format!("fairing system setup failed: {e}"))?;
    let scale = rhs
        .iter()
        .map(|r| r.abs().max_element())
        .fold(0.0, f64::max);
    let mut out = start.to_vec();
    for axis in 0..3 {
        let b: Vec<f64> = rhs.iter().map(|r| r[axis]).collect();
        let mut x: Vec<f64> = start.iter().map(|p| p[axis]).collect();
        let report = krylov_solve(
            KrylovMethod::Cg,
            &mut amg,
            &b,
            &mut x,
            SolverParams {
                max_iterations: 20 * k + 200,
                tolerance: 1e-12,
                absolute_tolerance: 1e-14 * scale,
                ..SolverParams::default()
            },
        )
        .map_err(|e| format!("fairing solve failed: {e}"))?;
        if !report.converged || x.iter().any(|v| !v.is_finite()) {
            return Err(format!(
                "fairing did not converge (relative residual {:.2e} after {} iterations)",
                report.relative_residual, report.iterations
            ));
        }
        for (p, v) in out.iter_mut().zip(x) {
            p[axis] = v;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::super::mwt::minimum_weight_triangulation;
    use super::super::refine_patch::refine_patch;
    use super::*;

    /// A hole of radius `r` in the sphere of radius `big` about the origin: the loop, its
    /// apexes and the surface ring around it (one ring of points a little farther out).
    fn spherical_hole(n: usize, r: f64, big: f64) -> (Vec<DVec3>, Vec<DVec3>, Vec<Vec<Neighbour>>) {
        let on_sphere = |rho: f64, a: f64| {
            let z = (big * big - rho * rho).sqrt();
            DVec3::new(rho * a.cos(), rho * a.sin(), z)
        };
        let step = std::f64::consts::TAU / n as f64;
        let points: Vec<DVec3> = (0..n).map(|i| on_sphere(r, -(i as f64) * step)).collect();
        let outer = |i: usize| on_sphere(1.25 * r, -(i as f64 + 0.5) * step);
        let apex = (0..n).map(outer).collect();
        let surface = (0..n)
            .map(|i| {
                let prev = (i + n - 1) % n;
                vec![
                    Neighbour::Loop(((i + 1) % n) as u32),
                    Neighbour::Loop(prev as u32),
                    Neighbour::Fixed(outer(i)),
                    Neighbour::Fixed(outer(prev)),
                    Neighbour::Fixed(on_sphere(1.5 * r, -(i as f64) * step)),
                ]
            })
            .collect();
        (points, apex, surface)
    }

    #[test]
    fn biharmonic_patch_follows_the_sphere_and_harmonic_stays_flatter() {
        let (n, r, big) = (24, 4.0, 10.0);
        let (points, apex, surface) = spherical_hole(n, r, big);
        let h = points[0].distance(points[1]);
        let mut base = minimum_weight_triangulation(&points, &apex, |_, _| false).unwrap();
        refine_patch(&mut base, &vec![h; n], |_, _| false, 10_000);
        assert!(base.interior_vertices() > 5);
        let deviation = |p: &Patch| {
            p.positions[p.boundary..]
                .iter()
                .map(|q| (q.length() - big).abs())
                .fold(0.0, f64::max)
        };
        let flat = deviation(&base);
        let mut thin_plate = base.clone();
        fair_patch(&mut thin_plate, &surface, Fairing::Biharmonic).unwrap();
        let mut membrane = base.clone();
        fair_patch(&mut membrane, &surface, Fairing::Harmonic).unwrap();
        let (d_bi, d_harm) = (deviation(&thin_plate), deviation(&membrane));
        // The cap of the sphere over the hole rises by big - sqrt(big² - r²) = 0.835.
        assert!(flat > 0.5, "unfaired patch is flat: {flat}");
        // With a single ring of surface around the loop, the thin plate recovers more than half
        // of the bulge (the full-mesh test is in `repair::tests`).
        assert!(d_bi < 0.5 * flat, "thin plate deviates {d_bi} of {flat}");
        assert!(d_bi < d_harm, "{d_bi} vs {d_harm}");
        let mut unchanged = base.clone();
        fair_patch(&mut unchanged, &surface, Fairing::None).unwrap();
        assert_eq!(unchanged, base);
    }
}
