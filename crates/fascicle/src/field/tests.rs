//! Acceptance tests of the field stage: exactness on linear fields, convergence on a
//! manufactured solution, the concentric-spheres solution, solver agreement, AMG scaling,
//! component and flux checks.

use glam::DVec3;

use super::assembly::tests::assemble_unloaded;
use super::gradient::{boundary_nodes, cell_gradients, recover_gradient, Recovery};
use super::incidence::NodeTets;
use super::solver::{solve_system, LinearOptions};
use super::*;
use crate::geom::Label;
use crate::volume::structured::box_mesh;
use crate::volume::topology::boundary_faces;
use crate::volume::{tet_signed_volume, TetMesh};
use crate::Silent;

/// A mesh from nodes and tets (re-oriented positive), boundary faces labelled by centroid.
pub(crate) fn labelled_mesh(
    nodes: Vec<DVec3>,
    mut tets: Vec<[u32; 4]>,
    label: impl Fn(DVec3) -> Label,
) -> TetMesh {
    for t in &mut tets {
        let [a, b, c, d] = t.map(|v| nodes[v as usize]);
        if tet_signed_volume(a, b, c, d) < 0.0 {
            t.swap(2, 3);
        }
    }
    let (faces, labels): (Vec<[u32; 3]>, Vec<Label>) = boundary_faces(&tets)
        .into_iter()
        .map(|(f, _)| {
            let c = f.iter().map(|&v| nodes[v as usize]).sum::<DVec3>() / 3.0;
            (f, label(c))
        })
        .unzip();
    TetMesh::with_labels(nodes, tets, faces, labels)
}

/// Keeps the tets of `m` for which `keep(centroid)` holds and drops unused nodes.
pub(crate) fn keep_tets(m: &TetMesh, keep: impl Fn(DVec3) -> bool) -> (Vec<DVec3>, Vec<[u32; 4]>) {
    let mut map = vec![u32::MAX; m.nodes.len()];
    let mut nodes = Vec::new();
    let mut tets = Vec::new();
    for t in 0..m.tets.len() {
        let c = m.corners(t).iter().sum::<DVec3>() / 4.0;
        if !keep(c) {
            continue;
        }
        tets.push(m.tets[t].map(|v| {
            if map[v as usize] == u32::MAX {
                map[v as usize] = nodes.len() as u32;
                nodes.push(m.nodes[v as usize]);
            }
            map[v as usize]
        }));
    }
    (nodes, tets)
}

/// Deterministic pseudo-random numbers in [-1, 1] (a 64-bit LCG).
pub(crate) fn noise(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// Moves every interior node by up to `amount` times the cell size `h` in each direction.
pub(crate) fn jitter(m: &mut TetMesh, h: f64, amount: f64, seed: u64) {
    let on = boundary_nodes(m.nodes.len(), &m.tets);
    let mut r = noise(seed);
    for (p, b) in m.nodes.iter_mut().zip(on) {
        let d = DVec3::new(r(), r(), r()) * amount * h;
        if !b {
            *p += d;
        }
    }
    m.validate().unwrap();
}

pub(crate) const L: f64 = 2.0;

fn caps(c: DVec3) -> Label {
    if c.z > L - 1e-9 {
        Label::Origin
    } else if c.z < 1e-9 {
        Label::Insertion
    } else {
        Label::Free
    }
}

fn z_box(n: usize) -> TetMesh {
    box_mesh(DVec3::ZERO, DVec3::new(1.0, 1.0, L), [n, n, 2 * n], caps)
}

/// A cylinder of radius 1 and length L: a box mesh of [-1,1]^2 x [0,L] with its cross-section
/// mapped radially from the square onto the disc.
pub(crate) fn cylinder(n: usize) -> TetMesh {
    let m = box_mesh(
        DVec3::new(-1.0, -1.0, 0.0),
        DVec3::new(1.0, 1.0, L),
        [n, n, n],
        |_| Label::Free,
    );
    let nodes = m
        .nodes
        .iter()
        .map(|p| {
            let r = p.x.hypot(p.y);
            let s = p.x.abs().max(p.y.abs());
            if r > 0.0 {
                DVec3::new(p.x * s / r, p.y * s / r, p.z)
            } else {
                *p
            }
        })
        .collect();
    labelled_mesh(nodes, m.tets, caps)
}

fn options(solver: Solver) -> SolveOptions {
    SolveOptions {
        solver,
        tolerance: 1e-13,
        ..Default::default()
    }
}

fn assert_linear_in_z(f: &Field) {
    for (p, u) in f.mesh.nodes.iter().zip(&f.potential) {
        assert!((u - p.z / L).abs() <= 1e-10, "u({p}) = {u}");
    }
    let exact = DVec3::new(0.0, 0.0, 1.0 / L);
    for g in f.cell_gradient.iter().chain(&f.gradient) {
        assert!(
            (*g - exact).length() <= 1e-10 * exact.length(),
            "gradient {g}"
        );
    }
    for t in 0..f.mesh.tets.len() {
        assert!((f.cell_fiber(t, 1.0) - DVec3::NEG_Z).length() < 1e-9);
    }
}

#[test]
fn box_potential_is_linear_in_z_on_any_mesh_size() {
    for n in [1, 2, 3, 5] {
        for solver in [Solver::Amg, Solver::Cholesky, Solver::Jacobi] {
            let (f, r) = solve(z_box(n), &options(solver), &Silent).unwrap();
            assert_linear_in_z(&f);
            assert!(r.residual < 1e-12, "{solver:?} n={n}: {}", r.residual);
        }
    }
}

#[test]
fn jittered_box_potential_is_still_linear_in_z() {
    for n in [3, 6] {
        let mut m = z_box(n);
        jitter(&mut m, 1.0 / n as f64, 0.2, n as u64);
        let (f, _) = solve(m, &options(Solver::Amg), &Silent).unwrap();
        assert_linear_in_z(&f);
    }
}

#[test]
fn cylinder_with_flat_caps_has_potential_linear_in_z() {
    for n in [2, 5, 8] {
        let m = cylinder(n);
        let exact = std::f64::consts::PI * L;
        assert!(
            n < 5 || (m.volume() - exact).abs() < 0.03 * exact,
            "{}",
            m.volume()
        );
        let (f, _) = solve(m, &options(Solver::Amg), &Silent).unwrap();
        assert_linear_in_z(&f);
    }
}

#[test]
fn solving_beside_other_work_gives_the_same_field_and_hands_that_work_the_mesh() {
    let (alone, alone_report) = solve(cylinder(5), &options(Solver::Amg), &Silent).unwrap();
    let beside = || {
        solve_beside(cylinder(5), &options(Solver::Amg), &Silent, |m| {
            m.tets.len()
        })
    };
    // In pools of one and two threads (sequential, a join) and from outside any (a thread).
    for threads in [Some(1), Some(2), None] {
        let (field, report, tets) = match threads {
            Some(n) => rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(beside),
            None => beside(),
        }
        .unwrap();
        assert_eq!(tets, alone.mesh.tets.len());
        assert_eq!(field.potential, alone.potential);
        assert_eq!(field.gradient, alone.gradient);
        assert_eq!(field.cell_gradient, alone.cell_gradient);
        assert_eq!(report.iterations, alone_report.iterations);
    }
}

/// The harmonic u = sin(x) sinh(y) + x^2 - z^2 + xyz and its gradient.
fn harmonic(p: DVec3) -> f64 {
    p.x.sin() * p.y.sinh() + p.x * p.x - p.z * p.z + p.x * p.y * p.z
}

fn harmonic_gradient(p: DVec3) -> DVec3 {
    DVec3::new(
        p.x.cos() * p.y.sinh() + 2.0 * p.x + p.y * p.z,
        p.x.sin() * p.y.cosh() + p.x * p.z,
        -2.0 * p.z + p.x * p.y,
    )
}

/// The P1 solution on `m` with Dirichlet data `harmonic` on every boundary node.
fn manufactured(m: &TetMesh, solver: Solver) -> (Vec<f64>, usize) {
    let on = boundary_nodes(m.nodes.len(), &m.tets);
    let fixed: Vec<Option<f64>> = m
        .nodes
        .iter()
        .zip(&on)
        .map(|(p, &b)| b.then(|| harmonic(*p)))
        .collect();
    let sys = assemble_unloaded(m, &vec![1.0; m.tets.len()], &fixed);
    let opts = LinearOptions {
        solver,
        tolerance: 1e-12,
        ..Default::default()
    };
    let (x, rep) = solve_system(&sys.matrix, &sys.rhs, &opts, &Silent).unwrap();
    (sys.expand(&x, &fixed, 0.0), rep.iterations)
}

/// Degree-2 four-point rule on a tet: barycentric points (a, b, b, b) and permutations.
const QA: f64 = 0.585_410_196_624_968_5;
const QB: f64 = 0.138_196_601_125_010_5;

/// L2 error of u_h and H1-seminorm error of its gradient against the harmonic solution.
fn errors(m: &TetMesh, u: &[f64]) -> (f64, f64) {
    let g = cell_gradients(&m.nodes, &m.tets, u);
    let (mut l2, mut h1) = (0.0, 0.0);
    for (t, gt) in g.iter().enumerate() {
        let p = m.corners(t);
        let vals = m.tets[t].map(|v| u[v as usize]);
        let w = m.tet_volume(t) / 4.0;
        for q in 0..4 {
            let bary: [f64; 4] = std::array::from_fn(|i| if i == q { QA } else { QB });
            let x: DVec3 = (0..4).map(|i| p[i] * bary[i]).sum();
            let uh: f64 = (0..4).map(|i| vals[i] * bary[i]).sum();
            l2 += w * (uh - harmonic(x)).powi(2);
            h1 += w * (*gt - harmonic_gradient(x)).length_squared();
        }
    }
    (l2.sqrt(), h1.sqrt())
}

#[test]
fn manufactured_solution_converges_at_second_order_in_l2_and_first_in_h1() {
    let mut prev: Option<(f64, f64)> = None;
    for n in [4, 8, 16] {
        let m = box_mesh(DVec3::ZERO, DVec3::ONE, [n, n, n], |_| Label::Free);
        let (u, _) = manufactured(&m, Solver::Amg);
        let (l2, h1) = errors(&m, &u);
        eprintln!("manufactured n={n}: L2 error {l2:.3e}, H1 error {h1:.3e}");
        if let Some((pl2, ph1)) = prev {
            let (rl2, rh1) = ((pl2 / l2).log2(), (ph1 / h1).log2());
            eprintln!("  rates: L2 {rl2:.2}, H1 {rh1:.2}");
            assert!(rl2 >= 1.9, "L2 rate {rl2} at n={n} ({pl2} -> {l2})");
            assert!(rh1 >= 0.9, "H1 rate {rh1} at n={n} ({ph1} -> {h1})");
        }
        prev = Some((l2, h1));
    }
}

/// Root-mean-square nodal error of a recovered gradient against the harmonic gradient.
fn recovery_error(m: &TetMesh, u: &[f64], method: Recovery) -> f64 {
    let inc = NodeTets::new(m.nodes.len(), &m.tets);
    let cell = cell_gradients(&m.nodes, &m.tets, u);
    let g = recover_gradient(&m.nodes, &m.tets, &inc, &cell, method);
    let sum: f64 = m
        .nodes
        .iter()
        .zip(&g)
        .map(|(p, g)| (*g - harmonic_gradient(*p)).length_squared())
        .sum();
    (sum / m.nodes.len() as f64).sqrt()
}

#[test]
fn patch_recovery_beats_averaging_and_converges() {
    for jittered in [false, true] {
        let mut prev: Option<[f64; 2]> = None;
        for n in [4, 8, 16] {
            let mut m = box_mesh(DVec3::ZERO, DVec3::ONE, [n, n, n], |_| Label::Free);
            if jittered {
                jitter(&mut m, 1.0 / n as f64, 0.15, 7 + n as u64);
            }
            let (u, _) = manufactured(&m, Solver::Cholesky);
            let e = [Recovery::Average, Recovery::Patch].map(|r| recovery_error(&m, &u, r));
            eprintln!(
                "recovery jittered={jittered} n={n}: average {:.3e}, patch {:.3e}{}",
                e[0],
                e[1],
                prev.map(|p| format!(
                    " (rates {:.2}, {:.2})",
                    (p[0] / e[0]).log2(),
                    (p[1] / e[1]).log2()
                ))
                .unwrap_or_default()
            );
            assert!(e[1] < e[0], "patch {} vs average {}", e[1], e[0]);
            if let Some(p) = prev {
                assert!((p[1] / e[1]).log2() > 1.0, "patch rate at n={n}");
            }
            prev = Some(e);
        }
    }
}

/// The part of the box mesh of [-1,1]^3 between the cubes |x|_inf = 1/2 and 1, mapped
/// radially onto the spherical shell r0 <= |x| <= r1; inner faces origin, outer insertion.
fn shell(n: usize, r0: f64, r1: f64) -> TetMesh {
    let m = box_mesh(DVec3::splat(-1.0), DVec3::ONE, [n, n, n], |_| Label::Free);
    let (nodes, tets) = keep_tets(&m, |c| c.abs().max_element() > 0.5);
    let nodes = nodes
        .into_iter()
        .map(|p| {
            let s = p.abs().max_element();
            p / p.length() * (r0 + (r1 - r0) * (s - 0.5) / 0.5)
        })
        .collect();
    let mid = 0.5 * (r0 + r1);
    labelled_mesh(nodes, tets, |c| {
        if c.length() < mid {
            Label::Origin
        } else {
            Label::Insertion
        }
    })
}

#[test]
fn concentric_spheres_converge_to_the_radial_solution() {
    let (r0, r1) = (1.0, 2.0);
    let exact = |r: f64| (1.0 / r - 1.0 / r1) / (1.0 / r0 - 1.0 / r1);
    let mut prev = f64::INFINITY;
    for n in [8, 16] {
        let m = shell(n, r0, r1);
        let (f, _) = solve(m, &options(Solver::Amg), &Silent).unwrap();
        let err = f
            .mesh
            .nodes
            .iter()
            .zip(&f.potential)
            .map(|(p, u)| (u - exact(p.length())).abs())
            .fold(0.0, f64::max);
        eprintln!("shell n={n}: max nodal error {err:.3e}");
        assert!(err < 0.6 * prev, "error {err} did not drop from {prev}");
        prev = err;
    }
    assert!(prev < 0.02, "max error {prev}");
}

/// The message of an expected error (without printing a whole field otherwise).
pub(crate) fn error_of<T>(r: crate::Result<T>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

fn max_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn all_solvers_agree_to_1e8() {
    let mut m = z_box(4);
    jitter(&mut m, 0.25, 0.2, 3);
    // Origin only on half of the top: a curved field.
    for (f, l) in m.faces.iter().zip(m.face_label.iter_mut()) {
        if *l == Label::Origin && f.iter().any(|&v| m.nodes[v as usize].x > 0.5) {
            *l = Label::Free;
        }
    }
    for mesh in [m, shell(8, 1.0, 2.0)] {
        let run = |s| {
            solve(
                mesh.clone(),
                &SolveOptions {
                    solver: s,
                    ..Default::default()
                },
                &Silent,
            )
            .unwrap()
            .0
        };
        let chol = run(Solver::Cholesky);
        for s in [Solver::Amg, Solver::Jacobi] {
            let other = run(s);
            let d = max_difference(&chol.potential, &other.potential);
            assert!(d < 1e-8, "{s:?} differs from Cholesky by {d}");
        }
    }
}

#[test]
fn amg_iterations_grow_slowly_under_refinement() {
    let mut counts = Vec::new();
    for n in [6, 12, 24] {
        let m = box_mesh(DVec3::ZERO, DVec3::ONE, [n, n, n], |_| Label::Free);
        counts.push(manufactured(&m, Solver::Amg).1);
    }
    eprintln!("AMG iterations at n = 6, 12, 24: {counts:?}");
    for w in counts.windows(2) {
        assert!(
            // ~30% per halving of the cell size, with one iteration of slack.
            w[1] as f64 <= 1.3 * w[0] as f64 + 1.0,
            "iterations {counts:?} grow too fast"
        );
    }
}

#[test]
fn disconnected_part_without_attachment_is_reported_with_size_and_location() {
    let main = z_box(2);
    let island = box_mesh(DVec3::splat(5.0), DVec3::splat(6.0), [2, 2, 2], |_| {
        Label::Free
    });
    let offset = main.nodes.len() as u32;
    let mut nodes = main.nodes.clone();
    nodes.extend(&island.nodes);
    let mut tets = main.tets.clone();
    tets.extend(island.tets.iter().map(|t| t.map(|v| v + offset)));
    let m = labelled_mesh(
        nodes,
        tets,
        |c| if c.x > 2.0 { Label::Free } else { caps(c) },
    );
    let dirichlet = SolveOptions {
        bc: BoundaryCondition::Dirichlet,
        ..SolveOptions::default()
    };
    let e = error_of(solve(m.clone(), &dirichlet, &Silent));
    assert!(
        e.contains("mesh part 2 of 2 (48 tets, 27 nodes, centred at (5.5000, 5.5000, 5.5000))"),
        "{e}"
    );
    let e = error_of(solve(
        m,
        &SolveOptions {
            bc: BoundaryCondition::Flux,
            ..Default::default()
        },
        &Silent,
    ));
    assert!(e.contains("part 2") && e.contains("neither"), "{e}");
}

#[test]
fn flux_condition_is_compatible_and_its_fibers_match_dirichlet_on_a_straight_box() {
    let mut m = z_box(3);
    jitter(&mut m, 1.0 / 3.0, 0.2, 11);
    let (d, _) = solve(m.clone(), &options(Solver::Amg), &Silent).unwrap();
    for solver in [Solver::Amg, Solver::Cholesky] {
        let opts = SolveOptions {
            bc: BoundaryCondition::Flux,
            ..options(solver)
        };
        let (f, r) = solve(m.clone(), &opts, &Silent).unwrap();
        let flux = r.flux.unwrap();
        assert!(flux.imbalance < 1e-12);
        // Unit inflow over a unit cap through a unit-conductivity bar of length L gives
        // gradient 1; normalising to a unit potential drop scales it by 1/L.
        assert!((flux.components[0].origin_flux_density - 1.0 / L).abs() < 1e-9);
        assert!(max_difference(&f.potential, &d.potential) < 1e-9);
        for t in 0..m.tets.len() {
            assert!((f.cell_fiber(t, 1.0) - d.cell_fiber(t, 1.0)).length() < 1e-8);
        }
    }
}

#[test]
fn conductivity_layers_bend_the_potential_as_in_series_resistors() {
    let mut m = z_box(2);
    m.groups.push(crate::volume::PhysicalGroup {
        dim: 3,
        tag: 9,
        name: "Stiff".into(),
    });
    let g = (m.groups.len() - 1) as u32;
    for t in 0..m.tets.len() {
        if m.corners(t).iter().all(|p| p.z >= 1.0) {
            m.tet_group[t] = g;
        }
    }
    let opts = SolveOptions {
        conductivity: vec![(RegionKey::Name("Stiff".into()), 2.0)],
        ..options(Solver::Cholesky)
    };
    let (f, _) = solve(m, &opts, &Silent).unwrap();
    // Bottom half (sigma 1) carries 2/3 of the drop, top half (sigma 2) 1/3.
    for (p, u) in f.mesh.nodes.iter().zip(&f.potential) {
        let expect = if p.z <= 1.0 {
            p.z * 2.0 / 3.0
        } else {
            2.0 / 3.0 + (p.z - 1.0) / 3.0
        };
        assert!(
            (u - expect).abs() < 1e-10,
            "u({p}) = {u}, expected {expect}"
        );
    }
}

#[test]
fn custom_potentials_scale_the_field() {
    let opts = SolveOptions {
        origin_potential: 10.0,
        insertion_potential: -2.0,
        ..options(Solver::Amg)
    };
    let (f, _) = solve(z_box(2), &opts, &Silent).unwrap();
    for (p, u) in f.mesh.nodes.iter().zip(&f.potential) {
        assert!((u - (-2.0 + 12.0 * p.z / L)).abs() < 1e-9);
    }
}

#[test]
fn solve_gives_identical_bits_for_any_thread_count() {
    let mut m = z_box(4);
    jitter(&mut m, 0.25, 0.2, 5);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                solve(m.clone(), &SolveOptions::default(), &Silent)
                    .unwrap()
                    .0
            })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn mesh_without_origin_is_an_error() {
    let m = box_mesh(DVec3::ZERO, DVec3::ONE, [2, 2, 2], |c| {
        if c.z < 1e-9 {
            Label::Insertion
        } else {
            Label::Free
        }
    });
    let e = error_of(solve(m, &SolveOptions::default(), &Silent));
    assert!(e.contains("no origin faces"), "{e}");
}

#[test]
fn disjoint_origin_patches_sharing_the_label_solve_symmetrically() {
    // Two origin patches on the top (x < 0.3 and x > 0.7), like the two heads of the biceps.
    let m = box_mesh(DVec3::ZERO, DVec3::new(1.0, 1.0, L), [10, 2, 8], |c| {
        if c.z > L - 1e-9 && (c.x < 0.3 || c.x > 0.7) {
            Label::Origin
        } else if c.z < 1e-9 {
            Label::Insertion
        } else {
            Label::Free
        }
    });
    let (f, r) = solve(m, &options(Solver::Cholesky), &Silent).unwrap();
    assert!(r.warnings.is_empty());
    // Mirror symmetry x -> 1 - x of the potential, up to the discretisation (the Kuhn
    // tets are not mirror-symmetric), and both patches held at 1.
    for (p, u) in f.mesh.nodes.iter().zip(&f.potential) {
        if p.z == L && (p.x < 0.3 - 1e-9 || p.x > 0.7 + 1e-9) {
            assert_eq!(*u, 1.0);
        }
        let mirror = DVec3::new(1.0 - p.x, p.y, p.z);
        let k = f
            .mesh
            .nodes
            .iter()
            .position(|q| (*q - mirror).length() < 1e-9)
            .unwrap();
        assert!(
            (u - f.potential[k]).abs() < 0.02,
            "u({p}) = {u}, mirror {}",
            f.potential[k]
        );
    }
    // Between the patches on the top the potential dips below 1.
    let top_middle = f
        .mesh
        .nodes
        .iter()
        .position(|q| (*q - DVec3::new(0.5, 0.5, L)).length() < 1e-9)
        .unwrap();
    assert!(f.potential[top_middle] < 0.999);
}

#[test]
fn solve_report_serialises_with_the_report_json_keys() {
    let (_, r) = solve(z_box(2), &SolveOptions::default(), &Silent).unwrap();
    let v = serde_json::to_value(&r).unwrap();
    assert_eq!(v["solver"], "amg");
    assert!(v["iterations"].as_u64().unwrap() > 0);
    assert!(v["residual"].as_f64().unwrap() < 1e-10);
    assert_eq!(v["bc"], "dirichlet");
    assert_eq!(v["tets"].as_u64().unwrap(), r.tets as u64);
}
