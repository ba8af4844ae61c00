//! `biceps`: two heads with separate proximal caps merging into one belly and one distal cap,
//! 250 mm along z, roughly like the biceps brachii.
//!
//! The solid is the smooth union (blend radius 10 mm) of round cones (hulls of two spheres):
//! - the belly and distal part, a chain along the z axis: radius 6 mm at z = -20, 16 mm at
//!   z = 50, 20 mm at z = 120 (the belly, 40 mm wide), 14 mm at z = 175;
//! - the long head from (-8, 1, 160), radius 12, to (-15, 3, 262), radius 6.5;
//! - the short head from (9, -1, 160), radius 12, to (15, -4, 262), radius 7;
//!
//! clipped by the planes z = 0 (the distal insertion cap, about 18 mm across) and z = 250 (the
//! two proximal origin caps, about 14 mm across and 15 mm apart). Both head caps are in the
//! group `origin`. The heads separate above about z = 200, where the fork is (the place of the
//! scan holes in the paper's figure 2).

use glam::DVec3;

use super::implicit::{smooth_min, RoundCone};
use super::marching_tetrahedra::{polygonise, ClippedSolid};
use super::{AttachmentPlane, PhantomInfo, PhantomKind};
use crate::error::Result;
use crate::surface::TriMesh;

/// Length along z, mm.
pub const LENGTH: f64 = 250.0;
/// Blend radius of the smooth union, mm.
pub(super) const BLEND: f64 = 10.0;

pub(super) const BELLY: [RoundCone; 3] = [
    RoundCone {
        a: DVec3::new(0.0, 0.0, -20.0),
        b: DVec3::new(0.0, 0.0, 50.0),
        ra: 6.0,
        rb: 16.0,
    },
    RoundCone {
        a: DVec3::new(0.0, 0.0, 50.0),
        b: DVec3::new(0.0, 0.0, 120.0),
        ra: 16.0,
        rb: 20.0,
    },
    RoundCone {
        a: DVec3::new(0.0, 0.0, 120.0),
        b: DVec3::new(0.0, 0.0, 175.0),
        ra: 20.0,
        rb: 14.0,
    },
];

pub(super) const LONG_HEAD: RoundCone = RoundCone {
    a: DVec3::new(-8.0, 1.0, 160.0),
    b: DVec3::new(-15.0, 3.0, 262.0),
    ra: 12.0,
    rb: 6.5,
};

pub(super) const SHORT_HEAD: RoundCone = RoundCone {
    a: DVec3::new(9.0, -1.0, 160.0),
    b: DVec3::new(15.0, -4.0, 262.0),
    ra: 12.0,
    rb: 7.0,
};

/// The implicit field (about the signed distance, mm).
pub fn field(p: DVec3) -> f64 {
    let belly = BELLY
        .iter()
        .map(|c| c.distance(p))
        .fold(f64::INFINITY, f64::min);
    let heads = LONG_HEAD.distance(p).min(SHORT_HEAD.distance(p));
    smooth_min(belly, heads, BLEND)
}

/// Metadata (no closed-form volume).
pub fn info() -> PhantomInfo {
    PhantomInfo {
        kind: PhantomKind::Biceps,
        description:
            "two heads merging into one belly (40 mm wide) and one distal cap, 250 mm along z",
        reference_width: 40.0,
        max_edge_length: 4.0,
        long_axis: DVec3::Z,
        reference_volume: None,
        attachments: AttachmentPlane::z_caps(LENGTH).to_vec(),
    }
}

/// The biceps with target edge length `h` (mm).
pub fn build(h: f64) -> Result<TriMesh> {
    let caps = AttachmentPlane::z_caps(LENGTH);
    polygonise(
        &ClippedSolid {
            field: &field,
            min: DVec3::new(-34.0, -30.0, 0.0),
            max: DVec3::new(34.0, 30.0, LENGTH),
            caps: &caps,
        },
        h,
    )
}
