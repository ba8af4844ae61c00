//! Phantom muscles: synthetic, closed, outward-oriented surfaces in millimetres with flat, known
//! attachment caps — the project's test data and the README's demo input.
//!
//! Every phantom is a [`TriMesh`] with three face groups: [`ORIGIN_GROUP`] and
//! [`INSERTION_GROUP`] (the flat attachment caps, potential 1 and 0) and [`SURFACE_GROUP`] (the
//! free muscle surface). Each cap lies exactly in an axis-aligned plane (its vertices have that
//! coordinate bit for bit) listed in [`PhantomInfo::attachments`], and every such plane is an
//! extreme of the bounding box along its axis, with no other triangle in it. So the caps are
//! also recoverable by geometry from a format without groups (STL): the flat faces at the
//! extremes of the long axis with normals along it (`cylinder`, `spindle`, `biceps`, `fan`), at
//! the ends of the two legs (`lbend`: z minimum and x maximum), or at the front and the sides
//! (`bipennate`: y maximum, x minimum and maximum).
//!
//! Two techniques build the shapes:
//! - tubes swept along a centreline with elliptical sections ([`tube`]): `cylinder`, `spindle`,
//!   `lbend`, `fan`;
//! - implicit solids clipped by a box whose faces are the caps, polygonised by marching
//!   tetrahedra on a Kuhn grid and projected onto the implicit surface
//!   ([`marching_tetrahedra`]): `biceps` (two heads merging), `bipennate`, and without caps
//!   (their attachments face groups) `biceps-whole` and `curved-fan`.
//!
//! Caps are filled by a constrained Delaunay triangulation ([`cap`]). The defects of real scans
//! are then added on request ([`defects`]): holes, noise, an unwelded soup. All randomness comes
//! from [`crate::random::SplitMix64`] seeded by [`PhantomOptions::seed`].

pub mod biceps;
pub mod biceps_whole;
pub mod bipennate;
pub mod cap;
pub mod curved_fan;
pub mod cylinder;
pub mod defects;
pub mod fan;
pub mod fe_export;
pub mod implicit;
pub mod lbend;
pub mod marching_tetrahedra;

pub mod sheet_pennate;
pub mod spindle;
pub mod tube;

use std::fmt;
use std::str::FromStr;

use glam::DVec3;

use super::{Label, TriMesh};
use crate::error::{Error, Result};
use crate::options::OptionName;

/// Face group of the origin caps (potential 1).
pub const ORIGIN_GROUP: &str = "origin";
/// Face group of the insertion caps (potential 0).
pub const INSERTION_GROUP: &str = "insertion";
/// Face group of the free muscle surface.
pub const SURFACE_GROUP: &str = "surface";

/// The name of the [`sheet_pennate`] phantom, a pair of surfaces outside [`PhantomKind`].
pub const SHEET_PENNATE: &str = "sheet-pennate";

/// The default [`PhantomOptions::resolution`]: about 12k triangles for `biceps`.
pub const DEFAULT_RESOLUTION: usize = 16;
/// The smallest accepted resolution.
pub const MIN_RESOLUTION: usize = 4;
/// The largest accepted resolution: about 3.2 million triangles for `biceps`, whose build
/// then peaks near 1.4 GB.
pub const MAX_RESOLUTION: usize = 256;

/// The phantom shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum PhantomKind {
    /// Circular cylinder, radius 20, z from 0 to 100; origin the top cap, insertion the bottom.
    Cylinder,
    /// Fusiform (spindle-shaped) muscle: a belly of radius 20 narrowing to caps of radius 6.
    Spindle,
    /// A tube of radius 10 going up, bending by 90 degrees, going sideways.
    Lbend,
    /// Two heads with separate proximal caps merging into one belly and one distal cap.
    Biceps,
    /// The biceps uncut: flat tendons on the heads, a round one distally, no caps.
    BicepsWhole,
    /// A leaf-shaped muscle with a central origin strip and two lateral insertions.
    Bipennate,
    /// A convergent (fan) muscle: a wide flat origin, a narrow insertion.
    Fan,
    /// A fan curved over a sphere like a deltoid, its narrow end a tendon, no caps.
    CurvedFan,
}

impl PhantomKind {
    /// Every phantom, in CLI order.
    pub const ALL: [PhantomKind; 8] = [
        PhantomKind::Cylinder,
        PhantomKind::Spindle,
        PhantomKind::Lbend,
        PhantomKind::Biceps,
        PhantomKind::BicepsWhole,
        PhantomKind::Bipennate,
        PhantomKind::Fan,
        PhantomKind::CurvedFan,
    ];

    /// The CLI name.
    pub fn name(self) -> &'static str {
        match self {
            PhantomKind::Cylinder => "cylinder",
            PhantomKind::Spindle => "spindle",
            PhantomKind::Lbend => "lbend",
            PhantomKind::Biceps => "biceps",
            PhantomKind::BicepsWhole => "biceps-whole",
            PhantomKind::Bipennate => "bipennate",
            PhantomKind::Fan => "fan",
            PhantomKind::CurvedFan => "curved-fan",
        }
    }

    /// What the phantom is and where its attachments are.
    pub fn info(self) -> PhantomInfo {
        match self {
            PhantomKind::Cylinder => cylinder::info(),
            PhantomKind::Spindle => spindle::info(),
            PhantomKind::Lbend => lbend::info(),
            PhantomKind::Biceps => biceps::info(),
            PhantomKind::BicepsWhole => biceps_whole::info(),
            PhantomKind::Bipennate => bipennate::info(),
            PhantomKind::Fan => fan::info(),
            PhantomKind::CurvedFan => curved_fan::info(),
        }
    }
}

impl fmt::Display for PhantomKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for PhantomKind {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        if s.trim().eq_ignore_ascii_case(SHEET_PENNATE) {
            return Err(Error::input(format!(
                "the {SHEET_PENNATE} phantom is two surfaces, a muscle and its aponeurosis \
                 sheet: `fascicle phantom {SHEET_PENNATE} -o FILE` writes both and prints the \
                 command that runs them (the library: `sheet_pennate::phantom`)"
            )));
        }
        PhantomKind::ALL
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| {
                let names: Vec<&str> = PhantomKind::ALL.iter().map(|k| k.name()).collect();
                Error::input(format!(
                    "unknown phantom '{s}': expected one of {}, or {SHEET_PENNATE} (a muscle \
                     and its aponeurosis as two surfaces, from `fascicle phantom`)",
                    names.join(", ")
                ))
            })
    }
}

/// How to build a phantom.
#[derive(Debug, Clone, PartialEq)]
pub struct PhantomOptions {
    /// Tessellation density: the target edge length is the phantom's
    /// [`PhantomInfo::reference_width`] divided by `resolution` (so about `resolution` edges
    /// across the belly). Between [`MIN_RESOLUTION`] and [`MAX_RESOLUTION`].
    pub resolution: usize,
    /// Number of small holes to punch in the free surface (each the removed star of one vertex),
    /// like the holes of a CT scan; the result has exactly this many boundary loops.
    pub holes: usize,
    /// Jitter the free-surface vertices along their normals by up to this many millimetres (caps
    /// stay exactly flat). Above about a third of the edge length triangles may fold.
    pub noise: f64,
    /// Unweld: give every triangle its own three vertices (positions unchanged).
    pub soup: bool,
    /// Seed of all randomness (hole positions, noise).
    pub seed: u64,
}

impl PhantomOptions {
    /// Checks the option values for the phantom `kind`: a resolution from [`MIN_RESOLUTION`]
    /// to [`MAX_RESOLUTION`], a noise amplitude from 0 to a quarter of the phantom's width.
    pub fn validate(&self, kind: PhantomKind) -> Result<()> {
        if !(MIN_RESOLUTION..=MAX_RESOLUTION).contains(&self.resolution) {
            let problem = format!(
                "must be from {MIN_RESOLUTION} to {MAX_RESOLUTION}, not {}",
                self.resolution
            );
            return Err(Error::option(OptionName::PhantomResolution, problem));
        }
        let width = kind.info().reference_width;
        if !self.noise.is_finite() || self.noise < 0.0 || self.noise > width / 4.0 {
            let problem = format!(
                "must be from 0 to {} mm for the {kind} phantom, not {}",
                width / 4.0,
                self.noise
            );
            return Err(Error::option(OptionName::Noise, problem));
        }
        Ok(())
    }
}

impl Default for PhantomOptions {
    fn default() -> Self {
        PhantomOptions {
            resolution: DEFAULT_RESOLUTION,
            holes: 0,
            noise: 0.0,
            soup: false,
            seed: 1,
        }
    }
}

/// An attachment cap's plane: `point[axis] == coordinate`, outward normal along `+axis` when
/// `outward > 0`, along `-axis` otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttachmentPlane {
    /// Origin or insertion.
    pub label: Label,
    /// 0, 1 or 2 for x, y, z.
    pub axis: usize,
    /// The plane's coordinate on `axis`, in mm.
    pub coordinate: f64,
    /// +1.0 or -1.0: the side the muscle's outward normal points to.
    pub outward: f64,
}

impl AttachmentPlane {
    /// The insertion cap of a phantom that stands on the xy plane: `z = 0`, facing -z.
    pub const BOTTOM_INSERTION: AttachmentPlane = AttachmentPlane {
        label: Label::Insertion,
        axis: 2,
        coordinate: 0.0,
        outward: -1.0,
    };

    /// The caps of a muscle along z from `z = 0` to `z = length`: the origin is the top cap
    /// (facing +z), the insertion the bottom cap ([`AttachmentPlane::BOTTOM_INSERTION`]).
    pub fn z_caps(length: f64) -> [AttachmentPlane; 2] {
        [
            AttachmentPlane {
                label: Label::Origin,
                axis: 2,
                coordinate: length,
                outward: 1.0,
            },
            AttachmentPlane::BOTTOM_INSERTION,
        ]
    }

    /// The outward unit normal.
    pub fn normal(&self) -> DVec3 {
        let mut n = DVec3::ZERO;
        n[self.axis] = self.outward.signum();
        n
    }

    /// The face group name of the cap.
    pub fn group(&self) -> &'static str {
        match self.label {
            Label::Origin => ORIGIN_GROUP,
            Label::Insertion => INSERTION_GROUP,
            Label::Free => SURFACE_GROUP,
        }
    }
}

/// A reference value for a phantom's enclosed volume.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceVolume {
    /// In mm³.
    pub value: f64,
    /// True for a closed formula (cylinder, spindle, L-bend); false for a high-accuracy
    /// quadrature of the exact shape (fan).
    pub analytic: bool,
}

/// Metadata about a phantom, for tests and the CLI.
#[derive(Debug, Clone, PartialEq)]
pub struct PhantomInfo {
    /// Which phantom.
    pub kind: PhantomKind,
    /// One line for humans.
    pub description: &'static str,
    /// The width that [`PhantomOptions::resolution`] divides into edges, in mm.
    pub reference_width: f64,
    /// The longest edge length any resolution gives, in mm: the shape's thin features (the
    /// biceps heads, the bipennate's attachment strips) need a few grid cells. Infinite for
    /// the swept shapes.
    pub max_edge_length: f64,
    /// The muscle's long axis (unit); for `lbend` the diagonal between its two legs.
    pub long_axis: DVec3,
    /// The enclosed volume of the exact (smooth) shape, where one is known.
    pub reference_volume: Option<ReferenceVolume>,
    /// The planes of the attachment caps; a plane may hold several caps (the two biceps heads).
    pub attachments: Vec<AttachmentPlane>,
}

impl PhantomInfo {
    /// The target edge length for `resolution`, in mm: `reference_width / resolution`, at most
    /// `max_edge_length`.
    pub fn edge_length(&self, resolution: usize) -> f64 {
        (self.reference_width / resolution.max(1) as f64).min(self.max_edge_length)
    }
}

/// Builds a phantom: the shape at the requested resolution, then holes, noise and unwelding.
/// Deterministic: the same kind and options give a bit-identical mesh on every platform and
/// for any thread count. Time and memory are linear in the triangle count (about
/// `50 * resolution²` for `biceps`).
pub fn phantom(kind: PhantomKind, options: &PhantomOptions) -> Result<TriMesh> {
    options.validate(kind)?;
    let info = kind.info();
    let h = info.edge_length(options.resolution);
    let mut mesh = match kind {
        PhantomKind::Cylinder => cylinder::build(h)?,
        PhantomKind::Spindle => spindle::build(h)?,
        PhantomKind::Lbend => lbend::build(h)?,
        PhantomKind::Biceps => biceps::build(h)?,
        PhantomKind::BicepsWhole => biceps_whole::build(h)?,
        PhantomKind::Bipennate => bipennate::build(h)?,
        PhantomKind::Fan => fan::build(h)?,
        PhantomKind::CurvedFan => curved_fan::build(h)?,
    };
    let mut rng = crate::random::SplitMix64::new(options.seed);
    if options.holes > 0 {
        defects::punch_holes(&mut mesh, options.holes, &mut rng).map_err(|e| {
            Error::input(format!(
                "{kind} phantom at resolution {}: {e}",
                options.resolution
            ))
        })?;
    }
    if options.noise > 0.0 {
        defects::jitter(&mut mesh, options.noise, &mut rng);
    }
    if options.soup {
        mesh = defects::unweld(&mesh);
    }
    Ok(mesh)
}

/// An empty mesh with the phantom groups `surface`, `origin`, `insertion` (indices 0, 1, 2).
pub(crate) fn empty_phantom_mesh() -> TriMesh {
    TriMesh {
        vertices: Vec::new(),
        triangles: Vec::new(),
        face_groups: Vec::new(),
        groups: vec![
            SURFACE_GROUP.to_string(),
            ORIGIN_GROUP.to_string(),
            INSERTION_GROUP.to_string(),
        ],
    }
}

/// The group index of a label in [`empty_phantom_mesh`].
pub(crate) fn group_of(label: Label) -> u32 {
    match label {
        Label::Free => 0,
        Label::Origin => 1,
        Label::Insertion => 2,
    }
}

/// Appends triangles to `mesh` in the group of `label`.
pub(crate) fn push(mesh: &mut TriMesh, triangles: &[[u32; 3]], label: Label) {
    mesh.triangles.extend_from_slice(triangles);
    mesh.face_groups
        .extend(std::iter::repeat_n(group_of(label), triangles.len()));
}

#[cfg(test)]
mod tests;
