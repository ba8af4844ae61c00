use std::io::Write;

use base64::Engine;
use glam::DVec3;

use super::*;
use crate::test_support::ASCII_VTP;

fn tet_grid() -> Dataset {
    let mut d = Dataset::new(DatasetKind::UnstructuredGrid);
    d.points = vec![
        DVec3::ZERO,
        DVec3::X,
        DVec3::Y,
        DVec3::Z,
        DVec3::new(1.0, 1.0, 1.0),
    ];
    d.cells = Cells::from_fixed(&[[0u32, 1, 2, 3], [1, 2, 3, 4]]);
    d.cell_types = vec![VTK_TETRA; 2];
    d.point_data = vec![
        DataArray::scalars("potential", vec![0.0, 0.25, 0.5, 0.75, 1.0 / 3.0]),
        DataArray::vectors("gradient", &[DVec3::new(0.1, -2.0, 3.5e-300); 5]),
    ];
    d.cell_data = vec![DataArray {
        name: "region".into(),
        components: 1,
        values: Values::I32(vec![7, -1]),
    }];
    d.field_data = vec![DataArray {
        name: "version".into(),
        components: 1,
        values: Values::U8(b"0.1.0".to_vec()),
    }];
    d
}

fn to_bytes(d: &Dataset) -> Vec<u8> {
    let mut out = Vec::new();
    write_dataset(&mut out, d).unwrap();
    out
}

#[test]
fn unstructured_grid_round_trips_exactly() {
    let d = tet_grid();
    let bytes = to_bytes(&d);
    let back = read_dataset(&bytes).unwrap();
    assert_eq!(back, d);
    assert_eq!(to_bytes(&back), bytes, "writing is deterministic");
}

/// Little-endian `bytes` of a number in the order asked for.
fn endian_bytes<const N: usize>(mut bytes: [u8; N], big_endian: bool) -> [u8; N] {
    if big_endian {
        bytes.reverse();
    }
    bytes
}

/// Builds a one-tet UnstructuredGrid whose arrays are written by `encode(bytes) -> text`.
fn encoded_grid(header: &str, encode: impl Fn(&[u8]) -> String, big_endian: bool) -> Vec<u8> {
    let f64s = |v: &[f64]| -> Vec<u8> {
        v.iter()
            .flat_map(|x| endian_bytes(x.to_le_bytes(), big_endian))
            .collect()
    };
    let i32s = |v: &[i32]| -> Vec<u8> {
        v.iter()
            .flat_map(|x| endian_bytes(x.to_le_bytes(), big_endian))
            .collect()
    };
    let pts = f64s(&[0., 0., 0., 1., 0., 0., 0., 1., 0., 0., 0., 1.]);
    let order = if big_endian {
        "BigEndian"
    } else {
        "LittleEndian"
    };
    format!(
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="{order}" {header}>
<UnstructuredGrid><Piece NumberOfPoints="4" NumberOfCells="1">
<PointData><DataArray type="Float64" Name="potential" format="binary">{}</DataArray></PointData>
<Points><DataArray type="Float64" NumberOfComponents="3" format="binary">{}</DataArray></Points>
<Cells>
<DataArray type="Int32" Name="connectivity" format="binary">{}</DataArray>
<DataArray type="Int32" Name="offsets" format="binary">{}</DataArray>
<DataArray type="UInt8" Name="types" format="binary">{}</DataArray>
</Cells></Piece></UnstructuredGrid></VTKFile>"#,
        encode(&f64s(&[1.0, 0.5, 0.25, 0.0])),
        encode(&pts),
        encode(&i32s(&[0, 1, 2, 3])),
        encode(&i32s(&[4])),
        encode(&[10u8]),
    )
    .into_bytes()
}

fn check_one_tet(bytes: &[u8]) {
    let d = read_dataset(bytes).unwrap();
    assert_eq!(d.points[3], DVec3::Z);
    assert_eq!(d.cells.cell(0), &[0, 1, 2, 3]);
    assert_eq!(d.cell_types, vec![10]);
    assert_eq!(
        d.point_array("potential").unwrap().values.to_f64(),
        vec![1.0, 0.5, 0.25, 0.0]
    );
}

/// `header` then `data`, in base64 as one block.
fn base64_after(header: &[u8], data: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode([header, data].concat())
}

#[test]
fn inline_base64_uncompressed_uint32_header() {
    let enc = |b: &[u8]| base64_after(&(b.len() as u32).to_le_bytes(), b);
    check_one_tet(&encoded_grid("", enc, false));
}

#[test]
fn inline_base64_big_endian() {
    let enc = |b: &[u8]| base64_after(&(b.len() as u64).to_be_bytes(), b);
    check_one_tet(&encoded_grid("header_type=\"UInt64\"", enc, true));
}

#[test]
fn inline_base64_zlib_compressed_as_paraview_writes() {
    let enc = |b: &[u8]| {
        let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        z.write_all(b).unwrap();
        let c = z.finish().unwrap();
        let mut header = Vec::new();
        for v in [1u32, b.len() as u32, b.len() as u32, c.len() as u32] {
            header.extend_from_slice(&v.to_le_bytes());
        }
        let e = &base64::engine::general_purpose::STANDARD;
        format!("{}{}", e.encode(header), e.encode(c))
    };
    check_one_tet(&encoded_grid(
        "compressor=\"vtkZLibDataCompressor\"",
        enc,
        false,
    ));
}

fn replace_bytes(hay: &[u8], from: &[u8], to: &[u8]) -> Vec<u8> {
    let i = hay.windows(from.len()).position(|w| w == from).unwrap();
    [&hay[..i], to, &hay[i + from.len()..]].concat()
}

#[test]
fn malformed_files_give_clear_errors() {
    let good = to_bytes(&tet_grid());
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (Vec::new(), "empty"),
        (b"<html></html>".to_vec(), "not a VTK XML file"),
        (
            b"<VTKFile type=\"ImageData\"><ImageData/></VTKFile>".to_vec(),
            "not supported",
        ),
        (good[..good.len() / 2].to_vec(), ""),
        (
            replace_bytes(&good, b"NumberOfPoints=\"5\"", b"NumberOfPoints=\"6\""),
            "points",
        ),
        (
            ASCII_VTP
                .replace("0 1 2 3</DataArray>", "0 1 2 9</DataArray>")
                .into_bytes(),
            "refers to point 9",
        ),
        (
            ASCII_VTP
                .replace("0 0 0  1 0 0", "0 0 nan  1 0 0")
                .into_bytes(),
            "non-finite",
        ),
    ];
    for (bytes, expect) in cases {
        let e = read_dataset(&bytes).expect_err("malformed input must fail");
        assert!(
            e.to_string().contains(expect),
            "{e} should mention {expect:?}"
        );
    }
}

#[test]
fn random_corruption_never_panics() {
    let good = to_bytes(&tet_grid());
    let mut s = 0x9e3779b97f4a7c15u64;
    for _ in 0..400 {
        let mut b = good.clone();
        for _ in 0..4 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let i = (s % b.len() as u64) as usize;
            b[i] = (s >> 32) as u8;
        }
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        b.truncate((s % (b.len() as u64 + 1)) as usize);
        let _ = read_dataset(&b);
    }
}
