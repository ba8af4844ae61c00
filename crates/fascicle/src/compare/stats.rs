//! Summaries of angles and lengths as the DTI literature reports them.

use serde::Serialize;

use crate::geom::polyline::median_of_sorted;
use crate::trace::metrics::Summary;

/// Angles between tract tangents and a fibre field (degrees, folded to 0-90).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AngleSummary {
    /// Number of angles.
    pub points: usize,
    pub mean_deg: f64,
    pub median_deg: f64,
    /// 90th percentile (nearest rank).
    pub p90_deg: f64,
    /// Shares (0-1) of the angles within 10, 20 and 30 degrees.
    pub within_10: f64,
    pub within_20: f64,
    pub within_30: f64,
}

impl AngleSummary {
    /// The summary of `angles` (NaN values left out); `None` when none is left.
    pub fn of(angles: impl IntoIterator<Item = f64>) -> Option<AngleSummary> {
        let mut a: Vec<f64> = angles.into_iter().filter(|v| !v.is_nan()).collect();
        if a.is_empty() {
            return None;
        }
        a.sort_by(f64::total_cmp);
        let n = a.len() as f64;
        let share = |limit: f64| a.iter().filter(|&&v| v <= limit).count() as f64 / n;
        Some(AngleSummary {
            points: a.len(),
            mean_deg: a.iter().sum::<f64>() / n,
            median_deg: median_of_sorted(&a),
            p90_deg: a[((0.9 * n).ceil() as usize).clamp(1, a.len()) - 1],
            within_10: share(10.0),
            within_20: share(20.0),
            within_30: share(30.0),
        })
    }
}

/// Mean, median, sample standard deviation and range of some values (mm or degrees).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Spread {
    pub count: usize,
    pub mean: f64,
    pub median: f64,
    pub sd: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    /// The spread of `values` (NaN left out); `None` when none is left.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Option<Spread> {
        let mut v: Vec<f64> = values.into_iter().filter(|x| !x.is_nan()).collect();
        v.sort_by(f64::total_cmp);
        let s = Summary::of(&v)?;
        Some(Spread {
            count: v.len(),
            mean: s.mean,
            median: median_of_sorted(&v),
            sd: s.sd,
            min: s.min,
            max: s.max,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_summary_counts_shares_and_ranks() {
        let s = AngleSummary::of([5.0, 15.0, 25.0, 35.0, f64::NAN]).unwrap();
        assert_eq!(s.points, 4);
        assert_eq!(s.mean_deg, 20.0);
        assert_eq!(s.median_deg, 20.0);
        assert_eq!(s.p90_deg, 35.0);
        assert_eq!((s.within_10, s.within_20, s.within_30), (0.25, 0.5, 0.75));
        assert!(AngleSummary::of([f64::NAN]).is_none());
    }

    #[test]
    fn spread_has_the_sample_sd() {
        let s = Spread::of([1.0, 2.0, 3.0]).unwrap();
        assert_eq!(
            (s.mean, s.median, s.sd, s.min, s.max),
            (2.0, 2.0, 1.0, 1.0, 3.0)
        );
    }
}
