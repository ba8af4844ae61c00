//! Tracing benchmark: 10,000 and 250,000 fascicles on reference fields of ~200k tets (a bent
//! box, the annular sector with circular fascicles, and a straight box), wall-clock seconds
//! and peak resident memory (VmHWM of a child process per case, so it includes the field).
//!
//! Run: `cargo bench -p fascicle --bench trace` (release). Prints a markdown table.

use std::time::Instant;

use fascicle::trace::analytic::{bent_sector, linear_box};
use fascicle::trace::locate::Locator;
use fascicle::trace::{fascicle_metrics, trace, MetricsOptions, TraceOptions};
use fascicle::{Field, Silent};
use glam::DVec3;

mod common;
use common::{cpu_seconds, peak_mib};

fn case(name: &str, field: &Field, seeds: usize) {
    let options = TraceOptions {
        seeds,
        ..TraceOptions::default()
    };
    let t = Instant::now();
    let setup = Locator::new(&field.mesh).expect("locator");
    let setup_s = t.elapsed().as_secs_f64();
    drop(setup);
    let (t, cpu) = (Instant::now(), cpu_seconds());
    let (fascicles, report) = trace(field, &options, &Silent).expect("trace");
    let trace_s = t.elapsed().as_secs_f64();
    let trace_cpu = cpu_seconds() - cpu;
    let trace_peak = peak_mib();
    let (t, cpu) = (Instant::now(), cpu_seconds());
    let metrics = fascicle_metrics(&fascicles, field, &MetricsOptions::default()).expect("metrics");
    let metrics_s = t.elapsed().as_secs_f64();
    let metrics_cpu = cpu_seconds() - cpu;
    let length = metrics.length_mm.map_or(f64::NAN, |l| l.mean);
    println!(
        "| {name} | {} | {seeds} | {:.2} | {trace_cpu:.2} | {setup_s:.2} | {trace_peak:.0} | {:.1} | {} | {:.1} | {:.1} | {:.0} | {:.2} | {metrics_cpu:.2} |",
        field.mesh.tets.len(),
        trace_s,
        100.0 * report.terminations.reached_insertion as f64 / seeds as f64,
        report.points,
        report.points as f64 / seeds as f64,
        (report.steps.accepted + report.steps.rejected) as f64 / seeds as f64,
        length,
        metrics_s,
    );
    drop(fascicles);
}

/// The reference field of a case name.
fn field(name: &str) -> Field {
    // ~200k tets each, cells about 1.6 mm.
    match name {
        "bent" => bent_sector([30.0, 70.0], 2.5, 30.0, [24, 77, 18]),
        _ => linear_box(DVec3::new(40.0, 30.0, 125.0), [24, 18, 77]),
    }
}

/// Runs every case in a child process of its own (so each peak memory is its own), or, with
/// arguments `FIELD SEEDS`, one case.
fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    if let [name, seeds] = &args[..] {
        let label = if name == "bent" {
            "bent sector (curved)"
        } else {
            "straight box"
        };
        case(label, &field(name), seeds.parse().expect("seed count"));
        return;
    }
    println!(
        "threads: {}, cores: {}",
        rayon::current_num_threads(),
        std::thread::available_parallelism().map_or(0, |n| n.get())
    );
    println!();
    println!(
        "| field | tets | fascicles | trace s (wall) | trace s (cpu) | of which set-up s | peak MB | reached % | points | points/line | steps/line | mean length mm | metrics s (wall) | metrics s (cpu) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let exe = std::env::current_exe().expect("own path");
    for name in ["bent", "straight"] {
        for seeds in ["10000", "250000"] {
            let out = std::process::Command::new(&exe)
                .args([name, seeds])
                .output()
                .expect("run a case");
            print!("{}", String::from_utf8_lossy(&out.stdout));
            eprint!("{}", String::from_utf8_lossy(&out.stderr));
        }
    }
}
