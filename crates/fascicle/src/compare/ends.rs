//! Where lines meet the muscle's surface: a tract's ends extended along their end tangents,
//! and the pennation at an end (the angle between the line and the surface there).

use glam::DVec3;

use crate::geom::{SurfaceIndex, TriMesh};
use crate::trace::locate::Locator;

/// The boundary of a tet mesh with its BVH and unit outward face normals.
pub struct Boundary<'a> {
    pub index: SurfaceIndex<'a>,
    normals: Vec<DVec3>,
    /// Longer than any chord of the mesh: the reach of a ray.
    reach: f64,
}

impl<'a> Boundary<'a> {
    /// The boundary of `surface` (outward faces).
    pub fn new(surface: &'a TriMesh) -> Self {
        let normals = (0..surface.len())
            .map(|t| {
                let [a, b, c] = surface.corners(t);
                (b - a).cross(c - a).normalize_or_zero()
            })
            .collect();
        let b = surface.bounding_box();
        Boundary {
            index: SurfaceIndex::new(surface),
            normals,
            reach: 2.0 * (b.max - b.min).length() + 1.0,
        }
    }

    /// The distance from `p` to the surface.
    pub fn depth(&self, p: DVec3) -> f64 {
        self.index.closest_point(p).map_or(f64::NAN, |c| c.distance)
    }

    /// How far the line from `end` along the unit `direction` runs before it crosses the
    /// surface: positive when `end` is inside (the extension), negative when it is outside
    /// (the part of the line beyond the surface, measured back along `-direction`); with the
    /// crossing point. `None` when no crossing is found.
    pub fn extension(
        &self,
        locator: &Locator,
        end: DVec3,
        direction: DVec3,
    ) -> Option<(f64, DVec3)> {
        let inside = locator.locate_bvh(end).is_some();
        let sign = if inside { 1.0 } else { -1.0 };
        let (_, t) = self
            .index
            .first_hit(end, sign * direction, 0.0, self.reach)?;
        Some((sign * t, end + sign * t * direction))
    }

    /// Pennation at a line's end `p` with unit end direction `direction`, degrees: 90 minus
    /// the angle between the line and the normal of the nearest surface face (0 along the
    /// surface, 90 head on).
    pub fn pennation_deg(&self, p: DVec3, direction: DVec3) -> f64 {
        let Some(c) = self.index.closest_point(p) else {
            return f64::NAN;
        };
        90.0 - folded_angle_deg(direction, self.normals[c.triangle as usize])
    }
}

/// The angle between two directions as lines (sign ignored), degrees in 0-90; NaN when
/// either is zero.
pub fn folded_angle_deg(a: DVec3, b: DVec3) -> f64 {
    let (a, b) = (a.normalize_or_zero(), b.normalize_or_zero());
    if a == DVec3::ZERO || b == DVec3::ZERO {
        return f64::NAN;
    }
    a.dot(b).abs().clamp(0.0, 1.0).acos().to_degrees()
}
