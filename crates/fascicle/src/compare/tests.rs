use glam::{DMat3, DVec3};

use super::*;
use crate::geom::Label;
use crate::volume::structured::box_mesh;

const PENNATION: f64 = 25.0;
const MIN: DVec3 = DVec3::new(-20.0, -10.0, 0.0);
const MAX: DVec3 = DVec3::new(20.0, 10.0, 80.0);

/// A bipennate fibre direction: tilted by 25 degrees towards +x for x > 0, towards -x for
/// x < 0 (the two halves meet on the cell faces at x = 0).
fn bipennate(p: DVec3) -> DVec3 {
    let s = PENNATION.to_radians();
    DVec3::new(p.x.signum() * s.sin(), 0.0, s.cos())
}

/// A box field whose fibre in every tet is `direction` at the tet's centroid.
fn field_of(direction: impl Fn(DVec3) -> DVec3) -> Field {
    let mesh = box_mesh(MIN, MAX, [8, 4, 16], |c| {
        if c.z > MAX.z - 1e-9 {
            Label::Origin
        } else if c.z < 1e-9 {
            Label::Insertion
        } else {
            Label::Free
        }
    });
    let potential: Vec<f64> = mesh.nodes.iter().map(|p| p.z / MAX.z).collect();
    let cell_gradient = (0..mesh.tets.len())
        .map(|t| {
            let c = mesh.corners(t).iter().sum::<DVec3>() / 4.0;
            -direction(c)
        })
        .collect();
    Field {
        gradient: vec![DVec3::Z; mesh.nodes.len()],
        potential,
        cell_gradient,
        mesh,
    }
}

/// Tracts drawn along the bipennate field, 1-mm steps, away from x = 0.
fn bipennate_tracts() -> Tracts {
    let mut lines = Vec::new();
    for side in [-1.0, 1.0] {
        for (x0, y0, z0) in [(2.0, -5.0, 10.0), (3.0, 0.0, 25.0), (2.5, 6.0, 40.0)] {
            let start = DVec3::new(side * x0, y0, z0);
            let d = bipennate(start);
            lines.push((0..25).map(|s| start + s as f64 * d).collect::<Vec<_>>());
        }
    }
    Tracts::from_lines(lines)
}

/// Where the ray `p + t d` (t > 0) leaves the box.
fn exit(p: DVec3, d: DVec3) -> f64 {
    (0..3)
        .filter(|&k| d[k] != 0.0)
        .map(|k| {
            let wall = if d[k] > 0.0 { MAX[k] } else { MIN[k] };
            (wall - p[k]) / d[k]
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn tracts_drawn_from_the_field_score_zero_and_the_long_axis_their_tilt() {
    let field = field_of(bipennate);
    let c = compare(
        &field,
        &bipennate_tracts(),
        None,
        &CompareOptions::default(),
    )
    .unwrap();
    let r = &c.comparison;
    assert_eq!(r.points, 6 * 23);
    assert_eq!(r.inside_share, 1.0);
    assert!(
        r.field.mean_deg < 1e-6 && r.field.p90_deg < 1e-6,
        "{:?}",
        r.field
    );
    assert_eq!(r.field.within_10, 1.0);
    let axis = DVec3::from_array(r.long_axis_direction);
    assert!(axis.angle_between(DVec3::Z) < 1e-12, "{axis}");
    assert!(
        (r.long_axis.mean_deg - PENNATION).abs() < 1e-6,
        "{:?}",
        r.long_axis
    );
    assert_eq!(r.long_axis.within_20, 0.0);
    assert_eq!(r.regions.len(), 5);
    assert!(r
        .regions
        .iter()
        .all(|g| g.field.is_none_or(|a| a.mean_deg < 1e-6)));
}

#[test]
fn a_field_rotated_by_fifteen_degrees_scores_fifteen() {
    // The same rotation about y for every fibre: each (in the x-z plane) turns by 15 degrees.
    let turn = DMat3::from_rotation_y(15f64.to_radians());
    let field = field_of(|p| turn * bipennate(p));
    let c = compare(
        &field,
        &bipennate_tracts(),
        None,
        &CompareOptions::default(),
    )
    .unwrap();
    let f = c.comparison.field;
    assert!(
        (f.mean_deg - 15.0).abs() < 1e-6 && (f.p90_deg - 15.0).abs() < 1e-6,
        "{f:?}"
    );
    assert_eq!((f.within_10, f.within_20), (0.0, 1.0));
}

#[test]
fn tracts_extend_to_the_surface_exactly_and_pennation_is_measured_at_the_walls() {
    let field = field_of(bipennate);
    let tracts = bipennate_tracts();
    let c = compare(&field, &tracts, None, &CompareOptions::default()).unwrap();
    let want: Vec<f64> = tracts
        .iter()
        .map(|t| {
            let d = (t[1] - t[0]).normalize();
            exit(t[0], -d) + crate::geom::polyline::polyline_length(t) + exit(t[t.len() - 1], d)
        })
        .collect();
    let lengths = c.comparison.length_mm;
    let mean = want.iter().sum::<f64>() / want.len() as f64;
    let got = lengths.tracts_extended.unwrap();
    assert!((got.mean - mean).abs() < 1e-9, "{} vs {mean}", got.mean);
    assert_eq!(lengths.tracts_not_extended, 0);
    // The lines leave through the bottom (pennation 90 - 25) and the sides (25).
    let p = c.comparison.pennation_deg.tracts.unwrap();
    assert!((p.min - PENNATION).abs() < 1e-9 && (p.max - (90.0 - PENNATION)).abs() < 1e-9);
}

#[test]
fn tracts_in_another_frame_or_filtered_away_are_refused() {
    let field = field_of(bipennate);
    let far = bipennate_tracts().transformed(glam::DMat4::from_translation(DVec3::X * 500.0));
    let e = compare(&field, &far, None, &CompareOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("another frame") && e.contains("scale or transform"),
        "{e}"
    );
    let strict = CompareOptions {
        filter: TractFilter {
            min_length_mm: 100.0,
            ..TractFilter::default()
        },
        ..CompareOptions::default()
    };
    let e = compare(&field, &bipennate_tracts(), None, &strict)
        .unwrap_err()
        .to_string();
    assert!(e.contains("6 are shorter than 100 mm"), "{e}");
}

#[test]
fn the_scores_csv_has_a_row_per_scored_point() {
    let field = field_of(bipennate);
    let c = compare(
        &field,
        &bipennate_tracts(),
        None,
        &CompareOptions::default(),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scores.csv");
    write_scores_csv(&path, &c.scores).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows.len(), 1 + c.scores.len());
    assert!(rows[1].starts_with("1,1,"), "{}", rows[1]);
    assert!(rows[1].split(',').nth(6).unwrap().parse::<f64>().unwrap() < 1e-6);
}

/// A DTI tensor volume of the bipennate field on a 2.5 mm grid wider than the box by 1.5
/// voxels on each side, i running towards -x (a flipped sform), in `convention`'s order and
/// frame.
fn bipennate_volume(convention: crate::dti::DtiConvention) -> crate::dti::DtiVolume {
    use crate::dti::nifti::write_nifti_f32 as nifti_bytes;
    use crate::dti::{read_dti_bytes, DtiFrame, DtiOptions, TensorOrder};
    let h = 2.5;
    let dims = [19usize, 11, 35];
    let origin = DVec3::new(MAX.x + 1.5 * h, MIN.y - 1.5 * h, MIN.z - 1.5 * h);
    let affine =
        glam::DMat4::from_mat3_translation(DMat3::from_diagonal(DVec3::new(-h, h, h)), origin);
    let n = dims.iter().product::<usize>();
    let mut values = vec![0f32; 6 * n];
    for v in 0..n {
        let ijk = DVec3::new(
            (v % dims[0]) as f64,
            ((v / dims[0]) % dims[1]) as f64,
            (v / (dims[0] * dims[1])) as f64,
        );
        let d = bipennate(affine.transform_point3(ijk));
        // The voxel axes are -x, y, z (det < 0: FSL does not negate i).
        let d = match convention.frame() {
            DtiFrame::World => d,
            DtiFrame::Voxel | DtiFrame::FslVoxel => DVec3::new(-d.x, d.y, d.z),
        };
        let t = |i: usize, j: usize| 0.4e-3 * f64::from(u8::from(i == j)) + 1.2e-3 * d[i] * d[j];
        let c = match convention.order() {
            TensorOrder::Fsl => [t(0, 0), t(0, 1), t(0, 2), t(1, 1), t(1, 2), t(2, 2)],
            TensorOrder::Mrtrix => [t(0, 0), t(1, 1), t(2, 2), t(0, 1), t(0, 2), t(1, 2)],
            TensorOrder::LowerTriangular => [t(0, 0), t(0, 1), t(1, 1), t(0, 2), t(1, 2), t(2, 2)],
        };
        for (q, x) in c.iter().enumerate() {
            values[v + q * n] = *x as f32;
        }
    }
    let bytes = nifti_bytes(&[dims[0], dims[1], dims[2], 6], affine, 0, &values);
    let options = DtiOptions {
        convention: Some(convention),
        ..DtiOptions::default()
    };
    read_dti_bytes(&bytes, &options).unwrap()
}

#[test]
fn a_dti_volume_of_the_field_scores_zero_in_every_convention() {
    use crate::dti::DtiConvention;
    let field = field_of(bipennate);
    for convention in [
        DtiConvention::Fsl,
        DtiConvention::Mrtrix,
        DtiConvention::Dipy,
    ] {
        let volume = bipennate_volume(convention);
        let c = voxels::compare_voxels(&field, &volume).unwrap();
        let r = &c.comparison;
        // The voxel centres inside the box: 16 x 8 x 32.
        assert_eq!(r.inside, 16 * 8 * 32, "{convention:?}");
        assert_eq!(r.points, 19 * 11 * 35);
        assert_eq!(r.muscle_in_view_share, 1.0);
        assert!(r.field.p90_deg < 1e-4, "{convention:?}: {:?}", r.field);
        assert!((r.long_axis.mean_deg - PENNATION).abs() < 1e-4);
        assert!(r
            .regions
            .iter()
            .all(|g| g.field.is_some_and(|a| a.mean_deg < 1e-4)));
    }
}

#[test]
fn a_dti_volume_against_a_rotated_field_scores_the_rotation() {
    let turn = DMat3::from_rotation_y(15f64.to_radians());
    let field = field_of(|p| turn * bipennate(p));
    let volume = bipennate_volume(crate::dti::DtiConvention::Fsl);
    let f = voxels::compare_voxels(&field, &volume)
        .unwrap()
        .comparison
        .field;
    assert!(
        (f.mean_deg - 15.0).abs() < 1e-4 && (f.p90_deg - 15.0).abs() < 1e-4,
        "{f:?}"
    );
}

#[test]
fn a_dti_volume_in_another_frame_is_refused_and_the_csv_has_the_inside_voxels() {
    let field = field_of(bipennate);
    let volume = bipennate_volume(crate::dti::DtiConvention::Mrtrix);
    let far = volume.transformed(glam::DMat4::from_translation(DVec3::X * 500.0));
    let e = voxels::compare_voxels(&field, &far)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("field of view") && e.contains("transform"),
        "{e}"
    );
    let back = far.transformed(glam::DMat4::from_translation(DVec3::X * -500.0));
    let c = voxels::compare_voxels(&field, &back).unwrap();
    assert!(c.comparison.field.p90_deg < 1e-4);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("voxels.csv");
    voxels::write_voxel_scores_csv(&path, &c.scores).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text.lines().count(), 1 + 16 * 8 * 32);
    assert!(
        text.lines().nth(1).unwrap().starts_with("2,2,2,"),
        "{text:.200}"
    );
}
