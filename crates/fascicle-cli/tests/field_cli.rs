//! `fascicle export` on a solved field: FE fiber files numbered like the mesh.

mod common;

use std::fs;

use common::{fascicle, ok};
use fascicle::field::solve::{solve, SolveOptions};
use fascicle::field::vtu::write_field_vtu;
use fascicle::geom::DVec3;
use fascicle::volume::structured::box_mesh;
use fascicle::{Label, Silent};

/// A solved 2 x 2 x 4 box: origin on top, insertion at the bottom, fibers along -z.
fn write_box_field(path: &std::path::Path) -> (usize, usize) {
    let mesh = box_mesh(DVec3::ZERO, DVec3::new(2.0, 2.0, 4.0), [2, 2, 4], |c| {
        if c.z > 4.0 - 1e-9 {
            Label::Origin
        } else if c.z < 1e-9 {
            Label::Insertion
        } else {
            Label::Free
        }
    });
    let (field, _) = solve(mesh, &SolveOptions::default(), &Silent).unwrap();
    write_field_vtu(path, &field).unwrap();
    (field.mesh.nodes.len(), field.mesh.tets.len())
}

#[test]
fn export_writes_every_format_with_one_fiber_per_element() {
    let dir = tempfile::tempdir().unwrap();
    let (nodes, tets) = write_box_field(&dir.path().join("field.vtu"));
    let csv = ok(
        dir.path(),
        &["export", "field.vtu", "--to", "csv", "--json"],
    )
    .json();
    assert_eq!(csv["elements"], tets);
    assert_eq!(csv["nodes"], nodes);
    let text = fs::read_to_string(dir.path().join("field.fibers.csv")).unwrap();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), tets);
    for row in rows {
        let v: Vec<f64> = row.split(',').map(|x| x.parse().unwrap()).collect();
        // element, centroid (3), fiber (3), potential: the fiber runs from origin (top) down.
        assert!((v[6] + 1.0).abs() < 1e-9, "fiber z {row}");
    }
    ok(
        dir.path(),
        &["export", "field.vtu", "--to", "febio", "-o", "m.feb"],
    );
    let feb = fs::read_to_string(dir.path().join("m.feb")).unwrap();
    assert_eq!(feb.matches("<elem id=").count(), tets);
    assert_eq!(feb.matches("<node id=").count(), nodes);
    assert_eq!(feb.matches("<a>").count(), tets);
    ok(dir.path(), &["export", "field.vtu", "--to", "abaqus"]);
    let inp = fs::read_to_string(dir.path().join("field.inp")).unwrap();
    assert!(
        inp.contains("*ELEMENT, TYPE=C3D4")
            || inp.contains("*ELEMENT,TYPE=C3D4")
            || inp.to_uppercase().contains("TYPE=C3D4")
    );
    let again = fascicle(dir.path(), &["export", "field.vtu", "--to", "abaqus"]);
    assert_eq!(again.code, 1, "existing output needs --force");
}

#[test]
fn export_of_a_missing_or_bad_field_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let r = fascicle(dir.path(), &["export", "nope.vtu", "--to", "csv"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("nope.vtu"), "{}", r.stderr);
    fs::write(
        dir.path().join("junk.vtu"),
        b"<VTKFile type=\"PolyData\"></VTKFile>",
    )
    .unwrap();
    let r = fascicle(dir.path(), &["export", "junk.vtu", "--to", "febio"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("junk.vtu"), "{}", r.stderr);
}

#[test]
fn export_to_calculix_writes_a_model_with_its_materials_sets_and_step() {
    let dir = tempfile::tempdir().unwrap();
    let (nodes, tets) = write_box_field(&dir.path().join("field.vtu"));
    fs::write(
        dir.path().join("materials.toml"),
        "[muscle]\ne_fibre = 2.5\n[tendon]\ne_fibre = 900\n",
    )
    .unwrap();
    let summary = ok(
        dir.path(),
        &[
            "export",
            "field.vtu",
            "--to",
            "calculix",
            "--model",
            "--elements",
            "tet10",
            "--strain",
            "-0.02",
            "--material",
            "materials.toml",
            "--muscle-material",
            "e_across=0.5",
            "--json",
        ],
    )
    .json();
    assert_eq!(summary["elements"], tets);
    let inp = fs::read_to_string(dir.path().join("field.inp")).unwrap();
    assert!(inp.contains("*ELEMENT, TYPE=C3D10, ELSET=MUSCLE"));
    // The file's moduli, then the list's: E1 2.5 and E2 = E3 0.5.
    assert!(
        inp.contains("\n2.5e0, 5e-1, 5e-1, 4.5e-1, 4.5e-1, 4.5e-1, "),
        "{inp}"
    );
    // A 4 mm box compressed by 2%: the insertion moves -0.08 mm along the line.
    assert!(inp.contains("INSERTION, 1, 1, -8e-2"));
    assert!(inp.contains("*NSET, NSET=ORIGIN") && inp.contains("*NSET, NSET=SURFACE"));
    let node_lines = inp
        .split("*NODE, NSET=NALL\n")
        .nth(1)
        .unwrap()
        .lines()
        .take_while(|l| !l.starts_with('*'))
        .count();
    assert!(node_lines > nodes, "tet10 adds the edges' middle nodes");

    let summary = ok(
        dir.path(),
        &[
            "export",
            "field.vtu",
            "--to",
            "febio",
            "--model",
            "--febio-material",
            "muscle",
            "-o",
            "model.feb",
            "--json",
        ],
    )
    .json();
    // The box's origin is its whole top: the line of action is -z, 4 mm long.
    assert_eq!(summary["model"]["line_of_action_mm"], 4.0);
    assert_eq!(summary["model"]["hold"], "line");
    let feb = fs::read_to_string(dir.path().join("model.feb")).unwrap();
    assert!(feb.contains("<febio_spec version=\"4.0\">"));
    assert!(feb.contains("type=\"muscle material\""));
    assert_eq!(feb.matches("<e lid=").count(), tets);
    assert!(
        feb.contains("<value lc=\"1\">-0.04</value>"),
        "the pull, 1% of 4 mm"
    );

    for (args, names) in [
        (vec!["--to", "csv", "--model"], "--model"),
        (
            vec!["--to", "febio", "--febio-material", "muscle"],
            "--febio-material",
        ),
        (vec!["--to", "febio", "--elements", "tet10"], "--model"),
        (vec!["--to", "calculix", "--strain", "0"], "--strain"),
        (
            vec!["--to", "calculix", "--muscle-material", "young=3"],
            "--muscle-material",
        ),
        (
            vec!["--to", "calculix", "--tendon-material", "nu_across=1.5"],
            "--tendon-material",
        ),
        (
            vec!["--to", "calculix", "--material", "nope.toml"],
            "nope.toml",
        ),
    ] {
        let mut all = vec!["export", "field.vtu", "-o", "bad.inp"];
        all.extend(args.iter());
        let r = fascicle(dir.path(), &all);
        assert_eq!(r.code, 1, "{args:?}");
        assert!(r.stderr.contains(names), "{args:?}: {}", r.stderr);
        assert!(!dir.path().join("bad.inp").exists());
    }
}
