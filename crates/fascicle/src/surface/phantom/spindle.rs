//! `spindle`: a fusiform muscle along z, 120 mm long, whose radius swells from 6 mm at the flat
//! caps to 20 mm at the belly: `R(z) = 6 + 14 sin²(pi z / L)`.
//!
//! `R'(0) = R'(L) = 0`, so the surface meets each cap at a right angle. The origin is the top
//! cap (z = 120), the insertion the bottom cap (z = 0).

use glam::DVec3;

use super::tube::{z_tube, Rings};
use super::{AttachmentPlane, PhantomInfo, PhantomKind, ReferenceVolume};
use crate::error::Result;
use crate::surface::TriMesh;

/// Length along z, mm.
pub const LENGTH: f64 = 120.0;
/// Radius of the caps, mm.
pub const CAP_RADIUS: f64 = 6.0;
/// Radius of the belly (at z = L/2), mm.
pub const BELLY_RADIUS: f64 = 20.0;

/// The radius at height `z` (mm).
pub fn radius(z: f64) -> f64 {
    let s = (std::f64::consts::PI * z / LENGTH).sin();
    CAP_RADIUS + (BELLY_RADIUS - CAP_RADIUS) * s * s
}

/// Metadata: the analytic volume `pi L (A² + A B + 3 B² / 8)`, A = cap radius, B = belly minus
/// cap radius (the integral of `pi R(z)²`).
pub fn info() -> PhantomInfo {
    let (a, b) = (CAP_RADIUS, BELLY_RADIUS - CAP_RADIUS);
    PhantomInfo {
        kind: PhantomKind::Spindle,
        description: "fusiform belly of radius 20 mm, caps of radius 6 mm, 120 mm along z",
        reference_width: 2.0 * BELLY_RADIUS,
        max_edge_length: f64::INFINITY,
        long_axis: DVec3::Z,
        reference_volume: Some(ReferenceVolume {
            value: std::f64::consts::PI * LENGTH * (a * a + a * b + 3.0 * b * b / 8.0),
            analytic: true,
        }),
        attachments: AttachmentPlane::z_caps(LENGTH).to_vec(),
    }
}

/// The spindle with target edge length `h` (mm).
pub fn build(h: f64) -> Result<TriMesh> {
    z_tube(
        LENGTH,
        |s| (radius(s * LENGTH), radius(s * LENGTH)),
        h,
        Rings::Staggered,
    )
}
