//! MSH round trips and hand-written fixtures that follow the Gmsh manual's format chapter.

use super::*;
use crate::geom::Label;
use crate::progress::Silent;
use crate::surface::AttachmentSpec;
use crate::surface::{label_surface, LabelledSurface};
use crate::test_support::capped_cylinder;
use crate::volume::TetMesh;
use crate::volume::{mesh, MeshOptions};
use std::path::Path;

/// A small stuffed cylinder with origin (top) and insertion (bottom).
fn stuffed() -> TetMesh {
    let c = capped_cylinder(5.0, 20.0, 32, 8);
    let (s, _): (LabelledSurface, _) =
        label_surface(&c, &["top".parse().unwrap()], &["bottom".parse().unwrap()]).unwrap();
    let o = MeshOptions {
        resolution: Some(10),
        ..Default::default()
    };
    mesh(&s, &o, &Silent).unwrap().0
}

/// Faces with their labels and group names, rotated to start at the smallest node and sorted.
fn face_set(m: &TetMesh) -> Vec<([u64; 3], Label, String)> {
    let mut v: Vec<([u64; 3], Label, String)> = m
        .faces
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let mut t = f.map(|n| m.node_tags[n as usize]);
            let k = (0..3).min_by_key(|&j| t[j]).unwrap_or(0);
            t.rotate_left(k);
            (
                t,
                m.face_label[i],
                m.groups[m.face_group[i] as usize].name.clone(),
            )
        })
        .collect();
    v.sort();
    v
}

fn round_trip(binary: bool) {
    let m = stuffed();
    let mut bytes = Vec::new();
    write_msh(&mut bytes, &m, binary).unwrap();
    let (r, report) = read_msh(&bytes).unwrap();
    assert_eq!(
        report.format,
        if binary { "4.1 binary" } else { "4.1 ascii" }
    );
    assert_eq!(r.nodes, m.nodes, "coordinates must round-trip exactly");
    assert_eq!(r.tets, m.tets);
    assert_eq!(r.node_tags, m.node_tags);
    assert_eq!(r.tet_tags, m.tet_tags);
    assert_eq!(r.groups, m.groups);
    assert_eq!(r.tet_group, m.tet_group);
    assert_eq!(face_set(&r), face_set(&m));
    assert!(report.warnings.is_empty(), "{:?}", report.warnings);
}

#[test]
fn ascii_round_trip_keeps_nodes_tets_faces_labels_groups_and_tags() {
    round_trip(false);
}

#[test]
fn binary_round_trip_keeps_nodes_tets_faces_labels_groups_and_tags() {
    round_trip(true);
}

#[test]
fn written_file_has_the_physical_groups_of_the_paper() {
    let m = stuffed();
    let mut bytes = Vec::new();
    write_msh(&mut bytes, &m, false).unwrap();
    let text = String::from_utf8(bytes).unwrap();
    for line in [
        "4.1 0 8",
        "3 1 \"Body\"",
        "2 2 \"Origin\"",
        "2 3 \"Insertion\"",
        "2 4 \"Surface\"",
    ] {
        assert!(text.contains(line), "missing {line}");
    }
}

/// The unit cube as six Kuhn tets; node tags 10 + 3c for corner c = x + 2y + 4z; the top two
/// triangles in "Electrode", the bottom two in "Ground", four of the eight side triangles in
/// "Sides" and four untagged; a point and a line element to skip; nodes in two blocks.
const CUBE_41: &str = "$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
4
3 1 \"Body\"
2 2 \"Electrode\"
2 3 \"Ground\"
2 4 \"Sides\"
$EndPhysicalNames
$Entities
1 1 3 1
1 0 0 0 0
1 0 0 0 1 0 0 0 2 1 -2
1 0 0 1 1 1 1 1 2 0
2 0 0 0 1 1 0 1 3 0
3 0 0 0 1 1 1 1 4 0
1 0 0 0 1 1 1 1 1 3 1 2 3
$EndEntities
$Nodes
2 8 10 31
0 1 0 1
10
0 0 0
3 1 0 7
13
16
19
22
25
28
31
1 0 0
0 1 0
1 1 0
0 0 1
1 0 1
0 1 1
1 1 1
$EndNodes
$Elements
6 16 1 55
0 1 15 1
1 10
1 1 1 1
2 10 13
2 1 2 2
3 22 25 31
4 22 28 31
2 2 2 2
5 10 13 19
6 10 16 19
2 3 2 4
7 16 10 28
8 10 22 28
9 13 19 31
10 13 25 31
3 1 4 6
50 10 13 19 31
51 10 13 25 31
52 10 16 19 31
53 10 16 28 31
54 10 22 25 31
55 10 22 28 31
$EndElements
";

fn check_cube(m: &TetMesh) {
    m.validate().unwrap();
    assert_eq!(m.tets.len(), 6);
    assert_eq!(m.faces.len(), 12);
    assert!((m.volume() - 1.0).abs() < 1e-12);
    assert_eq!(m.count_label(Label::Origin), 2);
    assert_eq!(m.count_label(Label::Insertion), 2);
    assert_eq!(m.count_label(Label::Free), 8);
    crate::volume::stuffing::tests::assert_valid(&m.nodes, &m.tets, &m.faces);
}

#[test]
fn hand_written_41_with_entities_and_sparse_tags_reads() {
    let (m, report) = read_msh(CUBE_41.as_bytes()).unwrap();
    check_cube(&m);
    assert_eq!(m.node_tags, vec![10, 13, 16, 19, 22, 25, 28, 31]);
    assert_eq!(m.tet_tags, vec![50, 51, 52, 53, 54, 55]);
    assert_eq!(report.format, "4.1 ascii");
    assert!(
        report.notes.iter().any(|n| n.contains("type 15")),
        "{:?}",
        report.notes
    );
    assert!(report.notes.iter().any(|n| n.contains("type 1")));
    assert!(report
        .warnings
        .iter()
        .any(|w| w.contains("4 boundary faces")));
    let sides = m.groups.iter().position(|g| g.name == "Sides").unwrap() as u32;
    assert_eq!(m.face_group.iter().filter(|&&g| g == sides).count(), 4);
    // Origin faces are the top ones (z = 1).
    for (f, l) in m.faces.iter().zip(&m.face_label) {
        let z: f64 = f.iter().map(|&n| m.nodes[n as usize].z).sum();
        assert_eq!(*l == Label::Origin, z == 3.0);
    }
}

const CUBE_22: &str = "$MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
3
2 2 \"Electrode\"
2 3 \"Ground\"
3 1 \"Muscle\"
$EndPhysicalNames
$Nodes
8
1 0 0 0
2 1 0 0
3 0 1 0
4 1 1 0
5 0 0 1
6 1 0 1
7 0 1 1
8 1 1 1
$EndNodes
$Elements
11
1 15 2 0 1 1
2 2 2 2 1 5 6 8
3 2 2 2 1 5 7 8
4 2 2 3 2 1 2 4
5 2 2 3 2 1 3 4
6 4 2 1 1 1 2 4 8
7 4 2 1 1 1 2 6 8
8 4 2 1 1 1 3 4 8
9 4 2 1 1 1 3 7 8
10 4 2 1 1 1 5 6 8
11 4 2 1 1 1 5 7 8
$EndElements
";

#[test]
fn hand_written_22_ascii_reads() {
    let (m, report) = read_msh(CUBE_22.as_bytes()).unwrap();
    check_cube(&m);
    assert_eq!(report.format, "2.2 ascii");
    assert_eq!(m.tet_tags, vec![6, 7, 8, 9, 10, 11]);
    assert_eq!(m.groups[m.tet_group[0] as usize].name, "Muscle");
}

/// The same cube as MSH 2.2 binary, built byte by byte from the manual's layout.
fn cube_22_binary(big_endian: bool) -> Vec<u8> {
    let i = |x: i32| {
        if big_endian {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        }
    };
    let d = |x: f64| {
        if big_endian {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        }
    };
    let mut b = Vec::new();
    b.extend_from_slice(b"$MeshFormat\n2.2 1 8\n");
    b.extend_from_slice(&i(1));
    b.extend_from_slice(b"\n$EndMeshFormat\n$PhysicalNames\n2\n2 2 \"Electrode\"\n2 3 \"Ground\"\n$EndPhysicalNames\n$Nodes\n8\n");
    for c in 0..8 {
        b.extend_from_slice(&i(c + 1));
        for x in [c & 1, (c >> 1) & 1, (c >> 2) & 1] {
            b.extend_from_slice(&d(x as f64));
        }
    }
    b.extend_from_slice(b"\n$EndNodes\n$Elements\n10\n");
    // Triangles: header (type 2, 4 elements, 2 tags).
    for x in [2, 4, 2] {
        b.extend_from_slice(&i(x));
    }
    for (tag, phys, nodes) in [
        (1, 2, [5, 6, 8]),
        (2, 2, [5, 7, 8]),
        (3, 3, [1, 2, 4]),
        (4, 3, [1, 3, 4]),
    ] {
        for x in [tag, phys, phys] {
            b.extend_from_slice(&i(x));
        }
        for n in nodes {
            b.extend_from_slice(&i(n));
        }
    }
    for x in [4, 6, 2] {
        b.extend_from_slice(&i(x));
    }
    for (k, nodes) in [
        [1, 2, 4, 8],
        [1, 2, 6, 8],
        [1, 3, 4, 8],
        [1, 3, 7, 8],
        [1, 5, 6, 8],
        [1, 5, 7, 8],
    ]
    .iter()
    .enumerate()
    {
        for x in [k as i32 + 5, 1, 1] {
            b.extend_from_slice(&i(x));
        }
        for &n in nodes {
            b.extend_from_slice(&i(n));
        }
    }
    b.extend_from_slice(b"\n$EndElements\n");
    b
}

#[test]
fn hand_built_22_binary_reads_in_both_byte_orders() {
    for big in [false, true] {
        let (m, report) = read_msh(&cube_22_binary(big)).unwrap();
        check_cube(&m);
        assert_eq!(report.format, "2.2 binary");
        assert_eq!(m.groups[m.tet_group[0] as usize].name, "Volume 1");
    }
}

#[test]
fn relabel_by_group_name_or_number() {
    let (mut m, _) = read_msh(CUBE_41.as_bytes()).unwrap();
    let g = |s: &str| -> AttachmentSpec { s.parse().unwrap() };
    relabel(&mut m, &[g("group:sides")], &[g("group:3")]).unwrap();
    assert_eq!(m.count_label(Label::Origin), 4);
    assert_eq!(m.count_label(Label::Insertion), 2);
    let e = relabel(&mut m, &[g("group:nothing")], &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("Electrode (2)"), "{e}");
    assert!(relabel(&mut m, &[g("top")], &[]).is_err());
    assert!(relabel(&mut m, &[g("group:2")], &[g("group:Electrode")]).is_err());
}

#[test]
fn unsupported_and_broken_files_are_clear_errors() {
    let no_tets = CUBE_22.replace("$Elements\n11\n", "$Elements\n5\n");
    let no_tets: String = no_tets
        .lines()
        .filter(|l| l.split(' ').nth(1).is_none_or(|t| t != "4"))
        .map(|l| format!("{l}\n"))
        .collect();
    let e = read_msh(no_tets.as_bytes()).unwrap_err().to_string();
    assert!(e.contains("no tetrahedra") && e.contains("type 4"), "{e}");

    let quadratic = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n10\n1 0 0 0\n2 1 0 0\n3 0 1 0\n4 0 0 1\n5 .5 0 0\n6 .5 .5 0\n7 0 .5 0\n8 0 0 .5\n9 0 .5 .5\n10 .5 0 .5\n$EndNodes\n$Elements\n1\n1 11 2 1 1 1 2 3 4 5 6 7 8 9 10\n$EndElements\n";
    let e = read_msh(quadratic.as_bytes()).unwrap_err().to_string();
    assert!(
        e.contains("higher-order") && e.contains("ElementOrder"),
        "{e}"
    );

    let e = read_msh(b"hello").unwrap_err().to_string();
    assert!(e.contains("not a Gmsh MSH file"), "{e}");
    let e = read_msh(b"$MeshFormat\n3.0 0 8\n$EndMeshFormat\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("version 3.0"), "{e}");
    let bad_node = CUBE_22.replace("11 4 2 1 1 1 5 7 8", "11 4 2 1 1 1 5 7 99");
    let e = read_msh(bad_node.as_bytes()).unwrap_err().to_string();
    assert!(e.contains("element 11") && e.contains("node 99"), "{e}");
    let huge = CUBE_22.replace("$Nodes\n8\n", "$Nodes\n900000000000\n");
    let e = read_msh(huge.as_bytes()).unwrap_err().to_string();
    assert!(e.contains("more than the rest of the file"), "{e}");
    let bad_number = CUBE_22.replace("4 1 1 0", "4 1 x 0");
    let e = read_msh(bad_number.as_bytes()).unwrap_err().to_string();
    assert!(e.contains("line 15") && e.contains("'x'"), "{e}");
    // Truncation anywhere is an error, never a panic.
    let bin = cube_22_binary(false);
    for cut in (0..bin.len()).step_by(7) {
        assert!(read_msh(&bin[..cut]).is_err(), "cut at {cut}");
    }
    let text = CUBE_41.as_bytes();
    for cut in (0..text.len()).step_by(11) {
        let _ = read_msh(&text[..cut]);
    }
}

#[test]
fn file_write_and_read_name_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.msh");
    let m = stuffed();
    write_msh_file(&p, &m, true).unwrap();
    let (r, _) = read_msh_file(&p).unwrap();
    assert_eq!(r.tets.len(), m.tets.len());
    std::fs::write(&p, b"$MeshFormat\n9 0 8\n").unwrap();
    let e = read_msh_file(&p).unwrap_err().to_string();
    assert!(e.contains("m.msh"), "{e}");
}

/// Runs `python3 -c script path`; `None` (with the reason) when python or the module is missing.
fn python(script: &str, path: &Path, module: &str) -> Option<String> {
    let out = match std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(path)
        .output()
    {
        Ok(o) => o,
        Err(_) => {
            eprintln!("skipped: python3 not found");
            return None;
        }
    };
    let err = String::from_utf8_lossy(&out.stderr);
    if err.contains("ModuleNotFoundError") {
        eprintln!("skipped: the python module {module} is not installed (pip install {module})");
        return None;
    }
    assert!(out.status.success(), "{module} failed: {err}");
    Some(String::from_utf8_lossy(&out.stdout).to_string())
}

#[test]
fn meshio_and_gmsh_open_our_msh_with_the_physical_groups() {
    let m = stuffed();
    let dir = tempfile::tempdir().unwrap();
    for binary in [false, true] {
        let p = dir.path().join(if binary { "b.msh" } else { "a.msh" });
        write_msh_file(&p, &m, binary).unwrap();
        let meshio = "import sys, meshio\n\
                      m = meshio.read(sys.argv[1])\n\
                      print(sorted((k, int(v[0]), int(v[1])) for k, v in m.field_data.items()))\n\
                      print(sum(len(c.data) for c in m.cells if c.type == 'tetra'))\n\
                      print(sum(len(c.data) for c in m.cells if c.type == 'triangle'))";
        if let Some(out) = python(meshio, &p, "meshio") {
            let lines: Vec<&str> = out.lines().filter(|l| !l.trim().is_empty()).collect();
            assert_eq!(lines.len(), 3, "meshio printed: {out}");
            assert_eq!(
                lines[0],
                "[('Body', 1, 3), ('Insertion', 3, 2), ('Origin', 2, 2), ('Surface', 4, 2)]"
            );
            assert_eq!(lines[1], m.tets.len().to_string());
            assert_eq!(lines[2], m.faces.len().to_string());
        }
        let gmsh = "import sys, gmsh\n\
                    gmsh.initialize(['', '-v', '0'])\n\
                    gmsh.open(sys.argv[1])\n\
                    print(sorted((d, t, gmsh.model.getPhysicalName(d, t)) for d, t in gmsh.model.getPhysicalGroups()))\n\
                    t, _, _ = gmsh.model.mesh.getElements(3)\n\
                    print(len(gmsh.model.mesh.getElementsByType(4)[0]))\n\
                    gmsh.finalize()";
        if let Some(out) = python(gmsh, &p, "gmsh") {
            let lines: Vec<&str> = out.lines().filter(|l| !l.trim().is_empty()).collect();
            assert_eq!(lines.len(), 2, "gmsh printed: {out}");
            assert_eq!(
                lines[0],
                "[(2, 2, 'Origin'), (2, 3, 'Insertion'), (2, 4, 'Surface'), (3, 1, 'Body')]"
            );
            assert_eq!(lines[1], m.tets.len().to_string());
        }
    }
}

/// The stuffed cylinder with its lower half classified as tendon.
fn with_tendon() -> TetMesh {
    let mut m = stuffed();
    let mid = m.nodes.iter().map(|p| p.z).sum::<f64>() / m.nodes.len() as f64;
    let tendon: Vec<bool> = (0..m.tets.len())
        .map(|t| m.corners(t).iter().map(|p| p.z).sum::<f64>() < 4.0 * mid)
        .collect();
    m.set_tendon(&tendon);
    m
}

#[test]
fn muscle_and_tendon_round_trip_as_two_volumes_both_in_body() {
    let m = with_tendon();
    let tendon = m.tendon_tets().unwrap();
    let count = tendon.iter().filter(|&&t| t).count();
    assert!(count > 0 && count < m.tets.len());
    for binary in [false, true] {
        let mut bytes = Vec::new();
        write_msh(&mut bytes, &m, binary).unwrap();
        if !binary {
            let text = String::from_utf8_lossy(&bytes);
            assert!(text.contains("3 5 \"Muscle\"") && text.contains("3 6 \"Tendon\""));
        }
        let (r, report) = read_msh(&bytes).unwrap();
        // Elements come back grouped by volume: compare by element tag.
        let by_tag = |m: &TetMesh, t: &[bool]| {
            let mut v: Vec<(u64, bool)> =
                m.tet_tags.iter().copied().zip(t.iter().copied()).collect();
            v.sort_unstable();
            v
        };
        let read = r.tendon_tets().unwrap();
        assert!(
            by_tag(&r, &read) == by_tag(&m, &tendon),
            "tendon tets differ after reading"
        );
        assert_eq!(face_set(&r), face_set(&m));
        assert!(report.warnings.is_empty(), "{:?}", report.warnings);
    }
    // Unclassified meshes keep their single Body volume.
    assert_eq!(stuffed().tendon_tets(), None);
}

#[test]
fn gmsh_sees_body_as_the_union_of_muscle_and_tendon() {
    let m = with_tendon();
    let tendon = m.tendon_tets().unwrap().iter().filter(|&&t| t).count();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("t.msh");
    write_msh_file(&p, &m, false).unwrap();
    let gmsh = "import sys, gmsh\n\
                gmsh.initialize(['', '-v', '0'])\n\
                gmsh.open(sys.argv[1])\n\
                for tag in (1, 5, 6):\n\
                \x20   n = 0\n\
                \x20   for e in gmsh.model.getEntitiesForPhysicalGroup(3, tag):\n\
                \x20       n += len(gmsh.model.mesh.getElementsByType(4, e)[0])\n\
                \x20   print(gmsh.model.getPhysicalName(3, tag), n)\n\
                gmsh.finalize()";
    if let Some(out) = python(gmsh, &p, "gmsh") {
        let lines: Vec<&str> = out.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(
            lines,
            vec![
                format!("Body {}", m.tets.len()),
                format!("Muscle {}", m.tets.len() - tendon),
                format!("Tendon {tendon}"),
            ]
        );
    }
}
