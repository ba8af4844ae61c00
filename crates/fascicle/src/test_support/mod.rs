//! The fixtures every test module shares, in one place: small surfaces built in memory and the
//! defects of real files made from them ([`surfaces`]), the closedness check of the stages that
//! build surfaces ([`checks`]), test fascicles ([`fascicles`]) and test files of the VTK formats
//! ([`vtk`]). Everything is re-exported here: `use crate::test_support::{unit_cube, soup}`.
//! The phantoms (`surface::phantom`) are the realistic test data; these are the small ones.

pub(crate) mod checks;
pub(crate) mod fascicles;
pub(crate) mod surfaces;
pub(crate) mod vtk;

pub(crate) use checks::*;
pub(crate) use fascicles::*;
pub(crate) use surfaces::*;
pub(crate) use vtk::*;
