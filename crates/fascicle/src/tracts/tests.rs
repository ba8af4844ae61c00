use std::path::Path;

use glam::{DMat4, DVec3};

use super::tck::write_tck;
use super::*;

fn sample() -> Tracts {
    Tracts::from_lines([
        vec![
            DVec3::new(1.0, 2.0, 3.0),
            DVec3::new(1.5, 2.0, 4.0),
            DVec3::new(2.0, 2.5, 5.0),
        ],
        vec![DVec3::new(-4.25, 0.5, 10.0), DVec3::new(-4.0, 0.5, 12.0)],
    ])
}

fn read(bytes: &[u8], name: &str) -> Result<Tracts> {
    read_tracts_bytes(bytes, Path::new(name))
}

#[test]
fn a_tck_reads_back_what_was_written() {
    let t = sample();
    let back = read(&write_tck(&t), "a.tck").unwrap();
    assert_eq!(back, t); // every coordinate is exact in f32
}

#[test]
fn a_cut_or_empty_or_nan_tck_is_refused() {
    let bytes = write_tck(&sample());
    // Cut inside a point, then cut between points inside a tract.
    for cut in [bytes.len() - 5, bytes.len() - 12 * 4] {
        let e = read(&bytes[..cut], "a.tck").unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
    }
    let e = read(b"", "a.tck").unwrap_err().to_string();
    assert!(e.contains("empty"), "{e}");
    let nan = Tracts::from_lines([vec![DVec3::new(f64::NAN, 1.0, 2.0), DVec3::ONE]]);
    let e = read(&write_tck(&nan), "a.tck").unwrap_err().to_string();
    assert!(e.contains("non-finite"), "{e}");
    let e = read(b"garbage\x00\x01", "a.xyz").unwrap_err().to_string();
    assert!(e.contains("not a tract file"), "{e}");
}

/// A TrackVis file of `tracts` given in voxel mm, with `vox_to_ras` and `voxel_order`.
fn trk_bytes(voxmm: &Tracts, voxel: [f32; 3], vox_to_ras: DMat4, order: &[u8; 3]) -> Vec<u8> {
    let mut h = vec![0u8; 1000];
    h[..6].copy_from_slice(b"TRACK\0");
    for (k, d) in [40i16, 50, 30].iter().enumerate() {
        h[6 + 2 * k..8 + 2 * k].copy_from_slice(&d.to_le_bytes());
    }
    for (k, v) in voxel.iter().enumerate() {
        h[12 + 4 * k..16 + 4 * k].copy_from_slice(&v.to_le_bytes());
    }
    let rows = vox_to_ras.transpose().to_cols_array();
    for (k, v) in rows.iter().enumerate() {
        h[440 + 4 * k..444 + 4 * k].copy_from_slice(&(*v as f32).to_le_bytes());
    }
    h[948..951].copy_from_slice(order);
    h[988..992].copy_from_slice(&(voxmm.len() as i32).to_le_bytes());
    h[992..996].copy_from_slice(&2i32.to_le_bytes());
    h[996..1000].copy_from_slice(&1000i32.to_le_bytes());
    for t in voxmm.iter() {
        h.extend_from_slice(&(t.len() as i32).to_le_bytes());
        for p in t {
            for v in [p.x, p.y, p.z] {
                h.extend_from_slice(&(v as f32).to_le_bytes());
            }
        }
    }
    h
}

#[test]
fn a_trk_in_voxel_mm_reads_in_world_mm() {
    // The layout of the gastrocnemius file: 1.5 x 1.5 x 5 mm voxels, origin offset.
    let affine = DMat4::from_cols_array(&[
        1.5, 0.0, 0.0, 0.0, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 5.0, 0.0, -39.0, -36.0, 0.0, 1.0,
    ]);
    let voxmm = sample();
    let t = read(&trk_bytes(&voxmm, [1.5, 1.5, 5.0], affine, b"RAS"), "a.trk").unwrap();
    for (got, p) in t.points.iter().zip(&voxmm.points) {
        // world = affine * (voxmm / size - 0.5)
        let voxel = *p / DVec3::new(1.5, 1.5, 5.0) - 0.5;
        let want = affine.transform_point3(voxel);
        assert!(got.distance(want) < 1e-5, "{got} vs {want}");
    }
    assert_eq!(t.ends, voxmm.ends);
}

#[test]
fn a_trk_whose_voxel_order_differs_from_its_affine_is_flipped_into_it() {
    // Stored in LAS order while the affine is RAS: x counts from the other side.
    let t = read(
        &trk_bytes(&sample(), [1.0, 1.0, 1.0], DMat4::IDENTITY, b"LAS"),
        "a.trk",
    )
    .unwrap();
    for (got, p) in t.points.iter().zip(&sample().points) {
        let v = *p - 0.5;
        let want = DVec3::new(39.0 - v.x, v.y, v.z);
        assert!(got.distance(want) < 1e-5, "{got} vs {want}");
    }
}

#[test]
fn a_trk_with_a_zero_voxel_or_cut_short_is_refused() {
    let bytes = trk_bytes(&sample(), [1.5, 0.0, 5.0], DMat4::IDENTITY, b"RAS");
    let e = read(&bytes, "a.trk").unwrap_err().to_string();
    assert!(e.contains("voxel size"), "{e}");
    let bytes = trk_bytes(&sample(), [1.0; 3], DMat4::IDENTITY, b"RAS");
    let e = read(&bytes[..bytes.len() - 6], "a.trk")
        .unwrap_err()
        .to_string();
    assert!(e.contains("truncated"), "{e}");
    let mut singular = DMat4::IDENTITY;
    singular.x_axis = glam::DVec4::ZERO;
    let bytes = trk_bytes(&sample(), [1.0; 3], singular, b"RAS");
    let e = read(&bytes, "a.trk").unwrap_err().to_string();
    assert!(e.contains("singular"), "{e}");
}

/// A MATLAB v5 element: tag, data, padding to 8 bytes.
fn element(kind: u32, data: &[u8]) -> Vec<u8> {
    let mut out = kind.to_le_bytes().to_vec();
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
    out.resize(out.len().div_ceil(8) * 8, 0);
    out
}

fn matrix(name: &str, class: u32, dims: [i32; 2], kind: u32, data: Vec<u8>) -> Vec<u8> {
    let mut body = element(6, &[class.to_le_bytes(), 0u32.to_le_bytes()].concat());
    body.extend(element(
        5,
        &[dims[0].to_le_bytes(), dims[1].to_le_bytes()].concat(),
    ));
    body.extend(element(1, name.as_bytes()));
    body.extend(element(kind, &data));
    element(14, &body)
}

fn mat_file(tracts: &Tracts, compress: bool) -> Vec<u8> {
    let mut out = b"MATLAB 5.0 MAT-file, written by fascicle's tests".to_vec();
    out.resize(124, b' ');
    out.extend_from_slice(&[0, 1, b'I', b'M']);
    let xyz: Vec<u8> = tracts
        .points
        .iter()
        .flat_map(|p| [p.x, p.y, p.z])
        .flat_map(f64::to_le_bytes)
        .collect();
    let n = tracts.points.len() as i32;
    let mut first_last: Vec<u16> = (0..tracts.len())
        .map(|i| (tracts.ends[i] - tracts.tract(i).len() + 1) as u16)
        .collect();
    first_last.extend(tracts.ends.iter().map(|&e| e as u16));
    let index: Vec<u8> = first_last.iter().flat_map(|v| v.to_le_bytes()).collect();
    let m = tracts.len() as i32;
    for e in [
        matrix("tracts_xyz", 6, [3, n], 9, xyz),
        matrix("fibindex", 11, [m, 2], 4, index),
    ] {
        if compress {
            use std::io::Write;
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
            z.write_all(&e).unwrap();
            let packed = z.finish().unwrap();
            out.extend_from_slice(&15u32.to_le_bytes());
            out.extend_from_slice(&(packed.len() as u32).to_le_bytes());
            out.extend(packed);
        } else {
            out.extend(e);
        }
    }
    out
}

#[test]
fn a_mat_file_reads_its_tracts_compressed_or_not() {
    for compress in [false, true] {
        let bytes = mat_file(&sample(), compress);
        assert_eq!(read(&bytes, "a.mat").unwrap(), sample(), "{compress}");
        let e = read(&bytes[..bytes.len() - 9], "a.mat")
            .unwrap_err()
            .to_string();
        assert!(e.contains("truncated") || e.contains("compressed"), "{e}");
    }
}

#[test]
fn a_mat_file_without_the_variables_names_what_it_holds() {
    let bytes = mat_file(&sample(), false);
    let only_xyz = {
        let mut b = bytes[..128].to_vec();
        let n = sample().points.len() as i32;
        let xyz: Vec<u8> = sample()
            .points
            .iter()
            .flat_map(|p| [p.x, p.y, p.z])
            .flat_map(f64::to_le_bytes)
            .collect();
        b.extend(matrix("tracts_xyz", 6, [3, n], 9, xyz));
        b
    };
    let e = read(&only_xyz, "a.mat").unwrap_err().to_string();
    assert!(e.contains("'fibindex'") && e.contains("tracts_xyz"), "{e}");
}

#[test]
fn vtk_polylines_read_as_tracts_legacy_and_xml() {
    let legacy = b"# vtk DataFile Version 3.0\ntracts\nASCII\nDATASET POLYDATA\n\
POINTS 5 float\n1 2 3 1.5 2 4 2 2.5 5 -4.25 0.5 10 -4 0.5 12\nLINES 2 7\n3 0 1 2\n2 3 4\n";
    assert_eq!(read(legacy, "t.vtk").unwrap(), sample());
    use crate::io::vtk_xml::{write_dataset, Cells, Dataset, DatasetKind};
    let mut d = Dataset::new(DatasetKind::PolyData);
    d.points = sample().points;
    d.lines = Cells::from_lists([&[0u32, 1, 2][..], &[3, 4][..]]);
    let mut bytes = Vec::new();
    write_dataset(&mut bytes, &d).unwrap();
    assert_eq!(read(&bytes, "t.vtp").unwrap(), sample());
    let no_lines =
        b"# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 1 float\n0 0 0\n";
    let e = read(no_lines, "t.vtk").unwrap_err().to_string();
    assert!(e.contains("no lines"), "{e}");
}

#[test]
fn the_filter_drops_short_and_tangled_tracts() {
    let zigzag: Vec<DVec3> = (0..40)
        .map(|i| DVec3::new(i as f64 * 0.5, (i % 2) as f64 * 0.5, 0.0))
        .collect();
    let straight: Vec<DVec3> = (0..30).map(|i| DVec3::new(0.0, 0.0, i as f64)).collect();
    let short = vec![DVec3::ZERO, DVec3::X];
    let t = Tracts::from_lines([zigzag, straight.clone(), short]);
    let (kept, report) = t.filtered(&TractFilter::default());
    assert_eq!(kept, Tracts::from_lines([straight]));
    assert_eq!(
        report,
        FilterReport {
            kept: 1,
            too_short: 1,
            too_curved: 1
        }
    );
}

#[test]
fn the_gastrocnemius_tracts_read_alike_from_tck_trk_and_mat() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/dti");
    if !dir.is_dir() {
        eprintln!("{} not present: skipped", dir.display());
        return;
    }
    let tck = read_tracts(&dir.join("tracts_MG.tck")).unwrap();
    assert_eq!(tck.len(), 395);
    for other in ["tracts_MG.trk", "tracts_MG.mat"] {
        let t = read_tracts(&dir.join(other)).unwrap();
        assert_eq!(t.ends, tck.ends, "{other}");
        let worst = t
            .points
            .iter()
            .zip(&tck.points)
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f64::max);
        assert!(worst < 1e-3, "{other}: {worst} mm");
    }
}

#[test]
fn an_affine_reads_from_twelve_or_sixteen_numbers() {
    let m = parse_affine("1 0 0 5, 0 2 0 0, 0 0 1 -1").unwrap();
    assert_eq!(m.transform_point3(DVec3::ONE), DVec3::new(6.0, 2.0, 0.0));
    let same = parse_affine("1,0,0,5,0,2,0,0,0,0,1,-1,0,0,0,1").unwrap();
    assert_eq!(m, same);
    for (text, why) in [
        ("1 2 3", "found 3"),
        ("1 0 0 0 0 1 0 0 0 0 0 0", "singular"),
        ("1 0 0 0 0 1 0 0 0 0 1 0 0 0 1 1", "0 0 0 1"),
        ("a b c", "numbers"),
    ] {
        let e = parse_affine(text).unwrap_err().to_string();
        assert!(e.contains(why), "{text}: {e}");
    }
}
