//! `fascicle compare`: tracts against a run's field, its files, and its refusals.

mod common;

use std::path::Path;

use common::{fascicle, ok, ok_words, read_table};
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

/// Runs the cylinder phantom into `d/run` with `seeds` fascicles and no tubes.
fn cylinder_run(d: &Path, seeds: usize) {
    let seeds = seeds.to_string();
    ok(
        d,
        &[
            "run",
            "--phantom",
            "cylinder",
            "-o",
            "run",
            "--seeds",
            &seeds,
            "--no-tubes",
            "-q",
        ],
    );
}

/// The mean angle of `d/run`'s comparison as `summarize` tables it.
fn summarized_angle(d: &Path) -> f64 {
    ok(d, &["summarize", "run", "-o", "table.csv", "--force"]);
    let rows = read_table(&d.join("table.csv"));
    rows[0]["compare_angle_mean_deg"].parse().unwrap()
}

#[test]
fn compare_scores_a_runs_field_and_writes_its_three_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    cylinder_run(d, 100);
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
    let value = summarized_angle(d);
    assert!((value - 30.0).abs() < 1e-4, "{value}");
}

#[test]
fn bad_tracts_exit_1_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    cylinder_run(d, 50);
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

/// A tensor volume (FSL's order and frame) of fibres along z, the cylinder phantom's field,
/// over the run's mesh: 2 mm voxels, an oblique sform (30 degrees about y) with i negated,
/// or as principal eigenvectors when `vector`.
fn dti_along_z(run: &Path, vector: bool) -> Vec<u8> {
    use glam::{DMat3, DMat4};
    let field = fascicle::field::read_field_vtu(&run.join("field.vtu")).unwrap();
    let b = fascicle::geom::Aabb::from_points(&field.mesh.nodes);
    let linear = DMat3::from_rotation_y(30f64.to_radians())
        * DMat3::from_diagonal(DVec3::new(-2.0, 2.0, 2.0));
    // Voxel centres over a box around the muscle whatever the rotation.
    let half = 0.5 * (b.max - b.min).length() + 4.0;
    let n = (2.0 * half / 2.0).ceil() as usize;
    let corner = b.center() - linear * DVec3::splat(0.5 * (n as f64 - 1.0));
    let affine = DMat4::from_mat3_translation(linear, corner);
    // In FSL's frame: along the voxel axes (det < 0, so i is not negated).
    let axes = DMat3::from_cols(
        linear.x_axis.normalize(),
        linear.y_axis.normalize(),
        linear.z_axis.normalize(),
    );
    let d = axes.inverse() * DVec3::Z;
    let t = |i: usize, j: usize| 0.4e-3 * f64::from(u8::from(i == j)) + 1.2e-3 * d[i] * d[j];
    let per_voxel: Vec<f64> = if vector {
        vec![d.x, d.y, d.z]
    } else {
        vec![t(0, 0), t(0, 1), t(0, 2), t(1, 1), t(1, 2), t(2, 2)]
    };
    let voxels = n * n * n;
    let mut values = vec![0f32; voxels * per_voxel.len()];
    for (q, &c) in per_voxel.iter().enumerate() {
        values[q * voxels..(q + 1) * voxels].fill(c as f32);
    }
    fascicle::dti::nifti::write_nifti_f32(&[n, n, n, per_voxel.len()], affine, 0, &values)
}

#[test]
fn compare_scores_a_dti_volume_voxel_by_voxel() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    cylinder_run(d, 50);
    std::fs::write(d.join("tensor.nii"), dti_along_z(&d.join("run"), false)).unwrap();
    std::fs::write(d.join("v1.nii"), dti_along_z(&d.join("run"), true)).unwrap();
    let r = ok(
        d,
        &[
            "compare",
            "run",
            "tensor.nii",
            "--dti-convention",
            "fsl",
            "--json",
        ],
    );
    let j = r.json();
    assert!(j["field"]["p90_deg"].as_f64().unwrap() < 1e-3, "{j}");
    assert_eq!(j["measured"].as_str(), Some("dti volume"));
    assert_eq!(j["muscle_in_view_share"].as_f64(), Some(1.0));
    let inside = j["inside"].as_u64().unwrap();
    assert!(inside > 100, "{j}");
    let rows = read_table(&d.join("run").join("compare_voxels.csv"));
    assert_eq!(rows.len() as u64, inside);
    assert!(d.join("run").join("compare.png").is_file());
    // The eigenvector map reads the same with its convention, and is refused without it.
    let j = ok_words(d, "compare run v1.nii --dti-convention fsl --json -o v1").json();
    assert!(j["field"]["p90_deg"].as_f64().unwrap() < 1e-3, "{j}");
    let r = fascicle(d, &["compare", "run", "v1.nii", "-o", "none"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("--dti-convention"), "{}", r.stderr);
    assert!(!d.join("none").exists());
    // The wrong frame is far off: world instead of FSL's voxel axes (30 degrees apart).
    let j = ok_words(
        d,
        "compare run v1.nii --dti-convention fsl --dti-frame world --json -o world",
    )
    .json();
    assert!(
        (j["field"]["mean_deg"].as_f64().unwrap() - 30.0).abs() < 1e-3,
        "{j}"
    );
    // summarize reads the voxel comparison like a tract one.
    let value = summarized_angle(d);
    assert!(value < 1e-3, "{value}");
}

#[test]
fn bad_dti_volumes_exit_1_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    cylinder_run(d, 20);
    let good = dti_along_z(&d.join("run"), false);
    std::fs::write(d.join("cut.nii"), &good[..good.len() - 100]).unwrap();
    let mut singular = good.clone();
    for b in &mut singular[280..328] {
        *b = 0; // the sform's rows: all zero
    }
    std::fs::write(d.join("singular.nii"), &singular).unwrap();
    let mut far = good.clone();
    far[292..296].copy_from_slice(&5000f32.to_le_bytes()); // srow_x[3]: 5 m along x
    std::fs::write(d.join("far.nii"), &far).unwrap();
    let mut zeros = good.clone();
    zeros[352..].fill(0);
    std::fs::write(d.join("zeros.nii"), &zeros).unwrap();
    for (file, why) in [
        ("cut.nii", "truncated"),
        ("singular.nii", "singular"),
        ("far.nii", "field of view"),
        ("zeros.nii", "no voxel with a direction"),
    ] {
        let r = fascicle(
            d,
            &[
                "compare",
                "run",
                file,
                "-o",
                "out",
                "--dti-convention",
                "fsl",
            ],
        );
        assert_eq!(r.code, 1, "{file}: {}", r.stdout);
        assert!(r.stderr.contains(why), "{file}: {}", r.stderr);
        assert!(!d.join("out").exists(), "{file}");
    }
}
