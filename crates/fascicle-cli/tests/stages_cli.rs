//! `fascicle repair`, `trace`, `tubes`, `render` and `print` from the command line: real
//! properties of their outputs, checked with `inspect` and by reading the files back.

mod common;

use std::fs;
use std::io::Read;
use std::path::Path;

use common::{fascicle, ok, ok_words};

/// `inspect --json` of `file` in `dir`.
fn inspect(dir: &Path, file: &str) -> serde_json::Value {
    ok(dir, &["inspect", file, "--json"]).json()
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

/// A small solved cylinder (radius 20, length 100 along z; origin on top) in `dir`:
/// surface.stl and field.vtu.
fn solved_cylinder(dir: &Path) {
    ok(
        dir,
        &["phantom", "cylinder", "--resolution", "10", "-o", "c.obj"],
    );
    ok(dir, &["repair", "c.obj", "-o", "surface.stl", "-q"]);
    ok(
        dir,
        &["mesh", "c.obj", "--resolution", "12", "-o", "m.msh", "-q"],
    );
    ok(dir, &["solve", "m.msh", "-o", "field.vtu", "-q"]);
}

/// A run folder `dir/out` with surface.stl and fascicles.vtp of `seeds` lines.
fn cylinder_run(dir: &Path, seeds: usize) {
    solved_cylinder(dir);
    fs::create_dir(dir.join("out")).unwrap();
    fs::rename(dir.join("surface.stl"), dir.join("out/surface.stl")).unwrap();
    let n = seeds.to_string();
    ok(
        dir,
        &[
            "trace",
            "field.vtu",
            "--seeds",
            &n,
            "-o",
            "out/fascicles.vtp",
            "-q",
        ],
    );
}

#[test]
fn repair_fills_the_holes_of_a_phantom_to_a_watertight_surface() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok_words(d, "phantom spindle --resolution 10 -o clean.obj");
    ok_words(d, "phantom spindle --resolution 10 --holes 3 -o holes.obj");
    assert_eq!(inspect(d, "holes.obj")["boundary_loops"], 3);
    let r = ok(d, &["repair", "holes.obj", "-o", "fixed.stl", "--json"]).json();
    assert_eq!(r["repair"]["holes_filled"], 3);
    assert_eq!(r["repair"]["holes"].as_array().unwrap().len(), 3);
    assert_eq!(r["repair"]["watertight"], true);
    let fixed = inspect(d, "fixed.stl");
    assert_eq!(fixed["watertight"], true);
    assert_eq!(fixed["boundary_loops"], 0);
    assert_eq!(fixed["inconsistent_edges"], 0);
    let (v, v0) = (f(&fixed["volume"]), f(&inspect(d, "clean.obj")["volume"]));
    assert!((v - v0).abs() / v0 < 0.01, "volume {v} vs clean {v0}");
    // trimesh, where installed, reads the STL as watertight and without duplicate faces.
    let script = "import sys, trimesh, numpy\n\
                  m = trimesh.load(sys.argv[1], process=False)\n\
                  m.merge_vertices()\n\
                  f = numpy.sort(m.faces, axis=1)\n\
                  print(m.is_watertight, m.is_winding_consistent, len(f) - len(numpy.unique(f, axis=0)))";
    match std::process::Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(d.join("fixed.stl"))
        .output()
    {
        Ok(out) if String::from_utf8_lossy(&out.stderr).contains("ModuleNotFoundError") => {
            eprintln!("skipped: the python module trimesh is not installed (pip install trimesh)")
        }
        Ok(out) => {
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "True True 0");
        }
        Err(_) => eprintln!("skipped: python3 not found"),
    }
    // --no-fill reports the holes instead of closing them.
    let open = ok_words(d, "repair holes.obj --no-fill -o open.obj --json").json();
    assert_eq!(open["repair"]["holes_filled"], 0);
    assert_eq!(open["repair"]["watertight"], false);
    assert_eq!(inspect(d, "open.obj")["boundary_loops"], 3);
    // The table lists every filled hole.
    let text = ok(d, &["repair", "holes.obj", "-o", "again.stl"]).stdout;
    assert_eq!(text.matches("hole of ").count(), 3, "{text}");
    assert!(text.contains("watertight"), "{text}");
}

#[test]
fn repair_cut_closes_the_section_with_a_cap_usable_as_origin() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        d,
        &["phantom", "cylinder", "--resolution", "10", "-o", "c.obj"],
    );
    let r = ok(
        d,
        &[
            "repair", "c.obj", "--cut", "z<=60", "-o", "cut.obj", "--json",
        ],
    )
    .json();
    assert_eq!(r["cuts"][0]["group"], "cut:1");
    assert_eq!(r["cuts"][0]["loops"], 1);
    let cut = inspect(d, "cut.obj");
    assert_eq!(cut["watertight"], true);
    let exact = std::f64::consts::PI * 20.0 * 20.0 * 60.0;
    let v = f(&cut["volume"]);
    assert!(
        (v - exact).abs() / exact < 0.01,
        "cut volume {v} vs {exact}"
    );
    let zmax = f(&cut["bbox"]["max"][2]);
    assert!(
        (zmax - 60.0).abs() < 1e-6,
        "the cap is flat at z = 60: {zmax}"
    );
    // The cap is an attachment: mesh with it as origin.
    let m = ok_words(
        d,
        "mesh cut.obj --origin cut:1 --insertion bottom --resolution 10 -o m.msh --json",
    )
    .json();
    assert!(m["faces"]["origin"].as_u64().unwrap() > 0, "{m}");
}

#[test]
fn repair_of_unrepairable_or_missing_inputs_exits_1_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let r = fascicle(d, &["repair", "nope.stl", "-o", "x.stl"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("nope.stl"), "{}", r.stderr);
    fs::write(d.join("tri.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let r = fascicle(d, &["repair", "tri.obj", "-o", "x.stl"]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(r.stderr.contains("tri.obj"), "{}", r.stderr);
    assert!(!d.join("x.stl").exists());
    ok(
        d,
        &["phantom", "cylinder", "--resolution", "8", "-o", "c.obj"],
    );
    let r = fascicle(d, &["repair", "c.obj", "--cut", "w<=3", "-o", "x.stl"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("--cut"), "{}", r.stderr);
    let r = fascicle(d, &["repair", "c.obj", "--cut", "z>=500", "-o", "x.stl"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("whole surface"), "{}", r.stderr);
}

#[test]
fn trace_reaches_the_insertion_and_its_outputs_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    solved_cylinder(d);
    let r = ok_words(
        d,
        "trace field.vtu --seeds 30 -o f.vtp --csv f.csv --geo f.geo --pos f.pos --json",
    )
    .json();
    assert_eq!(r["seeded"], 30);
    let reached = r["reached_insertion"].as_u64().unwrap();
    assert!(reached >= 29, "{reached} of 30 reached the insertion");
    let length = f(&r["length_mm"]["mean"]);
    assert!((length - 100.0).abs() < 2.0, "mean length {length}");
    assert!(f(&r["pennation_deg"]["mean"]) < 5.0);
    assert!(f(&r["pcsa_mm2"]) > 0.0);
    assert!(r["coverage_mm"]["mean"].as_f64().is_some());
    let lines = fascicle::export::read_fascicles_vtp(&d.join("f.vtp")).unwrap();
    assert_eq!(lines.lines.len(), 30);
    let points: usize = lines.lines.iter().map(|l| l.points.len()).sum();
    let csv = fs::read_to_string(d.join("f.csv")).unwrap();
    assert!(csv.starts_with("fascicle,point,x,y,z,potential,arc_length,muscle_arc_length\n"));
    assert_eq!(csv.lines().count(), points + 1);
    let geo = fs::read_to_string(d.join("f.geo")).unwrap();
    assert_eq!(geo.matches("Spline(").count(), 30);
    assert!(fs::metadata(d.join("f.pos")).unwrap().len() > 0);
    // The table names every metric.
    let text = ok(d, &["trace", "field.vtu", "--grid", "4x4", "-o", "g.vtp"]).stdout;
    for key in [
        "seeded",
        "reached insertion",
        "length",
        "pennation",
        "PCSA",
        "coverage",
    ] {
        assert!(text.contains(key), "{key} missing:\n{text}");
    }
    let g = fascicle::export::read_fascicles_vtp(&d.join("g.vtp")).unwrap();
    assert!(
        !g.lines.is_empty() && g.lines.len() <= 16,
        "{}",
        g.lines.len()
    );
}

#[test]
fn trace_is_byte_identical_for_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    solved_cylinder(d);
    for (t, out) in [("1", "a.vtp"), ("2", "b.vtp")] {
        ok(
            d,
            &[
                "trace",
                "field.vtu",
                "--seeds",
                "40",
                "--threads",
                t,
                "-o",
                out,
                "-q",
            ],
        );
    }
    assert_eq!(
        fs::read(d.join("a.vtp")).unwrap(),
        fs::read(d.join("b.vtp")).unwrap()
    );
}

#[test]
fn trace_of_bad_inputs_exits_1_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let r = fascicle(d, &["trace", "nope.vtu", "-o", "f.vtp"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("nope.vtu"), "{}", r.stderr);
    fs::write(d.join("junk.vtu"), b"\x00\x01garbage").unwrap();
    let r = fascicle(d, &["trace", "junk.vtu", "-o", "f.vtp"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("junk.vtu"), "{}", r.stderr);
    let r = fascicle(d, &["trace", "junk.vtu", "--grid", "4", "-o", "f.vtp"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("NXxNY"), "{}", r.stderr);
    let r = fascicle(
        d,
        &[
            "trace", "junk.vtu", "--seeds", "3", "--grid", "4x4", "-o", "f.vtp",
        ],
    );
    assert_eq!(r.code, 2, "conflicting flags are a usage error");
    assert!(!d.join("f.vtp").exists());
}

#[test]
fn tubes_are_closed_with_positive_volume_and_fit_inside() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    cylinder_run(d, 20);
    let r = ok(d, &["tubes", "out/fascicles.vtp", "-o", "t.stl", "--json"]).json();
    let n = r["tubes"].as_u64().unwrap();
    assert!(n >= 19, "{n} tubes");
    assert_eq!(f(&r["radius"]["max"]), 0.5);
    let t = inspect(d, "t.stl");
    // Every tube is closed and manifold. (Two seeds closer than a diameter make their tubes
    // overlap, which inspect counts as self-intersections of the file: not a defect of a tube.)
    assert_eq!(t["boundary_edges"], 0);
    assert_eq!(t["non_manifold_edges"], 0);
    assert_eq!(t["components"].as_u64().unwrap(), n);
    assert!(f(&t["volume"]) > 0.0);
    // Hexagonal tubes of radius 0.5 around ~100 mm lines: area of the hexagon times length.
    let hexagon = 1.5 * 3f64.sqrt() * 0.25;
    let expect = n as f64 * hexagon * 100.0;
    let v = f(&t["volume"]);
    assert!(
        (v - expect).abs() / expect < 0.05,
        "tube volume {v} vs {expect}"
    );

    let r = ok_words(d, "tubes out/fascicles.vtp --max-fibers 5 --tube-radius 3 --fit --surface out/surface.stl -o fit.stl --json")
    .json();
    // The five best-spread lines include the outermost; one that runs too close to the wall
    // for any tube is dropped as too shallow.
    let tubes = r["tubes"].as_u64().unwrap();
    assert!(tubes >= 4, "{r}");
    assert_eq!(tubes + r["dropped_degenerate"].as_u64().unwrap(), 5, "{r}");
    assert_eq!(r["verified_clear"], true);
    assert!(f(&r["radius"]["max"]) <= 3.0);
    let fit = inspect(d, "fit.stl");
    assert_eq!(fit["watertight"], true);
    assert_eq!(fit["components"].as_u64().unwrap(), tubes);
    // The same from a config file.
    fs::write(
        d.join("t.toml"),
        "[tubes]\nfit = true\nfit_mode = \"common\"\nmax_fibers = 3\ntube_radius = 3.0\n",
    )
    .unwrap();
    let r = ok_words(
        d,
        "tubes out/fascicles.vtp --config t.toml --surface out/surface.stl -o cfg.stl --json",
    )
    .json();
    let tubes = r["tubes"].as_u64().unwrap();
    assert!(tubes >= 2, "{r}");
    assert_eq!(tubes + r["dropped_degenerate"].as_u64().unwrap(), 3, "{r}");
    assert_eq!(r["fit"], "common");
    let radii: Vec<f64> = r["radii"].as_array().unwrap().iter().map(f).collect();
    assert!(
        radii.iter().all(|&x| x == radii[0]),
        "one common radius: {radii:?}"
    );
    let r = fascicle(
        d,
        &[
            "tubes",
            "out/fascicles.vtp",
            "--tube-radius",
            "0",
            "-o",
            "x.stl",
        ],
    );
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("--tube-radius"), "{}", r.stderr);
}

/// Pixels that differ from the white background.
fn foreground(img: &image::RgbaImage) -> usize {
    img.pixels()
        .filter(|p| p.0[0] < 245 || p.0[1] < 245 || p.0[2] < 245)
        .count()
}

#[test]
fn render_draws_a_picture_of_the_requested_size() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    cylinder_run(d, 20);
    let r = ok_words(d, "render out --size 320x200 -o front.png --json").json();
    assert_eq!(r["width"], 320);
    assert_eq!(r["height"], 200);
    let front = image::open(d.join("front.png")).unwrap().to_rgba8();
    assert_eq!(front.dimensions(), (320, 200));
    let fg = foreground(&front);
    let total = 320 * 200;
    assert!(fg > total / 20 && fg < total * 9 / 10, "{fg} of {total}");
    // The cylinder stands upright in the middle: the corners are background.
    assert_eq!(front.get_pixel(2, 2).0, [255, 255, 255, 255]);
    ok_words(d, "render --surface out/surface.stl --fascicles out/fascicles.vtp --view top --color-by pennation --size 320x200 -o top.png");
    let top = image::open(d.join("top.png")).unwrap().to_rgba8();
    assert_eq!(top.dimensions(), (320, 200));
    assert!(foreground(&top) > 0);
    assert_ne!(front.as_raw(), top.as_raw(), "different views differ");
}

#[test]
fn render_and_print_of_incomplete_folders_exit_1_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fs::create_dir(d.join("out")).unwrap();
    ok_words(d, "phantom cylinder --resolution 8 -o out/surface.stl");
    let r = fascicle(d, &["render", "out", "-o", "p.png"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("fascicles.vtp"), "{}", r.stderr);
    fs::write(d.join("out/fascicles.vtp"), b"<VTKFile type=\"PolyData\">").unwrap();
    let r = fascicle(d, &["print", "out"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("fascicles.vtp"), "{}", r.stderr);
    assert!(!d.join("out/print").exists());
    let r = fascicle(d, &["render", "out", "--size", "12", "-o", "p.png"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("--size"), "{}", r.stderr);
    let r = fascicle(d, &["render", "-o", "p.png"]);
    assert_eq!(r.code, 2, "no input is a usage error");
}

#[test]
fn print_writes_four_closed_halves_and_a_two_object_3mf() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    cylinder_run(d, 20);
    let r = ok(d, &["print", "out", "--max-fibers", "9", "--json"]).json();
    assert_eq!(r["tubes"]["tubes"], 9);
    let surface = f(&r["volumes"]["surface_volume"]);
    let mut sum = 0.0;
    for half in [
        "muscle_a.stl",
        "muscle_b.stl",
        "fibers_a.stl",
        "fibers_b.stl",
    ] {
        let h = inspect(d, &format!("out/print/{half}"));
        assert_eq!(h["watertight"], true, "{half}");
        let v = f(&h["volume"]);
        assert!(v > 0.0, "{half} volume {v}");
        sum += v;
    }
    assert!(
        (sum - surface).abs() / surface < 0.01,
        "halves {sum} vs surface {surface}"
    );
    let file = fs::File::open(d.join("out/print/muscle_fibers.3mf")).unwrap();
    let mut zip = zip::ZipArchive::new(file).unwrap();
    for part in ["[Content_Types].xml", "_rels/.rels"] {
        assert!(zip.by_name(part).is_ok(), "{part} missing");
    }
    let mut model = String::new();
    zip.by_name("3D/3dmodel.model")
        .unwrap()
        .read_to_string(&mut model)
        .unwrap();
    // PrusaSlicer's form: one object, split into two volumes on extruders 1 and 2.
    assert_eq!(model.matches("<object ").count(), 1, "one object");
    let mut config = String::new();
    zip.by_name("Metadata/Slic3r_PE_model.config")
        .unwrap()
        .read_to_string(&mut config)
        .unwrap();
    assert_eq!(config.matches("<volume ").count(), 2, "{config}");
    assert!(config.contains(r#"key="extruder" value="2""#), "{config}");
    // Cura's: a group of the two parts with their extruder numbers.
    let cura = fs::File::open(d.join("out/print/muscle_fibers_cura.3mf")).unwrap();
    let mut model = String::new();
    zip::ZipArchive::new(cura)
        .unwrap()
        .by_name("3D/3dmodel.model")
        .unwrap()
        .read_to_string(&mut model)
        .unwrap();
    assert_eq!(model.matches("<component ").count(), 2);
    assert_eq!(model.matches("cura:extruder_nr").count(), 2);
    let again = fascicle(d, &["print", "out"]);
    assert_eq!(again.code, 1, "existing outputs need --force");
    assert!(again.stderr.contains("--force"), "{}", again.stderr);
}

#[test]
fn trace_streams_the_same_file_and_summary_as_in_memory() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    solved_cylinder(d);
    // Only the VTP, without tendon and belly: traced, measured and written in batches. With
    // --csv: in memory.
    let streamed = ok_words(
        d,
        "trace field.vtu --seeds 300 --tendon off -o s.vtp --json",
    );
    let memory = ok_words(
        d,
        "trace field.vtu --seeds 300 --tendon off -o m.vtp --csv m.csv --json",
    );
    assert!(fs::read(d.join("s.vtp")).unwrap() == fs::read(d.join("m.vtp")).unwrap());
    let (mut a, mut b) = (streamed.json(), memory.json());
    for j in [&mut a, &mut b] {
        let m = j.as_object_mut().unwrap();
        m.remove("timings_s");
        m.remove("output");
    }
    assert_eq!(a, b);
    assert_eq!(a["seeded"], 300);
    let left: Vec<String> = fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".part"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn trace_tells_tendon_from_belly_as_run_does() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(d, &["phantom", "biceps-whole", "-o", "bw.obj"]);
    ok(d, &["mesh", "bw.obj", "-o", "bw.msh", "-q"]);
    ok(d, &["solve", "bw.msh", "-o", "field.vtu", "-q"]);
    let trace = |extra: &[&str]| {
        let mut args = vec!["trace", "field.vtu", "--seeds", "200", "--json", "--force"];
        args.extend_from_slice(extra);
        ok(d, &args).json()
    };
    let auto = trace(&["--csv", "f.csv", "-o", "f.vtp"]);
    let (total, muscle) = (
        f(&auto["length_mm"]["mean"]),
        f(&auto["muscle_length_mm"]["mean"]),
    );
    // The heads' tendons (26 mm) and the distal one (33 mm) are left out.
    assert!(
        muscle > total - 70.0 && muscle < total - 50.0,
        "{muscle} of {total}"
    );
    assert_eq!(auto["tendon"]["origin"]["tendon"], true);
    assert_eq!(auto["tendon"]["insertion"]["tendon"], true);
    let csv = fs::read_to_string(d.join("f.csv")).unwrap();
    assert!(csv.lines().next().unwrap().ends_with(",muscle_arc_length"));
    // The same muscle lengths as the whole run of the surface.
    ok_words(
        d,
        "run bw.obj --seeds 200 --outputs fascicles.csv -o run -q",
    );
    let report: serde_json::Value =
        serde_json::from_slice(&fs::read(d.join("run/report.json")).unwrap()).unwrap();
    let in_run = f(&report["fascicles"]["muscle_length_mm"]["mean"]);
    assert!(
        (in_run / muscle - 1.0).abs() < 0.005,
        "{in_run} vs {muscle}"
    );
    // Off: no tendon and no muscle length; a given tendon: its regions.
    let off = trace(&["--tendon", "off", "-o", "off.vtp"]);
    assert!(off["tendon"].is_null() && off["muscle_length_mm"].is_null());
    let given = trace(&["--tendon", "plane:z>=242.5,plane:z<=-12", "-o", "g.vtp"]);
    let muscle = f(&given["muscle_length_mm"]["mean"]);
    assert!((muscle - 254.5).abs() < 3.0, "{muscle}");
    let r = fascicle(
        d,
        &[
            "trace",
            "field.vtu",
            "--tendon",
            "plane:z>=-1000",
            "-o",
            "x.vtp",
        ],
    );
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("--tendon") && r.stderr.contains("whole muscle"),
        "{}",
        r.stderr
    );
    assert!(!d.join("x.vtp").exists());
}
