//! `cylinder`: a circular cylinder of radius 20 mm along z, from z = 0 to z = 100 mm.
//!
//! The origin is the top cap (z = 100, normal +z), the insertion the bottom cap (z = 0,
//! normal -z). The side is an exact prism (aligned rings: every facet a vertical rectangle), so
//! with these attachments the Laplace potential of the surface as tessellated is exactly linear
//! in z and every fascicle a straight segment of length 100: the reference case of the solver
//! and tracer. (Staggered rings would make the facets lean in and out by the sagitta of a step
//! over the ring spacing, about 0.02 at the default resolution, and the exact solution of that
//! surface bend near the wall.)

use glam::DVec3;

use super::tube::{z_tube, Rings};
use super::{AttachmentPlane, PhantomInfo, PhantomKind, ReferenceVolume};
use crate::error::Result;
use crate::surface::TriMesh;

/// Radius, mm.
pub const RADIUS: f64 = 20.0;
/// Length along z, mm.
pub const LENGTH: f64 = 100.0;

/// Metadata: analytic volume pi r² L.
pub fn info() -> PhantomInfo {
    PhantomInfo {
        kind: PhantomKind::Cylinder,
        description: "circular cylinder, radius 20 mm, z from 0 to 100 mm",
        reference_width: 2.0 * RADIUS,
        max_edge_length: f64::INFINITY,
        long_axis: DVec3::Z,
        reference_volume: Some(ReferenceVolume {
            value: std::f64::consts::PI * RADIUS * RADIUS * LENGTH,
            analytic: true,
        }),
        attachments: AttachmentPlane::z_caps(LENGTH).to_vec(),
    }
}

/// The cylinder with target edge length `h` (mm).
pub fn build(h: f64) -> Result<TriMesh> {
    z_tube(LENGTH, |_| (RADIUS, RADIUS), h, Rings::Aligned)
}
