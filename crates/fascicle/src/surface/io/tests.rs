//! Tests of the dispatcher: round trips through files, format detection, the table of
//! malformed inputs, and randomized corruption of valid files of every format.

use std::path::Path;

use super::ply::{write_ply_to, PlyEncoding};
use super::*;
use crate::test_support::{capped_box, capped_box_f64, soup, vtk_binary_5_1, vtk_classic_ascii};

fn stl_bytes(m: &TriMesh) -> Vec<u8> {
    let mut out = Vec::new();
    stl::write_stl_to(&mut out, m).unwrap();
    out
}

fn obj_bytes(m: &TriMesh) -> Vec<u8> {
    let mut out = Vec::new();
    obj::write_obj_to(&mut out, m).unwrap();
    out
}

fn ply_bytes(m: &TriMesh, encoding: PlyEncoding) -> Vec<u8> {
    let mut out = Vec::new();
    write_ply_to(&mut out, m, encoding).unwrap();
    out
}

/// ASCII STL of a mesh, one solid per named group.
fn ascii_stl_bytes(m: &TriMesh) -> Vec<u8> {
    let mut s = String::new();
    for (g, name) in m.groups.iter().enumerate() {
        s += &format!("solid {name}\n");
        for t in (0..m.len()).filter(|&t| m.face_groups[t] as usize == g) {
            s += "  facet normal 0 0 0\n    outer loop\n";
            for p in m.corners(t) {
                s += &format!("      vertex {} {} {}\n", p.x, p.y, p.z);
            }
            s += "    endloop\n  endfacet\n";
        }
        s += &format!("endsolid {name}\n");
    }
    s.into_bytes()
}

#[test]
fn every_writer_round_trips_through_files() {
    let dir = tempfile::tempdir().unwrap();
    for m in [capped_box(), capped_box_f64()] {
        for ext in ["stl", "obj", "ply", "STL"] {
            let path = dir.path().join(format!("m.{ext}"));
            write_surface(&path, &m).unwrap();
            let first = std::fs::read(&path).unwrap();
            let r = read_surface(&path).unwrap();
            if ext.eq_ignore_ascii_case("stl") {
                // f32 and no groups: exact only for f32-representable input.
                if m == capped_box() {
                    assert_eq!((&r.vertices, &r.triangles), (&m.vertices, &m.triangles));
                } else {
                    assert_eq!(r.triangles, m.triangles);
                    for (a, b) in r.vertices.iter().zip(&m.vertices) {
                        assert!((*a - *b).abs().max_element() < 1e-7);
                    }
                }
                assert_eq!(r.groups, vec![UNNAMED_GROUP]);
            } else {
                assert_eq!(r, m, "{ext}");
            }
            write_surface(&path, &m).unwrap();
            assert_eq!(
                std::fs::read(&path).unwrap(),
                first,
                "{ext} is deterministic"
            );
        }
    }
}

#[test]
fn write_surface_refuses_unknown_extensions_and_lists_the_supported_ones() {
    let dir = tempfile::tempdir().unwrap();
    for name in ["m.vtk", "m.xyz", "m"] {
        let e = write_surface(&dir.path().join(name), &capped_box())
            .unwrap_err()
            .to_string();
        assert!(e.contains(name) && e.contains(".stl, .obj, .ply"), "{e}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}

#[test]
fn content_decides_before_the_extension() {
    let m = capped_box();
    let cases: Vec<(Vec<u8>, &str, SurfaceFormat)> = vec![
        (obj_bytes(&m), "wrong.stl", SurfaceFormat::Obj),
        (stl_bytes(&m), "wrong.ply", SurfaceFormat::Stl),
        (ascii_stl_bytes(&m), "wrong.obj", SurfaceFormat::Stl),
        (
            ply_bytes(&m, PlyEncoding::BinaryBigEndian),
            "wrong.obj",
            SurfaceFormat::Ply,
        ),
        (
            vtk_classic_ascii(&m).into_bytes(),
            "x.txt",
            SurfaceFormat::VtkLegacy,
        ),
        (vtk_binary_5_1(&m), "x", SurfaceFormat::VtkLegacy),
        (
            b"<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\">".to_vec(),
            "x.xml",
            SurfaceFormat::Vtp,
        ),
        // Content that says nothing: the extension decides.
        (
            b"# just a comment\n".to_vec(),
            "comment.obj",
            SurfaceFormat::Obj,
        ),
    ];
    for (bytes, name, expected) in cases {
        assert_eq!(
            detect_format(&bytes, Path::new(name)).unwrap(),
            expected,
            "{name}"
        );
    }
    // Each of those reads (except the comment-only OBJ).
    let r = read_surface_bytes(&obj_bytes(&m), Path::new("wrong.stl")).unwrap();
    assert_eq!(r, m);
    let r = read_surface_bytes(&ascii_stl_bytes(&m), Path::new("a.stl")).unwrap();
    assert_eq!(r.groups, vec!["", "origin", "insertion"]);
    assert_eq!(r.face_groups, m.face_groups);
    assert_eq!(r.vertices.len(), 8, "ASCII soup welded");
}

#[test]
fn vtp_surfaces_read_through_vtk_xml() {
    use crate::io::vtk_xml::{write_dataset, Cells, Dataset, DatasetKind};
    let m = capped_box();
    let mut d = Dataset::new(DatasetKind::PolyData);
    d.points = m.vertices.clone();
    d.polys = Cells::from_fixed(&m.triangles);
    let mut bytes = Vec::new();
    write_dataset(&mut bytes, &d).unwrap();
    let r = read_surface_bytes(&bytes, Path::new("bone.vtp")).unwrap();
    assert_eq!(r.vertices, m.vertices);
    assert_eq!(r.triangles, m.triangles);
    // A .vtu (UnstructuredGrid) is not a surface: a clear error naming the file.
    let e = read_surface_bytes(
        b"<VTKFile type=\"UnstructuredGrid\"><UnstructuredGrid><Piece NumberOfPoints=\"0\" NumberOfCells=\"0\"/></UnstructuredGrid></VTKFile>",
        Path::new("field.vtu"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("field.vtu") && e.contains("PolyData"), "{e}");
}

#[test]
fn soup_input_welds_back_to_the_same_vertex_count() {
    let m = capped_box();
    let s = soup(&m, |_| false);
    for (bytes, name) in [(stl_bytes(&s), "s.stl"), (ascii_stl_bytes(&s), "s.stl")] {
        let r = read_surface_bytes(&bytes, Path::new(name)).unwrap();
        assert_eq!(r.vertices.len(), m.vertices.len());
        assert_eq!(r.triangles, m.triangles);
    }
    // OBJ and PLY keep what the file says; weld() restores the count.
    let r = read_surface_bytes(&obj_bytes(&s), Path::new("s.obj")).unwrap();
    assert_eq!(r.vertices.len(), 36);
    let (w, report) = crate::surface::weld(&r, 0.0);
    assert_eq!(w.vertices.len(), 8);
    assert_eq!(report.merged_vertices(), 28);
}

/// A binary STL header and count followed by `body` (not necessarily 50 × count bytes).
fn stl_with_count(count: u32, body: &[u8]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend(count.to_le_bytes());
    b.extend_from_slice(body);
    b
}

#[test]
fn malformed_inputs_name_the_file_and_the_problem() {
    let m = capped_box();
    let stl = stl_bytes(&m);
    let mut nan_stl = stl.clone();
    nan_stl[84 + 50 * 3 + 12 + 4..84 + 50 * 3 + 12 + 8].copy_from_slice(&f32::NAN.to_le_bytes());
    let mut inf_stl = stl.clone();
    inf_stl[84 + 50 * 5 + 36..84 + 50 * 5 + 40].copy_from_slice(&f32::NEG_INFINITY.to_le_bytes());
    let png = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\x01\0\0\0\x01\0\x08\x06\0\0\0\x5c\x72\xa8\x66"
        .iter()
        .chain([0u8; 200].iter())
        .copied()
        .collect::<Vec<u8>>();
    let ply_head = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n\
                    property float y\nproperty float z\nelement face 1\n\
                    property list uchar int vertex_indices\nend_header\n";
    let ply_ok = ply_bytes(&m, PlyEncoding::BinaryLittleEndian);
    let cases: Vec<(&str, Vec<u8>, Vec<&str>)> = vec![
        ("empty.stl", Vec::new(), vec!["empty"]),
        ("empty.obj", b"\n\n".to_vec(), vec!["no triangles"]),
        ("truncated.stl", stl[..stl.len() - 30].to_vec(), vec!["truncated binary STL", "byte 634"]),
        ("count.stl", stl_with_count(13, &stl[84..]), vec!["disagrees", "13 triangles"]),
        ("count2.stl", [&stl[..], &[0u8; 50]].concat(), vec!["disagrees", "50 bytes too many"]),
        ("nan.stl", nan_stl, vec!["triangle 3", "NaN", "non-finite"]),
        ("inf.stl", inf_stl, vec!["triangle 5", "corner 3", "inf", "byte 370"]),
        ("inf.obj", b"v 0 0 0\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n".to_vec(), vec!["line 2", "non-finite"]),
        ("range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n".to_vec(), vec!["line 4", "vertex 9"]),
        (
            "range.ply",
            [ply_head.as_bytes(), &[0u8; 36], &[3], &0i32.to_le_bytes(), &1i32.to_le_bytes(), &9i32.to_le_bytes()].concat(),
            vec!["face 0", "vertex 9"],
        ),
        ("range.vtk", vtk_classic_ascii(&m).replacen("3 0 1 2\n", "3 0 1 8\n", 1).into_bytes(), vec!["point 8"]),
        ("picture.stl", png.clone(), vec!["not an STL file", "PNG"]),
        ("picture.obj", png.clone(), vec!["not an OBJ file", "PNG"]),
        ("picture.dat", png, vec!["not a surface mesh file", "PNG", ".stl"]),
        ("garbage.stl", (0..300u32).map(|i| (i * 7919 % 251) as u8).collect(), vec!["not an STL file"]),
        ("short.stl", b"\x01\x02\x03".to_vec(), vec!["not an STL file", "too few"]),
        (
            "type.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quad x\nend_header\n".to_vec(),
            vec!["line 4", "unknown PLY property type 'quad'"],
        ),
        ("body.ply", ply_ok[..ply_ok.len() - 10].to_vec(), vec!["truncated body"]),
        ("header.ply", b"ply\nformat ascii 1.0\nelement vertex 1\n".to_vec(), vec!["end_header"]),
        ("novertex.ply", b"ply\nformat ascii 1.0\nend_header\n".to_vec(), vec!["no 'vertex' element"]),
        ("two.obj", b"v 0 0 0\nv 1 0 0\nf 1 2\n".to_vec(), vec!["line 3", "2 vertices"]),
        ("huge.stl", stl_with_count(4_000_000_000, &[0u8; 900]), vec!["4000000000 triangles"]),
        (
            "huge.ply",
            ply_head.replace("vertex 3", "vertex 4000000000").into_bytes(),
            vec!["claims 4000000000 records"],
        ),
        (
            "huge.vtk",
            b"# vtk DataFile Version 3.0\nx\nBINARY\nDATASET POLYDATA\nPOINTS 4000000000 float\n\0\0".to_vec(),
            vec!["claims 12000000000 values"],
        ),
        (
            "hugelist.ply",
            [ply_head.as_bytes(), &[0u8; 36], &[255u8]].concat(),
            vec!["does not fit"],
        ),
        (
            "cloud.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n".to_vec(),
            vec!["no triangles", "point cloud"],
        ),
        (
            "grid.vtk",
            b"# vtk DataFile Version 3.0\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 0 float\n".to_vec(),
            vec!["UNSTRUCTURED_GRID", "volume mesh"],
        ),
    ];
    for (name, bytes, expected) in cases {
        let e = read_surface_bytes(&bytes, Path::new(name))
            .map(|m| format!("read {} triangles", m.len()))
            .unwrap_err_or_message();
        assert!(e.starts_with(name), "{e:?} should name {name}");
        for x in expected {
            assert!(e.contains(x), "{name}: {e:?} should contain {x:?}");
        }
    }
}

/// `Err` as its message; `Ok` turned into a failing message.
trait ErrMessage {
    fn unwrap_err_or_message(self) -> String;
}

impl ErrMessage for std::result::Result<String, Error> {
    fn unwrap_err_or_message(self) -> String {
        match self {
            Ok(s) => panic!("expected an error, got: {s}"),
            Err(e) => e.to_string(),
        }
    }
}

#[test]
fn missing_file_error_names_the_path() {
    let e = read_surface(Path::new("/nonexistent/muscle.stl"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("/nonexistent/muscle.stl") && e.contains("read"),
        "{e}"
    );
}

/// xorshift64*: a small deterministic generator for the corruption test.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// One random corruption: overwritten bytes, a truncation, an insertion, a deleted range, a
/// digit changed, or a huge number written over a token.
fn mutate(bytes: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let len = b.len();
    match rng.below(7) {
        0 => {
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(len);
                b[i] = rng.next() as u8;
            }
        }
        1 => b.truncate(rng.below(len)),
        2 => {
            let i = rng.below(len);
            let extra: Vec<u8> = (0..1 + rng.below(16)).map(|_| rng.next() as u8).collect();
            b.splice(i..i, extra);
        }
        3 => {
            let i = rng.below(len);
            let j = (i + 1 + rng.below(64)).min(len);
            b.drain(i..j);
        }
        4 => {
            let digits: Vec<usize> = (0..len).filter(|&i| b[i].is_ascii_digit()).collect();
            if !digits.is_empty() {
                let i = digits[rng.below(digits.len())];
                b[i] = b"0123456789-"[rng.below(11)];
            }
        }
        5 => {
            let i = rng.below(len);
            let huge: &[u8] = [
                &b"4294967295"[..],
                b"-1",
                b"99999999999999999999",
                b"1e308",
                b"nan",
            ][rng.below(5)];
            let j = (i + huge.len()).min(len);
            b.splice(i..j, huge.iter().copied());
        }
        _ => {
            // Overwrite a 4-byte window with an extreme integer (binary counts and indices).
            if len >= 4 {
                let i = rng.below(len - 3);
                let v = [u32::MAX, 0x8000_0000, 1 << 20, 0][rng.below(4)];
                b[i..i + 4].copy_from_slice(&v.to_le_bytes());
            }
        }
    }
    b
}

#[test]
fn corrupted_files_of_every_format_never_panic() {
    let m = capped_box_f64();
    let mut quads = obj_bytes(&m);
    quads.extend(b"g quads\nf 1 2 3 4\nf -1 -2 -3 -4 -5\nf 1/1/1 2//2 3/3\n");
    let files: Vec<(&str, Vec<u8>)> = vec![
        ("a.stl", stl_bytes(&m)),
        ("b.stl", ascii_stl_bytes(&m)),
        ("c.obj", quads),
        ("d.ply", ply_bytes(&m, PlyEncoding::Ascii)),
        ("e.ply", ply_bytes(&m, PlyEncoding::BinaryLittleEndian)),
        ("f.ply", ply_bytes(&m, PlyEncoding::BinaryBigEndian)),
        ("g.vtk", vtk_classic_ascii(&m).into_bytes()),
        ("h.vtk", vtk_binary_5_1(&capped_box())),
    ];
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut outcomes = [0usize; 2];
    for (name, bytes) in &files {
        assert!(
            read_surface_bytes(bytes, Path::new(name)).is_ok(),
            "{name} valid"
        );
        for _ in 0..400 {
            let mut b = mutate(bytes, &mut rng);
            if rng.below(4) == 0 {
                b = mutate(&b, &mut rng);
            }
            match read_surface_bytes(&b, Path::new(name)) {
                Ok(mesh) => {
                    assert!(mesh.validate().is_ok(), "{name}: invalid mesh returned");
                    outcomes[0] += 1;
                }
                Err(e) => {
                    let msg = e.to_string();
                    assert!(msg.starts_with(name) || msg.contains(name), "{msg}");
                    outcomes[1] += 1;
                }
            }
        }
    }
    // The corruptions exercise both paths.
    assert!(outcomes[0] > 100 && outcomes[1] > 100, "{outcomes:?}");
}

#[test]
fn parallel_formatting_writes_the_sequential_bytes() {
    use std::fmt::Write as _;
    let n = FORMAT_CHUNK * 4 * rayon::current_num_threads() + 3 * FORMAT_CHUNK + 17;
    let mut parallel = Vec::new();
    write_formatted(&mut parallel, n, |out, i| {
        let _ = writeln!(out, "{i}");
    })
    .unwrap();
    let mut sequential = String::new();
    for i in 0..n {
        let _ = writeln!(sequential, "{i}");
    }
    assert_eq!(parallel, sequential.into_bytes());
}

#[test]
fn ascii_ply_records_with_undeclared_values_are_read_one_per_line_with_a_warning() {
    // As VCGLIB writes texture coordinates: six values on each face line the header does not
    // declare, and an undeclared normal on each vertex line.
    let text = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
                property float z\nelement face 4\nproperty list uchar int vertex_indices\n\
                end_header\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n0 0 1 0 0 1\n\
                3 0 2 1 0.1 0.2 0.3 0.4 0.5 0.6\n3 0 1 3 0.1 0.2 0.3 0.4 0.5 0.6\n\
                3 0 3 2 0.1 0.2 0.3 0.4 0.5 0.6\n3 1 2 3 0.1 0.2 0.3 0.4 0.5 0.6\n";
    let (mesh, warnings) =
        super::read_surface_bytes_noted(text.as_bytes(), Path::new("tex.ply")).unwrap();
    assert_eq!(
        mesh.triangles,
        vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
    );
    assert_eq!(mesh.vertices[3], glam::DVec3::Z);
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].contains("8 ASCII records carry 36 values")
            && warnings[0].contains("vertex at line 10, 3 more"),
        "{}",
        warnings[0]
    );
    // A file as its header declares it reads without a warning.
    let clean = ply_bytes(&mesh, PlyEncoding::Ascii);
    let (again, warnings) = super::read_surface_bytes_noted(&clean, Path::new("c.ply")).unwrap();
    assert_eq!(again.triangles, mesh.triangles);
    assert!(warnings.is_empty(), "{warnings:?}");
}
