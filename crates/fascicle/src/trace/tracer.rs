//! The tracing stage: seeds, streamlines and their assembly into [`Fascicles`].
//!
//! [`trace`] checks the field, places the seeds ([`super::seeding`]), integrates one
//! streamline per seed ([`super::integrate`]) in parallel over chunks of seeds, and returns
//! the fascicles in seed order with a [`TraceReport`]. Every line depends on its seed alone
//! and the results are gathered in seed order, so the output is byte-identical for any
//! thread count. Cost: O(seeds x steps per line) after an O(n log n) set-up.

use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;

use super::integrate::{Direction, Integrator, StepControl, StepStats, Streamline};
use super::locate::{Locator, LocatorIndex};
use super::options::{SeedingMethod, TraceOptions};
use super::seeding::{area_seeds, flux_seeds, grid_seeds, volume_seeds, Seed};
use super::{Fascicle, Fascicles, Termination, TerminationCounts};
use crate::error::{Error, Result};
use crate::field::Field;
use crate::geom::polyline::arc_lengths;
use crate::geom::Aabb;
use crate::geom::Label;
use crate::options::OptionName;
use crate::progress::Progress;

/// Seeds traced per parallel task (and per progress update).
const CHUNK: usize = 64;

pub use super::options::MAX_SEEDS;

/// Memory per fascicle point (position, potential, arc length), bytes.
const BYTES_PER_POINT: u64 = 40;
/// Memory per fascicle besides its points (three vectors and the termination), bytes.
const BYTES_PER_LINE: u64 = 80;

/// What the tracing did: the parameters in effect, counts and warnings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TraceReport {
    pub seeding: SeedingMethod,
    /// Number of seeds, one fascicle each.
    pub seeds: usize,
    /// Grid seeding: the number of grid points considered (`nx * ny`).
    pub grid_points: Option<usize>,
    pub terminations: TerminationCounts,
    /// The step control in effect, mm.
    pub tolerance_mm: f64,
    pub max_segment_mm: f64,
    pub max_step_mm: f64,
    pub max_length_mm: f64,
    /// The mesh's mean edge length, mm (the scale of the defaults).
    pub mean_edge_mm: f64,
    /// Integration steps over all lines.
    pub steps: StepStats,
    /// Points over all fascicles.
    pub points: usize,
    pub warnings: Vec<String>,
}

/// Checks that `field` can be traced: a valid mesh with origin and insertion faces, one
/// finite potential and gradient per node, and a gradient that does not vanish everywhere.
pub fn check_field(field: &Field) -> Result<()> {
    let mesh = &field.mesh;
    mesh.validate()
        .map_err(|e| Error::input(format!("the field's mesh is invalid: {e}")))?;
    if mesh.tets.is_empty() {
        return Err(Error::input("the field's mesh has no tetrahedra"));
    }
    let n = mesh.nodes.len();
    if field.potential.len() != n || field.gradient.len() != n {
        return Err(Error::input(format!(
            "the field has {} potential and {} gradient values for {n} nodes",
            field.potential.len(),
            field.gradient.len()
        )));
    }
    if let Some(i) = field.potential.iter().position(|u| !u.is_finite()) {
        return Err(Error::input(format!(
            "the potential at node {i} is not finite"
        )));
    }
    if let Some(i) = field.gradient.iter().position(|g| !g.is_finite()) {
        return Err(Error::input(format!(
            "the gradient at node {i} is not finite"
        )));
    }
    if field.gradient.iter().all(|g| *g == DVec3::ZERO) {
        return Err(Error::input(
            "the field's gradient is zero everywhere: no fascicle direction (was the potential \
             solved with distinct origin and insertion values?)",
        ));
    }
    if mesh.count_label(Label::Origin) == 0 {
        return Err(Error::input(format!(
            "the mesh has no origin faces to seed fascicles on: label the origin attachment \
                 when meshing ({} such as top)",
            OptionName::Origin
        )));
    }
    if mesh.count_label(Label::Insertion) == 0 {
        return Err(Error::input(format!(
            "the mesh has no insertion faces for fascicles to end on: label the insertion \
                 attachment when meshing ({} such as bottom)",
            OptionName::Insertion
        )));
    }
    Ok(())
}

/// The step control of `options` (checked by [`TraceOptions::validate`]) on a mesh of mean
/// edge `h` and bounding-box diagonal `d`; the lengths not given default to multiples of `h`
/// and `d`. Errors when a default is not a positive length (a degenerate mesh).
pub fn step_control(options: &TraceOptions, h: f64, d: f64) -> Result<StepControl> {
    let pick = |v: Option<f64>, default: f64, option: OptionName| -> Result<f64> {
        let x = v.unwrap_or(default);
        if x.is_finite() && x > 0.0 {
            Ok(x)
        } else {
            Err(Error::input(format!(
                "the mesh (mean edge {h}, diagonal {d}) gives no positive default for {option} \
                 ({x}): set it"
            )))
        }
    };
    let tolerance = pick(options.tolerance_mm, 1e-3 * h, OptionName::TraceTolerance)?;
    let max_step = pick(options.max_step_mm, 2.0 * h, OptionName::MaxStep)?;
    let max_segment = pick(options.max_segment_mm, h, OptionName::MaxSegment)?;
    let max_length = pick(options.max_length_mm, 5.0 * d, OptionName::MaxLength)?;
    Ok(StepControl {
        tolerance,
        max_step,
        min_step: (1e-6 * h).min(max_step),
        max_segment,
        max_length,
        max_steps: options.max_steps,
        max_slide_sine: options.max_slide_angle_deg.to_radians().sin(),
    })
}

/// The number of seeds `options` asks for (checked by [`TraceOptions::validate`]), refused
/// when the fascicles would take more than the memory limit.
fn requested_seeds(options: &TraceOptions, control: &StepControl, diagonal: f64) -> Result<usize> {
    let (n, option) = match options.seeding {
        SeedingMethod::Grid => (
            options.grid[0].saturating_mul(options.grid[1]),
            OptionName::Grid,
        ),
        _ => (options.seeds, OptionName::Seeds),
    };
    let points = (diagonal / control.max_segment).ceil().min(1e12) as u64 + 3;
    let bytes = (n as u64).saturating_mul(points * BYTES_PER_POINT + BYTES_PER_LINE);
    if bytes > options.memory_limit_bytes {
        let gb = |b: u64| b as f64 / (1u64 << 30) as f64;
        return Err(Error::Limit(format!(
            "tracing {n} fascicles of up to ~{points} points each (max segment {:.3} mm) needs \
             about {:.1} GB, above the limit of {:.1} GB: lower {option}, raise {}, or raise {}",
            control.max_segment,
            gb(bytes),
            gb(options.memory_limit_bytes),
            OptionName::MaxSegment,
            OptionName::TraceMemory
        )));
    }
    Ok(n)
}

/// Where the streamline through a surface seed's start meets the plane of its origin face,
/// going upstream along the field's tangent at the start: the seed point corrected for the
/// small inward offset of the start, so the line begins exactly on its streamline. The seed
/// point itself when the field runs (nearly) parallel to the face.
fn origin_point(integrator: &Integrator, seed: &Seed) -> DVec3 {
    let (g, _) = integrator.gradient_at(seed.start, seed.tet);
    let up = g.normalize_or_zero();
    let offset = seed.normal.dot(seed.point - seed.start);
    let rate = seed.normal.dot(up);
    let t = offset / rate;
    if rate > 0.1 && t.is_finite() && t >= 0.0 {
        seed.start + up * t
    } else {
        seed.point
    }
}

/// Traces the fascicle of one seed: downstream from a surface seed, with the seed itself as
/// first point; both ways from a volume seed, joined into one line from the origin side.
fn trace_seed(integrator: &Integrator, seed: &Seed) -> (Fascicle, StepStats) {
    let down = integrator.trace(seed.start, seed.tet, Direction::Downstream);
    let (points, potential, termination, stats) = if seed.interior {
        let up = integrator.trace(seed.start, seed.tet, Direction::Upstream);
        let termination = match up.termination {
            Termination::ReachedInsertion => down.termination,
            other => other,
        };
        let stats = up.stats.plus(down.stats);
        let (mut points, mut potential) = (up.points, up.potential);
        points.reverse();
        potential.reverse();
        points.extend_from_slice(&down.points[1..]);
        potential.extend_from_slice(&down.potential[1..]);
        (points, potential, termination, stats)
    } else {
        let Streamline {
            mut points,
            mut potential,
            termination,
            stats,
        } = down;
        points[0] = origin_point(integrator, seed);
        potential[0] = integrator.potential_at(points[0], seed.tet);
        (points, potential, termination, stats)
    };
    let arc_length = arc_lengths(&points);
    (
        Fascicle {
            points,
            potential,
            arc_length,
            termination,
        },
        stats,
    )
}

/// Places the seeds of `options` (`n` of them, or the kept points of the grid).
fn place_seeds(
    field: &Field,
    locator: &Locator,
    options: &TraceOptions,
    n: usize,
    warnings: &mut Vec<String>,
) -> Result<Vec<Seed>> {
    let stream = options.random_seed;
    let seeds = match options.seeding {
        SeedingMethod::Area => area_seeds(locator, n, stream)?,
        SeedingMethod::Flux => flux_seeds(field, locator, n, stream)?,
        SeedingMethod::Volume => volume_seeds(locator, n, stream),
        SeedingMethod::Grid => {
            let [nx, ny] = options.grid;
            let seeds = grid_seeds(locator, nx, ny)?;
            if seeds.is_empty() {
                return Err(Error::input(format!(
                    "none of the {nx}x{ny} grid points falls on the origin: use a finer {} or \
                     {} area",
                    OptionName::Grid,
                    OptionName::Seeding
                )));
            }
            if seeds.len() < n {
                warnings.push(format!(
                    "{} of the {nx}x{ny} grid points fall on the origin; the others were dropped",
                    seeds.len()
                ));
            }
            seeds
        }
    };
    Ok(seeds)
}

/// Traces the fascicles of `field` as `options` asks: seeds on the origin (or through the
/// volume), one streamline of `-gradient` per seed to the insertion, in seed order.
///
/// Errors: an invalid field or mesh, no origin or insertion faces, a gradient that is zero
/// everywhere, no seeds requested, more seeds than [`MAX_SEEDS`] or than the memory limit of
/// `options` allows (the message gives the estimate and the options that change it), or
/// [`Error::Cancelled`] when `progress` asks to stop. Lines that do not reach the insertion
/// are kept, with their [`Termination`], and counted in the report's warnings.
pub fn trace(
    field: &Field,
    options: &TraceOptions,
    progress: &dyn Progress,
) -> Result<(Fascicles, TraceReport)> {
    trace_indexed(field, None, options, progress)
}

/// [`trace`] with the point-location index of `field.mesh` already built (the pipeline builds
/// it while the potential is solved), or `None` to build it here. The same fascicles and
/// report. Errors: those of [`trace`], and an index of another mesh.
pub fn trace_indexed(
    field: &Field,
    index: Option<LocatorIndex>,
    options: &TraceOptions,
    progress: &dyn Progress,
) -> Result<(Fascicles, TraceReport)> {
    let mut lines = Vec::new();
    let mut sink = |batch| {
        if let Batch::Lines(batch) = batch {
            lines.extend(batch);
        }
        Ok(())
    };
    let report = trace_batches(field, index, options, progress, usize::MAX, &mut sink)?;
    Ok((Fascicles { lines }, report))
}

/// What [`trace_in_batches`] hands on.
#[derive(Debug)]
pub enum Batch {
    /// Before the first batch, when there is more than one: the lines of at most
    /// [`PILOT_LINES`] seeds evenly spread over all of them (traced again in their batch), so
    /// that a measure of the whole set (the coverage distances) starts from bounds everywhere
    /// rather than from the first batch's corner of the origin.
    Pilot(Vec<Fascicle>),
    /// The next fascicles, in seed order.
    Lines(Vec<Fascicle>),
}

/// The most lines of a [`Batch::Pilot`].
pub const PILOT_LINES: usize = 2000;

/// [`trace`] in batches of `batch` seeds: each batch's fascicles, in seed order, go to `sink`
/// as soon as they are traced (the whole batch in parallel), so the memory of the fascicles
/// is that of one batch; a [`Batch::Pilot`] comes first when there are several batches. The
/// fascicles and the report are those of [`trace`] for any batch size. Errors: those of
/// [`trace`], and the sink's (which stop the tracing).
pub fn trace_in_batches(
    field: &Field,
    options: &TraceOptions,
    progress: &dyn Progress,
    batch: usize,
    sink: &mut (dyn FnMut(Batch) -> Result<()> + Send),
) -> Result<TraceReport> {
    trace_batches(field, None, options, progress, batch, sink)
}

/// [`trace_in_batches`] with the mesh's point-location index, if built already. A field whose
/// potential rises from the origin to the insertion (an origin potential set below the
/// insertion's) is traced as its negation, which falls, and the lines' potentials are given
/// back in the field's own values: the fibers run from the origin to the insertion whatever the
/// two potentials.
fn trace_batches(
    field: &Field,
    index: Option<LocatorIndex>,
    options: &TraceOptions,
    progress: &dyn Progress,
    batch: usize,
    sink: &mut (dyn FnMut(Batch) -> Result<()> + Send),
) -> Result<TraceReport> {
    options.validate()?;
    check_field(field)?;
    if field.fiber_sign() < 0.0 {
        let falling = field.negated();
        let mut restore = |mut b: Batch| {
            let (Batch::Pilot(lines) | Batch::Lines(lines)) = &mut b;
            for line in lines {
                line.potential.iter_mut().for_each(|u| *u = -*u);
            }
            sink(b)
        };
        return trace_falling(&falling, index, options, progress, batch, &mut restore);
    }
    trace_falling(field, index, options, progress, batch, sink)
}

/// [`trace_batches`] on a field whose potential falls from the origin to the insertion.
fn trace_falling(
    field: &Field,
    index: Option<LocatorIndex>,
    options: &TraceOptions,
    progress: &dyn Progress,
    batch: usize,
    sink: &mut (dyn FnMut(Batch) -> Result<()> + Send),
) -> Result<TraceReport> {
    let locator = match index {
        Some(index) => Locator::with_index(&field.mesh, index)?,
        None => Locator::new(&field.mesh)?,
    };
    let diagonal = Aabb::from_points(&field.mesh.nodes).diagonal();
    let control = step_control(options, locator.edge_length(), diagonal)?;
    let n = requested_seeds(options, &control, diagonal)?;
    let mut warnings = Vec::new();
    let seeds = place_seeds(field, &locator, options, n, &mut warnings)?;
    let integrator = Integrator::new(field, &locator, control, options.tangential_boundary)?;
    progress.begin("trace", seeds.len() as u64);
    let mut steps = StepStats::default();
    let mut terminations = TerminationCounts::default();
    let mut points = 0usize;
    if seeds.len() > batch {
        let stride = seeds.len().div_ceil(PILOT_LINES);
        let pilot: Vec<Fascicle> = seeds
            .par_iter()
            .step_by(stride)
            .map(|s| trace_seed(&integrator, s).0)
            .collect();
        crate::progress::check_cancelled(progress)?;
        sink(Batch::Pilot(pilot))?;
    }
    // Each batch is traced while the sink takes the one before (two batches in memory).
    let trace_batch = |batch_seeds: &[Seed]| -> Result<Vec<(Fascicle, StepStats)>> {
        let chunks: Vec<Vec<(Fascicle, StepStats)>> = batch_seeds
            .par_chunks(CHUNK)
            .map(|chunk| {
                crate::progress::check_cancelled(progress)?;
                let lines = chunk.iter().map(|s| trace_seed(&integrator, s)).collect();
                progress.advance(chunk.len() as u64);
                Ok(lines)
            })
            .collect::<Result<_>>()?;
        Ok(chunks.into_iter().flatten().collect())
    };
    let mut pending: Option<Vec<Fascicle>> = None;
    let mut batches = seeds.chunks(batch.max(1));
    loop {
        let next = batches.next();
        let (traced, sunk) = rayon::join(
            || next.map(trace_batch).transpose(),
            || {
                pending
                    .take()
                    .map_or(Ok(()), |lines| sink(Batch::Lines(lines)))
            },
        );
        sunk?;
        let Some(traced) = traced? else { break };
        let mut lines = Vec::with_capacity(traced.len());
        for (line, stats) in traced {
            steps = steps.plus(stats);
            terminations.count(line.termination);
            points += line.points.len();
            lines.push(line);
        }
        pending = Some(lines);
    }
    progress.end();
    let missed = seeds.len() - terminations.reached_insertion;
    if missed > 0 {
        warnings.push(format!(
            "{missed} of {} fascicles did not reach the insertion ({} left the volume, {} \
             stalled, {} too long)",
            seeds.len(),
            terminations.left_volume,
            terminations.stalled,
            terminations.too_long
        ));
    }
    Ok(TraceReport {
        seeding: options.seeding,
        seeds: seeds.len(),
        grid_points: (options.seeding == SeedingMethod::Grid).then_some(n),
        terminations,
        tolerance_mm: control.tolerance,
        max_segment_mm: control.max_segment,
        max_step_mm: control.max_step,
        max_length_mm: control.max_length,
        mean_edge_mm: locator.edge_length(),
        steps,
        points,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Silent;
    use crate::trace::analytic::{bent_sector, fan_sector, linear_box};

    fn options(seeding: SeedingMethod, seeds: usize) -> TraceOptions {
        TraceOptions {
            seeding,
            seeds,
            ..TraceOptions::default()
        }
    }

    /// Largest distance of a line's points from its chord, relative to its length.
    fn lateral_deviation(l: &Fascicle) -> f64 {
        let (a, b) = (l.points[0], *l.points.last().unwrap());
        let d = (b - a).normalize();
        let worst = l
            .points
            .iter()
            .map(|p| {
                let v = *p - a;
                (v - d * v.dot(d)).length()
            })
            .fold(0.0, f64::max);
        worst / l.length()
    }

    #[test]
    fn solved_cylinder_fascicles_are_straight_and_as_long_as_the_cylinder() {
        // A mapped (surface-conforming) cylinder of radius 1 and length L with flat caps: the
        // solved potential is linear in z, so every fascicle is a straight axial line.
        use crate::field::solve::{solve, SolveOptions};
        use crate::field::tests::{cylinder, L};
        let options_solve = SolveOptions {
            tolerance: 1e-13,
            ..SolveOptions::default()
        };
        let (field, _) = solve(cylinder(6), &options_solve, &Silent).unwrap();
        let (f, report) = trace(&field, &options(SeedingMethod::Area, 200), &Silent).unwrap();
        assert_eq!(report.terminations.reached_insertion, 200, "{report:?}");
        for l in &f.lines {
            assert!(lateral_deviation(l) < 1e-6, "{}", lateral_deviation(l));
            assert!((l.length() - L).abs() < 1e-6 * L, "{}", l.length());
        }
    }

    #[test]
    fn box_fascicles_are_straight_and_as_long_as_the_box() {
        let field = linear_box(DVec3::new(20.0, 20.0, 100.0), [4, 4, 20]);
        let (f, report) = trace(&field, &options(SeedingMethod::Area, 300), &Silent).unwrap();
        assert_eq!(f.lines.len(), 300);
        assert_eq!(report.terminations.reached_insertion, 300);
        assert!(report.warnings.is_empty(), "{:?}", report.warnings);
        for l in &f.lines {
            assert_eq!(l.termination, Termination::ReachedInsertion);
            assert!((l.length() - 100.0).abs() < 1e-9, "{}", l.length());
            assert!(lateral_deviation(l) < 1e-6);
            assert!((l.points[0].z - 100.0).abs() < 1e-12);
            assert!(l.points.last().unwrap().z.abs() < 1e-9);
            assert!((l.potential[0] - 1.0).abs() < 1e-12);
            assert!(l.potential.last().unwrap().abs() < 1e-9);
            for w in l.points.windows(2) {
                assert!(w[0].distance(w[1]) <= report.max_segment_mm * (1.0 + 1e-12));
            }
            assert_eq!(l.points.len(), l.arc_length.len());
            assert_eq!(l.points.len(), l.potential.len());
        }
        // Evenly sampled: every segment but the first (from the seed on the face to the first
        // sample, which starts just inside) and the last is as long as the others.
        let l = &f.lines[0];
        let first = l.points[1].distance(l.points[2]);
        let n = l.points.len();
        for w in l.points[1..n - 1].windows(2) {
            assert!((w[0].distance(w[1]) - first).abs() < 1e-9);
        }
    }

    #[test]
    fn a_prebuilt_index_traces_the_same_fascicles_and_one_of_another_mesh_is_refused() {
        use super::super::locate::LocatorIndex;
        let field = bent_sector([40.0, 60.0], 1.5, 10.0, [4, 40, 2]);
        let opts = options(SeedingMethod::Area, 120);
        let (plain, plain_report) = trace(&field, &opts, &Silent).unwrap();
        let index = LocatorIndex::new(&field.mesh).unwrap();
        let (indexed, indexed_report) = trace_indexed(&field, Some(index), &opts, &Silent).unwrap();
        assert_eq!(plain, indexed);
        assert_eq!(plain_report.terminations, indexed_report.terminations);
        assert_eq!(plain_report.max_segment_mm, indexed_report.max_segment_mm);

        let other = linear_box(DVec3::new(20.0, 20.0, 100.0), [4, 4, 20]);
        let foreign = LocatorIndex::new(&other.mesh).unwrap();
        let err = trace_indexed(&field, Some(foreign), &opts, &Silent).unwrap_err();
        assert!(err.to_string().contains("point-location index"), "{err}");
    }

    #[test]
    fn bent_sector_fascicles_reach_the_insertion_along_circles() {
        let (r0, r1, angle) = (40.0, 60.0, 1.5);
        let field = bent_sector([r0, r1], angle, 10.0, [4, 40, 2]);
        let (f, report) = trace(&field, &options(SeedingMethod::Area, 200), &Silent).unwrap();
        assert_eq!(report.terminations.reached_insertion, 200, "{report:?}");
        for l in &f.lines {
            let r = l.points[0].truncate().length();
            let exact = r * angle;
            assert!(
                (l.length() - exact).abs() < 5e-3 * exact,
                "r {r}: {} vs {exact}",
                l.length()
            );
            let end = *l.points.last().unwrap();
            // Ends on the plane θ = angle.
            assert!((end.y.atan2(end.x) - angle).abs() < 1e-9);
            // Stays on its circle (the mesh is a polygonal approximation of it, with 5 mm
            // radial cells).
            for p in &l.points {
                assert!((p.truncate().length() - r).abs() < 0.2, "{p} from r = {r}");
            }
        }
    }

    #[test]
    fn fan_fascicles_are_radial_and_reach_the_outer_wall() {
        let field = fan_sector([20.0, 60.0], 1.0, 10.0, [8, 40, 2]);
        let (f, report) = trace(&field, &options(SeedingMethod::Flux, 150), &Silent).unwrap();
        assert_eq!(report.terminations.reached_insertion, 150, "{report:?}");
        for l in &f.lines {
            assert!(lateral_deviation(l) < 1e-3, "{}", lateral_deviation(l));
            assert!((l.length() - 40.0).abs() < 0.2, "{}", l.length());
        }
    }

    #[test]
    fn volume_seeded_fascicles_run_from_origin_to_insertion() {
        let (r0, r1, angle) = (40.0, 60.0, 1.5);
        let field = bent_sector([r0, r1], angle, 10.0, [4, 40, 2]);
        let (f, report) = trace(&field, &options(SeedingMethod::Volume, 100), &Silent).unwrap();
        assert_eq!(report.terminations.reached_insertion, 100, "{report:?}");
        for l in &f.lines {
            let (a, b) = (l.points[0], *l.points.last().unwrap());
            assert!(a.y.abs() < 1e-9, "starts on the origin plane y = 0: {a}");
            assert!((b.y.atan2(b.x) - angle).abs() < 1e-9);
            assert!((l.potential[0] - 1.0).abs() < 1e-9);
            assert!(l.potential.last().unwrap().abs() < 1e-9);
            // The potential falls monotonically from origin to insertion.
            assert!(l.potential.windows(2).all(|w| w[1] <= w[0] + 1e-12));
            let r = a.truncate().length();
            assert!((l.length() - r * angle).abs() < 5e-3 * r * angle);
            assert!(l.arc_length.windows(2).all(|w| w[1] > w[0]));
        }
    }

    #[test]
    fn grid_seeding_traces_every_kept_grid_point() {
        let field = linear_box(DVec3::new(20.0, 10.0, 50.0), [4, 2, 10]);
        let mut o = options(SeedingMethod::Grid, 0);
        o.grid = [6, 3];
        let (f, report) = trace(&field, &o, &Silent).unwrap();
        assert_eq!(report.grid_points, Some(18));
        assert_eq!(f.lines.len(), 18);
        assert_eq!(f.count(Termination::ReachedInsertion), 18);
        let first = f.lines[0].points[0];
        assert!((first - DVec3::new(20.0 / 12.0, 10.0 / 6.0, 50.0)).length() < 1e-9);
    }

    #[test]
    fn tracing_is_identical_for_one_and_two_threads() {
        let field = bent_sector([40.0, 60.0], 1.5, 10.0, [3, 30, 2]);
        let o = options(SeedingMethod::Area, 300);
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| trace(&field, &o, &Silent).unwrap())
        };
        let (a, ra) = run(1);
        let (b, rb) = run(2);
        assert_eq!(ra, rb);
        for (x, y) in a.lines.iter().zip(&b.lines) {
            let bits = |l: &Fascicle| -> Vec<u64> {
                l.points
                    .iter()
                    .flat_map(|p| p.to_array())
                    .chain(l.potential.iter().copied())
                    .map(f64::to_bits)
                    .collect()
            };
            assert_eq!(bits(x), bits(y));
        }
    }

    #[test]
    fn bad_requests_are_refused_with_a_reason() {
        let field = linear_box(DVec3::new(10.0, 10.0, 10.0), [2, 2, 2]);
        let msg = |o: &TraceOptions, f: &Field| trace(f, o, &Silent).unwrap_err().to_string();
        let e = trace(&field, &options(SeedingMethod::Area, 0), &Silent).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Option {
                    option: OptionName::Seeds,
                    ..
                }
            ),
            "{e}"
        );
        let m = msg(&options(SeedingMethod::Area, 50_000_000), &field);
        assert!(m.contains("GB") && m.contains("`trace.seeds`"), "{m}");
        let m = msg(&options(SeedingMethod::Area, MAX_SEEDS + 1), &field);
        assert!(m.contains("at most"), "{m}");
        let mut zero = field.clone();
        zero.gradient.iter_mut().for_each(|g| *g = DVec3::ZERO);
        assert!(msg(&TraceOptions::default(), &zero).contains("zero everywhere"));
        let mut nan = field.clone();
        nan.potential[3] = f64::NAN;
        assert!(msg(&TraceOptions::default(), &nan).contains("node 3"));
        let mut short = field.clone();
        short.gradient.pop();
        assert!(msg(&TraceOptions::default(), &short).contains("gradient values"));
        let mut no_origin = field.clone();
        no_origin.mesh.face_label.iter_mut().for_each(|l| {
            if *l == Label::Origin {
                *l = Label::Free
            }
        });
        assert!(msg(&TraceOptions::default(), &no_origin).contains("no origin faces"));
        let o = TraceOptions {
            tolerance_mm: Some(-1.0),
            ..TraceOptions::default()
        };
        assert_eq!(
            msg(&o, &field),
            "`trace.tolerance_mm` must be a positive length in mm, not -1"
        );
        assert!(msg(&TraceOptions::default(), &Field::default()).contains("no tetrahedra"));
    }

    #[test]
    fn cancellation_stops_tracing() {
        struct Stop;
        impl Progress for Stop {
            fn is_cancelled(&self) -> bool {
                true
            }
        }
        let field = linear_box(DVec3::new(10.0, 10.0, 10.0), [2, 2, 2]);
        let r = trace(&field, &TraceOptions::default(), &Stop);
        assert!(matches!(r, Err(Error::Cancelled)));
    }

    #[test]
    fn an_origin_below_the_insertion_gives_the_same_fibers() {
        // The potential rising from the origin to the insertion (an origin potential set below
        // the insertion's): the lines run from the origin as on the falling field, and carry
        // the field's own potentials.
        let falling = linear_box(DVec3::new(10.0, 10.0, 20.0), [2, 2, 4]);
        let rising = falling.negated();
        assert_eq!((falling.fiber_sign(), rising.fiber_sign()), (1.0, -1.0));
        assert_eq!(rising.cell_fibers(), falling.cell_fibers());
        let o = options(SeedingMethod::Flux, 30);
        let (a, ra) = trace(&falling, &o, &Silent).unwrap();
        let (b, rb) = trace(&rising, &o, &Silent).unwrap();
        assert_eq!(ra.terminations.reached_insertion, 30);
        assert_eq!(rb.terminations.reached_insertion, 30);
        assert_eq!(a.lines.len(), b.lines.len());
        for (x, y) in a.lines.iter().zip(&b.lines) {
            assert_eq!(x.points, y.points);
            assert!(x.potential.iter().zip(&y.potential).all(|(u, v)| *u == -*v));
        }
    }

    #[test]
    fn reversed_field_leaves_through_the_origin() {
        // With the gradient reversed the fibres point out of the origin at once.
        let mut field = linear_box(DVec3::new(10.0, 10.0, 20.0), [2, 2, 4]);
        field.gradient.iter_mut().for_each(|g| *g = -*g);
        let (f, report) = trace(&field, &options(SeedingMethod::Area, 20), &Silent).unwrap();
        assert_eq!(report.terminations.left_volume, 20);
        assert_eq!(report.warnings.len(), 1);
        for l in &f.lines {
            assert!(l.length() < 1e-3);
        }
    }
}
