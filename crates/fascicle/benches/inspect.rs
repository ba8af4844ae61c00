//! Benchmark: `inspect` on a closed surface of about one million triangles (a finely
//! tessellated `biceps` phantom, built in memory), and on the same surface as an unwelded soup.
//!
//! Run: `cargo bench -p fascicle --bench inspect` (release). Prints a markdown table with wall
//! times and the peak resident memory of each stage (VmHWM, reset between stages through
//! /proc/self/clear_refs where the kernel allows it).

use std::time::Instant;

use fascicle::surface::inspect::inspect;
use fascicle::surface::phantom::{defects, phantom, PhantomKind, PhantomOptions};
use fascicle::Silent;

mod common;
use common::{cpu_seconds, peak_mib, reset_peak};

fn main() {
    let resolution = std::env::args()
        .skip(1)
        .find_map(|a| a.parse::<usize>().ok())
        .unwrap_or(142);
    let mut rows = Vec::new();

    reset_peak();
    let (t, cpu) = (Instant::now(), cpu_seconds());
    let options = PhantomOptions {
        resolution,
        ..PhantomOptions::default()
    };
    let mesh = phantom(PhantomKind::Biceps, &options).expect("phantom");
    rows.push((
        format!("build biceps phantom (resolution {resolution})"),
        mesh.len(),
        t.elapsed().as_secs_f64(),
        cpu_seconds() - cpu,
        peak_mib(),
    ));

    let resettable = reset_peak();
    let (t, cpu) = (Instant::now(), cpu_seconds());
    let report = inspect(&mesh, &Silent).expect("inspect");
    rows.push((
        "inspect (welded, closed)".to_string(),
        mesh.len(),
        t.elapsed().as_secs_f64(),
        cpu_seconds() - cpu,
        peak_mib(),
    ));
    assert!(report.watertight, "benchmark surface must be watertight");

    let soup = defects::unweld(&mesh);
    drop(mesh);
    reset_peak();
    let (t, cpu) = (Instant::now(), cpu_seconds());
    let soup_report = inspect(&soup, &Silent).expect("inspect soup");
    rows.push((
        "inspect (same surface as a soup)".to_string(),
        soup.len(),
        t.elapsed().as_secs_f64(),
        cpu_seconds() - cpu,
        peak_mib(),
    ));
    assert_eq!(soup_report.self_intersections, 0);

    println!(
        "\ninspect benchmark, {} rayon threads{}\n",
        rayon::current_num_threads(),
        if resettable {
            ""
        } else {
            " (peak memory is cumulative: clear_refs unavailable)"
        }
    );
    println!("| stage | triangles | wall s | CPU s | peak RSS (MiB) |");
    println!("|---|---:|---:|---:|---:|");
    for (stage, triangles, seconds, cpu, peak) in rows {
        println!("| {stage} | {triangles} | {seconds:.2} | {cpu:.2} | {peak:.0} |");
    }
    println!(
        "\nwelded: {} vertices, {} edges, volume {:.0} mm³, area {:.0} mm², watertight {}",
        report.vertices, report.edges, report.volume, report.area, report.watertight
    );
}
