//! What `fascicle view` shows and saves, without the web server: a run folder or a surface as
//! one [`Scene`] (the prepared surface with its attachment regions, a spread subset of the
//! fascicles with their measures, the run's numbers), and the regions painted on that surface
//! written back as a surface whose face groups `fascicle run` reads ([`paint`]).
//!
//! Regions are one code per surface face: [`FREE`], origin `1..=`[`MAX_ORIGINS`] (one head
//! each) and [`INSERTION`]. A saved painting is the prepared surface itself with the groups
//! `origin-1`, ..., `insertion`: a run on it selects exactly the painted faces with `group:`
//! specs, whatever repair would renumber in the original file.

pub mod paint;
pub mod scene;

pub use paint::{painted_surface, region_areas, PaintedRegions};
pub use scene::{lines_scene, open_run, open_surface, Scene, SceneLines, SceneSurface};

/// The region code of a free face.
pub const FREE: u8 = 0;
/// The number of origin regions (heads) a painting can hold: codes `1..=MAX_ORIGINS`.
pub const MAX_ORIGINS: u8 = 4;
/// The region code of the insertion.
pub const INSERTION: u8 = MAX_ORIGINS + 1;

/// The face-group name of region `code` in a saved painting (`None` for free faces and codes
/// beyond [`INSERTION`]).
pub fn region_group(code: u8) -> Option<String> {
    match code {
        1..=MAX_ORIGINS => Some(format!("origin-{code}")),
        INSERTION => Some("insertion".to_string()),
        _ => None,
    }
}

#[cfg(test)]
mod tests;
