//! Replays the fuzzers' corpora (fuzz/corpus/TARGET, and any crash kept in
//! fuzz/artifacts/TARGET) through the same code the fuzz targets call: CI runs the corpus,
//! not the fuzzer. A reader may refuse an input, never panic, and what it accepts is valid.

use std::fs;
use std::path::{Path, PathBuf};

const NAMES: [&str; 6] = ["a.stl", "a.obj", "a.ply", "a.vtk", "a.vtp", "a.bin"];

fn inputs(target: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz");
    let mut files = Vec::new();
    for dir in [
        root.join("corpus").join(target),
        root.join("artifacts").join(target),
    ] {
        if let Ok(entries) = fs::read_dir(&dir) {
            files.extend(entries.flatten().map(|e| e.path()).filter(|p| p.is_file()));
        }
    }
    files.sort();
    files
}

/// 1 for a mesh `file` gave that is valid; a panic naming the file otherwise.
fn valid<E: std::fmt::Debug>(check: Result<(), E>, file: &Path) -> usize {
    if let Err(e) = check {
        panic!("{} gave an invalid mesh: {e:?}", file.display());
    }
    1
}

#[test]
fn surface_corpus_replays_without_panics() {
    let files = inputs("surface");
    assert!(files.len() > 100, "the surface corpus is missing");
    let mut accepted = 0;
    for f in &files {
        let data = fs::read(f).unwrap();
        let Some((&first, rest)) = data.split_first() else {
            continue;
        };
        let name = NAMES[first as usize % NAMES.len()];
        if let Ok(mesh) = fascicle::surface::read_surface_bytes(rest, Path::new(name)) {
            accepted += valid(mesh.validate(), f);
        }
    }
    assert!(
        accepted > 0,
        "no corpus file parses: the corpus lost its seeds"
    );
}

#[test]
fn vtk_xml_corpus_replays_without_panics() {
    let files = inputs("vtk_xml");
    assert!(!files.is_empty(), "the vtk_xml corpus is missing");
    for f in &files {
        let data = fs::read(f).unwrap();
        if let Ok(d) = fascicle::io::vtk_xml::read_dataset(&data) {
            for i in 0..d.cells.len() {
                let _ = d.cells.cell(i);
            }
            let _ = fascicle::surface::io::vtp::surface_from_polydata(&d);
            if let Ok(fascicles) = fascicle::export::fascicles_vtp::fascicles_from_dataset(&d) {
                for l in &fascicles.lines {
                    assert_eq!(l.points.len(), l.potential.len(), "{}", f.display());
                    assert_eq!(l.points.len(), l.arc_length.len(), "{}", f.display());
                }
            }
            if let Ok(field) = fascicle::field::vtu::field_from_dataset(&d) {
                assert!(field.mesh.validate().is_ok(), "{}", f.display());
                assert_eq!(field.potential.len(), field.mesh.nodes.len());
            }
        }
    }
}

#[test]
fn msh_corpus_replays_without_panics() {
    let files = inputs("msh");
    assert!(!files.is_empty(), "the msh corpus is missing");
    let mut accepted = 0;
    for f in &files {
        let data = fs::read(f).unwrap();
        if let Ok((mesh, _)) = fascicle::volume::msh::read_msh(&data) {
            accepted += valid(mesh.validate(), f);
        }
    }
    assert!(
        accepted > 0,
        "no msh corpus file parses: the seeds are lost"
    );
}
