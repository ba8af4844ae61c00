//! File plumbing shared by every stage: atomic writes, staged output folders, fast text output,
//! the VTK XML formats and the parsing of Gmsh MSH files.

pub mod atomic;
pub(crate) mod msh;
pub mod outdir;
pub mod text;
pub mod vtk_xml;

pub use atomic::{read_file, write_atomic, write_bytes_atomic};
pub use outdir::StagedDir;
