//! `lbend`: an L-shaped bent tube (the test shape of the paper's figure 3).
//!
//! A tube of radius 10 mm rises along z from the insertion cap at z = 0 for 70 mm, turns by 90
//! degrees on a centreline arc of radius 30 mm (centre (30, 0, 70)), and runs along +x for
//! another 70 mm to the origin cap at x = 100 (normal +x). The centreline lies in the xz plane.

use std::f64::consts::FRAC_PI_2;

use glam::DVec3;

use super::tube::{stations, swept_tube, Rings, Section};
use super::{AttachmentPlane, PhantomInfo, PhantomKind, ReferenceVolume};
use crate::error::Result;
use crate::surface::{Label, TriMesh};

/// Tube radius, mm.
pub const RADIUS: f64 = 10.0;
/// Length of the vertical leg, mm.
pub const RISE: f64 = 70.0;
/// Radius of the bend's centreline, mm.
pub const BEND_RADIUS: f64 = 30.0;
/// Length of the horizontal leg, mm.
pub const RUN: f64 = 70.0;

/// Length of the centreline, mm.
pub fn centreline_length() -> f64 {
    RISE + FRAC_PI_2 * BEND_RADIUS + RUN
}

/// Metadata: by Pappus' theorem the volume is `pi r²` times the centreline length.
pub fn info() -> PhantomInfo {
    PhantomInfo {
        kind: PhantomKind::Lbend,
        description: "L-shaped tube of radius 10 mm: up 70 mm, a 90-degree bend of radius 30 mm, 70 mm along x",
        reference_width: 2.0 * RADIUS,
        max_edge_length: f64::INFINITY,
        long_axis: DVec3::new(1.0, 0.0, 1.0).normalize(),
        reference_volume: Some(ReferenceVolume {
            value: std::f64::consts::PI * RADIUS * RADIUS * centreline_length(),
            analytic: true,
        }),
        attachments: attachments().to_vec(),
    }
}

fn attachments() -> [AttachmentPlane; 2] {
    [
        AttachmentPlane {
            label: Label::Origin,
            axis: 0,
            coordinate: BEND_RADIUS + RUN,
            outward: 1.0,
        },
        AttachmentPlane::BOTTOM_INSERTION,
    ]
}

/// Centre and unit tangent of the centreline at arc length `s` (mm).
fn centreline(s: f64) -> (DVec3, DVec3) {
    let bend = FRAC_PI_2 * BEND_RADIUS;
    if s <= RISE {
        (DVec3::new(0.0, 0.0, s), DVec3::Z)
    } else if s <= RISE + bend {
        let t = (s - RISE) / BEND_RADIUS;
        (
            DVec3::new(
                BEND_RADIUS * (1.0 - t.cos()),
                0.0,
                RISE + BEND_RADIUS * t.sin(),
            ),
            DVec3::new(t.sin(), 0.0, t.cos()),
        )
    } else {
        (
            DVec3::new(BEND_RADIUS + (s - RISE - bend), 0.0, RISE + BEND_RADIUS),
            DVec3::X,
        )
    }
}

/// The L-bend with target edge length `h` (mm).
pub fn build(h: f64) -> Result<TriMesh> {
    let section = |s: f64| {
        let (center, tangent) = centreline(s * centreline_length());
        // e2 = y is the binormal of the planar bend; e1 = y x tangent makes e1 x e2 = tangent.
        Section {
            center,
            e1: DVec3::Y.cross(tangent),
            e2: DVec3::Y,
            a: RADIUS,
            b: RADIUS,
        }
    };
    let [origin, insertion] = attachments();
    let st = stations(&section, h * 0.87);
    swept_tube(section, &st, &insertion, &origin, h, Rings::Staggered)
}
