//! `fascicle repair SURFACE -o FILE`: a closed, manifold, outward surface from a scan or an FE
//! export, optionally cut flat with planes first (`--cut 'z<=40'`) and smoothed.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use fascicle::settings::RepairSettings;
use fascicle::surface::cut::{cut_group, CutReport, HalfSpace};
use fascicle::surface::inspect_with_auto as inspect;
use fascicle::surface::io::{read_surface, write_surface};
use fascicle::surface::prepare_surface;
use fascicle::surface::repair::{ComponentPolicy, RepairOptions, RepairReport};
use serde::Serialize;

use super::{choice, in_file, Context, SurfaceInput};

/// Surface preparation options, shared by `repair` and `run`.
#[derive(Debug, Args, Clone, Default)]
pub struct RepairArgs {
    /// Keep the half-space AXIS<=V or AXIS>=V (AXIS x, y or z) and close the section with a
    /// flat cap in the face group cut:N (N-th --cut); repeatable. Use the cap as an
    /// attachment with --origin cut:1.
    #[arg(long = "cut", value_name = "AXIS<=V")]
    pub cut: Vec<String>,
    /// Taubin smoothing iterations for noisy scans (volume kept within 0.5%; caps and
    /// attachment groups stay fixed). 0: off.
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub smooth: usize,
    /// Which connected components to keep.
    #[arg(long, value_parser = choice::<ComponentPolicy>(), default_value = "largest")]
    pub components: ComponentPolicy,
    /// Do not fill holes: a surface left open is reported, not closed (and cannot be meshed
    /// reliably).
    #[arg(long)]
    pub no_fill: bool,
}

impl RepairArgs {
    /// The flags as the library's settings.
    pub fn settings(&self) -> RepairSettings {
        RepairSettings {
            cut: self.cut.clone(),
            smooth: self.smooth,
            components: self.components,
            no_fill: self.no_fill,
        }
    }

    /// The library's repair options, checked, and the parsed cuts, in the order given.
    pub fn options(&self) -> Result<(RepairOptions, Vec<HalfSpace>)> {
        Ok(self.settings().options()?)
    }
}

/// The summary of `fascicle repair`: the repair, the cuts (with the `--cut` text and the cap's
/// face group) and the written surface.
#[derive(Debug, Clone, Serialize)]
pub struct RepairSummary {
    /// The repair (before the cuts).
    pub repair: RepairReport,
    /// One report per `--cut`, in order; its cap is the face group `cut:N`.
    pub cuts: Vec<CutSummary>,
    /// The written surface.
    pub result: SurfaceTotals,
}

/// One cut and its cap group.
#[derive(Debug, Clone, Serialize)]
pub struct CutSummary {
    pub spec: String,
    pub group: String,
    #[serde(flatten)]
    pub report: CutReport,
}

/// Counts and closedness of the written surface.
#[derive(Debug, Clone, Serialize)]
pub struct SurfaceTotals {
    pub vertices: usize,
    pub triangles: usize,
    pub area: f64,
    pub volume: f64,
    pub watertight: bool,
    pub boundary_edges: usize,
}

/// Arguments of `fascicle repair`.
#[derive(Debug, Args)]
#[command(after_help = "\
Steps, each counted in the summary: weld duplicate vertices, drop degenerate and duplicate
triangles, remove the interior faces of finite-element exports, resolve non-manifold edges
and pinched vertices, orient consistently and outward, keep the largest component (or all),
fill holes (Liepa 2003: minimum-weight triangulation, refinement, fairing; patches go into
the face group `filled`), optionally smooth (Taubin), and check that the result is closed.

--cut keeps one side of a plane and closes the section with a flat cap, as the paper cut its
biceps below the fork: the caps become the face groups cut:1, cut:2, ... of an OBJ or PLY
output, usable as attachments (`fascicle mesh out.obj --origin cut:1`). The surface is
repaired first and then cut (cuts need a closed surface), exactly as `fascicle run` prepares
it, and the cut surface is checked again.

Examples:
  fascicle repair scan.stl -o clean.stl
  fascicle repair scan.stl --smooth 10 -o smooth.obj
  fascicle repair biceps.obj --cut 'z<=240' --cut 'z>=20' -o cut.obj
  fascicle repair two_muscles.stl --components all -o both.stl")]
pub struct RepairCmdArgs {
    #[command(flatten)]
    pub input: SurfaceInput,
    /// Output surface (.stl, .obj or .ply; face groups such as cut:1 are kept in OBJ and PLY).
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    #[command(flatten)]
    pub repair: RepairArgs,
}

/// Runs `fascicle repair`.
pub fn run(args: RepairCmdArgs, ctx: &Context) -> Result<()> {
    ctx.check_output(&args.output)?;
    let (options, cuts) = args.repair.options()?;
    let surface = args.input.read(ctx)?;
    let (repaired, prepared) = prepare_surface(&surface, Some(&options), &cuts, &ctx.progress)
        .map_err(in_file(&args.input.path))?;
    let repair = prepared.repair.unwrap_or_default();
    // The repair checked the surface before the cuts; a cut surface is checked again.
    let result = if cuts.is_empty() {
        SurfaceTotals {
            vertices: repair.vertices,
            triangles: repair.triangles,
            area: repair.area,
            volume: repair.volume,
            watertight: repair.watertight,
            boundary_edges: repair.boundary_edges,
        }
    } else {
        let r = inspect(&repaired, &ctx.progress).map_err(in_file(&args.input.path))?;
        SurfaceTotals {
            vertices: r.vertices,
            triangles: r.triangles,
            area: r.area,
            volume: r.volume,
            watertight: r.watertight,
            boundary_edges: r.boundary_edges,
        }
    };
    ctx.finish_progress();
    ctx.warn(&repair.warnings);
    write_surface(&args.output, &repaired)?;
    if let Some(problem) = read_back_problem(&args.output, &result, ctx)? {
        ctx.warn(&[problem]);
    }
    let report = RepairSummary {
        cuts: args
            .repair
            .cut
            .iter()
            .zip(prepared.cuts)
            .enumerate()
            .map(|(i, (spec, report))| CutSummary {
                spec: spec.clone(),
                group: cut_group(i + 1),
                report,
            })
            .collect(),
        repair,
        result,
    };
    ctx.print_summary(&report, || {
        let mut text = changes(&report.repair);
        for c in &report.cuts {
            text.push_str(&format!(
                "cut {}: {} section loop(s) ({} hole(s)) capped by {} triangles, area {:.1}, group {}\n",
                c.spec, c.report.loops, c.report.holes, c.report.cap_triangles, c.report.cap_area, c.group
            ));
        }
        let r = &report.result;
        text.push_str(&format!(
            "{}: {} vertices, {} triangles, area {:.1}, volume {:.1}; {}\n",
            args.output.display(),
            r.vertices,
            r.triangles,
            r.area,
            r.volume,
            if r.watertight {
                "watertight".to_string()
            } else {
                format!("NOT watertight ({} boundary edges)", r.boundary_edges)
            }
        ));
        text
    })
}

/// Reads the written surface back and says what it lost, if anything: a format keeps less
/// than the mesh (STL only positions, so vertex copies that separate two sheets at one point
/// merge again), and a repair is only as good as the file a user opens.
fn read_back_problem(
    path: &std::path::Path,
    written: &SurfaceTotals,
    ctx: &Context,
) -> Result<Option<String>> {
    if !written.watertight {
        return Ok(None);
    }
    let back = read_surface(path)?;
    let r = inspect(&back, &ctx.progress)?;
    ctx.finish_progress();
    if r.watertight && r.duplicate_triangles == 0 && r.triangles == written.triangles {
        return Ok(None);
    }
    Ok(Some(format!(
        "{} read back is not what was written: {} triangles (written {}), {} non-manifold \
         edges, {} non-manifold vertices, {} duplicate triangles, {} boundary edges; write OBJ \
         or PLY, which keep the vertices as they are",
        path.display(),
        r.triangles,
        written.triangles,
        r.non_manifold_edges,
        r.non_manifold_vertices,
        r.duplicate_triangles,
        r.boundary_edges
    )))
}

/// One line per change the report lists (nothing for steps that changed nothing).
fn changes(r: &RepairReport) -> String {
    let mut out = format!(
        "  input: {} vertices, {} triangles\n",
        r.input_vertices, r.input_triangles
    );
    fn count(out: &mut String, n: usize, what: &str) {
        if n > 0 {
            out.push_str(&format!("  {n} {what}\n"));
        }
    }
    count(
        &mut out,
        r.weld.exact_merged,
        "vertices welded at equal positions",
    );
    count(
        &mut out,
        r.weld.tolerance_merged,
        "vertices welded within the tolerance",
    );
    count(
        &mut out,
        r.degenerate_triangles_dropped,
        "degenerate triangles dropped",
    );
    count(
        &mut out,
        r.slivers_split,
        "slivers split into their neighbours",
    );
    count(
        &mut out,
        r.duplicate_triangles_dropped,
        "duplicate triangles dropped",
    );
    count(&mut out, r.fins_dropped, "fins dropped from holes' rims");
    count(
        &mut out,
        r.tangled_rim_triangles_dropped,
        "triangles peeled from tangled holes' rims",
    );
    count(
        &mut out,
        r.interior_faces_removed,
        "interior (FE element) faces removed",
    );
    count(
        &mut out,
        r.non_manifold_edges_resolved,
        "non-manifold edges resolved",
    );
    count(
        &mut out,
        r.non_manifold_edges - r.non_manifold_edges_resolved.min(r.non_manifold_edges),
        "non-manifold edges left",
    );
    count(&mut out, r.pinched_vertices_split, "pinched vertices split");
    count(
        &mut out,
        r.vertices_split,
        "vertex copies made to separate sheets",
    );
    count(
        &mut out,
        r.triangles_flipped,
        "triangles flipped to agree with their neighbours",
    );
    count(
        &mut out,
        r.non_orientable_edges,
        "edges left inconsistently oriented",
    );
    if r.inverted {
        out.push_str("  the surface was wound inward: reversed\n");
    } else {
        count(
            &mut out,
            r.inverted_components,
            "components wound inward reversed",
        );
    }
    count(&mut out, r.components_dropped.len(), "components dropped");
    if r.components_kept.len() > 1 {
        count(&mut out, r.components_kept.len(), "components kept");
    }
    count(
        &mut out,
        r.unreferenced_vertices_removed,
        "unused vertices removed",
    );
    count(
        &mut out,
        r.self_intersections,
        "self-intersecting triangle pairs (not repaired)",
    );
    for h in &r.holes {
        out.push_str(&format!(
            "  hole of {} edges (perimeter {:.2}) at ({:.1}, {:.1}, {:.1}) filled: {} triangles, area {:.2}\n",
            h.vertices,
            h.perimeter,
            h.centroid[0],
            h.centroid[1],
            h.centroid[2],
            h.patch_triangles,
            h.patch_area
        ));
    }
    if let Some(s) = &r.smoothing {
        out.push_str(&format!(
            "  smoothed: {} iterations, volume {:+.3}%, largest move {:.3}\n",
            s.iterations,
            100.0 * s.relative_volume_change,
            s.max_displacement
        ));
    }
    out
}
