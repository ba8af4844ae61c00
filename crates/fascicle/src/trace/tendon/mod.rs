//! Tendon and belly: which tets of a whole muscle are tendon, from the cross-sections of the
//! solved field along its traced fibres.
//!
//! The level sets of the potential are the muscle's cross-sections along its fibres. Over
//! bins of the potential (scaled to 0-1), the tets give each bin's volume and the traced
//! fascicles the fibres' length through it (the median over the lines that cross it); their
//! quotient is the bin's cross-section. (The co-area formula, `∫ |∇s| dV` over the bin, gives
//! the area of the discrete level set instead; on the biceps-whole phantom both agree within
//! a few percent, so either would do.) The flux through every level is the same, so the
//! potential falls fastest where the section is smallest: a thin tendon spans many bins, and
//! the junction is resolved finely.
//!
//! An end is thin when, from the origin or the insertion inwards, its bins stay under
//! `area_fraction` of the belly's area (the largest area, averaged over five bins), and that
//! thin run is a tendon only when it is a cord: at least `min_aspect` times longer than its
//! mean diameter (a fusiform muscle's tapering tip is not). The tendon's own section is the
//! median area over the thin run; the musculotendinous junction is where, walking in from
//! the end, the section first exceeds `junction_factor` times it (the belly's taper begins).
//! Tets an attachment encloses (every corner at the end's potential: a tendon that the
//! attachment wraps) are tendon too. Tets whose centroid potential lies in a tendon run are
//! tendon; the rest, between the two junctions, is the belly, and a fascicle's muscle length
//! is the part of it whose potential lies in the belly's range.
//!
//! Levels hold every head at once: where two heads' tendons are at one level their areas add,
//! and where one head's tendon meets the other's belly at a level, that level is belly. Cost:
//! O(tets + points + lines x bins), over an even subset of at most 2000 lines.

use glam::DVec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub mod given;

use super::{Fascicle, Fascicles, Termination};
use crate::field::Field;
use crate::geom::polyline::median_of_sorted;

/// How tendon is told from belly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TendonOptions {
    /// Levels whose cross-section is under this share of the belly's are thin (0-1).
    pub area_fraction: f64,
    /// A thin end is tendon when its length is at least this many mean diameters.
    pub min_aspect: f64,
    /// The musculotendinous junction: where, walking in from a tendon's end, the
    /// cross-section first exceeds this many times the tendon's own (its median over the thin
    /// end).
    pub junction_factor: f64,
    /// Bins over the potential range.
    pub bins: usize,
}

impl Default for TendonOptions {
    /// Thin under 10% of the belly's cross-section, a cord at least two diameters long, the
    /// junction where the section reaches 1.5 times the tendon's, 200 bins (human tendons: 1-5% of their belly's section, tens of diameters long).
    fn default() -> Self {
        TendonOptions {
            area_fraction: 0.1,
            min_aspect: 2.0,
            junction_factor: 1.5,
            bins: 200,
        }
    }
}

impl TendonOptions {
    /// Checks the options: `area_fraction` in (0, 1), `min_aspect` finite and ≥ 0, `bins`
    /// 10-100,000.
    pub fn validate(&self) -> crate::Result<()> {
        use crate::options::OptionName;
        if !(self.area_fraction > 0.0 && self.area_fraction < 1.0) {
            return Err(crate::Error::option(
                OptionName::TendonFraction,
                format!(
                    "must lie between 0 and 1 (a share of the belly's cross-section), not {}",
                    self.area_fraction
                ),
            ));
        }
        if !(self.min_aspect.is_finite() && self.min_aspect >= 0.0) {
            return Err(crate::Error::option(
                OptionName::Tendon,
                format!(
                    "the cord aspect must be a number ≥ 0, not {}",
                    self.min_aspect
                ),
            ));
        }
        if !(self.junction_factor.is_finite() && self.junction_factor > 1.0) {
            return Err(crate::Error::option(
                OptionName::Tendon,
                format!(
                    "the junction factor must be a number > 1, not {}",
                    self.junction_factor
                ),
            ));
        }
        if !(10..=100_000).contains(&self.bins) {
            return Err(crate::Error::option(
                OptionName::Tendon,
                format!("the potential bins must be 10-100000, not {}", self.bins),
            ));
        }
        Ok(())
    }
}

/// What one end of the muscle holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TendonEnd {
    /// True when the end is tendon.
    pub tendon: bool,
    /// The tendon's length along the fibres from the attachment to the junction (mm), and
    /// its cross-section (mm², the median over the thin end) and diameter (mm, of a circle of
    /// that area); 0 when the end is not tendon.
    pub length_mm: f64,
    pub area_mm2: f64,
    pub diameter_mm: f64,
    /// The length along the fibres (mm) of the thin end: the bins under the area fraction
    /// (the tendon and the belly's taper into it).
    pub thin_length_mm: f64,
    /// The end's smallest cross-section over the belly's.
    pub min_area_share: f64,
    /// The volume (mm³) at the end's potential: tets the attachment encloses, as when it
    /// wraps a whole tendon; tendon.
    pub enclosed_mm3: f64,
    /// Why it is or is not tendon.
    pub why: String,
}

/// What [`classify_tendon`] found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TendonReport {
    pub options: TendonOptions,
    /// The belly's cross-section (mm²).
    pub belly_area_mm2: f64,
    pub origin: TendonEnd,
    pub insertion: TendonEnd,
    /// The belly's potential range (low, high), in the field's potential.
    pub belly_potential: [f64; 2],
    pub tendon_tets: usize,
    /// The tendon's share of the muscle's volume.
    pub tendon_volume_share: f64,
    /// The belly's volume (mm³).
    pub belly_volume_mm3: f64,
}

/// Tendon or belly, per tet.
#[derive(Debug, Clone, PartialEq)]
pub struct Tendon {
    pub is_tendon: Vec<bool>,
    pub report: TendonReport,
}

/// How a fascicle's muscle length is measured: within the belly's potential range (the
/// thin ends found by [`classify_tendon`]), or as measured against a given tendon
/// ([`given::GivenTendon`]) per line.
#[derive(Debug, Clone, PartialEq)]
pub enum Belly {
    /// The belly's potential range (low, high).
    Potential([f64; 2]),
    /// Every line's muscle arc length, in the order of the lines.
    Measured(std::sync::Arc<given::MuscleArcs>),
}

impl Belly {
    /// The muscle length from the first point to each point of line number `index`.
    pub fn muscle_arc_length(&self, index: usize, line: &Fascicle) -> Vec<f64> {
        match self {
            Belly::Potential(range) => muscle_arc_length(&line.points, &line.potential, *range),
            Belly::Measured(arcs) => arcs
                .0
                .get(index)
                .cloned()
                .unwrap_or_else(|| line.arc_length.clone()),
        }
    }

    /// The muscle length of every line of `fascicles` (those this was measured for), in order.
    pub fn muscle_lengths(&self, fascicles: &Fascicles) -> Vec<f64> {
        fascicles
            .lines
            .par_iter()
            .enumerate()
            .map(|(i, l)| self.muscle_length(i, l))
            .collect()
    }

    /// The muscle length of line number `index`.
    pub fn muscle_length(&self, index: usize, line: &Fascicle) -> f64 {
        match self {
            Belly::Potential(range) => muscle_length(&line.points, &line.potential, *range),
            Belly::Measured(arcs) => arcs
                .0
                .get(index)
                .and_then(|a| a.last().copied())
                .unwrap_or_else(|| line.length()),
        }
    }
}

/// Tendon and belly of the tets of `field` along the `fascicles` traced in it: the regions
/// of `given` when there are any ([`given::GivenTendon`]), else the thin ends of the
/// cross-sections ([`classify_tendon`] with `options`); with how the muscle lengths are
/// measured and the warnings. Errors: a given tendon that cannot be read or covers every tet.
pub fn tendon_and_belly(
    field: &Field,
    fascicles: &Fascicles,
    options: &TendonOptions,
    given: &[given::TendonSpec],
) -> crate::Result<(Tendon, Belly, Vec<String>)> {
    if given.is_empty() {
        let t = classify_tendon(field, fascicles, options);
        let belly = Belly::Potential(t.report.belly_potential);
        return Ok((t, belly, Vec::new()));
    }
    let (t, arcs, notes) = given::GivenTendon::load(given)?.classify(field, fascicles)?;
    Ok((t, Belly::Measured(std::sync::Arc::new(arcs)), notes))
}

/// The length (mm) of the part of the polyline `points` (with their `potential`) whose
/// potential lies in `belly` (low, high), the crossings interpolated linearly: the last value
/// of [`muscle_arc_length`].
pub fn muscle_length(points: &[DVec3], potential: &[f64], belly: [f64; 2]) -> f64 {
    muscle_steps(points, potential, belly).sum()
}

/// The muscle length from the first point up to each point (0 at the first; see
/// [`muscle_length`]).
pub fn muscle_arc_length(points: &[DVec3], potential: &[f64], belly: [f64; 2]) -> Vec<f64> {
    let mut arc = Vec::with_capacity(points.len());
    if !points.is_empty() {
        arc.push(0.0);
    }
    let mut s = 0.0;
    for step in muscle_steps(points, potential, belly) {
        s += step;
        arc.push(s);
    }
    arc
}

/// The belly's length of each segment of the polyline.
fn muscle_steps<'a>(
    points: &'a [DVec3],
    potential: &'a [f64],
    belly: [f64; 2],
) -> impl Iterator<Item = f64> + 'a {
    let [lo, hi] = belly;
    points
        .windows(2)
        .zip(potential.windows(2))
        .map(move |(p, u)| (p[1] - p[0]).length() * share_inside(u[0], u[1], lo, hi))
}

/// The share of the segment from potential `a` to `b` (linear along it) within `[lo, hi]`.
fn share_inside(a: f64, b: f64, lo: f64, hi: f64) -> f64 {
    let (x, y) = if a <= b { (a, b) } else { (b, a) };
    if y - x <= 0.0 {
        return f64::from(u8::from(x >= lo && x <= hi));
    }
    ((y.min(hi) - x.max(lo)) / (y - x)).clamp(0.0, 1.0)
}

/// The cross-section profile over the scaled potential.
struct Profile {
    /// Area (mm²), volume (mm³) and the fibres' length through it (mm), per bin.
    area: Vec<f64>,
    volume: Vec<f64>,
    length: Vec<f64>,
}

impl Profile {
    /// The volume per bin from the tets (but those an attachment encloses, `enclosed`), the
    /// fibres' length through each bin as the median over `lines` (those that cross it), and
    /// their quotient, the area.
    fn of(
        field: &Field,
        enclosed: &[Option<bool>],
        lines: &[&Fascicle],
        lo: f64,
        span: f64,
        bins: usize,
    ) -> Profile {
        let mesh = &field.mesh;
        let parts: Vec<(usize, f64)> = (0..mesh.tets.len())
            .into_par_iter()
            .filter(|&t| enclosed[t].is_none())
            .flat_map_iter(|t| {
                let (a, b) = scaled_range(field, t, lo, span);
                let volume = mesh.tet_volume(t).abs();
                spread(a, b, bins)
                    .into_iter()
                    .map(move |(bin, w)| (bin, w * volume))
            })
            .collect();
        let mut volume = vec![0.0; bins];
        for (bin, v) in parts {
            volume[bin] += v;
        }
        let per_line: Vec<Vec<f64>> = lines
            .par_iter()
            .map(|l| {
                let mut out = vec![0.0; bins];
                for (p, u) in l.points.windows(2).zip(l.potential.windows(2)) {
                    let length = (p[1] - p[0]).length();
                    let (a, b) = ((u[0] - lo) / span, (u[1] - lo) / span);
                    for (bin, w) in spread(a.min(b), a.max(b), bins) {
                        out[bin] += w * length;
                    }
                }
                out
            })
            .collect();
        let length: Vec<f64> = (0..bins)
            .map(|b| {
                let mut v: Vec<f64> = per_line.iter().map(|l| l[b]).filter(|&x| x > 0.0).collect();
                v.sort_by(f64::total_cmp);
                if v.is_empty() {
                    0.0
                } else {
                    median_of_sorted(&v)
                }
            })
            .collect();
        let area = volume
            .iter()
            .zip(&length)
            .map(|(&v, &l)| if l > 0.0 { v / l } else { 0.0 })
            .collect();
        Profile {
            area,
            volume,
            length,
        }
    }

    /// The largest area, averaged over five bins.
    fn belly_area(&self) -> f64 {
        let n = self.area.len();
        (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(2), (i + 3).min(n));
                self.area[a..b].iter().sum::<f64>() / (b - a) as f64
            })
            .fold(0.0, f64::max)
    }

    /// The end run of bins under `limit`, from bin 0 up (`reverse` false) or from the last
    /// down: how many bins from the end it reaches, the fibres' length through it, its volume
    /// and its smallest area. Empty bins and up to `bins / 50` bins over the limit right at
    /// the end (the tets that touch the attachment, through which the fibres' length is
    /// short) belong to the run when thin bins follow them.
    fn thin_run(&self, limit: f64, reverse: bool) -> (usize, f64, f64, f64) {
        let n = self.area.len();
        let at = |i: usize| if reverse { n - 1 - i } else { i };
        let lead = n / 50;
        let (mut reach, mut length, mut volume, mut smallest) = (0, 0.0, 0.0, f64::INFINITY);
        let mut thin_seen = false;
        for i in 0..n {
            let b = at(i);
            let empty = self.volume[b] <= 0.0 || self.length[b] <= 0.0;
            let thin = !empty && self.area[b] < limit;
            if !thin && !empty && (thin_seen || i >= lead) {
                break;
            }
            if empty && thin_seen {
                break;
            }
            length += if empty { 0.0 } else { self.length[b] };
            volume += self.volume[b];
            if thin {
                thin_seen = true;
                smallest = smallest.min(self.area[b]);
                reach = i + 1;
            }
        }
        if !thin_seen {
            return (0, 0.0, 0.0, f64::INFINITY);
        }
        (reach, length, volume, smallest)
    }

    /// The tendon within the thin end run of `reach` bins (from the high end when `reverse`):
    /// its cross-section (the median area of the run's bins) and, walking in from the end,
    /// the bins and length up to the first bin whose area exceeds `factor` times it (the
    /// junction; the leading bins at the attachment, where the fibres' length is short, do
    /// not stop the walk).
    fn junction(&self, reach: usize, reverse: bool, factor: f64) -> (f64, usize, f64) {
        let n = self.area.len();
        let at = |i: usize| if reverse { n - 1 - i } else { i };
        let filled = |b: usize| self.volume[b] > 0.0 && self.length[b] > 0.0;
        let mut areas: Vec<f64> = (0..reach)
            .map(at)
            .filter(|&b| filled(b))
            .map(|b| self.area[b])
            .collect();
        if areas.is_empty() {
            return (0.0, 0, 0.0);
        }
        areas.sort_by(f64::total_cmp);
        let area = median_of_sorted(&areas);
        let lead = n / 50;
        let (mut bins, mut length, mut inside) = (0, 0.0, false);
        for i in 0..reach {
            let b = at(i);
            if !filled(b) {
                continue;
            }
            let wide = self.area[b] > factor * area;
            if wide && (inside || i >= lead) {
                break;
            }
            inside |= !wide;
            bins = i + 1;
            length += self.length[b];
        }
        (area, bins, length)
    }
}

/// The smallest and largest scaled potential of tet `t`'s corners.
fn scaled_range(field: &Field, t: usize, lo: f64, span: f64) -> (f64, f64) {
    let s = field.mesh.tets[t].map(|n| (field.potential[n as usize] - lo) / span);
    (
        s.iter().copied().fold(f64::INFINITY, f64::min),
        s.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    )
}

/// Scaled potentials within this of an end's value are that end's.
const END_TOLERANCE: f64 = 1e-6;

/// The end (false: low, true: high) whose potential every corner of tet `t` has: a tet an
/// attachment encloses (a tendon that `auto` or a painted region wraps), through which no
/// fascicle runs.
fn enclosed_end(field: &Field, t: usize, lo: f64, span: f64) -> Option<bool> {
    let (a, b) = scaled_range(field, t, lo, span);
    if b <= END_TOLERANCE {
        Some(false)
    } else if a >= 1.0 - END_TOLERANCE {
        Some(true)
    } else {
        None
    }
}

/// The bins a tet spanning scaled potentials `[a, b]` overlaps, with the share of the span in
/// each.
fn spread(a: f64, b: f64, bins: usize) -> Vec<(usize, f64)> {
    let bin = |s: f64| ((s * bins as f64) as usize).min(bins - 1);
    if (b - a).is_nan() || b - a <= 1e-12 {
        return vec![(bin(0.5 * (a + b)), 1.0)];
    }
    let (first, last) = (bin(a), bin(b));
    (first..=last)
        .map(|k| {
            let (lo, hi) = (k as f64 / bins as f64, (k + 1) as f64 / bins as f64);
            (k, ((b.min(hi) - a.max(lo)) / (b - a)).max(0.0))
        })
        .filter(|&(_, w)| w > 0.0)
        .collect()
}

/// At most about this many fascicles give the profile's lengths.
const PROFILE_LINES: usize = 2000;

/// The verdict on one end of the profile (the high-potential end when `reverse`): whether it
/// is tendon and why, and how many of the profile's bins it takes.
fn judge_end(
    profile: &Profile,
    belly: f64,
    enclosed_mm3: f64,
    reverse: bool,
    options: &TendonOptions,
) -> (TendonEnd, usize) {
    let limit = options.area_fraction * belly;
    let (count, length, volume, smallest) = profile.thin_run(limit, reverse);
    let diameter = if length > 0.0 {
        2.0 * (volume / length / std::f64::consts::PI).sqrt()
    } else {
        0.0
    };
    let share = if count > 0 { smallest / belly } else { 1.0 };
    let cord = count > 0 && length >= options.min_aspect * diameter;
    let tendon = cord || enclosed_mm3 > 0.0;
    let wrapped = if enclosed_mm3 > 0.0 {
        format!("the attachment encloses {enclosed_mm3:.0} mm³ (tendon); then ")
    } else {
        String::new()
    };
    let why = wrapped
        + &if count == 0 {
            format!(
                "its cross-section stays above {:.0}% of the belly's",
                100.0 * options.area_fraction
            )
        } else if cord {
            format!(
                "under {:.0}% of the belly's cross-section for {length:.1} mm, a cord \
                 {diameter:.1} mm across",
                100.0 * options.area_fraction
            )
        } else {
            format!(
                "thin for {length:.1} mm at {diameter:.1} mm across: a taper, not a cord of \
             {} diameters",
                options.min_aspect
            )
        };
    let (area, kept, tendon_length) = if cord {
        profile.junction(count, reverse, options.junction_factor)
    } else {
        (0.0, 0, 0.0)
    };
    let why = if cord {
        format!(
            "{why}; the tendon, {tendon_length:.1} mm of {area:.1} mm², ends where the \
             section exceeds {} times its own",
            options.junction_factor
        )
    } else {
        why
    };
    (
        TendonEnd {
            tendon,
            length_mm: tendon_length,
            area_mm2: area,
            diameter_mm: 2.0 * (area / std::f64::consts::PI).sqrt(),
            thin_length_mm: if count > 0 { length } else { 0.0 },
            min_area_share: share,
            enclosed_mm3,
            why,
        },
        kept,
    )
}

/// Classifies every tet of `field` as tendon or belly from its traced `fascicles` (those that
/// reached the insertion; see the module documentation).
pub fn classify_tendon(field: &Field, fascicles: &Fascicles, options: &TendonOptions) -> Tendon {
    let (lo, hi) = field
        .potential
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &u| {
            (a.min(u), b.max(u))
        });
    let span = (hi - lo).max(1e-300);
    let bins = options.bins.max(10);
    let complete: Vec<&Fascicle> = fascicles
        .lines
        .iter()
        .filter(|l| l.termination == Termination::ReachedInsertion)
        .collect();
    // An even subset is enough for the median length per bin, and keeps the cost and memory
    // (bins per line) bounded on runs of 250,000 lines.
    let stride = complete.len().div_ceil(PROFILE_LINES).max(1);
    let lines: Vec<&Fascicle> = complete.into_iter().step_by(stride).collect();
    let ends: Vec<Option<bool>> = (0..field.mesh.tets.len())
        .into_par_iter()
        .map(|t| enclosed_end(field, t, lo, span))
        .collect();
    let profile = Profile::of(field, &ends, &lines, lo, span, bins);
    let belly = profile.belly_area();
    // The origin lies at the high potential when the fibre sign is 1.
    let origin_high = field.fiber_sign() > 0.0;
    let mut enclosed = [0.0f64; 2];
    for (t, end) in ends.iter().enumerate() {
        if let Some(high) = end {
            enclosed[usize::from(*high)] += field.mesh.tet_volume(t).abs();
        }
    }
    let end = |reverse: bool| {
        judge_end(
            &profile,
            belly,
            enclosed[usize::from(reverse)],
            reverse,
            options,
        )
    };
    let (mut low_end, mut low_bins) = end(false);
    let (mut high_end, mut high_bins) = end(true);
    if low_bins + high_bins >= bins {
        // The two tendons would meet: no belly between them, so no tendon either.
        for e in [&mut low_end, &mut high_end] {
            e.tendon = e.enclosed_mm3 > 0.0;
            e.length_mm = 0.0;
            e.why = format!(
                "{}; but the thin ends meet, leaving no belly: not tendon",
                e.why
            );
        }
        (low_bins, high_bins) = (0, 0);
    }
    let s_lo = low_bins as f64 / bins as f64;
    let s_hi = 1.0 - high_bins as f64 / bins as f64;
    let mesh = &field.mesh;
    let is_tendon: Vec<bool> = (0..mesh.tets.len())
        .into_par_iter()
        .map(|t| {
            if ends[t].is_some() {
                return true;
            }
            let s = mesh.tets[t]
                .iter()
                .map(|&n| (field.potential[n as usize] - lo) / span)
                .sum::<f64>()
                / 4.0;
            s < s_lo || s > s_hi
        })
        .collect();
    let total: f64 = (0..mesh.tets.len()).map(|t| mesh.tet_volume(t).abs()).sum();
    let tendon_volume: f64 = (0..mesh.tets.len())
        .filter(|&t| is_tendon[t])
        .map(|t| mesh.tet_volume(t).abs())
        .sum();
    let (origin, insertion) = if origin_high {
        (high_end, low_end)
    } else {
        (low_end, high_end)
    };
    let report = TendonReport {
        options: *options,
        belly_area_mm2: belly,
        origin,
        insertion,
        belly_potential: [lo + s_lo * span, lo + s_hi * span],
        tendon_tets: is_tendon.iter().filter(|&&t| t).count(),
        tendon_volume_share: if total > 0.0 && tendon_volume > 0.0 {
            tendon_volume / total
        } else {
            0.0
        },
        belly_volume_mm3: total - tendon_volume,
    };
    Tendon { is_tendon, report }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::{compute, InputInfo, RunConfig};
    use crate::surface::phantom::{phantom, PhantomKind, PhantomOptions};
    use crate::Silent;

    fn computed(kind: PhantomKind, groups: bool) -> crate::pipeline::Computed {
        let mut surface = phantom(kind, &PhantomOptions::default()).unwrap();
        if !groups {
            surface.face_groups = vec![0; surface.len()];
            surface.groups = vec![crate::surface::UNNAMED_GROUP.to_string()];
        }
        let mut config = RunConfig::default();
        config.trace.seeds = 100;
        config.metrics.coverage_samples = 64;
        let input = InputInfo::of(&surface, "test", "phantom", 1.0, vec![]);
        compute(&surface, input, &config, &Silent).unwrap()
    }

    fn field_of(kind: PhantomKind, groups: bool) -> (Field, Fascicles) {
        let c = computed(kind, groups);
        (c.field, c.fascicles)
    }

    /// The length of the part of `points` with `z` in `(lo, hi)`, the crossings interpolated.
    fn length_between(points: &[DVec3], lo: f64, hi: f64) -> f64 {
        points
            .windows(2)
            .map(|p| (p[1] - p[0]).length() * share_inside(p[0].z, p[1].z, lo, hi))
            .sum()
    }

    #[test]
    fn the_whole_biceps_muscle_lengths_are_its_built_bellys() {
        use crate::surface::phantom::biceps_whole::{DISTAL_JUNCTION_Z, PROXIMAL_JUNCTION_Z};
        let c = computed(PhantomKind::BicepsWhole, true);
        let t = c.report.tendon.as_ref().unwrap();
        eprintln!("{t:#?}");
        let (lo, hi) = (DISTAL_JUNCTION_Z, PROXIMAL_JUNCTION_Z);
        let (mut ratios, mut muscles) = (Vec::new(), Vec::new());
        for l in &c.fascicles.lines {
            if l.termination != Termination::ReachedInsertion {
                continue;
            }
            let built = length_between(&l.points, lo, hi);
            let muscle = muscle_length(&l.points, &l.potential, t.belly_potential);
            ratios.push(muscle / built);
            muscles.push(muscle);
        }
        let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
        let worst = ratios.iter().map(|r| (r - 1.0).abs()).fold(0.0, f64::max);
        eprintln!(
            "muscle / built belly: mean {mean:.4}, worst {worst:.4} over {}",
            ratios.len()
        );
        assert!(ratios.len() >= 99, "{}", ratios.len());
        assert!((mean - 1.0).abs() < 0.03 && worst < 0.03, "{mean} {worst}");
        // The tendons, from where the lines end on the tip groups (the last 4 mm) to the
        // junctions: the heads' 25.5-29.5 mm, the distal one 31-35 mm.
        let (o, i) = (&t.origin, &t.insertion);
        assert!(
            o.tendon && o.length_mm > 25.0 && o.length_mm < 30.0,
            "{o:#?}"
        );
        assert!(
            i.tendon && i.length_mm > 30.5 && i.length_mm < 35.5,
            "{i:#?}"
        );
        let m = c.report.fascicles.muscle_length_mm.unwrap();
        let mean = muscles.iter().sum::<f64>() / muscles.len() as f64;
        assert!(
            (m.mean - mean).abs() < 1e-9 * mean,
            "the report measures {} not {mean}",
            m.mean
        );
        let total = c.report.fascicles.length_mm.unwrap();
        assert!(m.mean < total.mean - 40.0, "{m:?} {total:?}");
    }

    #[test]
    fn segment_shares_inside_a_range() {
        assert_eq!(share_inside(0.0, 1.0, 0.25, 0.75), 0.5);
        assert_eq!(share_inside(1.0, 0.0, 0.5, 2.0), 0.5);
        assert_eq!(share_inside(0.3, 0.3, 0.0, 1.0), 1.0);
        assert_eq!(share_inside(2.0, 3.0, 0.0, 1.0), 0.0);
    }

    #[test]
    fn spread_conserves_the_weight() {
        let s = spread(0.101, 0.349, 10);
        assert_eq!(s.first().unwrap().0, 1);
        assert_eq!(s.last().unwrap().0, 3);
        assert!((s.iter().map(|x| x.1).sum::<f64>() - 1.0).abs() < 1e-12);
        assert_eq!(spread(0.5, 0.5, 10), vec![(5, 1.0)]);
    }

    #[test]
    fn the_cylinder_has_an_exact_constant_section_and_no_tendon() {
        let (field, lines) = field_of(PhantomKind::Cylinder, true);
        let t = classify_tendon(&field, &lines, &TendonOptions::default());
        let r = &t.report;
        eprintln!("{r:#?}");
        assert_eq!(r.tendon_tets, 0);
        assert!(!r.origin.tendon && !r.insertion.tendon);
        // Every level is a disc of the cylinder's radius.
        use crate::surface::phantom::cylinder::RADIUS;
        let disc = std::f64::consts::PI * RADIUS * RADIUS;
        assert!(
            (r.belly_area_mm2 / disc - 1.0).abs() < 0.005,
            "{}",
            r.belly_area_mm2
        );
        assert_eq!(
            (r.origin.min_area_share, r.insertion.min_area_share),
            (1.0, 1.0)
        );
    }

    #[test]
    fn no_complete_fascicle_gives_no_tendon() {
        let (field, mut lines) = field_of(PhantomKind::Cylinder, true);
        lines.lines.clear();
        let t = classify_tendon(&field, &lines, &TendonOptions::default());
        assert_eq!(t.report.tendon_tets, 0);
        assert!(t.is_tendon.iter().all(|&x| !x));
        assert_eq!(t.report.belly_potential, [0.0, 1.0]);
    }

    #[test]
    fn the_spindle_tapers_but_has_no_tendon() {
        let (field, lines) = field_of(PhantomKind::Spindle, true);
        let r = classify_tendon(&field, &lines, &TendonOptions::default()).report;
        eprintln!("{r:#?}");
        assert_eq!(r.tendon_tets, 0, "{r:#?}");
    }

    #[test]
    fn the_whole_biceps_has_its_three_tendons() {
        use crate::surface::phantom::biceps_whole::{DISTAL_TIP_Z, PROXIMAL_TIP_Z, TENDON_LENGTH};
        for groups in [false, true] {
            let (field, lines) = field_of(PhantomKind::BicepsWhole, groups);
            let t = classify_tendon(&field, &lines, &TendonOptions::default());
            let r = &t.report;
            eprintln!("groups {groups}: {r:#?}");
            let centroid = |k: usize| field.mesh.corners(k).iter().sum::<DVec3>() / 4.0;
            let tendon_where = |keep: &dyn Fn(DVec3) -> bool| {
                (0..field.mesh.tets.len())
                    .filter(|&k| keep(centroid(k)))
                    .map(|k| t.is_tendon[k])
                    .collect::<Vec<bool>>()
            };
            let share =
                |v: Vec<bool>| v.iter().filter(|&&x| x).count() as f64 / v.len().max(1) as f64;
            let long = share(tendon_where(&|c| {
                c.z > PROXIMAL_TIP_Z - TENDON_LENGTH && c.x < 0.0
            }));
            let short = share(tendon_where(&|c| {
                c.z > PROXIMAL_TIP_Z - TENDON_LENGTH && c.x > 0.0
            }));
            let distal = share(tendon_where(&|c| c.z < DISTAL_TIP_Z + TENDON_LENGTH));
            let middle = share(tendon_where(&|c| c.z > 60.0 && c.z < 160.0));
            eprintln!("groups {groups}: tendon shares long {long:.3} short {short:.3} distal {distal:.3} middle {middle:.3}");
            assert!(r.origin.tendon && r.insertion.tendon, "{r:#?}");
            assert!(
                long > 0.8 && short > 0.8 && distal > 0.9,
                "{long} {short} {distal}"
            );
            assert_eq!(middle, 0.0);
        }
    }
}
