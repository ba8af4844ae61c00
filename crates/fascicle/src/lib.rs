//! fascicle: the fascicle (fiber) arrangement of a skeletal muscle from its surface mesh.
//!
//! The muscle is filled with tetrahedra, Laplace's equation is solved between the two tendon
//! attachments (potential 1 on the origin, 0 on the insertion, zero flux elsewhere), and the
//! streamlines of the gradient are traced: those are the fascicles (Choi & Blemker 2013).
//!
//! Data flows one way, one stage per module:
//! `surface` (read, prepare) → `volume` (mesh) → `field` (solve) → `trace` → `export`/`render`.
//! Every stage is a plain function from one typed value to the next.

pub mod compare;
pub mod dti;
pub mod error;
pub mod export;
pub mod field;
pub mod formats;
pub mod geom;
pub mod io;
pub mod options;
pub mod pipeline;
pub mod progress;
pub mod random;
pub mod render;
pub mod settings;
pub mod surface;
#[cfg(test)]
pub(crate) mod test_support;
pub mod tracts;
/// The former name of [`test_support`], which the mesher's tests (`volume/mesher.rs`,
/// `volume/stuffing.rs`) still use while that work is on another branch.
#[cfg(test)]
pub(crate) use test_support as test_shapes;
pub mod trace;
pub mod union_find;
pub mod view;
pub mod volume;

pub use error::{Error, Location, Result};
pub use field::Field;
pub use progress::{Progress, Silent};
pub use surface::{Label, LabelledSurface, TriMesh};
pub use trace::{Fascicle, Fascicles, Termination};
pub use volume::TetMesh;

/// The library version, as written into reports and file headers.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
