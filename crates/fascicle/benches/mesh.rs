//! Mesher benchmark: tets per second and peak bytes per tet at about 100k, 1M and 5M tets, and
//! fast winding-number queries per second (1M queries on a 100k-triangle surface).
//!
//! Run: `cargo bench -p fascicle --bench mesh` (release). Each mesh size runs in a child process
//! of this binary so that the peak resident memory (VmHWM) belongs to that size alone.
//! Arguments: `mesh TARGET_TETS` or `winding` run one measurement and print one table row.

use std::process::Command;
use std::time::Instant;

use fascicle::geom::{winding_number::DEFAULT_BETA, FastWindingNumber, SurfaceIndex};
use fascicle::surface::phantom::{phantom, PhantomKind, PhantomOptions};
use fascicle::surface::{label_surface, AttachmentSpec, TriMesh};
use fascicle::volume::{mesh, MeshOptions};
use fascicle::Silent;
use glam::DVec3;

mod common;
use common::peak_mib;

/// Peak resident memory in bytes (0 where unknown).
fn peak_bytes_now() -> u64 {
    let mib = peak_mib();
    if mib.is_finite() {
        (mib * 1024.0 * 1024.0) as u64
    } else {
        0
    }
}

fn biceps(resolution: usize) -> TriMesh {
    phantom(
        PhantomKind::Biceps,
        &PhantomOptions {
            resolution,
            ..Default::default()
        },
    )
    .expect("biceps phantom")
}

fn run_mesh(target: usize) {
    let surface = biceps(32);
    let (labelled, _) =
        label_surface(&surface, &[AttachmentSpec::Auto], &[AttachmentSpec::Auto]).unwrap();
    let options = MeshOptions {
        target_tets: target,
        ..Default::default()
    };
    let before = peak_bytes_now();
    let clock = Instant::now();
    let (m, report) = mesh(&labelled, &options, &Silent).unwrap();
    let seconds = clock.elapsed().as_secs_f64();
    let peak = peak_bytes_now().max(before);
    println!(
        "| {} | {} | {:.4} | {:.2} | {:.2} | {:.0} | {:.0} | {:.1}–{:.1} |",
        target,
        m.tets.len(),
        report.cell_size,
        seconds,
        m.tets.len() as f64 / seconds / 1e6,
        peak as f64 / m.tets.len() as f64,
        peak as f64 / 1e6,
        report.min_dihedral_deg,
        report.max_dihedral_deg
    );
    eprintln!("  phases (s): {:?}", report.timings_s);
    if let Some(st) = &report.stuffing {
        eprintln!("  stuffing (s): {:?}", st.phase_seconds);
        eprintln!(
            "  evaluated vertices {}, cut points {}, lattice {:?}",
            st.evaluated_vertices, st.cut_points, st.lattice_cells
        );
    }
}

fn run_winding() {
    let surface = biceps(45);
    let index = SurfaceIndex::new(&surface);
    let fwn = FastWindingNumber::new(&index, DEFAULT_BETA);
    let bbox = surface.bounding_box().expanded(5.0);
    let mut s = 42u64;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let e = bbox.extent();
    let points: Vec<DVec3> = (0..1_000_000)
        .map(|_| bbox.min + DVec3::new(next() * e.x, next() * e.y, next() * e.z))
        .collect();
    let clock = Instant::now();
    let w = fwn.winding_numbers(&points);
    let seconds = clock.elapsed().as_secs_f64();
    let inside = w.iter().filter(|&&x| x >= 0.5).count();
    println!(
        "| {} | {} | {:.2} | {:.2} | {:.3} |",
        surface.len(),
        points.len(),
        seconds,
        points.len() as f64 / seconds / 1e6,
        inside as f64 / points.len() as f64
    );
}

/// Node visits and exact triangles per query (single thread), for tuning.
fn winding_stats() {
    let surface = biceps(45);
    let index = SurfaceIndex::new(&surface);
    let fwn = FastWindingNumber::new(&index, DEFAULT_BETA);
    let bbox = surface.bounding_box().expanded(5.0);
    let e = bbox.extent();
    let (mut visits, mut exact, n) = (0u64, 0u64, 20_000);
    let mut s = 7u64;
    let mut next = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let pts: Vec<DVec3> = (0..n)
        .map(|_| bbox.min + DVec3::new(next() * e.x, next() * e.y, next() * e.z))
        .collect();
    for &q in &pts {
        let mut stack = vec![0u32];
        while let Some(i) = stack.pop() {
            visits += 1;
            let node = &index.bvh.nodes[i as usize];
            let d = &fwn.dipoles[i as usize];
            if (d.center - q).length_squared() > (fwn.beta * d.radius).powi(2) {
                continue;
            }
            if node.is_leaf() {
                exact += node.count as u64;
            } else {
                stack.push(node.index);
                stack.push(i + 1);
            }
        }
    }
    let clock = Instant::now();
    let mut sum = 0.0;
    for &q in &pts {
        sum += fwn.winding_number(q);
    }
    let us = clock.elapsed().as_secs_f64() * 1e6 / n as f64;
    println!(
        "visits/query {:.0}, exact triangles/query {:.0}, {us:.2} us/query single-threaded ({sum:.0})",
        visits as f64 / n as f64,
        exact as f64 / n as f64
    );
}

fn child(args: &[&str]) {
    let exe = std::env::current_exe().expect("the benchmark binary");
    let status = Command::new(exe).args(args).status().expect("run child");
    assert!(status.success(), "child {args:?} failed");
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    match args.first().map(String::as_str) {
        Some("mesh") => run_mesh(args[1].parse().expect("target tets")),
        Some("winding") => run_winding(),
        Some("winding-stats") => winding_stats(),
        _ => {
            println!(
                "mesher benchmark on {} threads (biceps phantom, resolution 32: {} triangles)\n",
                rayon::current_num_threads(),
                biceps(32).len()
            );
            println!("| target tets | tets | cell mm | seconds | Mtets/s | peak B/tet | peak MB | dihedral deg |");
            println!("|---|---|---|---|---|---|---|---|");
            for target in [100_000, 1_000_000, 5_000_000] {
                child(&["mesh", &target.to_string()]);
            }
            println!("\n| triangles | queries | seconds | Mqueries/s | inside fraction |");
            println!("|---|---|---|---|---|");
            child(&["winding"]);
        }
    }
}
