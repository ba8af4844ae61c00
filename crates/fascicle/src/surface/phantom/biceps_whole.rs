//! `biceps-whole`: the biceps as a scan segments it, uncut: the belly and two heads of
//! [`super::biceps`], but the heads end in flat tendons and the belly in a round one, with no
//! flat caps anywhere.
//!
//! - Each head's muscle tapers to a radius of 2.5 mm at z = 240 (its rounded end at 242.5,
//!   [`PROXIMAL_JUNCTION_Z`]) and continues as a flat tendon 6 mm wide (along x) and 1.5 mm
//!   thick (along y), edges and tip rounded, up to z = 272: its last 29.5 mm are tendon only.
//! - The belly's distal part tapers to a round tendon 4 mm across (a capsule of radius 2 along
//!   z), whose tip is at z = -47 and whose taper into the belly starts at z = -12
//!   ([`DISTAL_JUNCTION_Z`]): its last 35 mm are tendon only.
//!
//! The tendons join the muscle by a smooth union of blend radius 1.5 mm, the heads the belly by
//! one of 10 mm as in `biceps`. The tendon tips are the attachments, recorded as face groups:
//! the faces within [`TIP_GROUP_LENGTH`] of the two proximal tips are `origin`, those of the
//! distal tip `insertion`. The grid of the polygonisation is finer around the tendons
//! ([`super::marching_tetrahedra::FineBox`]), so the surface keeps them at any resolution.

use glam::DVec3;

use super::biceps::{BELLY, BLEND};
use super::implicit::{smooth_min, RoundCone};
use super::marching_tetrahedra::{polygonise_graded, ClippedSolid, FineBox};
use super::{group_of, PhantomInfo, PhantomKind};
use crate::error::Result;
use crate::surface::{Label, TriMesh};

/// The proximal tendon tips' z (mm).
pub const PROXIMAL_TIP_Z: f64 = 272.0;
/// The distal tendon tip's z (mm).
pub const DISTAL_TIP_Z: f64 = -47.0;
/// The tendons' length from their tip over which they are tendon only, at least (mm).
pub const TENDON_LENGTH: f64 = 29.5;
/// Where the muscle meets its tendons (z, mm): the distal taper's start and the heads'
/// rounded ends. Between them lies the belly.
pub const DISTAL_JUNCTION_Z: f64 = -12.0;
pub const PROXIMAL_JUNCTION_Z: f64 = HEAD_END_Z + HEAD_END_RADIUS;
/// The heads' cones end at this z, with this radius (mm).
const HEAD_END_Z: f64 = 240.0;
const HEAD_END_RADIUS: f64 = 2.5;
/// Faces whose centroid is within this distance of a tip (along z) form its attachment.
pub const TIP_GROUP_LENGTH: f64 = 4.0;
/// The flat tendons' width and thickness, and the round tendon's diameter (mm).
pub const FLAT_TENDON_WIDTH: f64 = 6.0;
pub const FLAT_TENDON_THICKNESS: f64 = 1.5;
pub const ROUND_TENDON_DIAMETER: f64 = 4.0;
/// Blend radius between a tendon and its muscle (mm).
const TENDON_BLEND: f64 = 1.5;

/// The distal round tendon and the taper into the belly.
const DISTAL: [RoundCone; 2] = [
    RoundCone {
        a: DVec3::new(0.0, 0.0, DISTAL_TIP_Z + 2.0),
        b: DVec3::new(0.0, 0.0, DISTAL_JUNCTION_Z),
        ra: 2.0,
        rb: 2.0,
    },
    RoundCone {
        a: DVec3::new(0.0, 0.0, DISTAL_JUNCTION_Z),
        b: DVec3::new(0.0, 0.0, 50.0),
        ra: 2.0,
        rb: 16.0,
    },
];

/// The heads' muscle: from the belly to the start of their tendons.
const HEADS: [RoundCone; 2] = [
    RoundCone {
        a: DVec3::new(-8.0, 1.0, 160.0),
        b: DVec3::new(-15.0, 2.5, HEAD_END_Z),
        ra: 12.0,
        rb: HEAD_END_RADIUS,
    },
    RoundCone {
        a: DVec3::new(9.0, -1.0, 160.0),
        b: DVec3::new(14.0, -3.0, HEAD_END_Z),
        ra: 12.0,
        rb: HEAD_END_RADIUS,
    },
];

/// A flat tendon along z: a rectangle of `FLAT_TENDON_WIDTH` by `FLAT_TENDON_THICKNESS`
/// swept from `z0` to the tip, every edge rounded by half the thickness.
#[derive(Debug, Clone, Copy)]
struct FlatTendon {
    x: f64,
    y: f64,
    z0: f64,
}

impl FlatTendon {
    /// Exact signed distance of the rounded box.
    fn distance(&self, p: DVec3) -> f64 {
        let r = 0.5 * FLAT_TENDON_THICKNESS;
        let centre = DVec3::new(self.x, self.y, 0.5 * (self.z0 + PROXIMAL_TIP_Z));
        let half = DVec3::new(
            0.5 * FLAT_TENDON_WIDTH - r,
            0.0,
            0.5 * (PROXIMAL_TIP_Z - self.z0) - r,
        );
        let q = (p - centre).abs() - half;
        q.max(DVec3::ZERO).length() + q.max_element().min(0.0) - r
    }

    fn fine_box(&self, h: f64) -> FineBox {
        let margin = DVec3::splat(1.0);
        let half = DVec3::new(0.5 * FLAT_TENDON_WIDTH, 0.5 * FLAT_TENDON_THICKNESS, 0.0);
        FineBox {
            min: DVec3::new(self.x, self.y, self.z0) - half - margin,
            max: DVec3::new(self.x, self.y, PROXIMAL_TIP_Z) + half + margin,
            h,
        }
    }
}

const TENDONS: [FlatTendon; 2] = [
    FlatTendon {
        x: -15.0,
        y: 2.5,
        z0: 236.0,
    },
    FlatTendon {
        x: 14.0,
        y: -3.0,
        z0: 236.0,
    },
];

/// The implicit field (about the signed distance, mm).
pub fn field(p: DVec3) -> f64 {
    let belly = BELLY[1..]
        .iter()
        .chain(&DISTAL)
        .map(|c| c.distance(p))
        .fold(f64::INFINITY, f64::min);
    let heads = HEADS[0].distance(p).min(HEADS[1].distance(p));
    let muscle = smooth_min(belly, heads, BLEND);
    let tendons = TENDONS[0].distance(p).min(TENDONS[1].distance(p));
    smooth_min(muscle, tendons, TENDON_BLEND)
}

/// Metadata (no closed-form volume, no caps: the attachments are face groups).
pub fn info() -> PhantomInfo {
    PhantomInfo {
        kind: PhantomKind::BicepsWhole,
        description: "the biceps uncut: two heads ending in flat tendons 6 x 1.5 mm, the belly in \
                      a round tendon 4 mm across; the tendon tips are the attachment groups",
        reference_width: 40.0,
        max_edge_length: 4.0,
        long_axis: DVec3::Z,
        reference_volume: None,
        attachments: Vec::new(),
    }
}

/// The whole biceps with target edge length `h` (mm) on the belly, finer on the tendons.
pub fn build(h: f64) -> Result<TriMesh> {
    let flat = h.min(FLAT_TENDON_THICKNESS / 5.0);
    let round = h.min(ROUND_TENDON_DIAMETER / 8.0);
    let mut fine: Vec<FineBox> = TENDONS.iter().map(|t| t.fine_box(flat)).collect();
    let r = 0.5 * ROUND_TENDON_DIAMETER + 1.0;
    fine.push(FineBox {
        min: DVec3::new(-r, -r, DISTAL_TIP_Z - 1.0),
        max: DVec3::new(r, r, DISTAL_TIP_Z + TENDON_LENGTH + 5.0),
        h: round,
    });
    let mut mesh = polygonise_graded(
        &ClippedSolid {
            field: &field,
            min: DVec3::new(-36.0, -30.0, DISTAL_TIP_Z - 6.0),
            max: DVec3::new(36.0, 30.0, PROXIMAL_TIP_Z + 6.0),
            caps: &[],
        },
        h,
        &fine,
    )?;
    label_tips(&mut mesh);
    Ok(mesh)
}

/// Puts the faces near the tendon tips into the attachment groups.
fn label_tips(mesh: &mut TriMesh) {
    for t in 0..mesh.len() {
        let [a, b, c] = mesh.corners(t);
        let z = (a.z + b.z + c.z) / 3.0;
        if z > PROXIMAL_TIP_Z - TIP_GROUP_LENGTH {
            mesh.face_groups[t] = group_of(Label::Origin);
        } else if z < DISTAL_TIP_Z + TIP_GROUP_LENGTH {
            mesh.face_groups[t] = group_of(Label::Insertion);
        }
    }
}
