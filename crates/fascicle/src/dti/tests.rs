use glam::{DMat3, DMat4, DVec3};

use super::nifti::write_nifti_f32 as nifti_bytes;
use super::*;
use crate::compare::folded_angle_deg;

/// Two oblique sforms with 2 x 2.5 x 3 mm voxels: one with i negated (det < 0, as most
/// scanners store images) and one without (det > 0, where FSL negates i in its vectors).
fn affines() -> [DMat4; 2] {
    let rotation = DMat3::from_rotation_z(0.4) * DMat3::from_rotation_x(-0.2);
    let flipped = rotation * DMat3::from_diagonal(DVec3::new(-2.0, 2.5, 3.0));
    let plain = rotation * DMat3::from_diagonal(DVec3::new(2.0, 2.5, 3.0));
    let t = DVec3::new(-20.0, 5.0, 12.0);
    [
        DMat4::from_mat3_translation(flipped, t),
        DMat4::from_mat3_translation(plain, t),
    ]
}

/// The known world field: a direction that turns across the volume.
fn field_at(p: DVec3) -> DVec3 {
    DVec3::new(1.0, 0.3 + 0.02 * p.y, 0.5 - 0.01 * p.x).normalize()
}

const DIMS: [usize; 3] = [6, 5, 4];

/// The six components of the tensor at every voxel in `convention`'s order and frame, or the
/// vector (3 values) when `vector`.
fn volume_values(affine: DMat4, convention: DtiConvention, vector: bool) -> Vec<f32> {
    let n = DIMS.iter().product::<usize>();
    let count = if vector { 3 } else { 6 };
    let mut out = vec![0f32; n * count];
    let linear = DMat3::from_mat4(affine);
    let axes = DMat3::from_cols(
        linear.x_axis.normalize(),
        linear.y_axis.normalize(),
        linear.z_axis.normalize(),
    );
    let flip = DMat3::from_diagonal(DVec3::new(-1.0, 1.0, 1.0));
    let to_frame = match convention.frame() {
        DtiFrame::World => DMat3::IDENTITY,
        DtiFrame::Voxel => axes.inverse(),
        DtiFrame::FslVoxel if linear.determinant() > 0.0 => flip * axes.inverse(),
        DtiFrame::FslVoxel => axes.inverse(),
    };
    for v in 0..n {
        let ijk = DVec3::new(
            (v % DIMS[0]) as f64,
            ((v / DIMS[0]) % DIMS[1]) as f64,
            (v / (DIMS[0] * DIMS[1])) as f64,
        );
        let d = to_frame * field_at(affine.transform_point3(ijk));
        let c: Vec<f64> = if vector {
            vec![d.x, d.y, d.z]
        } else {
            let t =
                |i: usize, j: usize| 0.3e-3 * f64::from(u8::from(i == j)) + 1.5e-3 * d[i] * d[j];
            let (xx, xy, xz, yy, yz, zz) = (t(0, 0), t(0, 1), t(0, 2), t(1, 1), t(1, 2), t(2, 2));
            match convention.order() {
                TensorOrder::Fsl => vec![xx, xy, xz, yy, yz, zz],
                TensorOrder::Mrtrix => vec![xx, yy, zz, xy, xz, yz],
                TensorOrder::LowerTriangular => vec![xx, xy, yy, xz, yz, zz],
            }
        };
        for (q, x) in c.iter().enumerate() {
            out[v + q * n] = *x as f32;
        }
    }
    out
}

fn max_angle_to_field(volume: &DtiVolume) -> f64 {
    volume
        .voxels
        .iter()
        .map(|v| folded_angle_deg(v.direction, field_at(v.position)))
        .fold(0.0, f64::max)
}

#[test]
fn tensors_of_every_convention_give_the_world_field() {
    for affine in affines() {
        for convention in [
            DtiConvention::Fsl,
            DtiConvention::Mrtrix,
            DtiConvention::Dipy,
        ] {
            let values = volume_values(affine, convention, false);
            let bytes = nifti_bytes(&[DIMS[0], DIMS[1], DIMS[2], 6], affine, 0, &values);
            let given = DtiOptions {
                convention: Some(convention),
                ..DtiOptions::default()
            };
            for options in [given, DtiOptions::default()] {
                let volume = match read_dti_bytes(&bytes, &options) {
                    Ok(v) => v,
                    // FSL's order and the lower triangle differ by swapping yy and xz: when
                    // both give positive-definite tensors the data cannot tell them apart.
                    Err(e)
                        if options.convention.is_none() && convention != DtiConvention::Mrtrix =>
                    {
                        assert!(e.to_string().contains("cannot tell"), "{e}");
                        continue;
                    }
                    Err(e) => panic!("{convention:?} {options:?}: {e}"),
                };
                assert_eq!(volume.voxels.len(), DIMS.iter().product::<usize>());
                assert_eq!(volume.report.order, Some(convention.order()));
                assert_eq!(volume.report.frame, convention.frame());
                let worst = max_angle_to_field(&volume);
                assert!(worst < 1e-3, "{convention:?} {options:?}: {worst} deg");
                let fa = volume.voxels[0].fa;
                // Eigenvalues 1.8e-3, 0.3e-3, 0.3e-3.
                let expected = (0.5f64).sqrt() * (2.0 * 1.5f64.powi(2)).sqrt()
                    / (1.8f64.powi(2) + 2.0 * 0.09).sqrt();
                assert!((fa - expected).abs() < 1e-5, "{fa} vs {expected}");
            }
        }
    }
}

#[test]
fn the_order_found_is_said_and_the_wrong_order_is_far_off() {
    let affine = affines()[0];
    let values = volume_values(affine, DtiConvention::Mrtrix, false);
    let bytes = nifti_bytes(&[DIMS[0], DIMS[1], DIMS[2], 6], affine, 0, &values);
    let found = read_dti_bytes(&bytes, &DtiOptions::default()).unwrap();
    assert!(
        found.report.order_rule.starts_with("found"),
        "{}",
        found.report.order_rule
    );
    assert_eq!(found.report.not_positive_definite, 0);
    let forced = DtiOptions {
        convention: Some(DtiConvention::Fsl),
        ..DtiOptions::default()
    };
    let wrong = read_dti_bytes(&bytes, &forced).unwrap();
    assert!(wrong.report.not_positive_definite > wrong.voxels.len() / 2);
    assert!(max_angle_to_field(&wrong) > 20.0);
}

#[test]
fn symmatrix_intent_means_lower_triangular() {
    let affine = affines()[1];
    let values = volume_values(affine, DtiConvention::Dipy, false);
    let dims = [DIMS[0], DIMS[1], DIMS[2], 1, 6];
    let bytes = nifti_bytes(&dims, affine, nifti::INTENT_SYMMATRIX, &values);
    let volume = read_dti_bytes(&bytes, &DtiOptions::default()).unwrap();
    assert_eq!(volume.report.order, Some(TensorOrder::LowerTriangular));
    assert!(volume.report.order_rule.contains("intent"));
    assert!(max_angle_to_field(&volume) < 1e-3);
}

#[test]
fn vector_maps_need_their_convention() {
    for affine in affines() {
        for convention in [
            DtiConvention::Fsl,
            DtiConvention::Mrtrix,
            DtiConvention::Dipy,
        ] {
            let values = volume_values(affine, convention, true);
            let bytes = nifti_bytes(&[DIMS[0], DIMS[1], DIMS[2], 3], affine, 0, &values);
            let e = read_dti_bytes(&bytes, &DtiOptions::default()).unwrap_err();
            assert!(e.to_string().contains("`dti.convention`"), "{e}");
            let options = DtiOptions {
                convention: Some(convention),
                ..DtiOptions::default()
            };
            let volume = read_dti_bytes(&bytes, &options).unwrap();
            assert_eq!(volume.report.content, DtiContent::Vector);
            assert!(max_angle_to_field(&volume) < 1e-3, "{convention:?}");
        }
    }
}

#[test]
fn the_mask_and_the_fa_threshold_leave_voxels_out() {
    let affine = affines()[1];
    let mut values = volume_values(affine, DtiConvention::Fsl, false);
    let n = DIMS.iter().product::<usize>();
    for q in 0..6 {
        values[q * n] = 0.0; // voxel 0: outside the mask
        values[1 + q * n] = f32::NAN; // voxel 1: not finite
    }
    let bytes = nifti_bytes(&[DIMS[0], DIMS[1], DIMS[2], 6], affine, 0, &values);
    let options = DtiOptions {
        convention: Some(DtiConvention::Fsl),
        ..DtiOptions::default()
    };
    let volume = read_dti_bytes(&bytes, &options).unwrap();
    assert_eq!(volume.report.empty, 2);
    assert_eq!(volume.voxels.len(), n - 2);
    assert_eq!(volume.voxels[0].index, [2, 0, 0]);
    let strict = DtiOptions {
        min_fa: 0.9,
        ..options
    };
    let e = read_dti_bytes(&bytes, &strict).unwrap_err();
    assert!(e.to_string().contains("no voxel"), "{e}");
}

#[test]
fn gzip_reads_the_same() {
    use std::io::Write;
    let affine = affines()[0];
    let values = volume_values(affine, DtiConvention::Fsl, false);
    let bytes = nifti_bytes(&[DIMS[0], DIMS[1], DIMS[2], 6], affine, 0, &values);
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(&bytes).unwrap();
    let gz = gz.finish().unwrap();
    assert!(looks_like_nifti(&gz) && looks_like_nifti(&bytes));
    let options = DtiOptions::default();
    assert_eq!(
        read_dti_bytes(&gz, &options).unwrap(),
        read_dti_bytes(&bytes, &options).unwrap()
    );
    let e = read_dti_bytes(&gz[..gz.len() / 2], &options).unwrap_err();
    assert!(e.to_string().contains("gzip"), "{e}");
}

#[test]
fn bad_files_are_clear_errors() {
    let affine = affines()[0];
    let values = volume_values(affine, DtiConvention::Fsl, false);
    let bytes = nifti_bytes(&[DIMS[0], DIMS[1], DIMS[2], 6], affine, 0, &values);
    let options = DtiOptions::default();
    let truncated = read_dti_bytes(&bytes[..bytes.len() - 10], &options).unwrap_err();
    assert!(truncated.to_string().contains("truncated"), "{truncated}");
    let singular = DMat4::from_mat3_translation(
        DMat3::from_cols(DVec3::X, DVec3::X * 2.0, DVec3::Z),
        DVec3::ZERO,
    );
    let bytes = nifti_bytes(&[DIMS[0], DIMS[1], DIMS[2], 6], singular, 0, &values);
    let e = read_dti_bytes(&bytes, &options).unwrap_err();
    assert!(e.to_string().contains("singular"), "{e}");
    let scalar = nifti_bytes(&DIMS, affine, 0, &values[..DIMS.iter().product::<usize>()]);
    let e = read_dti_bytes(&scalar, &options).unwrap_err();
    assert!(e.to_string().contains("values per voxel"), "{e}");
    let mut garbage: Vec<u8> = (0..2000u32)
        .map(|i| ((i * 2654435761u32) >> 13) as u8)
        .collect();
    garbage[344..348].copy_from_slice(b"n+1\0");
    assert!(read_dti_bytes(&garbage, &options).is_err());
    assert!(read_dti_bytes(b"", &options).is_err());
    let e = read_dti_bytes(
        &bytes,
        &DtiOptions {
            min_fa: f64::NAN,
            ..options
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("`dti.min_fa`"), "{e}");
}
