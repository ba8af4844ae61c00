//! `fascicle formats` and the registry behind it: the README's table, `--json`, and an unknown
//! output extension refused with the registry's list.

mod common;

use common::{fascicle, ok};

#[test]
fn the_readme_holds_the_registrys_table() {
    let dir = tempfile::tempdir().unwrap();
    let table = ok(dir.path(), &["formats", "--markdown"]).stdout;
    assert_eq!(table, fascicle::formats::markdown_table());
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let begin = readme
        .find("<!-- formats:begin")
        .expect("the README marks its table");
    let start = begin + readme[begin..].find('\n').unwrap() + 1;
    let end = readme.find("<!-- formats:end -->").unwrap();
    assert_eq!(
        &readme[start..end],
        table,
        "README.md's format table differs from `fascicle formats --markdown`: paste it again"
    );
}

#[test]
fn formats_lists_every_entry_as_text_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let text = ok(dir.path(), &["formats"]).stdout;
    assert_eq!(text.lines().count(), fascicle::formats::FORMATS.len() + 1);
    assert!(text
        .lines()
        .any(|l| l.starts_with("surface") && l.contains(".ply")));
    let json = ok(dir.path(), &["formats", "--json"]).json();
    let entries = json.as_array().unwrap();
    assert_eq!(entries.len(), fascicle::formats::FORMATS.len());
    let nifti = entries.iter().find(|e| e["name"] == "NIfTI-1").unwrap();
    assert_eq!(nifti["kind"], "volume");
    assert_eq!(nifti["extensions"][1], "nii.gz");
    assert_eq!(nifti["module"], "dti::nifti");
}

#[test]
fn an_unknown_extension_is_refused_with_the_registrys_list_and_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(
        d,
        &["phantom", "cylinder", "--resolution", "8", "-o", "c.stl"],
    );
    let r = fascicle(d, &["mesh", "c.stl", "-o", "m.mesh"]);
    assert_eq!(r.code, 1, "{}", r.stderr);
    assert!(r.stderr.contains("one of .msh, .vtu"), "{}", r.stderr);
    assert!(!d.join("m.mesh").exists());
    let r = fascicle(d, &["repair", "c.stl", "-o", "c.vtk"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("one of .stl, .obj, .ply"), "{}", r.stderr);
    std::fs::write(d.join("noise.xyz"), b"not a mesh at all\n").unwrap();
    let r = fascicle(d, &["inspect", "noise.xyz"]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr
            .contains("one of .stl, .obj, .ply, .vtk, .vtp, .msh"),
        "{}",
        r.stderr
    );
    // The help names the same list.
    let help = ok(d, &["inspect", "--help"]).stdout;
    assert!(
        help.contains(".stl, .obj, .ply, .vtk, .vtp, .msh"),
        "{help}"
    );
}
