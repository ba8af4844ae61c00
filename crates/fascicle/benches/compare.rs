//! Comparison benchmark: 400 synthetic tracts (30 points each, oblique) against the field of
//! a ~300k-tet box, and, where `../shared/data/dti` holds them, the gastrocnemius tracts
//! against a field solved on MG.stl's mesh by the default chain. Wall-clock seconds of
//! `compare` alone (the field is built or read first).
//!
//! A second table: a DTI tensor volume (NIfTI, 1 mm voxels over the box and a margin)
//! read and compared voxel by voxel against the same field.
//!
//! Run: `cargo bench -p fascicle --bench compare` (release). Prints markdown tables.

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
    volume_case(&field);
}

/// A uniform oblique tensor field on 1 mm voxels, 4 mm beyond the box on every side.
fn volume_case(field: &fascicle::Field) {
    use fascicle::dti::{nifti::write_nifti_f32, read_dti_bytes, DtiConvention, DtiOptions};
    use glam::DMat4;
    let margin = 4.0;
    let dims = [48usize, 38, 128];
    let affine = DMat4::from_translation(DVec3::splat(-margin));
    let d = DVec3::new(0.3, 0.1, 1.0).normalize();
    let t = |i: usize, j: usize| 0.4e-3 * f64::from(u8::from(i == j)) + 1.2e-3 * d[i] * d[j];
    let per_voxel = [t(0, 0), t(1, 1), t(2, 2), t(0, 1), t(0, 2), t(1, 2)];
    let n = dims.iter().product::<usize>();
    let mut values = vec![0f32; 6 * n];
    for (q, &c) in per_voxel.iter().enumerate() {
        values[q * n..(q + 1) * n].fill(c as f32);
    }
    let bytes = write_nifti_f32(&[dims[0], dims[1], dims[2], 6], affine, 0, &values);
    let options = DtiOptions {
        convention: Some(DtiConvention::Mrtrix),
        ..DtiOptions::default()
    };
    let t = Instant::now();
    let volume = read_dti_bytes(&bytes, &options).expect("volume");
    let read = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let c = fascicle::compare::voxels::compare_voxels(field, &volume).expect("compare");
    let seconds = t.elapsed().as_secs_f64();
    println!();
    println!("| case | tets | voxels | inside | read s | compare s | mean angle deg |");
    println!("|---|---|---|---|---|---|---|");
    println!(
        "| box, tensor volume | {} | {} | {} | {read:.3} | {seconds:.3} | {:.2} |",
        field.mesh.tets.len(),
        n,
        c.comparison.inside,
        c.comparison.field.mean_deg
    );
}
