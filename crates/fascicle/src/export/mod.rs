//! Outputs for other tools: Gmsh geo/pos and field views, ParaView vtp, csv, FE fiber files,
//! tubes, printing sets and glTF.

pub mod abaqus;
pub mod calculix;
pub mod fascicles_csv;
pub mod fascicles_vtp;
pub mod fe_model;
pub mod febio;
pub mod febio_model;
pub mod fiber_csv;
pub mod fiber_frame;
pub mod gltf;
pub mod msh_views;
pub mod overlap;
pub mod pos;
pub mod potential_pos;
pub mod print;
pub mod streamlines_geo;
pub mod streamlines_pos;
pub mod threemf;
pub mod tubes;

pub use fascicles_csv::{write_fascicles_csv, write_fascicles_csv_file};
pub use fascicles_vtp::{
    fascicles_dataset, read_fascicles_vtp, write_fascicles_vtp, write_fascicles_vtp_with,
    Precision, VtpOptions, VtpStream,
};
pub use streamlines_geo::{
    write_streamlines_geo, write_streamlines_geo_file, GeoCurve, GeoOptions,
};
pub use streamlines_pos::{write_streamlines_pos, write_streamlines_pos_file};
pub use tubes::{tubes, FitMode, TubeGroups, TubeOptions, TubeReport};
