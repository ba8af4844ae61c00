//! Polylines (fascicles, tube centrelines, tracts): arc length, end directions, extents.

use glam::DVec3;

/// The arc length at every vertex of the polyline `points`: 0 at the first, then the running
/// sum of the segment lengths. O(n).
pub fn arc_lengths(points: &[DVec3]) -> Vec<f64> {
    let mut s = 0.0;
    let mut out = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        if i > 0 {
            s += points[i - 1].distance(*p);
        }
        out.push(s);
    }
    out
}

/// The length of a polyline (the sum of its segments).
pub fn polyline_length(points: &[DVec3]) -> f64 {
    points.windows(2).map(|w| w[0].distance(w[1])).sum()
}

/// The unit direction in which a polyline leaves its last point (the last segment), or at
/// the start when `at_start` (pointing away from the line); zero for fewer than two points.
pub fn end_direction(points: &[DVec3], at_start: bool) -> DVec3 {
    let n = points.len();
    if n < 2 {
        return DVec3::ZERO;
    }
    if at_start {
        (points[0] - points[1]).normalize_or_zero()
    } else {
        (points[n - 1] - points[n - 2]).normalize_or_zero()
    }
}

/// The smallest and largest of `points` projected on `axis` (infinities for no points).
pub fn extent_along<'a>(points: impl IntoIterator<Item = &'a DVec3>, axis: DVec3) -> (f64, f64) {
    points
        .into_iter()
        .map(|p| p.dot(axis))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
            (lo.min(s), hi.max(s))
        })
}

/// The median of sorted values (the mean of the middle two for an even count; NaN for none).
pub fn median_of_sorted(a: &[f64]) -> f64 {
    match a.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => a[n / 2],
        n => 0.5 * (a[n / 2 - 1] + a[n / 2]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_length_sums_the_segments_and_starts_at_zero() {
        let p = [
            DVec3::ZERO,
            DVec3::new(3.0, 4.0, 0.0),
            DVec3::new(3.0, 4.0, 2.0),
        ];
        assert_eq!(arc_lengths(&p), vec![0.0, 5.0, 7.0]);
        assert_eq!(arc_lengths(&p[..1]), vec![0.0]);
        assert!(arc_lengths(&[]).is_empty());
    }
}
