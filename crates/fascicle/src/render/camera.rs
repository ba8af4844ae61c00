//! Orthographic cameras for the standard views, fitted to the scene.
//!
//! Anatomical figures use parallel projection: lengths compare across the picture and the
//! picture does not depend on a viewing distance. Screen x grows to the right, y downwards;
//! depth is the distance along the viewing direction (smaller is nearer).

use glam::DVec3;
use serde::Serialize;

use crate::geom::Aabb;

/// The standard views. The muscle's long axis is usually z (phantoms stand upright).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum View {
    /// Looking along +y, z up.
    #[default]
    Front,
    /// Looking along −x, z up.
    Side,
    /// Looking down −z, y up.
    Top,
    /// Looking along (−1, 1, −1), z up.
    Iso,
}

crate::named_choices!(View, "view", [
    Front => "front": "Looking along +y, z up",
    Side => "side": "Looking along -x, z up",
    Top => "top": "Looking down -z, y up",
    Iso => "iso": "Looking along (-1, 1, -1), z up",
]);

impl View {
    /// Viewing direction and up vector (unit, orthogonal).
    pub fn direction_and_up(self) -> (DVec3, DVec3) {
        match self {
            View::Front => (DVec3::Y, DVec3::Z),
            View::Side => (-DVec3::X, DVec3::Z),
            View::Top => (-DVec3::Z, DVec3::Y),
            View::Iso => {
                let d = DVec3::new(-1.0, 1.0, -1.0).normalize();
                let up = (DVec3::Z - d * d.z).normalize();
                (d, up)
            }
        }
    }
}

/// A fitted orthographic camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub direction: DVec3,
    pub up: DVec3,
    pub right: DVec3,
    /// World point shown at `center_px`.
    pub target: DVec3,
    pub center_px: [f64; 2],
    /// Pixels per world unit.
    pub scale: f64,
}

/// A screen-space point: pixel coordinates and depth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScreenPoint {
    pub x: f64,
    pub y: f64,
    pub depth: f64,
}

impl Camera {
    /// The camera of `view` that shows `bounds` centred in the pixel rectangle
    /// `[x0, x0 + w) × [y0, y0 + h)` with a margin of `margin` (fraction of the smaller side).
    pub fn fit(view: View, bounds: &Aabb, viewport: [f64; 4], margin: f64) -> Camera {
        let (direction, up) = view.direction_and_up();
        let right = direction.cross(up);
        let [x0, y0, w, h] = viewport;
        let corners: Vec<DVec3> = if bounds.is_empty() {
            vec![DVec3::ZERO]
        } else {
            bounds.corners().to_vec()
        };
        let span = |axis: DVec3| {
            let v: Vec<f64> = corners.iter().map(|c| c.dot(axis)).collect();
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (lo, hi)
        };
        let (rl, rh) = span(right);
        let (ul, uh) = span(up);
        let pad = margin * w.min(h);
        let sx = (w - 2.0 * pad).max(1.0) / (rh - rl).max(1e-12);
        let sy = (h - 2.0 * pad).max(1.0) / (uh - ul).max(1e-12);
        let scale = sx.min(sy);
        let target = bounds.center();
        let target = if target.is_finite() {
            target
        } else {
            DVec3::ZERO
        };
        // Centre the projected box (not the box centre, which projects there anyway for an
        // orthographic camera).
        let mid_r = 0.5 * (rl + rh);
        let mid_u = 0.5 * (ul + uh);
        let target = target - right * (target.dot(right) - mid_r) - up * (target.dot(up) - mid_u);
        Camera {
            direction,
            up,
            right,
            target,
            center_px: [x0 + 0.5 * w, y0 + 0.5 * h],
            scale,
        }
    }

    /// Projects a world point.
    #[inline]
    pub fn project(&self, p: DVec3) -> ScreenPoint {
        let q = p - self.target;
        ScreenPoint {
            x: self.center_px[0] + self.scale * q.dot(self.right),
            y: self.center_px[1] - self.scale * q.dot(self.up),
            depth: q.dot(self.direction),
        }
    }

    /// The pixel rectangle `[xmin, ymin, xmax, ymax]` covered by the projection of `bounds`.
    pub fn projected_box(&self, bounds: &Aabb) -> [f64; 4] {
        let mut r = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for c in bounds.corners() {
            let s = self.project(c);
            r = [r[0].min(s.x), r[1].min(s.y), r[2].max(s.x), r[3].max(s.y)];
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_are_right_handed_and_fit_the_box() {
        for v in [View::Front, View::Side, View::Top, View::Iso] {
            let (d, up) = v.direction_and_up();
            assert!(d.dot(up).abs() < 1e-12);
            let b = Aabb::from_points(&[DVec3::new(-1.0, -2.0, 0.0), DVec3::new(3.0, 2.0, 10.0)]);
            let c = Camera::fit(v, &b, [0.0, 0.0, 400.0, 300.0], 0.05);
            let [x0, y0, x1, y1] = c.projected_box(&b);
            assert!(
                x0 >= 14.9 && y0 >= 14.9 && x1 <= 385.1 && y1 <= 285.1,
                "{v:?}"
            );
            assert!((x1 - x0 - 370.0).abs() < 1e-6 || (y1 - y0 - 270.0).abs() < 1e-6);
            assert!(
                ((x0 + x1) / 2.0 - 200.0).abs() < 1e-6 && ((y0 + y1) / 2.0 - 150.0).abs() < 1e-6
            );
        }
        // Front view: +z is up on screen, +x to the right, +y farther away.
        let b = Aabb::from_points(&[DVec3::ZERO, DVec3::ONE]);
        let c = Camera::fit(View::Front, &b, [0.0, 0.0, 100.0, 100.0], 0.0);
        let (a, z, x, y) = (
            c.project(DVec3::ZERO),
            c.project(DVec3::Z),
            c.project(DVec3::X),
            c.project(DVec3::Y),
        );
        assert!(z.y < a.y && x.x > a.x && y.depth > a.depth);
        assert_eq!("iso".parse::<View>().ok(), Some(View::Iso));
        assert!("back".parse::<View>().is_err());
    }
}
