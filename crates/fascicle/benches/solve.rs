//! Benchmark of the `solve` stage on box meshes of about 100k, 1M and 5M tets: assembly, solver
//! setup and solve seconds, iterations and peak memory for AMG (several smoother / thread
//! settings), Cholesky (METIS and AMD orderings) and Jacobi-CG.
//!
//! Each configuration runs in its own child process so that its peak memory (VmHWM) is its
//! own. Run: `cargo bench -p fascicle --bench solve` (all sizes) or with `-- quick` (100k only).
//! Prints a markdown table.

use std::process::Command;

use fascicle::field::amg::{AmgSettings, AmgSmoother};
use fascicle::field::ordering::Ordering;
use fascicle::field::{solve, SolveOptions, Solver};
use fascicle::surface::Label;
use fascicle::volume::structured::box_mesh;
use fascicle::Silent;
use glam::DVec3;

mod common;
use common::{cpu_seconds, peak_mib};

/// Cubes per edge for about 100k, 1M and 5M tets (6 tets per cube).
const SIZES: [usize; 3] = [26, 55, 94];

/// Runs one configuration and prints one table row.
fn child(n: usize, config: &str) {
    // Origin on half of the top, insertion on the whole bottom: a curved field.
    let mesh = box_mesh(DVec3::ZERO, DVec3::ONE, [n, n, n], |c| {
        if c.z > 1.0 - 1e-9 && c.x < 0.5 {
            Label::Origin
        } else if c.z < 1e-9 {
            Label::Insertion
        } else {
            Label::Free
        }
    });
    let tets = mesh.tets.len();
    let nodes = mesh.nodes.len();
    let mut o = SolveOptions::default();
    let amg = |smoother, threads| AmgSettings { smoother, threads };
    match config {
        "amg-gs-1" => o.amg = amg(AmgSmoother::GaussSeidel, 1),
        "amg-gs-2" => o.amg = amg(AmgSmoother::GaussSeidel, 2),
        "amg-spai0-1" => o.amg = amg(AmgSmoother::Spai0, 1),
        "amg-spai0-2" => o.amg = amg(AmgSmoother::Spai0, 2),
        "amg-jacobi-2" => o.amg = amg(AmgSmoother::Jacobi, 2),
        "cholesky-metis" => {
            o.solver = Solver::Cholesky;
            o.ordering = Ordering::Metis;
        }
        "cholesky-amd" => {
            o.solver = Solver::Cholesky;
            o.ordering = Ordering::Amd;
        }
        "jacobi" => o.solver = Solver::Jacobi,
        other => panic!("unknown configuration {other}"),
    }
    let t = std::time::Instant::now();
    let c0 = cpu_seconds();
    let (_, r) = solve(mesh, &o, &Silent).expect("solve");
    let total = t.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - c0;
    let fill = r
        .linear
        .cholesky
        .map(|c| format!("{:.1}M", c.factor_nonzeros as f64 / 1e6))
        .unwrap_or_else(|| "-".into());
    println!(
        "| {tets} | {nodes} | {} | {config} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {cpu:.2} | {} | {:.1e} | {fill} | {:.0} |",
        r.unknowns,
        r.assembly_seconds,
        r.setup_seconds,
        r.solve_seconds,
        r.assembly_seconds + r.setup_seconds + r.solve_seconds,
        total,
        r.iterations,
        r.residual,
        peak_mib()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let Some(i) = args.iter().position(|a| a == "--child") {
        let n: usize = args[i + 1].parse().expect("size");
        child(n, &args[i + 2]);
        return;
    }
    let quick = args.iter().any(|a| a == "quick");
    let exe = std::env::current_exe().expect("own path");
    println!("| tets | nodes | unknowns | configuration | assembly s | setup s | solve s | assembly+setup+solve s | stage total s | stage CPU s | iterations | residual | L nnz | peak MB |");
    println!("|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (k, &n) in SIZES.iter().enumerate() {
        if quick && k > 0 {
            break;
        }
        // Every solver on the two smaller sizes (plain Jacobi only on the smallest, where it
        // still converges in reasonable time), the two best AMG set-ups on the largest.
        const SOLVERS: [&str; 8] = [
            "amg-gs-1",
            "amg-gs-2",
            "amg-spai0-1",
            "amg-spai0-2",
            "amg-jacobi-2",
            "cholesky-metis",
            "cholesky-amd",
            "jacobi",
        ];
        let configs: &[&str] = match k {
            0 => &SOLVERS,
            1 => &SOLVERS[..7],
            _ => &["amg-gs-1", "amg-spai0-2"],
        };
        for c in configs {
            let out = Command::new(&exe)
                .args(["--child", &n.to_string(), c])
                .output()
                .expect("run child");
            let text = String::from_utf8_lossy(&out.stdout);
            if out.status.success() {
                print!("{text}");
            } else {
                println!(
                    "| {} | | | {c} | failed: {} |",
                    6 * n * n * n,
                    String::from_utf8_lossy(&out.stderr)
                        .lines()
                        .last()
                        .unwrap_or("")
                );
            }
        }
    }
}
