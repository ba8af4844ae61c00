//! `fan`: a convergent muscle like the pectoralis major, flattened and fan-shaped.
//!
//! Elliptical sections along z from the narrow insertion cap at z = 0 (a circle of radius 8 mm,
//! a tendon-like attachment) to the wide, flat origin cap at z = 120 (an ellipse 140 mm wide in
//! x and 10 mm thick in y). Half-width `a(t) = 8 + 62 t^1.3` and half-thickness
//! `b(t) = 8 - 3 t + 4 sin(pi t)` for `t = z / 120`, so the muscle is thickest (about 10.5 mm
//! half-thickness) in its middle and the fibres converge from the wide origin to the insertion.

use glam::DVec3;

use super::tube::{z_tube, Rings};
use super::{AttachmentPlane, PhantomInfo, PhantomKind, ReferenceVolume};
use crate::error::Result;
use crate::surface::TriMesh;

/// Length along z, mm.
pub const LENGTH: f64 = 120.0;

/// Half-width (x) at `t = z / LENGTH`, mm.
pub fn half_width(t: f64) -> f64 {
    8.0 + 62.0 * t.powf(1.3)
}

/// Half-thickness (y) at `t = z / LENGTH`, mm.
pub fn half_thickness(t: f64) -> f64 {
    8.0 - 3.0 * t + 4.0 * (std::f64::consts::PI * t).sin()
}

/// Metadata: the volume integral of `pi a b` by composite Simpson quadrature (20000 intervals,
/// relative error far below 1e-9).
pub fn info() -> PhantomInfo {
    let n = 20_000;
    let f = |i: usize| {
        let t = i as f64 / n as f64;
        std::f64::consts::PI * half_width(t) * half_thickness(t)
    };
    let sum: f64 = (0..=n)
        .map(|i| {
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            w * f(i)
        })
        .sum();
    PhantomInfo {
        kind: PhantomKind::Fan,
        description:
            "convergent fan: 140 x 10 mm origin at z = 120, 16 mm round insertion at z = 0",
        reference_width: 40.0,
        max_edge_length: f64::INFINITY,
        long_axis: DVec3::Z,
        reference_volume: Some(ReferenceVolume {
            value: sum * LENGTH / (3.0 * n as f64),
            analytic: false,
        }),
        attachments: AttachmentPlane::z_caps(LENGTH).to_vec(),
    }
}

/// The fan with target edge length `h` (mm).
pub fn build(h: f64) -> Result<TriMesh> {
    z_tube(
        LENGTH,
        |s| (half_width(s), half_thickness(s)),
        h,
        Rings::Staggered,
    )
}
