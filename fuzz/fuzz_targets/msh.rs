//! The Gmsh MSH reader (2.2 and 4.1, ASCII and binary).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok((mesh, _)) = fascicle::volume::msh::read_msh(data) {
        assert!(mesh.validate().is_ok(), "the MSH reader returned an invalid mesh");
    }
});
