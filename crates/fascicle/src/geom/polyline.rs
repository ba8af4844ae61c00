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

/// The distance from `p` to the segment `a`-`b`.
fn segment_distance(p: DVec3, a: DVec3, b: DVec3) -> f64 {
    let ab = b - a;
    let t = if ab.length_squared() > 0.0 {
        ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + t * ab)
}

/// The vertices of `points` to keep so that every dropped vertex lies within `tolerance` of
/// the simplified polyline (Ramer-Douglas-Peucker; the ends are always kept), in order.
/// O(n log n) for a well-spread line, O(n^2) at worst.
pub fn simplified(points: &[DVec3], tolerance: f64) -> Vec<usize> {
    let n = points.len();
    if n < 3 {
        return (0..n).collect();
    }
    let mut keep = vec![false; n];
    keep[0] = true;
    keep[n - 1] = true;
    let mut spans = vec![(0usize, n - 1)];
    while let Some((a, b)) = spans.pop() {
        let far = (a + 1..b)
            .map(|i| (i, segment_distance(points[i], points[a], points[b])))
            .max_by(|x, y| x.1.total_cmp(&y.1));
        if let Some((i, d)) = far {
            if d > tolerance {
                keep[i] = true;
                spans.push((a, i));
                spans.push((i, b));
            }
        }
    }
    (0..n).filter(|&i| keep[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simplified_lines_keep_their_ends_and_stay_within_the_tolerance() {
        let straight: Vec<DVec3> = (0..50).map(|i| DVec3::new(0.0, 0.0, i as f64)).collect();
        assert_eq!(simplified(&straight, 1e-9), [0, 49]);
        let arc: Vec<DVec3> = (0..200)
            .map(|i| {
                let a = i as f64 * 0.01;
                DVec3::new(10.0 * a.cos(), 10.0 * a.sin(), 0.0)
            })
            .collect();
        let kept = simplified(&arc, 0.01);
        assert!(kept.len() < 40 && kept.len() > 3, "{}", kept.len());
        assert_eq!((kept[0], *kept.last().unwrap()), (0, 199));
        for w in kept.windows(2) {
            for i in w[0]..w[1] {
                assert!(segment_distance(arc[i], arc[w[0]], arc[w[1]]) <= 0.01);
            }
        }
        assert_eq!(simplified(&arc[..2], 1.0), [0, 1]);
    }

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
