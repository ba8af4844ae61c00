//! Headless pictures of a surface and its fascicles.

pub mod colormap;
