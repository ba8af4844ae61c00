//! Polylines (fascicles, tube centrelines): cumulative arc length.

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
