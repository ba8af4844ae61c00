//! The VTK XML reader (field.vtu, fascicles.vtp read back by later stages).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(d) = fascicle::io::vtk_xml::read_dataset(data) {
        for i in 0..d.cells.len() {
            let _ = d.cells.cell(i);
        }
        for i in 0..d.polys.len() {
            let _ = d.polys.cell(i);
        }
        let _ = fascicle::surface::io::vtp::surface_from_polydata(&d);
        // The readers of our own outputs on top of it: fascicles.vtp and field.vtu.
        if let Ok(f) = fascicle::export::fascicles_vtp::fascicles_from_dataset(&d) {
            for l in &f.lines {
                assert_eq!(l.points.len(), l.potential.len());
                assert_eq!(l.points.len(), l.arc_length.len());
            }
        }
        if let Ok(field) = fascicle::field::vtu::field_from_dataset(&d) {
            assert!(field.mesh.validate().is_ok(), "field.vtu reader returned an invalid mesh");
            assert_eq!(field.potential.len(), field.mesh.nodes.len());
        }
    }
});
