//! FE model export benchmark: a complete CalculiX and FEBio model (`export --model`) of
//! the field of a ~300k-tet box, with linear and with quadratic tets. Wall-clock seconds of
//! building the model (fibres, node sets, line of action, middle nodes) and of writing it to
//! a file.
//!
//! Run: `cargo bench -p fascicle --bench export` (release). Prints a markdown table.

use std::io::BufWriter;
use std::time::Instant;

use fascicle::export::calculix::write_calculix;
use fascicle::export::fe_model::{Elements, FeModel, ModelOptions};
use fascicle::export::febio_model::{write_febio_model, FebioMaterial};
use fascicle::trace::analytic::linear_box;
use glam::DVec3;

fn main() {
    let field = linear_box(DVec3::new(40.0, 30.0, 120.0), [36, 27, 52]);
    let dir = tempfile::tempdir().expect("temporary folder");
    println!("| format | elements | tets | nodes | model s | write s | total s | MB |");
    println!("|---|---|---|---|---|---|---|---|");
    for elements in [Elements::Tet4, Elements::Tet10] {
        let options = ModelOptions {
            elements,
            ..ModelOptions::default()
        };
        let t = Instant::now();
        let model = FeModel::new(&field, elements).expect("model");
        let built = t.elapsed().as_secs_f64();
        for format in ["calculix", "febio"] {
            let path = dir.path().join(format!("{elements}.{format}"));
            let t = Instant::now();
            let mut w = BufWriter::new(std::fs::File::create(&path).expect("file"));
            if format == "calculix" {
                write_calculix(&mut w, &model, Some(&options)).expect("write");
            } else {
                write_febio_model(&mut w, &model, &options, FebioMaterial::Linear).expect("write");
            }
            drop(w);
            let written = t.elapsed().as_secs_f64();
            let mb = std::fs::metadata(&path).expect("size").len() as f64 / 1e6;
            println!(
                "| {format} | {elements} | {} | {} | {built:.3} | {written:.3} | {:.3} | {mb:.1} |",
                field.mesh.tets.len(),
                model.node_count(),
                built + written
            );
        }
    }
}
