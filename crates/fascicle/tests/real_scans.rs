//! The whole-muscle checks on the paper's CT surfaces, where `../shared/data` (beside the
//! repository) holds them; skipped, with a note, on machines without the data.

use std::path::PathBuf;

use fascicle::pipeline::RunConfig;
use fascicle::surface::{label_surface_with, prepare_surface, read_surface};
use fascicle::volume::mesh;
use fascicle::Silent;

fn scan(name: &str) -> Option<PathBuf> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(name);
    if path.is_file() {
        Some(path)
    } else {
        eprintln!("{} not present: skipped", path.display());
        None
    }
}

/// Repaired and meshed with the default options: the mesh keeps the surface's volume within
/// 1%, drops no part and labels both attachments with many faces.
fn check_whole_muscle(name: &str) {
    let Some(path) = scan(name) else {
        return;
    };
    let config = RunConfig::default();
    let raw = read_surface(&path).unwrap();
    let (surface, _) = prepare_surface(&raw, config.repair.as_ref(), &[], &Silent).unwrap();
    let (labelled, _) = label_surface_with(&surface, &[], &[], &config.attach).unwrap();
    let (tets, report) = mesh(&labelled, &config.mesh_options(), &Silent).unwrap();
    let relative = (report.volume - report.surface_volume).abs() / report.surface_volume;
    assert!(relative < 0.01, "{name}: volume off by {relative}");
    for w in &report.warnings {
        assert!(
            !w.contains("dropped") && !w.contains("smaller than the cells"),
            "{name}: {w}"
        );
    }
    let stuffing = report.stuffing.as_ref().unwrap();
    assert_eq!(stuffing.dropped_components, 0, "{name}");
    assert!(
        report.min_dihedral_deg > 10.0,
        "{name}: {}",
        report.min_dihedral_deg
    );
    assert!(
        report.faces.origin > 100 && report.faces.insertion > 100,
        "{name}"
    );
    tets.validate().unwrap();
}

#[test]
fn the_raw_triceps_meshes_whole() {
    check_whole_muscle("triceps-raw.stl");
}

#[test]
fn the_cut_biceps_meshes_whole() {
    check_whole_muscle("biceps-cut.stl");
}

/// `auto` on the raw triceps as segmented (after the repair `run` does): the origins are the
/// narrow ends of its heads at the proximal end (high z), the insertion its single distal end,
/// and the default run's fascicles reach the insertion.
#[test]
fn the_raw_triceps_gets_its_heads_as_origins_and_its_fascicles_reach() {
    let Some(path) = scan("triceps-raw.stl") else {
        return;
    };
    let config = RunConfig::default();
    let raw = read_surface(&path).unwrap();
    let (surface, _) = prepare_surface(&raw, config.repair.as_ref(), &[], &Silent).unwrap();
    let (labelled, attach) = label_surface_with(&surface, &[], &[], &config.attach).unwrap();
    let tips = &attach.auto[0].tips;
    let z = |role: &str| -> Vec<f64> {
        tips.iter()
            .filter(|t| t.role == role)
            .map(|t| t.position[2])
            .collect()
    };
    // The muscle runs from z = -595 (distal) to z = -320 (proximal).
    assert!(z("origin").len() >= 2, "{tips:#?}");
    assert!(z("origin").iter().all(|&z| z > -400.0), "{tips:#?}");
    assert_eq!(z("insertion").len(), 1, "{tips:#?}");
    assert!(z("insertion")[0] < -550.0, "{tips:#?}");
    let (tets, _) = mesh(&labelled, &config.mesh_options(), &Silent).unwrap();
    let (field, _) = fascicle::field::solve(tets, &config.solve, &Silent).unwrap();
    let (_, report) = fascicle::trace::trace(&field, &config.trace_options(), &Silent).unwrap();
    let reached = report.terminations.reached_insertion;
    assert!(
        reached * 100 >= 99 * report.seeds,
        "{reached} of {}: {:?}",
        report.seeds,
        report.terminations
    );
}

/// The raw triceps' element faces are removed and it is closed; the STL written from the
/// repaired surface reads back as the same watertight surface, without duplicates.
#[test]
fn the_raw_triceps_repaired_reads_back_watertight_from_stl() {
    let Some(path) = scan("triceps-raw.stl") else {
        return;
    };
    let raw = read_surface(&path).unwrap();
    let options = fascicle::surface::repair::RepairOptions::default();
    let (repaired, _) = prepare_surface(&raw, Some(&options), &[], &Silent).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("triceps.stl");
    fascicle::surface::write_surface(&out, &repaired).unwrap();
    let back = read_surface(&out).unwrap();
    let report = fascicle::surface::inspect::inspect(&back, &Silent).unwrap();
    assert!(report.watertight && report.outward, "{report:#?}");
    assert_eq!(report.duplicate_triangles, 0);
    assert_eq!(back.len(), repaired.len());
}
