//! `repair`: from whatever a scan or a finite-element export gives to a closed, manifold,
//! outward surface — the first step of the `prepare` stage.
//!
//! The steps, in order, each in its own file:
//!
//! 1. weld exactly equal positions, then, if rims remain, positions within a small tolerance
//!    when that closes some of them ([`crate::surface::weld`]);
//! 2. drop duplicate triangles and remove degenerate ones, splitting slivers into their
//!    neighbour ([`clean`]);
//! 3. when edges are non-manifold, find which side of every triangle faces the solid and
//!    remove the faces between elements of a finite-element export ([`interior`]);
//! 4. pair the triangles around the remaining non-manifold edges and split pinched vertices
//!    ([`manifold`]);
//! 5. orient consistently across every edge ([`orient`]);
//! 6. keep the largest component, or all ([`components`]);
//! 7. fill holes: minimum-weight triangulation, refinement, fairing (Liepa 2003;
//!    [`fill_holes`]), in the face group `filled`;
//! 8. reverse components wound inward ([`orient`]);
//! 9. optionally Taubin smoothing with volume correction ([`crate::surface::smooth`]);
//! 10. drop unused vertices and check the result: closed and manifold, or an
//!     [`Error::Input`] saying where the remaining boundary is.
//!
//! Face groups of the input are kept. Every change is counted in the [`RepairReport`]. The
//! whole is O(n log n) in the triangles plus O(Σ k³) for holes of k vertices; deterministic for
//! any thread count.

pub mod clean;
pub mod components;
pub mod edit;
pub mod fair_patch;
pub mod fill_holes;
pub mod fins;
pub mod interior;
pub mod manifold;
pub mod mwt;
pub mod orient;
pub mod patch;
pub mod refine_patch;

#[cfg(test)]
mod tests;

use serde::{Deserialize, Serialize};

pub use components::{ComponentPolicy, ComponentReport};
pub use fair_patch::Fairing;
pub use fill_holes::{FillMethod, HoleOptions, HoleReport, FILLED_GROUP};

use crate::error::{Error, Result};
use crate::options::OptionName;
use crate::progress::{check_cancelled, Progress};
use crate::surface::inspect::self_intersecting_pairs;
use crate::surface::smooth::{taubin_smooth, SmoothOptions, SmoothReport};
use crate::surface::topology::{boundary_loops, EdgeMap};
use crate::surface::weld::{default_weld_tolerance, weld_with, WeldOptions};
use crate::surface::TriMesh;

/// How [`repair`] works. Every field has a config key of the same name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RepairOptions {
    /// Distance within which vertices are merged when exact welding leaves rims; `None` uses
    /// [`default_weld_tolerance`] (1e-6 of the bounding-box diagonal); 0 disables it.
    pub weld_tolerance: Option<f64>,
    /// Remove faces with solid on both sides (finite-element exports).
    pub remove_interior_faces: bool,
    /// Fill holes (otherwise a surface with holes is an error, see `require_closed`).
    pub fill_holes: bool,
    /// How holes are filled.
    pub holes: HoleOptions,
    /// Which components to keep.
    pub components: ComponentPolicy,
    /// Taubin smoothing (0 iterations by default: off).
    pub smooth: SmoothOptions,
    /// Fail when the result is not closed; otherwise the rims are reported as warnings.
    pub require_closed: bool,
    /// Count self-intersecting triangle pairs of the result (O(n log n), about the cost of
    /// `inspect`); they are reported, not repaired.
    pub check_self_intersections: bool,
}

impl RepairOptions {
    /// Checks the option values: a non-negative weld tolerance, hole options within their
    /// limits, and the smoothing options ([`SmoothOptions::validate`]).
    pub fn validate(&self) -> Result<()> {
        if let Some(t) = self.weld_tolerance {
            if !(t >= 0.0 && t.is_finite()) {
                let problem = format!("must be a non-negative distance, not {t}");
                return Err(Error::option(OptionName::WeldTolerance, problem));
            }
        }
        if self.holes.max_mwt_vertices > fill_holes::MAX_MWT_VERTICES {
            let problem = format!(
                "must be at most {} (the triangulation needs memory quadratic in it; longer \
                 loops are closed by a fan), not {}",
                fill_holes::MAX_MWT_VERTICES,
                self.holes.max_mwt_vertices
            );
            return Err(Error::option(OptionName::MaxMwtVertices, problem));
        }
        let f = self.holes.max_area_fraction;
        if !(f > 0.0 && f <= 1.0) {
            let problem = format!("must be in (0, 1], not {f}");
            return Err(Error::option(OptionName::MaxHoleArea, problem));
        }
        self.smooth.validate()
    }
}

impl Default for RepairOptions {
    fn default() -> Self {
        RepairOptions {
            weld_tolerance: None,
            remove_interior_faces: true,
            fill_holes: true,
            holes: HoleOptions::default(),
            components: ComponentPolicy::Largest,
            smooth: SmoothOptions::default(),
            require_closed: true,
            check_self_intersections: true,
        }
    }
}

/// What the welding step did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct WeldStep {
    /// Vertices merged into an equal position.
    pub exact_merged: usize,
    /// The tolerance tried after exact welding (0 when not tried).
    pub tolerance: f64,
    /// Vertices merged within the tolerance (0 when it closed nothing and was not applied).
    pub tolerance_merged: usize,
    /// Boundary edges after exact welding.
    pub boundary_edges_exact: usize,
    /// Boundary edges after the welding step.
    pub boundary_edges: usize,
}

/// Every change [`repair`] made. Lengths, areas and volumes in the mesh's units.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct RepairReport {
    /// Vertices of the input.
    pub input_vertices: usize,
    /// Triangles of the input.
    pub input_triangles: usize,
    /// Welding.
    pub weld: WeldStep,
    /// Vertices merged in all (exact and within the tolerance).
    pub vertices_welded: usize,
    /// Degenerate triangles removed without replacement (including those welding collapsed).
    pub degenerate_triangles_dropped: usize,
    /// Slivers removed by splitting the triangle across their longest edge.
    pub slivers_split: usize,
    /// Duplicate triangles removed.
    pub duplicate_triangles_dropped: usize,
    /// Triangles hanging off a hole's rim by one edge, folded away, dropped before filling
    /// ([`fins`]; absent from report.json when none).
    #[serde(skip_serializing_if = "is_zero")]
    pub fins_dropped: usize,
    /// Triangles peeled from holes' rims that were no simple loops (overlapping triangles on
    /// the rim, [`fins::peel_tangled_rims`]; absent from report.json when none).
    #[serde(skip_serializing_if = "is_zero")]
    pub tangled_rim_triangles_dropped: usize,
    /// Faces with solid on both sides removed (finite-element exports).
    pub interior_faces_removed: usize,
    /// Non-manifold edges found after removing interior faces.
    pub non_manifold_edges: usize,
    /// Of those, resolved by pairing their triangles.
    pub non_manifold_edges_resolved: usize,
    /// Pinched vertices (fans touching at a point) split.
    pub pinched_vertices_split: usize,
    /// Vertex copies made by resolving non-manifold edges and pinches.
    pub vertices_split: usize,
    /// Triangles reversed to agree with their neighbours.
    pub triangles_flipped: usize,
    /// Edges left inconsistent because a piece is not orientable.
    pub non_orientable_edges: usize,
    /// Components reversed as a whole because they were wound inward.
    pub inverted_components: usize,
    /// True when the kept surface was wound inward and was reversed (every kept component).
    pub inverted: bool,
    /// Number of holes filled.
    pub holes_filled: usize,
    /// Every filled hole.
    pub holes: Vec<HoleReport>,
    /// Total area of the patches.
    pub filled_area: f64,
    /// The components kept.
    pub components_kept: Vec<ComponentReport>,
    /// The components dropped.
    pub components_dropped: Vec<ComponentReport>,
    /// Smoothing, when asked for.
    pub smoothing: Option<SmoothReport>,
    /// Vertices no triangle used, removed at the end.
    pub unreferenced_vertices_removed: usize,
    /// Vertices of the result.
    pub vertices: usize,
    /// Triangles of the result.
    pub triangles: usize,
    /// Area of the result.
    pub area: f64,
    /// Enclosed volume of the result.
    pub volume: f64,
    /// Volume change by smoothing, relative (0 without smoothing).
    pub relative_volume_change: f64,
    /// Boundary edges of the result (0 when closed).
    pub boundary_edges: usize,
    /// Self-intersecting triangle pairs of the result (when checked).
    pub self_intersections: usize,
    /// Closed, manifold, consistently oriented, outward and (when checked) free of
    /// self-intersections.
    pub watertight: bool,
    /// Notes for the user: dropped components, fans, unfixed defects.
    pub warnings: Vec<String>,
}

/// Repairs `mesh` (see the module doc) and reports every change. Fails with
/// [`Error::Input`] for an invalid mesh, an empty one, or one that cannot be closed (the
/// message says where), and with [`Error::Cancelled`] when asked to stop.
pub fn repair(
    mesh: &TriMesh,
    options: &RepairOptions,
    progress: &dyn Progress,
) -> Result<(TriMesh, RepairReport)> {
    mesh.validate()
        .map_err(|m| Error::input(format!("cannot repair the surface: {m}")))?;
    options.validate()?;
    if mesh.is_empty() {
        return Err(Error::input(
            "cannot repair the surface: it has no triangles",
        ));
    }
    let mut report = RepairReport {
        input_vertices: mesh.vertices.len(),
        input_triangles: mesh.len(),
        ..RepairReport::default()
    };
    progress.begin("repair: cleaning", 0);
    let (mut m, collapsed) = weld_step(mesh, options, &mut report);
    report.duplicate_triangles_dropped = clean::drop_duplicate_triangles(&mut m);
    let degenerate = clean::remove_degenerate_triangles(&mut m);
    report.degenerate_triangles_dropped = collapsed + degenerate.dropped;
    report.slivers_split = degenerate.split;
    progress.end();
    check_cancelled(progress)?;

    progress.begin("repair: topology", 0);
    let solid = if options.remove_interior_faces {
        let edges = EdgeMap::new(&m.triangles);
        (edges.counts().non_manifold > 0).then(|| {
            let mut solid = interior::solid_sides(&m, &edges);
            drop(edges);
            report.interior_faces_removed = interior::remove_interior_faces(&mut m, &mut solid);
            solid
        })
    } else {
        None
    };
    let manifold = manifold::make_manifold(&mut m, solid.as_ref());
    report.non_manifold_edges = manifold.non_manifold_edges;
    report.non_manifold_edges_resolved =
        manifold.non_manifold_edges - manifold.non_manifold_edges_left;
    report.pinched_vertices_split = manifold.pinched_vertices;
    report.vertices_split = manifold.vertices_added;
    let consistency = orient::orient_consistently(&mut m);
    report.triangles_flipped = consistency.flipped;
    report.non_orientable_edges = consistency.conflicts;
    if consistency.conflicts > 0 {
        report.warnings.push(format!(
            "{} edges could not be oriented consistently (a one-sided, Möbius-like piece)",
            consistency.conflicts
        ));
    }
    let (kept, dropped) = components::select_components(&mut m, options.components);
    report
        .warnings
        .extend(components::dropped_warning(&dropped));
    report.components_kept = kept;
    report.components_dropped = dropped;
    if m.is_empty() {
        return Err(Error::input(
            "cannot repair the surface: no triangle is left after removing degenerate, \
             duplicate and interior ones",
        ));
    }
    progress.end();
    check_cancelled(progress)?;

    if options.fill_holes {
        report.fins_dropped = fins::drop_fins(&mut m);
        report.tangled_rim_triangles_dropped = fins::peel_tangled_rims(&mut m);
        if report.tangled_rim_triangles_dropped > 0 {
            // Peeling may leave specks beside the holes.
            let (kept, dropped) = components::select_components(&mut m, options.components);
            report
                .warnings
                .extend(components::dropped_warning(&dropped));
            report.components_kept = kept;
            report.components_dropped.extend(dropped);
        }
        let fill = fill_holes::fill_holes(&mut m, &options.holes, progress)?;
        report.holes_filled = fill.holes.len();
        report.filled_area = fill.holes.iter().map(|h| h.patch_area).sum();
        report.holes = fill.holes;
        report.warnings.extend(fill.warnings);
    }
    let inverted = orient::orient_outward(&mut m);
    report.inverted_components = inverted.iter().filter(|&&i| i).count();
    report.inverted = !inverted.is_empty() && inverted.iter().all(|&i| i);

    if options.smooth.iterations > 0 {
        let (smoothed, s) = taubin_smooth(&m, &options.smooth)?;
        m = smoothed;
        report.relative_volume_change = s.relative_volume_change;
        report.warnings.extend(s.warnings.iter().cloned());
        report.smoothing = Some(s);
    }
    report.unreferenced_vertices_removed = edit::remove_unreferenced_vertices(&mut m);
    finish(&m, options, &mut report)?;
    Ok((m, report))
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// Exact welding, then tolerance welding when it closes rims. Returns the mesh and the number
/// of triangles welding collapsed (removed).
fn weld_step(
    mesh: &TriMesh,
    options: &RepairOptions,
    report: &mut RepairReport,
) -> (TriMesh, usize) {
    let exact_options = WeldOptions {
        tolerance: 0.0,
        drop_collapsed: true,
    };
    let (exact, r) = weld_with(mesh, &exact_options);
    let boundary = EdgeMap::new(&exact.triangles).counts().boundary;
    report.weld = WeldStep {
        exact_merged: r.merged_vertices(),
        boundary_edges_exact: boundary,
        boundary_edges: boundary,
        ..WeldStep::default()
    };
    let mut collapsed = r.dropped_triangles;
    let tolerance = options
        .weld_tolerance
        .unwrap_or_else(|| default_weld_tolerance(mesh));
    let mut result = exact;
    if boundary > 0 && tolerance > 0.0 {
        report.weld.tolerance = tolerance;
        let (near, r2) = weld_with(
            &result,
            &WeldOptions {
                tolerance,
                drop_collapsed: true,
            },
        );
        let after = EdgeMap::new(&near.triangles).counts().boundary;
        if after < boundary {
            report.weld.tolerance_merged = r2.merged_vertices();
            report.weld.boundary_edges = after;
            collapsed += r2.dropped_triangles;
            result = near;
        }
    }
    report.vertices_welded = report.weld.exact_merged + report.weld.tolerance_merged;
    (result, collapsed)
}

/// Final counts and the closedness check.
fn finish(m: &TriMesh, options: &RepairOptions, report: &mut RepairReport) -> Result<()> {
    let edges = EdgeMap::new(&m.triangles);
    let counts = edges.counts();
    report.vertices = m.vertices.len();
    report.triangles = m.len();
    report.area = m.area();
    report.volume = m.signed_volume();
    report.boundary_edges = counts.boundary;
    let closed = counts.boundary == 0 && counts.non_manifold == 0;
    if !closed {
        let loops = boundary_loops(&edges);
        let mut where_: Vec<String> = loops
            .iter()
            .take(5)
            .map(|l| {
                let c = l.centroid(&m.vertices);
                format!(
                    "a rim of {} edges, perimeter {:.4}, around ({:.3}, {:.3}, {:.3})",
                    l.vertices.len(),
                    l.perimeter(&m.vertices),
                    c.x,
                    c.y,
                    c.z
                )
            })
            .collect();
        if counts.non_manifold > 0 {
            let first = (0..edges.len())
                .find(|&e| edges.kind(e) == crate::surface::topology::EdgeKind::NonManifold)
                .map(|e| {
                    let [a, b] = edges.vertices(e);
                    0.5 * (m.vertices[a as usize] + m.vertices[b as usize])
                })
                .unwrap_or_default();
            where_.push(format!(
                "{} non-manifold edges (edges of three or more triangles), the first at \
                 ({:.3}, {:.3}, {:.3})",
                counts.non_manifold, first.x, first.y, first.z
            ));
        }
        let message = format!(
            "the repaired surface is not closed: {}{}",
            where_.join("; "),
            if options.fill_holes {
                ""
            } else {
                " (hole filling is off)"
            }
        );
        if options.require_closed {
            return Err(Error::input(message));
        }
        report.warnings.push(message);
    }
    if closed && (report.volume.is_nan() || report.volume <= 0.0) {
        return Err(Error::input(format!(
            "the repaired surface is closed but encloses no volume ({:.4e}): it is a flat or \
             doubled sheet, not a solid",
            report.volume
        )));
    }
    if options.check_self_intersections {
        report.self_intersections = self_intersecting_pairs(m)?.len();
        if report.self_intersections > 0 {
            report.warnings.push(format!(
                "{} pairs of triangles intersect; they are not repaired (see inspect)",
                report.self_intersections
            ));
        }
    }
    report.watertight = closed
        && counts.inconsistent == 0
        && report.volume > 0.0
        && (!options.check_self_intersections || report.self_intersections == 0);
    Ok(())
}
