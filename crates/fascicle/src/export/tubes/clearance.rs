//! Clearances of fascicle polylines: to the muscle surface and to each other, and the tube
//! radii they allow (the `fit` option).
//!
//! A tube of radius `r` around a polyline lies within distance `r` of it (every ring vertex is
//! at distance `r` from its centre and the shell is made of convex combinations of ring
//! vertices). So tubes `k` and `l` cannot meet when `r_k + r_l` is less than the distance
//! between the polylines, and a tube stays inside the surface when its polyline is deeper than
//! `r`. With a safety factor `m > 1`, line `k` gets
//! `r_k = min(r_requested, depth_k / m, gap_k / (2 m))` where `gap_k` is its distance to the
//! nearest other line: then `r_k + r_l <= gap / m`. The ends, which lie on the attachments
//! (depth 0), are trimmed back to where the line is deep enough.
//!
//! Distances between lines use a [`Bvh`] over all segments and exact segment–segment
//! distances (Ericson, *Real-Time Collision Detection*, 5.1.9): O(n log n) for n segments.

use glam::DVec3;
use rayon::prelude::*;

use crate::geom::polyline::arc_lengths;
use crate::geom::{Aabb, Bvh};

/// The safety factor `m` on every clearance.
pub const FIT_MARGIN: f64 = 1.2;

/// Distance between segments `p1 q1` and `p2 q2` (exact for degenerate segments too).
pub fn segment_distance(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> f64 {
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.dot(d1);
    let e = d2.dot(d2);
    let f = d2.dot(r);
    let eps = 1e-300;
    let (s, t) = if a <= eps && e <= eps {
        (0.0, 0.0)
    } else if a <= eps {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(r);
        if e <= eps {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let mut s = if denom > 0.0 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    (p1 + d1 * s).distance(p2 + d2 * t)
}

/// The largest radius, at most `requested`, that the surface allows the polyline `points`,
/// and the trimmed polyline for it. `depth(p)` is the distance of `p` inside the surface
/// (negative outside; it may be capped from above).
///
/// Depth is 1-Lipschitz along the arc length, so the line is sampled by sphere tracing: a step
/// of `h = requested / 8` where the line is shallower than `need = m requested + h/2`, and of
/// `depth − need − h/2` where it is deeper (every point skipped is then deeper than `need` and cannot
/// limit the radius). Between samples one `h` apart the depth is at least the shallower sample
/// minus `h/2`. The ends, which lie on the attachments, are cut back to depth `m r + h/2`.
/// `None` when the line is nowhere deep enough.
pub fn surface_fit(
    points: &[DVec3],
    requested: f64,
    depth: impl Fn(DVec3) -> f64,
) -> Option<(Vec<DVec3>, f64)> {
    let h = requested / 8.0;
    let need = FIT_MARGIN * requested + 0.5 * h;
    let arc = arc_lengths(points);
    let total = arc.last().copied().unwrap_or(0.0);
    let mut samples: Vec<(f64, f64)> = Vec::new();
    let mut s = 0.0;
    loop {
        let d = depth(point_at(points, &arc, s));
        samples.push((s, d));
        if s >= total || samples.len() > 10_000_000 {
            break;
        }
        // Land half a step deeper than `need`, so rounding never drops a jump's landing
        // point below the trimming threshold.
        let step = if d.is_nan() {
            h
        } else {
            h.max(d - need - 0.5 * h)
        };
        s = (s + step).min(total);
    }
    let deepest = samples
        .iter()
        .map(|x| x.1)
        .fold(f64::NEG_INFINITY, f64::max);
    if deepest.is_nan() || deepest <= h {
        return None;
    }
    let target = requested.min((deepest - h) / (2.0 * FIT_MARGIN));
    let threshold = FIT_MARGIN * target + 0.5 * h;
    let first = samples.iter().position(|x| x.1 >= threshold)?;
    let last = samples.iter().rposition(|x| x.1 >= threshold)?;
    if last <= first {
        return None;
    }
    let shallowest = samples[first..=last]
        .iter()
        .map(|x| x.1)
        .fold(f64::INFINITY, f64::min);
    let r = target.min((shallowest - 0.5 * h) / FIT_MARGIN);
    if r.is_nan() || r <= 0.0 {
        return None;
    }
    Some((cut_polyline(points, samples[first].0, samples[last].0), r))
}

/// The point at arc length `s` (clamped), by binary search on the vertex arc lengths.
fn point_at(points: &[DVec3], arc: &[f64], s: f64) -> DVec3 {
    let Some(&last) = points.last() else {
        return DVec3::ZERO;
    };
    let i = arc.partition_point(|&a| a <= s);
    if i == 0 {
        return points[0];
    }
    if i >= points.len() {
        return last;
    }
    let len = arc[i] - arc[i - 1];
    let f = if len > 0.0 {
        ((s - arc[i - 1]) / len).clamp(0.0, 1.0)
    } else {
        0.0
    };
    points[i - 1].lerp(points[i], f)
}

/// The part of the polyline between arc lengths `a <= b`, with interpolated ends.
pub fn cut_polyline(points: &[DVec3], a: f64, b: f64) -> Vec<DVec3> {
    let at = |s: f64| {
        let mut acc = 0.0;
        for w in points.windows(2) {
            let len = w[0].distance(w[1]);
            if acc + len >= s {
                let f = if len > 0.0 {
                    ((s - acc) / len).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                return w[0].lerp(w[1], f);
            }
            acc += len;
        }
        points.last().copied().unwrap_or(DVec3::ZERO)
    };
    let mut out = vec![at(a)];
    let mut acc = 0.0;
    for (i, &p) in points.iter().enumerate() {
        if i > 0 {
            acc += points[i - 1].distance(p);
        }
        if acc > a && acc < b {
            out.push(p);
        }
    }
    out.push(at(b));
    out
}

/// Per line, its distance to the nearest other line, capped at `cap` (lines farther apart do
/// not matter). Lines with fewer than two points count as points.
pub fn gaps_to_other_lines(lines: &[Vec<DVec3>], cap: f64) -> Vec<f64> {
    let mut segments: Vec<(u32, DVec3, DVec3)> = Vec::new();
    for (k, l) in lines.iter().enumerate() {
        if l.len() == 1 {
            segments.push((k as u32, l[0], l[0]));
        }
        for w in l.windows(2) {
            segments.push((k as u32, w[0], w[1]));
        }
    }
    let boxes: Vec<Aabb> = segments
        .iter()
        .map(|&(_, a, b)| Aabb::from_points(&[a, b]))
        .collect();
    let bvh = Bvh::build(&boxes);
    // Nearest other-line segment by a best-first BVH search from the segment's midpoint: for a
    // segment of length L, `distance + L/2` bounds the distance from the midpoint to the other
    // segment (hence to its box) from above, so it is a valid search key, and it orders the
    // candidates like the distance itself. Dense bundles stay cheap: the bound shrinks fast.
    let per_segment: Vec<f64> = segments
        .par_iter()
        .map(|&(k, a, b)| {
            let mid = 0.5 * (a + b);
            let half = 0.5 * a.distance(b);
            let limit = (cap + half) * (cap + half);
            bvh.nearest(mid, limit, |j| {
                let (l, c, d) = segments[j as usize];
                if l == k {
                    f64::INFINITY
                } else {
                    (segment_distance(a, b, c, d) + half).powi(2)
                }
            })
            .map_or(cap, |(_, key)| (key.sqrt() - half).clamp(0.0, cap))
        })
        .collect();
    let mut gaps = vec![cap; lines.len()];
    for (&(k, _, _), g) in segments.iter().zip(per_segment) {
        let slot = &mut gaps[k as usize];
        *slot = slot.min(g);
    }
    gaps
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distances_match_geometry() {
        let d = segment_distance(
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(0.5, 1.0, 2.0),
            DVec3::new(0.5, -1.0, 2.0),
        );
        assert!((d - 2.0).abs() < 1e-15);
        // Parallel, offset.
        let d = segment_distance(
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(3.0, 1.0, 0.0),
            DVec3::new(4.0, 1.0, 0.0),
        );
        assert!((d - 5f64.sqrt()).abs() < 1e-15);
        // Degenerate to points.
        let d = segment_distance(
            DVec3::ZERO,
            DVec3::ZERO,
            DVec3::new(0.0, 3.0, 4.0),
            DVec3::new(0.0, 3.0, 4.0),
        );
        assert_eq!(d, 5.0);
        // Crossing.
        let d = segment_distance(
            DVec3::new(-1.0, 0.0, 0.0),
            DVec3::X,
            DVec3::new(0.0, -1.0, 0.0),
            DVec3::Y,
        );
        assert_eq!(d, 0.0);
    }

    #[test]
    fn gaps_are_the_nearest_other_line() {
        let line = |x: f64| vec![DVec3::new(x, 0.0, 0.0), DVec3::new(x, 0.0, 10.0)];
        let gaps = gaps_to_other_lines(&[line(0.0), line(1.0), line(3.5), line(100.0)], 5.0);
        assert_eq!(gaps, vec![1.0, 1.0, 2.5, 5.0]);
    }

    #[test]
    fn surface_fit_trims_shallow_ends() {
        let pts = vec![DVec3::ZERO, DVec3::new(0.0, 0.0, 10.0)];
        // Depth of a line across a slab 0 <= z <= 10.
        let slab = |p: DVec3| p.z.min(10.0 - p.z);
        let (t, r) = surface_fit(&pts, 1.0, slab).unwrap();
        assert_eq!(r, 1.0);
        let (a, b) = (t[0].z, t.last().unwrap().z);
        assert!((FIT_MARGIN + 0.0625..FIT_MARGIN + 0.2).contains(&a), "{a}");
        // Sphere tracing evaluates far fewer points than a uniform h-sampling would (160).
        let calls = std::cell::Cell::new(0);
        surface_fit(&pts, 1.0, |p| {
            calls.set(calls.get() + 1);
            slab(p)
        });
        assert!(calls.get() < 60, "{}", calls.get());
        assert!(
            (FIT_MARGIN + 0.0625..FIT_MARGIN + 0.2).contains(&(10.0 - b)),
            "{b}"
        );
        // A thin slab forces a smaller radius, still clear of the surface.
        let thin = |p: DVec3| 0.1 * slab(p);
        let (t, r) = surface_fit(&pts, 1.0, thin).unwrap();
        assert!(r < 0.5 / FIT_MARGIN && r > 0.1, "{r}");
        assert!(t.iter().all(|&p| thin(p) > r));
        assert!(surface_fit(&pts, 1.0, |_| -1.0).is_none());
    }

    #[test]
    fn cutting_a_polyline_interpolates_its_ends() {
        let pts: Vec<DVec3> = (0..=4).map(|i| DVec3::new(i as f64, 0.0, 0.0)).collect();
        let c = cut_polyline(&pts, 0.5, 2.5);
        let xs: Vec<f64> = c.iter().map(|p| p.x).collect();
        assert_eq!(xs, vec![0.5, 1.0, 2.0, 2.5]);
        let arc = arc_lengths(&pts);
        assert_eq!(point_at(&pts, &arc, 2.25), DVec3::new(2.25, 0.0, 0.0));
        assert_eq!(point_at(&pts, &arc, 9.0), DVec3::new(4.0, 0.0, 0.0));
        assert_eq!(point_at(&pts, &arc, -1.0), DVec3::ZERO);
    }
}
