//! `curved-fan`: a fan as the deltoid is one: a shell curved over a sphere, of uneven
//! thickness, its broad border ragged, its narrow end tapering into a tendon.
//!
//! The shell's mid-surface lies on the sphere of radius [`RADIUS`] about the origin. On that
//! sphere, with the polar angle `θ` measured from the pole `(0, 0, -RADIUS)` (the narrow end)
//! and the azimuth `φ` about the z axis, the fan covers `|φ| <= HALF_ANGLE` and
//! `θ <= border(φ)`: a sector opening towards `+x` from the pole, up over the equator (the
//! border's polar angle is 95-102 degrees, ragged by two small waves). Its half-thickness
//! grows from 3 mm at the pole and at the border to about 7 mm in between, and varies along
//! the border; so the muscle is 6-14 mm thick. At the pole it turns into a round tendon, a
//! capsule of radius [`TENDON_RADIUS`] along `-x`, tangent to the sphere, whose tip is at
//! `x = -TENDON_TIP` ([`TENDON_TIP`]); muscle and tendon join by a smooth union.
//!
//! Face groups: `insertion` is the faces within [`TIP_GROUP_LENGTH`] of the tendon's tip;
//! `origin` the faces within [`BORDER_GROUP_WIDTH`] (along the sphere) of the broad border,
//! between the two straight sides.

use std::f64::consts::PI;

use glam::DVec3;

use super::implicit::{smooth_min, RoundCone};
use super::marching_tetrahedra::{polygonise_graded, ClippedSolid, FineBox};
use super::{group_of, PhantomInfo, PhantomKind};
use crate::error::Result;
use crate::surface::{Label, TriMesh};

/// The radius of the sphere the shell's mid-surface lies on (mm).
pub const RADIUS: f64 = 70.0;
/// The fan's half-angle about its axis (radians): 55 degrees.
pub const HALF_ANGLE: f64 = 55.0 * PI / 180.0;
/// The round tendon's radius (mm) and its tip's distance from the pole along `-x` (mm).
pub const TENDON_RADIUS: f64 = 2.5;
pub const TENDON_TIP: f64 = 32.5;
/// Faces within this distance of the tendon's tip (along x) are the insertion group (mm).
pub const TIP_GROUP_LENGTH: f64 = 4.0;
/// Faces within this distance of the border (along the sphere) are the origin group (mm).
pub const BORDER_GROUP_WIDTH: f64 = 4.0;
/// The smooth union's blend between the shell and its tendon (mm).
const TENDON_BLEND: f64 = 3.0;

/// The border's polar angle at azimuth `phi` (radians): higher in the middle, ragged.
pub fn border(phi: f64) -> f64 {
    let across = phi / HALF_ANGLE;
    (95.0
        + 7.0 * (1.0 - across * across)
        + 1.5 * (9.0 * phi + 0.7).sin()
        + 0.8 * (17.0 * phi + 2.1).sin())
    .to_radians()
}

/// The shell's half-thickness (mm) at polar angle `theta` and azimuth `phi`.
pub fn half_thickness(theta: f64, phi: f64) -> f64 {
    let s = (theta / border(phi)).clamp(0.0, 1.0);
    3.0 + 3.5 * (PI * s).sin().powf(0.8) * (1.0 + 0.12 * (3.0 * phi).cos())
}

/// The polar angle from the pole `(0, 0, -1)` and the azimuth of the direction of `p`.
fn polar(p: DVec3) -> (f64, f64) {
    let r = p.length().max(1e-12);
    ((-p.z / r).clamp(-1.0, 1.0).acos(), p.y.atan2(p.x))
}

/// The curved shell alone: about its signed distance near the surface (mm).
fn shell(p: DVec3) -> f64 {
    let (theta, phi) = polar(p);
    let radial = (p.length() - RADIUS).abs() - half_thickness(theta, phi);
    let beyond_border = RADIUS * (theta - border(phi));
    // Distance along the sphere to the side's meridian; behind the pole, to the pole.
    let off_side = phi.abs() - HALF_ANGLE;
    let beside = if off_side < 0.5 * PI {
        RADIUS * (theta.sin() * off_side.sin()).clamp(-1.0, 1.0).asin()
    } else {
        RADIUS * theta
    };
    let terms = [radial, beyond_border, beside];
    let outside = terms.iter().map(|d| d.max(0.0).powi(2)).sum::<f64>().sqrt();
    let inside = terms
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max)
        .min(0.0);
    outside + inside
}

/// The tendon: a capsule tangent to the sphere at the pole, along `-x`.
const TENDON: RoundCone = RoundCone {
    a: DVec3::new(0.0, 0.0, -RADIUS),
    b: DVec3::new(-(TENDON_TIP - TENDON_RADIUS), 0.0, -RADIUS),
    ra: TENDON_RADIUS,
    rb: TENDON_RADIUS,
};

/// The implicit field (about the signed distance, mm).
pub fn field(p: DVec3) -> f64 {
    smooth_min(shell(p), TENDON.distance(p), TENDON_BLEND)
}

/// Metadata (no closed-form volume, no caps: the attachments are face groups).
pub fn info() -> PhantomInfo {
    PhantomInfo {
        kind: PhantomKind::CurvedFan,
        description: "a fan curved over a sphere of radius 70 mm like a deltoid, 6-14 mm \
                      thick, its ragged broad border the origin group, its narrow end a round \
                      tendon 5 mm across whose tip is the insertion group",
        reference_width: 40.0,
        max_edge_length: 1.25,
        long_axis: DVec3::X,
        reference_volume: None,
        attachments: Vec::new(),
    }
}

/// The curved fan with target edge length `h` (mm) on the shell, finer on the tendon.
pub fn build(h: f64) -> Result<TriMesh> {
    let fine = FineBox {
        min: DVec3::new(-TENDON_TIP - 1.0, -TENDON_RADIUS - 2.0, -RADIUS - 4.0),
        max: DVec3::new(6.0, TENDON_RADIUS + 2.0, -RADIUS + 4.0),
        h: h.min(2.0 * TENDON_RADIUS / 8.0),
    };
    let mut mesh = polygonise_graded(
        &ClippedSolid {
            field: &field,
            min: DVec3::new(-TENDON_TIP - 6.0, -74.0, -RADIUS - 12.0),
            max: DVec3::new(RADIUS + 14.0, 74.0, 30.0),
            caps: &[],
        },
        h,
        &[fine],
    )?;
    label_ends(&mut mesh);
    Ok(mesh)
}

/// Puts the faces near the tendon's tip and along the broad border into their groups.
fn label_ends(mesh: &mut TriMesh) {
    for t in 0..mesh.len() {
        let [a, b, c] = mesh.corners(t);
        let centroid = (a + b + c) / 3.0;
        let (theta, phi) = polar(centroid);
        if centroid.x < -TENDON_TIP + TIP_GROUP_LENGTH {
            mesh.face_groups[t] = group_of(Label::Insertion);
        } else if phi.abs() <= HALF_ANGLE && RADIUS * (border(phi) - theta) < BORDER_GROUP_WIDTH {
            mesh.face_groups[t] = group_of(Label::Origin);
        }
    }
}
