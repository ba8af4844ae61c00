//! The tracing stage end to end on reference fields: thread-count determinism of the written
//! files and metrics, streamed tracing against in-memory tracing, and (where Gmsh is
//! installed) that Gmsh reads the geometry and the view.

use std::path::Path;
use std::process::Command;

use fascicle::export::{
    write_fascicles_csv_file, write_fascicles_vtp, write_streamlines_geo_file,
    write_streamlines_pos_file, GeoOptions, Precision, VtpOptions, VtpStream,
};
use fascicle::trace::analytic::bent_sector;
use fascicle::trace::metrics::MetricsAccumulator;
use fascicle::trace::{fascicle_metrics, trace, MetricsOptions, SeedingMethod, TraceOptions};
use fascicle::trace::{trace_in_batches, Batch};
use fascicle::{Field, Silent};

fn outputs(field: &Field, options: &TraceOptions, dir: &Path, threads: usize) -> (Vec<u8>, String) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let (f, _) = trace(field, options, &Silent).unwrap();
        let m = fascicle_metrics(&f, field, &MetricsOptions::default()).unwrap();
        let path = dir.join(format!("fascicles-{threads}.vtp"));
        write_fascicles_vtp(&path, &f, &Default::default()).unwrap();
        (
            std::fs::read(&path).unwrap(),
            serde_json::to_string(&m).unwrap(),
        )
    })
}

#[test]
fn one_and_two_threads_write_identical_fascicles_and_metrics() {
    let field = bent_sector([40.0, 60.0], 1.5, 10.0, [3, 30, 2]);
    let dir = tempfile::tempdir().unwrap();
    for seeding in [
        SeedingMethod::Area,
        SeedingMethod::Flux,
        SeedingMethod::Grid,
        SeedingMethod::Volume,
    ] {
        let o = TraceOptions {
            seeding,
            seeds: 200,
            grid: [12, 6],
            ..TraceOptions::default()
        };
        let (vtp1, json1) = outputs(&field, &o, dir.path(), 1);
        let (vtp2, json2) = outputs(&field, &o, dir.path(), 2);
        assert!(
            vtp1 == vtp2,
            "{seeding:?}: fascicles.vtp differs between thread counts"
        );
        assert_eq!(json1, json2, "{seeding:?}");
        assert!(json1.contains("\"reached_insertion\""));
    }
}

#[test]
fn streamed_batches_give_the_in_memory_fascicles_file_and_metrics() {
    let field = bent_sector([40.0, 60.0], 1.5, 10.0, [3, 30, 2]);
    let o = TraceOptions {
        seeds: 300,
        ..TraceOptions::default()
    };
    let (whole, report) = trace(&field, &o, &Silent).unwrap();
    let metrics = fascicle_metrics(&whole, &field, &MetricsOptions::default()).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for (batch, options) in [
        (7, VtpOptions::default()),
        (
            64,
            VtpOptions {
                precision: Precision::F64,
                compress: true,
            },
        ),
        (1000, VtpOptions::default()),
    ] {
        let path = dir.path().join(format!("streamed-{batch}.vtp"));
        let mut file = VtpStream::create(&path, options).unwrap();
        let mut acc = MetricsAccumulator::new(&field, &MetricsOptions::default()).unwrap();
        let (mut pilots, mut lines) = (0, Vec::new());
        let streamed_report = trace_in_batches(&field, &o, &Silent, batch, &mut |b| {
            match b {
                Batch::Pilot(p) => {
                    // Spread over every seed, and traced exactly as in its batch.
                    assert!(p.len() <= 300 && whole.lines.contains(&p[p.len() - 1]));
                    pilots += 1;
                    acc.prime(&p);
                }
                Batch::Lines(b) => {
                    assert!(b.len() <= batch);
                    acc.add(&b)?;
                    file.push(&b)?;
                    lines.extend(b);
                }
            }
            Ok(())
        })
        .unwrap();
        file.finish().unwrap();
        assert_eq!(pilots, usize::from(batch < 300), "batch {batch}");
        assert_eq!(lines, whole.lines, "batch {batch}");
        assert_eq!(format!("{streamed_report:?}"), format!("{report:?}"));
        assert_eq!(acc.finish(), metrics, "batch {batch}");
        let memory = dir.path().join(format!("memory-{batch}.vtp"));
        write_fascicles_vtp(&memory, &whole, &options).unwrap();
        assert!(
            std::fs::read(&path).unwrap() == std::fs::read(&memory).unwrap(),
            "batch {batch}: the streamed file differs"
        );
    }
    // No part file is left behind, and a stream dropped midway leaves nothing.
    let dropped = dir.path().join("dropped.vtp");
    let mut file = VtpStream::create(&dropped, VtpOptions::default()).unwrap();
    file.push(&whole.lines[..10]).unwrap();
    drop(file);
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names
            .iter()
            .all(|n| !n.ends_with(".part") && n != "dropped.vtp"),
        "{names:?}"
    );
}

#[test]
fn gmsh_reads_streamlines_geo_and_pos() {
    let field = bent_sector([40.0, 60.0], 1.0, 10.0, [2, 16, 2]);
    let o = TraceOptions {
        seeds: 25,
        ..TraceOptions::default()
    };
    let (f, _) = trace(&field, &o, &Silent).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let geo = dir.path().join("streamlines.geo");
    let pos = dir.path().join("streamlines.pos");
    let opts = GeoOptions {
        physical_groups: true,
        ..GeoOptions::default()
    };
    write_streamlines_geo_file(&geo, &f, &opts).unwrap();
    write_streamlines_pos_file(&pos, &f).unwrap();
    write_fascicles_csv_file(&dir.path().join("fascicles.csv"), &f, None).unwrap();
    let script = format!(
        r#"
import gmsh
gmsh.initialize(["-noenv"])
gmsh.option.setNumber("General.Terminal", 0)
gmsh.open(r"{geo}")
print("curves", len(gmsh.model.getEntities(1)))
print("points", len(gmsh.model.getEntities(0)))
print("groups", len(gmsh.model.getPhysicalGroups(1)))
gmsh.clear()
gmsh.open(r"{pos}")
tags = gmsh.view.getTags()
types, counts, data = gmsh.view.getListData(tags[0])
print("views", len(tags))
print("lines", dict(zip(types, counts)).get("SL", 0))
gmsh.finalize()
"#,
        geo = geo.display(),
        pos = pos.display()
    );
    let Ok(out) = Command::new("python3").args(["-c", &script]).output() else {
        eprintln!("skipped: python3 is not installed");
        return;
    };
    if String::from_utf8_lossy(&out.stderr).contains("No module named 'gmsh'") {
        eprintln!("skipped: the gmsh Python module is not installed");
        return;
    }
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let value = |key: &str| -> usize {
        text.lines()
            .find_map(|l| l.strip_prefix(key).map(|v| v.trim().parse().unwrap()))
            .unwrap_or_else(|| panic!("no {key} in {text}"))
    };
    let points: usize = f.lines.iter().map(|l| l.points.len()).sum();
    let segments: usize = f.lines.iter().map(|l| l.points.len() - 1).sum();
    assert_eq!(value("curves "), f.lines.len());
    assert_eq!(value("points "), points);
    assert_eq!(value("groups "), 1);
    assert_eq!(value("views "), 1);
    assert_eq!(value("lines "), segments);
}
