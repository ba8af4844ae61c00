//! Comparison benchmark: 400 synthetic tracts (30 points each, oblique) against the field of
//! a ~300k-tet box, and, where `../shared/data/dti` holds them, the gastrocnemius tracts
//! against a field solved on MG.stl's mesh by the default chain. Wall-clock seconds of
//! `compare` alone (the field is built or read first).
//!
//! Run: `cargo bench -p fascicle --bench compare` (release). Prints a markdown table.

use std::path::PathBuf;
use std::time::Instant;

use fascicle::compare::{compare, CompareOptions};
use fascicle::trace::analytic::linear_box;
use fascicle::tracts::{read_tracts, Tracts};
use glam::DVec3;

fn synthetic_tracts(low: DVec3, high: DVec3, count: usize) -> Tracts {
    let d = DVec3::new(0.3, 0.1, 1.0).normalize();
    let size = high - low;
    let lines = (0..count).map(|k| {
        let u = (k % 20) as f64 / 20.0 + 0.025;
        let v = (k / 20) as f64 / (count / 20).max(1) as f64 + 0.01;
        let start = low + DVec3::new(0.2 + 0.5 * u, 0.2 + 0.5 * v, 0.1) * size;
        (0..30)
            .map(|s| start + s as f64 * 0.01 * size.z * d)
            .collect::<Vec<_>>()
    });
    Tracts::from_lines(lines)
}

fn row(name: &str, tets: usize, tracts: &Tracts, seconds: f64, mean: f64) {
    println!(
        "| {name} | {tets} | {} | {} | {seconds:.3} | {mean:.2} |",
        tracts.len(),
        tracts.points.len()
    );
}

fn main() {
    println!("| case | tets | tracts | points | compare s | mean angle deg |");
    println!("|---|---|---|---|---|---|");
    let field = linear_box(DVec3::new(40.0, 30.0, 120.0), [36, 27, 52]);
    let tracts = synthetic_tracts(DVec3::ZERO, DVec3::new(40.0, 30.0, 120.0), 400);
    let t = Instant::now();
    let c = compare(&field, &tracts, None, &CompareOptions::default()).expect("compare");
    row(
        "box, oblique tracts",
        field.mesh.tets.len(),
        &tracts,
        t.elapsed().as_secs_f64(),
        c.comparison.field.mean_deg,
    );
    let dti = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/dti");
    let run = std::env::var_os("FASCICLE_MG_RUN").map(PathBuf::from);
    if let (true, Some(run)) = (dti.is_dir(), run) {
        let field = fascicle::field::read_field_vtu(&run.join("field.vtu")).expect("field");
        let tracts = read_tracts(&dti.join("tracts_MG.tck")).expect("tracts");
        let t = Instant::now();
        let c = compare(&field, &tracts, None, &CompareOptions::default()).expect("compare");
        row(
            "MG, DTI tracts",
            field.mesh.tets.len(),
            &tracts,
            t.elapsed().as_secs_f64(),
            c.comparison.field.mean_deg,
        );
    } else {
        eprintln!("set FASCICLE_MG_RUN=DIR (a run of MG.stl) to time the gastrocnemius case");
    }
}
