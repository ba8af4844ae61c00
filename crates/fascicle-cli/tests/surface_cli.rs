//! `fascicle phantom` and `fascicle inspect` from the command line: exit codes, JSON keys,
//! malformed inputs, config files.

mod common;

use std::f64::consts::PI;
use std::fs;

use common::{fascicle, ok};

#[test]
fn cylinder_phantom_inspects_watertight_with_the_analytic_volume() {
    let dir = tempfile::tempdir().unwrap();
    ok(dir.path(), &["phantom", "cylinder", "-o", "c.stl"]);
    let r = ok(dir.path(), &["inspect", "c.stl", "--json"]).json();
    assert_eq!(r["watertight"], true);
    assert_eq!(r["components"], 1);
    assert_eq!(r["boundary_loops"], 0);
    assert_eq!(r["inconsistent_edges"], 0);
    let v = r["volume"].as_f64().unwrap();
    let exact = PI * 20.0 * 20.0 * 100.0;
    assert!((v - exact).abs() / exact < 0.01, "volume {v} vs {exact}");
    for key in [
        "vertices",
        "triangles",
        "non_manifold_edges",
        "degenerate_triangles",
        "duplicate_triangles",
        "self_intersections",
        "area",
        "bbox",
        "principal_axis",
    ] {
        assert!(r.get(key).is_some(), "missing key {key}");
    }
}

#[test]
fn holes_and_soups_are_reported() {
    let dir = tempfile::tempdir().unwrap();
    ok(
        dir.path(),
        &["phantom", "spindle", "--holes", "3", "-o", "h.obj"],
    );
    let r = ok(dir.path(), &["inspect", "h.obj", "--json"]).json();
    assert_eq!(r["boundary_loops"], 3);
    assert_eq!(r["watertight"], false);
    ok(dir.path(), &["phantom", "spindle", "-o", "w.ply"]);
    ok(dir.path(), &["phantom", "spindle", "--soup", "-o", "s.stl"]);
    let welded = ok(dir.path(), &["inspect", "w.ply", "--json"]).json();
    let soup = ok(dir.path(), &["inspect", "s.stl", "--json"]).json();
    assert_eq!(
        soup["vertices"], welded["vertices"],
        "an STL soup welds back"
    );
    assert_eq!(soup["watertight"], true);
}

#[test]
fn the_table_names_the_file_and_the_verdict() {
    let dir = tempfile::tempdir().unwrap();
    ok(dir.path(), &["phantom", "lbend", "-o", "l.obj"]);
    let r = ok(dir.path(), &["inspect", "l.obj"]);
    assert!(r.stdout.starts_with("l.obj\n"), "{}", r.stdout);
    assert!(
        r.stdout.contains("watertight              yes"),
        "{}",
        r.stdout
    );
    assert!(r.stdout.contains("group origin"), "{}", r.stdout);
}

/// A valid binary STL of one triangle.
fn one_triangle_stl(coords: [f32; 9]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&1u32.to_le_bytes());
    b.extend_from_slice(&[0u8; 12]);
    for c in coords {
        b.extend_from_slice(&c.to_le_bytes());
    }
    b.extend_from_slice(&[0, 0]);
    b
}

#[test]
fn malformed_inputs_exit_1_with_the_file_and_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let good = one_triangle_stl([0., 0., 0., 1., 0., 0., 0., 1., 0.]);
    let mut wrong_count = good.clone();
    wrong_count[80..84].copy_from_slice(&7u32.to_le_bytes());
    let png: Vec<u8> = [&b"\x89PNG\r\n\x1a\n"[..], &[0u8; 64][..]].concat();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.stl", Vec::new(), "empty"),
        ("truncated.stl", good[..100].to_vec(), "truncated"),
        ("count.stl", wrong_count, "7"),
        (
            "nan.stl",
            one_triangle_stl([0., f32::NAN, 0., 1., 0., 0., 0., 1., 0.]),
            "finite",
        ),
        (
            "inf.obj",
            b"v 0 0 0\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n".to_vec(),
            "finite",
        ),
        ("range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n".to_vec(), "9"),
        ("image.stl", png, "PNG"),
        (
            "badtype.ply",
            b"ply\nformat ascii 1.0\nelement vertex 3\nproperty quad x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n".to_vec(),
            "quad",
        ),
    ];
    for (name, bytes, problem) in cases {
        fs::write(dir.path().join(name), &bytes).unwrap();
        let r = fascicle(dir.path(), &["inspect", name]);
        assert_eq!(r.code, 1, "{name}: {}", r.stderr);
        assert!(
            r.stderr.contains(name) && r.stderr.to_lowercase().contains(&problem.to_lowercase()),
            "{name}: message should name the file and {problem:?}: {}",
            r.stderr
        );
        assert!(!r.stderr.contains("panicked"), "{name}: {}", r.stderr);
    }
}

#[test]
fn random_bytes_never_panic_the_binary() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = 0x2545f4914f6cdd1du64;
    for i in 0..12 {
        let n = 84 + (i * 37) % 300;
        let bytes: Vec<u8> = (0..n)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s >> 24) as u8
            })
            .collect();
        let name = format!("r{i}.{}", ["stl", "obj", "ply", "vtk", "vtp"][i % 5]);
        fs::write(dir.path().join(&name), bytes).unwrap();
        let r = fascicle(dir.path(), &["inspect", &name]);
        assert!(r.code == 1 || r.code == 0, "{name}: {}", r.stderr);
        assert!(!r.stderr.contains("panicked"), "{name}: {}", r.stderr);
    }
}

#[test]
fn usage_errors_exit_2_and_help_exits_0() {
    let dir = tempfile::tempdir().unwrap();
    assert_eq!(fascicle(dir.path(), &["phantom"]).code, 2);
    assert_eq!(fascicle(dir.path(), &["nosuchcommand"]).code, 2);
    assert_eq!(
        fascicle(dir.path(), &["inspect", "a.stl", "--bogus"]).code,
        2
    );
    let h = fascicle(dir.path(), &["phantom", "--help"]);
    assert_eq!(h.code, 0);
    assert!(h.stdout.contains("biceps") && h.stdout.contains("--holes"));
    let v = fascicle(dir.path(), &["--version"]);
    assert!(v.stdout.contains(env!("CARGO_PKG_VERSION")));
}

#[test]
fn outputs_are_not_overwritten_without_force() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(dir.path().join("c.stl"), b"keep").unwrap();
    let r = fascicle(dir.path(), &["phantom", "cylinder", "-o", "c.stl"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("--force"), "{}", r.stderr);
    assert_eq!(fs::read(dir.path().join("c.stl")).unwrap(), b"keep");
    ok(
        dir.path(),
        &["phantom", "cylinder", "-o", "c.stl", "--force"],
    );
    assert!(fs::metadata(dir.path().join("c.stl")).unwrap().len() > 1000);
}

#[test]
fn config_file_sets_options_and_flags_win() {
    let dir = tempfile::tempdir().unwrap();
    fs::write(
        dir.path().join("f.toml"),
        "quiet = false\n[phantom]\nresolution = 8\nholes = 2\n",
    )
    .unwrap();
    ok(
        dir.path(),
        &["phantom", "spindle", "-o", "a.obj", "--config", "f.toml"],
    );
    let a = ok(dir.path(), &["inspect", "a.obj", "--json"]).json();
    assert_eq!(a["boundary_loops"], 2);
    ok(
        dir.path(),
        &[
            "phantom", "spindle", "-o", "b.obj", "--config", "f.toml", "--holes", "0",
        ],
    );
    let b = ok(dir.path(), &["inspect", "b.obj", "--json"]).json();
    assert_eq!(b["boundary_loops"], 0, "the flag wins over the file");
    ok(
        dir.path(),
        &["phantom", "spindle", "-o", "c.obj", "--resolution", "8"],
    );
    let c = ok(dir.path(), &["inspect", "c.obj", "--json"]).json();
    assert_eq!(
        b["triangles"], c["triangles"],
        "resolution came from the file"
    );
    fs::write(dir.path().join("bad.toml"), "[phantom]\nresolutoin = 8\n").unwrap();
    let r = fascicle(
        dir.path(),
        &["phantom", "spindle", "-o", "d.obj", "--config", "bad.toml"],
    );
    assert_eq!(r.code, 2);
    assert!(r.stderr.contains("resolutoin"), "{}", r.stderr);
}

#[test]
fn a_muscle_in_metres_is_named_and_scale_1000_gives_the_millimetre_run() {
    let dir = tempfile::tempdir().unwrap();
    ok(dir.path(), &["phantom", "spindle", "-o", "mm.stl"]);
    let mut metres = fascicle::surface::read_surface(&dir.path().join("mm.stl")).unwrap();
    metres.scale(0.001);
    fascicle::surface::write_surface(&dir.path().join("m.stl"), &metres).unwrap();
    let table = ok(dir.path(), &["inspect", "m.stl"]).stdout;
    assert!(
        table.contains("metres") && table.contains("--scale 1000"),
        "{table}"
    );
    let mm = ok(dir.path(), &["inspect", "mm.stl"]).stdout;
    assert!(!mm.contains("--scale"), "{mm}");
    let quick = ["--seeds", "200", "--no-tubes", "--no-render", "--no-glb"];
    let run = |input: &str, out: &str, extra: &[&str]| {
        let mut args = vec!["run", input, "-o", out];
        args.extend(quick);
        args.extend(extra);
        ok(dir.path(), &args)
    };
    let warned = run("m.stl", "m", &[]);
    assert!(warned.stderr.contains("--scale 1000"), "{}", warned.stderr);
    run("m.stl", "scaled", &["--scale", "1000"]);
    run("mm.stl", "reference", &[]);
    let report = |out: &str| -> serde_json::Value {
        serde_json::from_str(&fs::read_to_string(dir.path().join(out).join("report.json")).unwrap())
            .unwrap()
    };
    let (a, b) = (report("scaled"), report("reference"));
    assert_eq!(a["mesh"]["tets"], b["mesh"]["tets"]);
    for key in ["mean", "min", "max"] {
        let (x, y) = (
            a["fascicles"]["length_mm"][key].as_f64().unwrap(),
            b["fascicles"]["length_mm"][key].as_f64().unwrap(),
        );
        assert!((x - y).abs() <= 1e-6 * y, "length {key}: {x} vs {y}");
    }
    assert!(a["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .all(|w| !w.as_str().unwrap().contains("metres")));
}

/// A Gmsh MSH 2.2 surface of a 10 x 10 x 40 box (80 triangles) with the physical surfaces
/// Tendon (z = 40), Bone (z = 0) and Side, committed as Gmsh writes it.
const BOX_MSH: &str = include_str!("data/box-groups.msh");

#[test]
fn a_gmsh_triangle_surface_runs_with_its_physical_surfaces_as_attachments() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fs::write(d.join("box.msh"), BOX_MSH).unwrap();
    let i = ok(d, &["inspect", "box.msh", "--json"]).json();
    assert_eq!(i["triangles"], 80);
    assert_eq!(i["watertight"], true);
    let groups: Vec<(String, u64)> = i["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| {
            (
                g["name"].as_str().unwrap().to_string(),
                g["triangles"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        groups,
        [
            ("Bone".to_string(), 8),
            ("Tendon".to_string(), 8),
            ("Side".to_string(), 64)
        ]
    );
    ok(
        d,
        &[
            "run",
            "box.msh",
            "--origin",
            "group:Tendon",
            "--insertion",
            "group:Bone",
            "-o",
            "out",
            "--seeds",
            "200",
        ],
    );
    let r: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.join("out/report.json")).unwrap()).unwrap();
    let f = &r["fascicles"];
    assert_eq!(f["reached_insertion"], f["seeded"]);
    // Straight lines from z = 40 to z = 0: the potential is linear on a prism. (Lines that
    // slide along a wall are 40 to within 1e-4: 4e-5 measured.)
    let length = &f["length_mm"];
    for key in ["min", "max"] {
        let l = length[key].as_f64().unwrap();
        assert!((l - 40.0).abs() < 1e-4, "{key} length {l}");
    }
    assert!(
        (length["mean"].as_f64().unwrap() - 40.0).abs() < 1e-5,
        "{length}"
    );
    // A wrong group name lists the file's groups.
    let bad = fascicle(
        d,
        &["run", "box.msh", "--origin", "group:Nope", "-o", "bad"],
    );
    assert_eq!(bad.code, 1);
    assert!(
        bad.stderr.contains("Tendon") && bad.stderr.contains("Nope"),
        "{}",
        bad.stderr
    );
}

#[test]
fn a_gmsh_made_triangle_surface_reads_with_its_physical_surfaces() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Gmsh meshes a cylinder's surface and writes MSH 2.2 with named physical surfaces.
    let script = "import sys, gmsh\n\
        gmsh.initialize(['', '-v', '0'])\n\
        gmsh.model.occ.addCylinder(0, 0, 0, 0, 0, 30, 6)\n\
        gmsh.model.occ.synchronize()\n\
        s = {round(gmsh.model.occ.getCenterOfMass(2, t)[2]): t for _, t in gmsh.model.getEntities(2)}\n\
        gmsh.model.addPhysicalGroup(2, [s[30]], name='Top')\n\
        gmsh.model.addPhysicalGroup(2, [s[0]], name='Bottom')\n\
        gmsh.model.addPhysicalGroup(2, [s[15]], name='Wall')\n\
        gmsh.option.setNumber('Mesh.MeshSizeMax', 2.0)\n\
        gmsh.model.mesh.generate(2)\n\
        gmsh.option.setNumber('Mesh.MshFileVersion', 2.2)\n\
        gmsh.write(sys.argv[1])\n\
        gmsh.finalize()";
    let path = d.join("cyl.msh");
    let out = match std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(&path)
        .output()
    {
        Ok(o) => o,
        Err(_) => {
            eprintln!("skipped: python3 not found");
            return;
        }
    };
    if String::from_utf8_lossy(&out.stderr).contains("ModuleNotFoundError") {
        eprintln!("skipped: the python module gmsh is not installed (pip install gmsh)");
        return;
    }
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let i = ok(d, &["inspect", "cyl.msh", "--json"]).json();
    assert_eq!(i["watertight"], true, "{i}");
    let volume = i["volume"].as_f64().unwrap();
    let exact = std::f64::consts::PI * 36.0 * 30.0;
    assert!((volume - exact).abs() < 0.05 * exact, "{volume} vs {exact}");
    ok(
        d,
        &[
            "run",
            "cyl.msh",
            "--origin",
            "group:Top",
            "--insertion",
            "group:Bottom",
            "-o",
            "out",
            "--seeds",
            "100",
        ],
    );
    let r: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(d.join("out/report.json")).unwrap()).unwrap();
    assert_eq!(
        r["fascicles"]["reached_insertion"],
        r["fascicles"]["seeded"]
    );
}
