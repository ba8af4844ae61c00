//! Outputs for other tools: Gmsh geo/pos, ParaView vtp, csv, FE fiber files, tubes, printing
//! sets and glTF.

pub mod abaqus;
pub mod febio;
pub mod fiber_csv;
pub mod fiber_frame;
pub mod gltf;
pub mod overlap;
pub mod pos;
pub mod print;
pub mod threemf;
pub mod tubes;

pub use tubes::{tubes, FitMode, TubeGroups, TubeOptions, TubeReport};

#[cfg(test)]
pub(crate) mod test_meshes;
