//! Surfaces: file formats of the triangle mesh type, welding, inspection, phantoms, repair and
//! attachment regions.

pub mod adjacency;
pub mod attach;
pub mod attach_band;
pub mod auto_attach;
pub mod auto_summary;
pub mod cut;
pub mod geodesic;
pub mod inspect;
pub mod io;
pub mod label;
pub mod phantom;
pub mod prepare;
pub mod principal_axes;
pub mod repair;
pub mod sheet;
pub mod smooth;
pub mod topology;
pub mod tract_attach;
pub mod weld;

/// The surface type lives in the ground layer ([`crate::geom::tri_mesh`]); it is re-exported here
/// so that `surface::TriMesh` stays the way stages and outside code name it.
pub use crate::geom::tri_mesh::{TriMesh, UNNAMED_GROUP};
pub use attach::{label_surface, label_surface_with, AttachOptions, AttachReport, AttachmentSpec};
pub use auto_attach::{auto_attachments, AutoChoice, AutoOptions};
pub use auto_summary::inspect_with_auto;
pub use cut::{cut_and_cap, split_in_halves, CutReport, HalfSpace};
pub use inspect::{inspect, InspectReport};
pub use io::{detect_format, read_surface, read_surface_bytes, write_surface, SurfaceFormat};
pub use label::{Label, LabelledSurface};
pub use prepare::{prepare_surface, PrepareReport};
pub use repair::{repair, RepairOptions, RepairReport};
pub use smooth::{taubin_smooth, SmoothOptions, SmoothReport};
pub use weld::{default_weld_tolerance, weld, weld_with, WeldOptions, WeldReport};
