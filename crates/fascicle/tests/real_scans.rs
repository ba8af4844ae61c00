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

/// The pennate acceptance on the MRI gastrocnemius (`../shared/data/dti`): attachments from
/// half the DTI tracts, default options otherwise, scored on the other half: at most 15
/// degrees on average, at least 75% of points within 20, at least 99% of fascicles reaching
/// the insertion, their mean length within 15% of the tracts' extended to the surface.
#[test]
fn gastrocnemius_fibres_from_half_the_tracts_match_the_other_half() {
    use fascicle::compare::{compare, CompareOptions};
    use fascicle::pipeline::{compute, InputInfo};
    use fascicle::surface::attach::AttachmentSpec;
    use fascicle::tracts::read_tracts;
    use fascicle::Termination;

    let (Some(surface), Some(fit), Some(score)) = (
        scan("dti/MG.stl"),
        scan("dti/tracts_MG_a.tck"),
        scan("dti/tracts_MG_b.tck"),
    ) else {
        return;
    };
    let config = RunConfig {
        origin: vec![AttachmentSpec::Tracts(fit.clone())],
        insertion: vec![AttachmentSpec::Tracts(fit)],
        ..RunConfig::default()
    };
    let raw = read_surface(&surface).unwrap();
    let input = InputInfo::of(&raw, "MG.stl", "stl", 1.0, Vec::new());
    let run = compute(&raw, input, &config, &Silent).unwrap();
    let lines = &run.fascicles.lines;
    let reached = lines
        .iter()
        .filter(|l| l.termination == Termination::ReachedInsertion)
        .count();
    assert!(
        reached * 100 >= lines.len() * 99,
        "{reached} of {}",
        lines.len()
    );
    let tracts = read_tracts(&score).unwrap();
    let c = compare(
        &run.field,
        &tracts,
        Some(&run.fascicles),
        &CompareOptions::default(),
    )
    .unwrap()
    .comparison;
    assert!(c.field.mean_deg <= 15.0, "{:?}", c.field);
    assert!(c.field.within_20 >= 0.75, "{:?}", c.field);
    assert!(c.field.mean_deg < c.long_axis.mean_deg - 10.0);
    let extended = c.length_mm.tracts_extended.unwrap().mean;
    let fascicles = c.length_mm.fascicles.unwrap().mean;
    assert!(
        (fascicles - extended).abs() <= 0.15 * extended,
        "{fascicles} mm against {extended} mm"
    );
}
