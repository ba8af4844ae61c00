//! Surface I/O benchmark: a closed torus of about one million triangles, written as binary STL
//! (and PLY, OBJ) and read back with format detection and exact welding.
//!
//! Run: `cargo bench -p fascicle --bench surface_io`. Prints a markdown table: wall seconds
//! and CPU seconds (best of three for reads) and the peak resident memory of each step (VmHWM, reset before
//! the step through /proc/self/clear_refs where the kernel allows it).

use std::f64::consts::TAU;
use std::path::Path;
use std::time::Instant;

use fascicle::surface::io::ply::{write_ply, PlyEncoding};
use fascicle::surface::io::{obj, stl};
use fascicle::surface::{default_weld_tolerance, read_surface, read_surface_bytes, weld, TriMesh};
use glam::DVec3;

mod common;
use common::{cpu_seconds, peak_mib, reset_peak};

/// A torus (major radius 60, minor 20, mm) of `nu` × `nv` quads split into triangles:
/// 2 nu nv triangles, nu nv vertices, closed and outward.
fn torus(nu: usize, nv: usize) -> TriMesh {
    let (big, small) = (60.0, 20.0);
    let mut vertices = Vec::with_capacity(nu * nv);
    for i in 0..nu {
        let u = TAU * i as f64 / nu as f64;
        for j in 0..nv {
            let v = TAU * j as f64 / nv as f64;
            let r = big + small * v.cos();
            // Rounded to f32 so that the STL round trip is exact.
            let p = DVec3::new(r * u.cos(), r * u.sin(), small * v.sin());
            vertices.push(p.as_vec3().as_dvec3());
        }
    }
    let id = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
    let mut triangles = Vec::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    TriMesh::new(vertices, triangles)
}

struct Row {
    step: String,
    seconds: f64,
    cpu: f64,
    peak: f64,
    note: String,
}

fn timed<T>(
    rows: &mut Vec<Row>,
    step: &str,
    repeats: usize,
    mut f: impl FnMut() -> (T, String),
) -> T {
    reset_peak();
    let mut best = f64::INFINITY;
    let mut last = None;
    let mut note = String::new();
    let mut cpu = f64::INFINITY;
    for _ in 0..repeats {
        drop(last.take());
        let t = Instant::now();
        let c = cpu_seconds();
        let (value, n) = f();
        best = best.min(t.elapsed().as_secs_f64());
        cpu = cpu.min(cpu_seconds() - c);
        last = Some(value);
        note = n;
    }
    rows.push(Row {
        step: step.to_string(),
        seconds: best,
        cpu,
        peak: peak_mib(),
        note,
    });
    last.expect("at least one repeat")
}

fn file_mib(path: &Path) -> f64 {
    std::fs::metadata(path).map_or(f64::NAN, |m| m.len() as f64 / (1 << 20) as f64)
}

fn main() {
    let dir = tempfile::tempdir().expect("temporary folder");
    let stl_path = dir.path().join("torus.stl");
    let ply_path = dir.path().join("torus.ply");
    let obj_path = dir.path().join("torus.obj");
    let mut rows = Vec::new();
    let peak_resets = reset_peak();

    let mesh = timed(&mut rows, "generate torus", 1, || {
        let m = torus(1000, 500);
        let note = format!("{} triangles, {} vertices", m.len(), m.vertices.len());
        (m, note)
    });
    let (n_tris, n_verts) = (mesh.len(), mesh.vertices.len());
    timed(&mut rows, "write binary STL", 1, || {
        stl::write_stl(&stl_path, &mesh).expect("write STL");
        ((), format!("{:.1} MiB", file_mib(&stl_path)))
    });
    timed(&mut rows, "write binary PLY", 1, || {
        write_ply(&ply_path, &mesh, PlyEncoding::BinaryLittleEndian).expect("write PLY");
        ((), format!("{:.1} MiB", file_mib(&ply_path)))
    });
    timed(&mut rows, "write OBJ", 1, || {
        obj::write_obj(&obj_path, &mesh).expect("write OBJ");
        ((), format!("{:.1} MiB", file_mib(&obj_path)))
    });
    drop(mesh);

    let bytes = timed(&mut rows, "(file bytes only: std::fs::read)", 3, || {
        let b = std::fs::read(&stl_path).expect("read bytes");
        let note = format!("{} bytes", b.len());
        (b, note)
    });
    timed(&mut rows, "(decode + weld from memory)", 3, || {
        let m = read_surface_bytes(&bytes, &stl_path).expect("decode STL");
        let note = format!("{} vertices", m.vertices.len());
        (m, note)
    });
    drop(bytes);
    let read = timed(&mut rows, "read binary STL + exact weld", 3, || {
        let m = read_surface(&stl_path).expect("read STL");
        let note = format!("{} triangles, {} vertices", m.len(), m.vertices.len());
        (m, note)
    });
    assert_eq!(
        (read.len(), read.vertices.len()),
        (n_tris, n_verts),
        "welded back"
    );
    let tolerance = default_weld_tolerance(&read);
    timed(&mut rows, "tolerance weld (1e-6 diagonal)", 3, || {
        let (w, report) = weld(&read, tolerance);
        let note = format!(
            "{} -> {} vertices",
            report.vertices_before,
            w.vertices.len()
        );
        (w, note)
    });
    drop(read);
    timed(&mut rows, "read binary PLY", 3, || {
        let m = read_surface(&ply_path).expect("read PLY");
        let note = format!("{} triangles", m.len());
        (m, note)
    });
    timed(&mut rows, "read OBJ", 3, || {
        let m = read_surface(&obj_path).expect("read OBJ");
        let note = format!("{} triangles", m.len());
        (m, note)
    });

    println!("## surface_io: torus, {n_tris} triangles, {n_verts} vertices");
    println!();
    println!("| step | wall s | CPU s | peak RSS (MiB) | notes |");
    println!("|---|---:|---:|---:|---|");
    for r in &rows {
        println!(
            "| {} | {:.3} | {:.2} | {:.0} | {} |",
            r.step, r.seconds, r.cpu, r.peak, r.note
        );
    }
    println!();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "threads: {}; load average {}; CPU s: user + system of all threads (10 ms ticks); \
         peak RSS {}",
        rayon::current_num_threads(),
        load.split_whitespace().next().unwrap_or("?"),
        if peak_resets {
            "reset before each step (per-step peak)"
        } else {
            "not resettable here (cumulative peak)"
        }
    );
}
