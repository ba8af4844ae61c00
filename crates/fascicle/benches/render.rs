//! Render and tube benchmarks: pictures and the printing tubes.
//!
//! `cargo bench -p fascicle --bench render` prints a markdown table: render time at 1600x1200
//! for a ~30k-triangle spindle surface with 2,000 fascicles of 100 points, tube generation for
//! 10,000 fascicles, fitted tubes for 2,000, and the GLB. Set `FASCICLE_BENCH_OUT=DIR` to also
//! write the pictures there.

use std::time::Instant;

use fascicle::export::gltf::{glb_bytes, GltfScene};
use fascicle::export::overlap::check_shells;
use fascicle::export::tubes::clearance::gaps_to_other_lines;
use fascicle::export::tubes::{tubes, FitMode, TubeOptions};
use fascicle::render::{render, write_png, Caption, RenderOptions, Scene, View, DEFAULT_VIEWS};
use fascicle::{Fascicle, Fascicles, Silent, Termination, TriMesh};
use glam::DVec3;

mod common;
use common::peak_mib;

/// Radius of the spindle at height z in [0, h].
fn spindle_radius(z: f64, h: f64) -> f64 {
    let t = z / h;
    4.0 + 16.0 * (std::f64::consts::PI * t).sin()
}

/// A closed spindle (surface of revolution) with `around * rings * 2` triangles.
fn spindle(around: usize, rings: usize, h: f64) -> TriMesh {
    let mut v = vec![DVec3::ZERO];
    for i in 0..=rings {
        let z = h * i as f64 / rings as f64;
        let r = spindle_radius(z, h);
        for j in 0..around {
            let a = std::f64::consts::TAU * j as f64 / around as f64;
            v.push(DVec3::new(r * a.cos(), r * a.sin(), z));
        }
    }
    v.push(DVec3::new(0.0, 0.0, h));
    let id = |i: usize, j: usize| (1 + i * around + j % around) as u32;
    let top = (v.len() - 1) as u32;
    let mut t = Vec::new();
    for j in 0..around {
        t.push([0, id(0, j + 1), id(0, j)]);
        t.push([top, id(rings, j), id(rings, j + 1)]);
    }
    for i in 0..rings {
        for j in 0..around {
            let (a, b, c, d) = (id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j));
            t.push([a, b, c]);
            t.push([a, c, d]);
        }
    }
    TriMesh::new(v, t)
}

/// `n` fascicles of `points` points following the spindle, on a sunflower pattern of seeds.
fn fascicles(n: usize, points: usize, h: f64) -> Fascicles {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let lines = (0..n)
        .map(|k| {
            let s = ((k as f64 + 0.5) / n as f64).sqrt() * 0.85;
            let a0 = k as f64 * golden;
            let mut pts = Vec::with_capacity(points);
            let mut pot = Vec::with_capacity(points);
            let mut arc = Vec::with_capacity(points);
            let mut len = 0.0;
            for i in 0..points {
                let f = i as f64 / (points - 1) as f64;
                let z = h * (0.02 + 0.96 * f);
                let r = s * spindle_radius(z, h);
                let a = a0 + 0.6 * f;
                let p = DVec3::new(r * a.cos(), r * a.sin(), z);
                if let Some(&q) = pts.last() {
                    len += p.distance(q);
                }
                pts.push(p);
                pot.push(1.0 - f);
                arc.push(len);
            }
            Fascicle {
                points: pts,
                potential: pot,
                arc_length: arc,
                termination: Termination::ReachedInsertion,
            }
        })
        .collect();
    Fascicles { lines }
}

/// Tube index of every triangle: tubes are written one after another, each with the same
/// number of triangles per ring, so recover it from the connected vertex ranges.
fn vec_shell_of(mesh: &TriMesh, tubes: usize) -> Vec<u32> {
    // Vertices of tube k are contiguous; a triangle's first vertex tells its tube.
    let mut starts: Vec<u32> = Vec::with_capacity(tubes);
    let mut max_seen = 0u32;
    for t in &mesh.triangles {
        let lo = *t.iter().min().unwrap_or(&0);
        if starts.is_empty() || lo > max_seen {
            starts.push(lo);
        }
        max_seen = max_seen.max(*t.iter().max().unwrap_or(&0));
    }
    mesh.triangles
        .iter()
        .map(|t| (starts.partition_point(|&s| s <= t[0]) - 1) as u32)
        .collect()
}

fn time<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let r = f();
    (r, t.elapsed().as_secs_f64())
}

fn main() {
    let h = 120.0;
    let surface = spindle(200, 75, h);
    let lines = fascicles(2000, 100, h);
    let out = std::env::var_os("FASCICLE_BENCH_OUT").map(std::path::PathBuf::from);
    let caption = Caption {
        input: "spindle benchmark".into(),
        tets: Some(300_000),
        seeded: lines.lines.len(),
        reached: lines.lines.len(),
        mean_length_mm: Some(h),
        mean_pennation_deg: Some(0.0),
    };
    let scene = Scene {
        surface: Some(&surface),
        fascicles: &lines,
        line_values: None,
        labels: None,
        tendon: None,
        caption: Some(&caption),
    };
    println!("| task | size | time (s) |");
    println!("|---|---|---|");
    let skip_render = std::env::var_os("FASCICLE_BENCH_FIT_ONLY").is_some();
    let views = [DEFAULT_VIEWS.to_vec(), vec![View::Iso]];
    for views in views.into_iter().filter(|_| !skip_render) {
        let opts = RenderOptions {
            views: views.clone(),
            title: Some("Spindle benchmark".into()),
            ..RenderOptions::default()
        };
        let _ = render(&scene, &opts); // warm up
        let best = (0..3)
            .map(|_| time(|| render(&scene, &opts).expect("render")).1)
            .fold(f64::INFINITY, f64::min);
        let img = render(&scene, &opts).expect("render");
        let name = views
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join("+");
        println!(
            "| render {name} {}x{} (300 lines drawn) | {} triangles, {} lines x 100 points | {best:.3} |",
            img.width(),
            img.height(),
            surface.len(),
            lines.lines.len()
        );
        if let Some(dir) = &out {
            write_png(&dir.join(format!("bench-{name}.png")), &img).expect("png");
        }
    }
    let many = fascicles(if skip_render { 10 } else { 10_000 }, 100, h);
    let opts = TubeOptions::default();
    let ((mesh, _), t) = time(|| tubes(&many, None, &opts, &Silent).expect("tubes"));
    println!(
        "| tubes (r 0.5, 6 sides) | 10,000 lines x 100 points -> {} triangles | {t:.3} |",
        mesh.len()
    );
    let ((mesh, _), t) = time(|| tubes(&many, Some(&surface), &opts, &Silent).expect("tubes"));
    println!(
        "| tubes, inside check | 10,000 lines -> {} triangles | {t:.3} |",
        mesh.len()
    );
    let fit = TubeOptions {
        radius: 0.5,
        fit: Some(FitMode::PerFascicle),
        ..TubeOptions::default()
    };
    let ((mesh, rep), t) = time(|| tubes(&lines, Some(&surface), &fit, &Silent).expect("fit"));
    println!(
        "| tubes --fit (verified: {:?} in {} rounds, radii {:.3}/{:.3}/{:.3}) | 2,000 lines -> {} triangles | {t:.3} |",
        rep.verified_clear,
        rep.fit_rounds,
        rep.radius.min,
        rep.radius.mean,
        rep.radius.max,
        mesh.len()
    );
    let shell_of = vec_shell_of(&mesh, rep.tubes);
    let (overlap, t) = time(|| check_shells(&mesh, &shell_of, Some(&surface)));
    println!(
        "| exact overlap check of the fitted tubes (clear: {}) | {} triangles vs {} | {t:.3} |",
        overlap.is_clear(),
        mesh.len(),
        surface.len()
    );
    let polylines: Vec<Vec<DVec3>> = lines.lines.iter().map(|l| l.points.clone()).collect();
    let (_, t) = time(|| gaps_to_other_lines(&polylines, 1.2));
    println!("| clearance between lines | 2,000 lines x 100 points | {t:.3} |");
    let (glb, t) = time(|| glb_bytes(&GltfScene::new(Some(&surface), &lines)).expect("glb"));
    println!("| fibers.glb | {} bytes | {t:.3} |", glb.len());
    println!("\npeak memory (VmHWM): {:.0} MB", peak_mib());
}
