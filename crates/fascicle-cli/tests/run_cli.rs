//! `fascicle run`: the whole chain, determinism across thread counts, and hostile inputs.

mod common;

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

use common::{fascicle, ok};

/// Small and quick: a coarse lattice and few fascicles.
const SMALL: [&str; 8] = [
    "--resolution",
    "12",
    "--seeds",
    "40",
    "--size",
    "200x150",
    "--max-fibers",
    "10",
];

fn run_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["run"];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(extra);
    args
}

/// Every file under `dir` (relative path -> bytes).
fn folder(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let name = p.strip_prefix(dir).unwrap().display().to_string();
                out.insert(name, fs::read(&p).unwrap());
            }
        }
    }
    out
}

/// report.json without its timings (keys `timings_s` and `*seconds`).
fn report_without_timings(bytes: &[u8]) -> serde_json::Value {
    fn strip(v: &mut serde_json::Value) {
        match v {
            serde_json::Value::Object(m) => {
                m.retain(|k, _| k != "timings_s" && !k.ends_with("seconds"));
                m.values_mut().for_each(strip);
            }
            serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
            _ => {}
        }
    }
    let mut v: serde_json::Value = serde_json::from_slice(bytes).unwrap();
    strip(&mut v);
    v
}

#[test]
fn run_on_a_phantom_writes_every_output_and_a_consistent_report() {
    let tmp = tempfile::tempdir().unwrap();
    let r = ok(
        tmp.path(),
        // The heads are thin: 30 cells along the muscle (the default is about 80).
        &run_args(&[
            "--phantom",
            "biceps",
            "--resolution",
            "30",
            "--json",
            "-o",
            "out",
        ]),
    );
    let json = r.json();
    let files = folder(&tmp.path().join("out"));
    let listed: Vec<String> = json["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    assert_eq!(
        files.keys().cloned().collect::<Vec<_>>().len(),
        listed.len()
    );
    // The default set: the core files, the tubes, the picture, the glTF and the report.
    let default_set = ["fibers.stl", "render.png", "fibers.glb", "report.json"];
    for &name in fascicle::pipeline::outputs::CORE_FILES
        .iter()
        .chain(&default_set)
    {
        assert!(files.contains_key(name), "{name} missing");
        assert!(listed.iter().any(|l| l == name), "{name} not listed");
    }
    // The summary on stdout is report.json.
    let report: serde_json::Value = serde_json::from_slice(&files["report.json"]).unwrap();
    assert_eq!(report["mesh"]["tets"], json["mesh"]["tets"]);
    // Both heads of the biceps are origin; (nearly) every fascicle reaches the insertion.
    let seeded = report["fascicles"]["seeded"].as_u64().unwrap();
    let reached = report["fascicles"]["reached_insertion"].as_u64().unwrap();
    assert_eq!(seeded, 40);
    assert!(reached * 100 >= 99 * seeded, "{reached} of {seeded}");
    let mean = report["fascicles"]["length_mm"]["mean"].as_f64().unwrap();
    assert!((200.0..300.0).contains(&mean), "mean length {mean}");
    // The CSV has one row per point of the VTP's lines, 40 fascicles.
    let csv = String::from_utf8(files["fascicles.csv"].clone()).unwrap();
    let ids: std::collections::BTreeSet<&str> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(ids.len(), 40);
    assert_eq!(
        csv.lines().next().unwrap(),
        "fascicle,point,x,y,z,potential,arc_length,muscle_arc_length"
    );
    // The geo file has a curve per fascicle.
    let geo = String::from_utf8(files["streamlines.geo"].clone()).unwrap();
    assert_eq!(geo.matches("Spline(").count(), 40);
    // The picture has the requested size.
    let png = image::load_from_memory(&files["render.png"]).unwrap();
    assert_eq!((png.width(), png.height()), (200, 150));
}

#[test]
fn run_is_byte_identical_for_one_and_two_threads_on_two_phantoms() {
    let tmp = tempfile::tempdir().unwrap();
    for name in ["spindle", "fan"] {
        let mut outputs = Vec::new();
        for threads in ["1", "2"] {
            let out = format!("{name}-{threads}");
            ok(
                tmp.path(),
                &run_args(&["--phantom", name, "--threads", threads, "-q", "-o", &out]),
            );
            outputs.push(folder(&tmp.path().join(out)));
        }
        assert_eq!(
            outputs[0].keys().collect::<Vec<_>>(),
            outputs[1].keys().collect::<Vec<_>>()
        );
        for (file, bytes) in &outputs[0] {
            if file == "report.json" {
                // Equal but for the timings and the command line, which records the
                // --threads it was given.
                let [a, b] = [bytes, &outputs[1][file]].map(|r| {
                    let mut v = report_without_timings(r);
                    let words = v["input"]["command_line"].take();
                    assert!(words.to_string().contains("--threads"), "{words}");
                    v
                });
                assert_eq!(a, b, "{name}: report.json differs");
            } else {
                assert!(
                    bytes == &outputs[1][file],
                    "{name}: {file} differs between 1 and 2 threads"
                );
            }
        }
    }
}

/// Writes the hostile input files of the table into `dir`.
fn hostile_files(dir: &Path) -> Vec<(&'static str, Vec<u8>)> {
    let mut truncated_stl = vec![0u8; 80];
    truncated_stl.extend_from_slice(&1000u32.to_le_bytes());
    truncated_stl.extend_from_slice(&[0u8; 100]);
    let mut nan_stl = vec![0u8; 80];
    nan_stl.extend_from_slice(&1u32.to_le_bytes());
    for _ in 0..12 {
        nan_stl.extend_from_slice(&f32::NAN.to_le_bytes());
    }
    nan_stl.extend_from_slice(&[0, 0]);
    let garbage: Vec<u8> = (0..4096u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    let files = vec![
        ("empty.stl", Vec::new()),
        ("truncated.stl", truncated_stl),
        ("nan.stl", nan_stl),
        ("garbage.ply", garbage.clone()),
        ("garbage.obj", garbage),
        (
            "bad_index.obj",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n".to_vec(),
        ),
        (
            "truncated.ply",
            b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\x00\x00".to_vec(),
        ),
        (
            "bad.vtk",
            b"# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0\n".to_vec(),
        ),
        (
            "bad.vtp",
            b"<?xml version=\"1.0\"?><VTKFile type=\"PolyData\"><PolyData><Piece NumberOfPoints=\"3\" NumberOfPolys=\"1\"><Points><DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">0 0 0</DataArray>".to_vec(),
        ),
        (
            "one_triangle.stl",
            b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n".to_vec(),
        ),
    ];
    for (name, bytes) in &files {
        fs::write(dir.join(name), bytes).unwrap();
    }
    files
}

#[test]
fn hostile_inputs_exit_1_with_a_message_and_leave_a_good_outdir_untouched() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    ok(
        dir,
        &run_args(&["--phantom", "cylinder", "-q", "-o", "good"]),
    );
    let good = folder(&dir.join("good"));
    ok(dir, &["phantom", "cylinder", "-o", "cyl.stl"]);
    hostile_files(dir);
    fs::write(dir.join("a_file"), b"not a folder").unwrap();

    let mut cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["empty.stl"], "empty.stl"),
        (vec!["truncated.stl"], "truncated.stl"),
        (vec!["nan.stl"], "nan.stl"),
        (vec!["garbage.ply"], "garbage.ply"),
        (vec!["garbage.obj"], "garbage.obj"),
        (vec!["bad_index.obj"], "bad_index.obj"),
        (vec!["truncated.ply"], "truncated.ply"),
        (vec!["bad.vtk"], "bad.vtk"),
        (vec!["bad.vtp"], "bad.vtp"),
        (vec!["one_triangle.stl"], ""),
        (vec!["missing.stl"], "missing.stl"),
        // No attachment where asked.
        (vec!["cyl.stl", "--origin", "group:tendon"], "tendon"),
        (vec!["cyl.stl", "--origin", "plane:z>=1000"], "plane"),
        // Origin and insertion the same faces.
        (
            vec!["cyl.stl", "--origin", "top", "--insertion", "top"],
            "overlap",
        ),
        // An absurd resolution: refused up front with the estimate.
        (vec!["cyl.stl", "--resolution", "100000"], "tets"),
        (vec!["cyl.stl", "--max-memory", "1M"], "tets"),
        (vec!["cyl.stl", "--seeds", "1000000000"], "seeds"),
        // A tendon spec that does not parse, a file that is not there, a tendon that is the
        // whole muscle.
        (vec!["cyl.stl", "--tendon", "plane:q>=1"], "--tendon"),
        (vec!["cyl.stl", "--tendon", "file:none.stl"], "none.stl"),
        (vec!["cyl.stl", "--tendon", "plane:z>=-1"], "whole muscle"),
    ];
    for (args, needle) in cases.drain(..) {
        let mut full = vec!["run"];
        full.extend_from_slice(&args);
        full.extend_from_slice(&["--force", "-o", "good"]);
        let r = fascicle(dir, &full);
        assert_eq!(r.code, 1, "{args:?} exited {}: {}", r.code, r.stderr);
        assert!(r.stderr.starts_with("error: "), "{args:?}: {}", r.stderr);
        assert!(
            r.stderr.to_lowercase().contains(&needle.to_lowercase()),
            "{args:?}: message lacks {needle:?}: {}",
            r.stderr
        );
        assert!(!r.stderr.contains("panicked"), "{args:?}: {}", r.stderr);
        assert_eq!(folder(&dir.join("good")), good, "{args:?} touched good/");
    }

    // An output path that is a file, and an existing folder without --force.
    let r = fascicle(dir, &run_args(&["cyl.stl", "-o", "a_file"]));
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(r.stderr.contains("a_file"), "{}", r.stderr);
    let r = fascicle(dir, &run_args(&["cyl.stl", "-o", "good"]));
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("--force"), "{}", r.stderr);
    assert_eq!(folder(&dir.join("good")), good);

    // A read-only parent folder (skipped when running as root, which ignores permissions).
    let locked = dir.join("locked");
    fs::create_dir(&locked).unwrap();
    let mut perms = fs::metadata(&locked).unwrap().permissions();
    std::os::unix::fs::PermissionsExt::set_mode(&mut perms, 0o555);
    fs::set_permissions(&locked, perms).unwrap();
    if fs::write(locked.join("probe"), b"x").is_err() {
        let r = fascicle(dir, &run_args(&["cyl.stl", "-o", "locked/out"]));
        assert_eq!(r.code, 1, "{}", r.stderr);
        assert!(r.stderr.contains("locked"), "{}", r.stderr);
    } else {
        eprintln!("skipping the read-only folder case: permissions are not enforced (root)");
    }
    // Usage errors exit 2.
    assert_eq!(fascicle(dir, &["run", "-o", "x"]).code, 2);
    assert_eq!(
        fascicle(dir, &["run", "--phantom", "blob", "-o", "x"]).code,
        1
    );
}

#[test]
fn repair_with_cuts_writes_the_surface_that_run_prepares() {
    // A holed, noisy soup: repair has to weld, fill and smooth before the cuts can be made.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        d,
        &[
            "phantom", "spindle", "--holes", "2", "--noise", "0.2", "--soup", "--seed", "3", "-o",
            "scan.stl",
        ],
    );
    let prepare = ["--cut", "z<=100", "--cut", "z>=15", "--smooth", "3"];
    let mut repair = vec!["repair", "scan.stl", "-o", "a.stl"];
    repair.extend_from_slice(&prepare);
    let summary = ok(d, &[&repair[..], &["--json"]].concat()).json();
    assert_eq!(summary["cuts"][1]["group"], "cut:2");
    assert_eq!(summary["result"]["watertight"], true, "{summary}");
    let mut run = run_args(&[
        "scan.stl",
        "--origin",
        "cut:1",
        "--insertion",
        "cut:2",
        "--no-render",
        "--no-tubes",
        "--no-glb",
        "-o",
        "out",
    ]);
    run.extend_from_slice(&prepare);
    ok(d, &run);
    let a = fs::read(d.join("a.stl")).unwrap();
    let b = fs::read(d.join("out/surface.stl")).unwrap();
    assert!(a == b, "repair and run prepared different surfaces");
}

#[test]
fn render_of_a_run_folder_colours_pennation_as_the_run_did() {
    // The L-bend's fascicles turn: the line of action of the field and the mean seed-to-end
    // direction of the lines differ, so only the metrics' line of action redraws render.png.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        d,
        &run_args(&[
            "--phantom",
            "lbend",
            "--color-by",
            "pennation",
            "--no-tubes",
            "--no-glb",
            "-o",
            "out",
            "-q",
        ]),
    );
    ok(
        d,
        &[
            "render",
            "out",
            "--color-by",
            "pennation",
            "--size",
            "200x150",
            "-o",
            "p.png",
            "-q",
        ],
    );
    let again = fs::read(d.join("p.png")).unwrap();
    assert!(again == fs::read(d.join("out/render.png")).unwrap());
}

#[test]
fn the_pictures_caption_states_the_reports_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        d,
        &run_args(&[
            "--phantom",
            "fan",
            "--no-tubes",
            "--no-glb",
            "-o",
            "out",
            "-q",
        ]),
    );
    // Redrawn from the folder, the picture is the run's byte for byte, so the caption the
    // summary gives is the one on render.png.
    let r = ok(
        d,
        &[
            "render", "out", "--size", "200x150", "-o", "p.png", "--json",
        ],
    )
    .json();
    assert!(fs::read(d.join("p.png")).unwrap() == fs::read(d.join("out/render.png")).unwrap());
    let report: serde_json::Value =
        serde_json::from_slice(&fs::read(d.join("out/report.json")).unwrap()).unwrap();
    let caption: Vec<&str> = r["caption"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l.as_str().unwrap())
        .collect();
    let f = &report["fascicles"];
    assert_eq!(caption[0], "phantom:fan");
    assert_eq!(
        caption[1],
        format!(
            "{} TETS, {} OF {} FASCICLES REACH THE INSERTION",
            report["mesh"]["tets"], f["reached_insertion"], f["seeded"]
        )
    );
    let one_decimal = |v: &serde_json::Value| format!("{:.1}", v.as_f64().unwrap());
    assert_eq!(
        caption[2],
        format!(
            "MEAN LENGTH {} MM, PENNATION {} DEG",
            one_decimal(&f["length_mm"]["mean"]),
            one_decimal(&f["pennation_deg"]["mean"])
        )
    );
}

#[test]
fn outputs_chooses_the_files_and_the_timings_cover_the_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    ok(
        d,
        &run_args(&[
            "--phantom",
            "cylinder",
            "--outputs",
            "fascicles.vtp,render.png",
            "--compress",
            "-q",
            "-o",
            "out",
        ]),
    );
    let files = folder(&d.join("out"));
    assert_eq!(
        files.keys().map(String::as_str).collect::<Vec<_>>(),
        ["fascicles.vtp", "render.png", "report.json"]
    );
    let report: serde_json::Value = serde_json::from_slice(&files["report.json"]).unwrap();
    assert_eq!(
        report["outputs"],
        serde_json::json!(["fascicles.vtp", "render.png", "report.json"])
    );
    // Every second: the stages, reading and the outputs add up to the total.
    let t = report["timings_s"].as_object().unwrap();
    let total = t["total"].as_f64().unwrap();
    let stages = [
        "read", "prepare", "inspect", "attach", "mesh", "solve", "trace", "metrics", "outputs",
    ];
    let sum: f64 = stages.iter().map(|s| t[*s].as_f64().unwrap()).sum();
    assert!(
        sum <= total && total - sum < 0.02 + 0.02 * total,
        "{sum} of {total}: {t:?}"
    );
    // The zlib Float32 file reads back: 40 straight lines of 100 mm (this coarse mesh).
    let vtp = String::from_utf8_lossy(&files["fascicles.vtp"]);
    assert!(vtp.contains("compressor=\"vtkZLibDataCompressor\""));
    assert!(vtp.contains("type=\"Float32\" Name=\"Points\""));
    let lines = fascicle::export::read_fascicles_vtp(&d.join("out/fascicles.vtp")).unwrap();
    assert_eq!(lines.lines.len(), 40);
    for l in &lines.lines {
        assert!((l.length() - 100.0).abs() < 1e-2, "{}", l.length());
    }
    // VTK (ParaView's reader), where installed, reads both encodings to the same points.
    ok(
        d,
        &run_args(&[
            "--phantom",
            "cylinder",
            "--outputs",
            "fascicles.vtp",
            "-q",
            "-o",
            "raw",
        ]),
    );
    let script = "import sys, vtk\n\
                  from vtk.util.numpy_support import vtk_to_numpy as np\n\
                  def read(p):\n\
                  \x20   r = vtk.vtkXMLPolyDataReader()\n\
                  \x20   r.SetFileName(p)\n\
                  \x20   r.Update()\n\
                  \x20   return r.GetErrorCode(), r.GetOutput()\n\
                  (ea, a), (eb, b) = read(sys.argv[1]), read(sys.argv[2])\n\
                  pa, pb = np(a.GetPoints().GetData()), np(b.GetPoints().GetData())\n\
                  same = (pa == pb).all() and (np(a.GetCellData().GetArray('length')) == np(b.GetCellData().GetArray('length'))).all()\n\
                  print(ea, eb, pa.dtype, len(pa), a.GetNumberOfLines(), b.GetNumberOfLines(), same)";
    match std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(d.join("out/fascicles.vtp"))
        .arg(d.join("raw/fascicles.vtp"))
        .output()
    {
        Ok(out) if String::from_utf8_lossy(&out.stderr).contains("ModuleNotFoundError") => {
            eprintln!("skipped: the python module vtk is not installed (pip install vtk)")
        }
        Ok(out) => {
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success() && !err.contains("ERROR"), "{err}");
            let text = String::from_utf8_lossy(&out.stdout);
            let points: usize = lines.lines.iter().map(|l| l.points.len()).sum();
            assert_eq!(text.trim(), format!("0 0 float32 {points} 40 40 True"));
        }
        Err(_) => eprintln!("skipped: python3 not found"),
    }
    // Unknown names are refused with the list; --outputs and --no-tubes do not mix.
    let bad = fascicle(
        d,
        &run_args(&[
            "--phantom",
            "cylinder",
            "--outputs",
            "fibres.stl",
            "-o",
            "bad",
        ]),
    );
    assert_eq!(bad.code, 1);
    assert!(
        bad.stderr.contains("fibres.stl") && bad.stderr.contains("fibers.stl, render.png"),
        "{}",
        bad.stderr
    );
    assert!(!d.join("bad").exists());
    let clash = fascicle(
        d,
        &run_args(&[
            "--phantom",
            "cylinder",
            "--outputs",
            "default",
            "--no-tubes",
            "-o",
            "c",
        ]),
    );
    assert_eq!(clash.code, 2, "{}", clash.stderr);
}

#[test]
fn an_origin_below_the_insertion_gives_the_defaults_fascicles() {
    // `--origin-potential -1 --insertion-potential 1`: negative numbers are values, and the
    // fascicles still run from the origin to the insertion, the default's lines to rounding,
    // their potentials the field's own (-1 at the origin, 1 at the insertion).
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let base = [
        "--phantom",
        "cylinder",
        "--outputs",
        "fascicles.csv",
        "-q",
        "-o",
    ];
    ok(d, &run_args(&[&base[..], &["default"]].concat()));
    let flipped = ["--origin-potential", "-1", "--insertion-potential", "1"];
    ok(
        d,
        &run_args(&[&base[..], &["flipped"], &flipped[..]].concat()),
    );
    let rows = |name: &str| -> Vec<Vec<f64>> {
        fs::read_to_string(d.join(name).join("fascicles.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect()
    };
    let (a, b) = (rows("default"), rows("flipped"));
    assert_eq!(a.len(), b.len());
    assert!(a.len() > 100, "{}", a.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x[..2], y[..2], "fascicle and point numbers");
        for k in [2, 3, 4, 6] {
            assert!((x[k] - y[k]).abs() < 1e-6, "{x:?} {y:?}");
        }
        // The potential maps affinely: 1 -> -1, 0 -> 1.
        assert!((y[5] - (1.0 - 2.0 * x[5])).abs() < 1e-6, "{x:?} {y:?}");
    }
}

#[test]
fn the_sheet_pennate_phantom_writes_its_sheet_and_runs_as_its_summary_says() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let r = ok(
        dir,
        &[
            "phantom",
            "sheet-pennate",
            "--angle",
            "35",
            "-o",
            "p.obj",
            "--json",
        ],
    );
    let summary = r.json();
    let sheet = &summary["sheet"];
    assert_eq!(sheet["output"], "p-sheet.obj");
    assert!(dir.join("p.obj").is_file() && dir.join("p-sheet.obj").is_file());
    let built = sheet["fibre_length_mm"].as_f64().unwrap();
    assert!((built - 10.0 / 35f64.to_radians().sin()).abs() < 1e-12);
    // The muscle's walls are its origin group (two walls of 80 x 12 mm each, sheared).
    let groups = summary["groups"].as_array().unwrap();
    assert!(groups
        .iter()
        .any(|g| g[0] == "origin" && g[1].as_u64() > Some(0)));
    // The printed command, run as printed (with fewer seeds and only the report).
    let command = sheet["run"].as_str().unwrap().replace('\'', "");
    let mut args: Vec<&str> = command.split_whitespace().skip(1).collect();
    args.extend(["--seeds", "200", "--outputs", "fascicles.csv", "-q"]);
    ok(dir, &args);
    let report: serde_json::Value =
        serde_json::from_slice(&fs::read(dir.join("out/report.json")).unwrap()).unwrap();
    let f = &report["fascicles"];
    assert_eq!(f["reached_insertion"], f["seeded"]);
    let length = f["length_mm"]["mean"].as_f64().unwrap();
    assert!((length / built - 1.0).abs() < 0.02, "{length} vs {built}");
    let at_sheet = f["attachment_pennation_deg"]["insertion"]["mean"]
        .as_f64()
        .unwrap();
    assert!((at_sheet - 35.0).abs() < 2.0, "{at_sheet}");
    // The surface's volume is the muscle's less the sheet's part inside it (1.5 x 12 x 79),
    // which is what the mesh fills.
    let mesh = &report["mesh"];
    let (volume, surface) = (
        mesh["volume"].as_f64().unwrap(),
        mesh["surface_volume"].as_f64().unwrap(),
    );
    assert!(
        (volume / surface - 1.0).abs() < 0.002,
        "{volume} vs {surface}"
    );
    // Options of the other phantoms, and theirs elsewhere, are refused.
    for (args, words) in [
        (
            vec!["phantom", "sheet-pennate", "--angle", "5", "-o", "x.stl"],
            "--angle must be from 10 to 80",
        ),
        (
            vec!["phantom", "sheet-pennate", "--holes", "2", "-o", "x.stl"],
            "no --holes",
        ),
        (
            vec!["phantom", "cylinder", "--angle", "20", "-o", "x.stl"],
            "sheet-pennate phantom only",
        ),
        (
            vec!["run", "--phantom", "sheet-pennate", "-o", "o"],
            "two surfaces",
        ),
    ] {
        let r = fascicle(dir, &args);
        assert_eq!(r.code, 1, "{args:?}");
        assert!(r.stderr.contains(words), "{args:?}: {}", r.stderr);
    }
    assert!(!dir.join("x.stl").exists() && !dir.join("o").exists());
}
