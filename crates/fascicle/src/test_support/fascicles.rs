//! Test fascicles: polylines with a potential falling along them.

use glam::DVec3;

use crate::trace::{Fascicle, Termination};

/// A fascicle through `points`, with potential falling linearly from 1 to 0 along arc length.
pub(crate) fn fascicle(points: Vec<DVec3>, termination: Termination) -> Fascicle {
    let arc = crate::geom::polyline::arc_lengths(&points);
    let total = arc.last().copied().unwrap_or(0.0).max(f64::MIN_POSITIVE);
    let potential = arc.iter().map(|s| 1.0 - s / total).collect();
    Fascicle {
        points,
        potential,
        arc_length: arc,
        termination,
    }
}

/// A straight fascicle from `a` to `b` with `n` points.
pub(crate) fn straight(a: DVec3, b: DVec3, n: usize) -> Fascicle {
    let pts = (0..n)
        .map(|i| a.lerp(b, i as f64 / (n - 1) as f64))
        .collect();
    fascicle(pts, Termination::ReachedInsertion)
}

/// A grid of straight fascicles along z inside the capped cylinder of radius `radius` and
/// height `height`: points from z = 0 to z = height (ending on the caps), spacing `step`.
pub(crate) fn parallel_fascicles(radius: f64, height: f64, step: f64, n: usize) -> Vec<Fascicle> {
    let mut out = Vec::new();
    let k = (radius / step).floor() as i64;
    for ix in -k..=k {
        for iy in -k..=k {
            let (x, y) = (ix as f64 * step, iy as f64 * step);
            if x * x + y * y < (0.8 * radius).powi(2) {
                out.push(straight(
                    DVec3::new(x, y, 0.0),
                    DVec3::new(x + 0.1 * y, y, height),
                    n,
                ));
            }
        }
    }
    out
}
