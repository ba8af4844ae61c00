//! `fascicle compare`: tracts against a run's field, its files, and its refusals.

mod common;

use std::path::Path;

use common::{fascicle, ok, read_table};
use fascicle::tracts::{write_tck, Tracts};
use glam::DVec3;

/// Tracts along the cylinder phantom's axis (z), tilted by `tilt` degrees about x, shifted
/// by `shift`.
fn tracts_in(run: &Path, tilt: f64, shift: f64) -> Tracts {
    let field = fascicle::field::read_field_vtu(&run.join("field.vtu")).unwrap();
    let b = fascicle::geom::Aabb::from_points(&field.mesh.nodes);
    let (c, r) = (b.center(), 0.25 * (b.max.x - b.min.x));
    let d = DVec3::new(0.0, tilt.to_radians().sin(), tilt.to_radians().cos());
    let length = 0.5 * (b.max.z - b.min.z);
    Tracts::from_lines((0..8).map(|k| {
        let a = std::f64::consts::TAU * k as f64 / 8.0;
        let start = c + r * DVec3::new(a.cos(), a.sin(), 0.0) - 0.5 * length * d + DVec3::X * shift;
        (0..length as usize)
            .map(|s| start + s as f64 * d)
            .collect::<Vec<_>>()
    }))
}

#[test]
fn compare_scores_a_runs_field_and_writes_its_three_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        d,
        &[
            "run",
            "--phantom",
            "cylinder",
            "-o",
            "run",
            "--seeds",
            "100",
            "--no-tubes",
            "-q",
        ],
    );
    std::fs::write(
        d.join("along.tck"),
        write_tck(&tracts_in(&d.join("run"), 0.0, 0.0)),
    )
    .unwrap();
    std::fs::write(
        d.join("tilted.tck"),
        write_tck(&tracts_in(&d.join("run"), 30.0, 0.0)),
    )
    .unwrap();
    let r = ok(d, &["compare", "run", "along.tck", "--json"]);
    let j = r.json();
    assert!(j["field"]["mean_deg"].as_f64().unwrap() < 1e-4, "{j}");
    assert_eq!(j["inside_share"].as_f64(), Some(1.0));
    for f in ["compare.json", "compare_points.csv", "compare.png"] {
        assert!(d.join("run").join(f).is_file(), "{f}");
    }
    // A second comparison needs --force, and measures the tilt (f32 points: 1e-4 degrees).
    let again = fascicle(d, &["compare", "run", "tilted.tck"]);
    assert_eq!(again.code, 1);
    assert!(again.stderr.contains("--force"), "{}", again.stderr);
    let j = ok(d, &["compare", "run", "tilted.tck", "--json", "--force"]).json();
    assert!(
        (j["field"]["mean_deg"].as_f64().unwrap() - 30.0).abs() < 1e-4,
        "{j}"
    );
    // summarize carries the comparison.
    ok(d, &["summarize", "run", "-o", "table.csv"]);
    let rows = read_table(&d.join("table.csv"));
    let value: f64 = rows[0]["compare_angle_mean_deg"].parse().unwrap();
    assert!((value - 30.0).abs() < 1e-4, "{value}");
}

#[test]
fn bad_tracts_exit_1_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        d,
        &[
            "run",
            "--phantom",
            "cylinder",
            "-o",
            "run",
            "--seeds",
            "50",
            "--no-tubes",
            "-q",
        ],
    );
    let good = write_tck(&tracts_in(&d.join("run"), 0.0, 0.0));
    std::fs::write(d.join("empty.tck"), b"").unwrap();
    std::fs::write(d.join("cut.tck"), &good[..good.len() - 30]).unwrap();
    std::fs::write(
        d.join("far.tck"),
        write_tck(&tracts_in(&d.join("run"), 0.0, 500.0)),
    )
    .unwrap();
    std::fs::write(d.join("zero.trk"), {
        let mut h = vec![0u8; 1000];
        h[..6].copy_from_slice(b"TRACK\0");
        h[996..1000].copy_from_slice(&1000i32.to_le_bytes());
        h
    })
    .unwrap();
    for (file, why) in [
        ("empty.tck", "empty"),
        ("cut.tck", "truncated"),
        ("far.tck", "another frame"),
        ("zero.trk", "voxel size"),
        ("missing.tck", "missing.tck"),
    ] {
        let r = fascicle(d, &["compare", "run", file, "-o", "out"]);
        assert_eq!(r.code, 1, "{file}: {}", r.stdout);
        assert!(r.stderr.contains(why), "{file}: {}", r.stderr);
        assert!(!d.join("out").join("compare.json").exists(), "{file}");
        assert!(!d.join("out").join("compare_points.csv").exists(), "{file}");
    }
}
