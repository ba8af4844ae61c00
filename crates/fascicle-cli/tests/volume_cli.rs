//! `fascicle mesh` and `fascicle solve` from the command line.

mod common;

use common::{fascicle, ok, ok_words};

#[test]
fn mesh_then_solve_the_cylinder_gives_a_linear_potential() {
    let dir = tempfile::tempdir().unwrap();
    ok(
        dir.path(),
        &["phantom", "cylinder", "--resolution", "8", "-o", "c.obj"],
    );
    let m = ok(
        dir.path(),
        &[
            "mesh",
            "c.obj",
            "--resolution",
            "24",
            "-o",
            "m.msh",
            "--json",
        ],
    )
    .json();
    // The summary is the mesh report: every number of it, as the library names them.
    let keys = "nodes tets min_dihedral_deg max_dihedral_deg volume surface_volume \
                max_boundary_distance";
    for key in keys.split_whitespace() {
        assert!(m[key].is_number(), "mesh --json lacks {key}: {m}");
    }
    assert!(m["min_dihedral_deg"].as_f64().unwrap() > 10.0);
    assert!(m["max_dihedral_deg"].as_f64().unwrap() < 165.0);
    let (v, s) = (
        m["volume"].as_f64().unwrap(),
        m["surface_volume"].as_f64().unwrap(),
    );
    assert!((v - s).abs() / s < 0.01, "mesh volume {v} vs surface {s}");
    let r = ok(
        dir.path(),
        &[
            "solve", "m.msh", "-o", "f.vtu", "--pos", "p.pos", "--msh", "f.msh", "--json",
        ],
    )
    .json();
    assert_eq!(r["solver"], "amg");
    assert!(r["residual"].as_f64().unwrap() < 1e-9);
    let field = fascicle::field::vtu::read_field_vtu(&dir.path().join("f.vtu")).unwrap();
    // Origin is the top cap z = 100 (u = 1), insertion the bottom (u = 0): u = z / 100. The
    // stuffed mesh does not follow the caps' rims exactly, so rim nodes carry a small error.
    let errors: Vec<f64> = field
        .mesh
        .nodes
        .iter()
        .zip(&field.potential)
        .map(|(p, u)| (u - p.z / 100.0).abs())
        .collect();
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    let worst = errors.iter().copied().fold(0.0, f64::max);
    assert!(
        rms < 0.003 && worst < 0.05,
        "potential vs z/100: rms {rms}, max {worst}"
    );
    let msh = std::fs::read_to_string(dir.path().join("f.msh")).unwrap();
    assert!(msh.contains("$NodeData") && msh.contains("\"potential\""));
    let pos = std::fs::read_to_string(dir.path().join("p.pos")).unwrap();
    assert!(pos.starts_with("View \"potential\""));
}

#[test]
fn a_missing_attachment_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    ok(
        dir.path(),
        &["phantom", "spindle", "--resolution", "8", "-o", "s.obj"],
    );
    let r = fascicle(
        dir.path(),
        &["mesh", "s.obj", "--origin", "group:tendon", "-o", "m.msh"],
    );
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("group:tendon") && r.stderr.contains("origin"),
        "{}",
        r.stderr
    );
    assert!(!dir.path().join("m.msh").exists());
    let r = fascicle(
        dir.path(),
        &["mesh", "s.obj", "--origin", "sideways", "-o", "m.msh"],
    );
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("sideways"), "{}", r.stderr);
}

#[test]
fn gmsh_style_groups_can_be_chosen_as_attachments() {
    let dir = tempfile::tempdir().unwrap();
    ok(
        dir.path(),
        &["phantom", "cylinder", "--resolution", "8", "-o", "c.obj"],
    );
    ok(
        dir.path(),
        &["mesh", "c.obj", "--resolution", "8", "-o", "m.msh"],
    );
    // Rename the physical groups as the paper's Gmsh script named them.
    let text = std::fs::read_to_string(dir.path().join("m.msh")).unwrap();
    let renamed = text
        .replace("\"Origin\"", "\"Electrode\"")
        .replace("\"Insertion\"", "\"Ground\"");
    std::fs::write(dir.path().join("g.msh"), renamed).unwrap();
    let r = ok(
        dir.path(),
        &[
            "solve",
            "g.msh",
            "--origin",
            "group:Electrode",
            "--insertion",
            "group:Ground",
            "-o",
            "f.vtu",
            "--json",
        ],
    )
    .json();
    assert!(r["residual"].as_f64().unwrap() < 1e-9);
    let r = fascicle(
        dir.path(),
        &["solve", "g.msh", "--origin", "group:Nope", "-o", "x.vtu"],
    );
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("Nope") && r.stderr.contains("Electrode"),
        "{}",
        r.stderr
    );
}

/// A noisy scan's ridge: on the L-bend with 1 mm of noise (as an STL, attachments by `auto`,
/// finest cells 0.38 mm: 1.27M tets),
/// the stuffing projects three boundary nodes onto one straight edge of the input, in a line,
/// and the two tets holding the three are flat (0.0 and 180.0 degrees, which no node's move
/// can mend: the smoothing left them, and the mesh stage warned of 2 tets outside 10-170).
/// Removing the interior edge that spans the line takes them away.
#[test]
fn flat_tets_on_a_noisy_ridge_are_swapped_out() {
    let dir = tempfile::tempdir().unwrap();
    ok_words(dir.path(), "phantom lbend --noise 1 --seed 3 -o bend.stl");
    let r = ok_words(
        dir.path(),
        "mesh bend.stl -o m.msh --min-cell-size 0.6 --json -q",
    );
    let report = r.json();
    let swaps = &report["conform"]["swaps"];
    assert!(swaps["poor_before"].as_u64().unwrap() >= 1, "{swaps}");
    assert!(swaps["edges_removed"].as_u64().unwrap() >= 1, "{swaps}");
    assert_eq!(swaps["poor_after"], 0, "{swaps}");
    let (lo, hi) = (
        report["min_dihedral_deg"].as_f64().unwrap(),
        report["max_dihedral_deg"].as_f64().unwrap(),
    );
    assert!(lo >= 10.0 && hi <= 170.0, "dihedrals {lo}-{hi}");
    let warnings = report["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .all(|w| !w.as_str().unwrap().contains("dihedral")),
        "{warnings:?}"
    );
    // The boundary is the stuffing's: the volume within the noise's reach of the surface's.
    let (v, s) = (
        report["volume"].as_f64().unwrap(),
        report["surface_volume"].as_f64().unwrap(),
    );
    assert!((v - s).abs() < 0.01 * s, "{v} vs {s}");
}
