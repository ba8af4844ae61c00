//! `fascicle inspect SURFACE`: what is in a surface file, before meshing it.

use std::fmt::{self, Write as _};

use anyhow::Result;
use clap::Args;
use fascicle::surface::auto_attach::EndKind;
use fascicle::surface::auto_summary::AutoAttachmentSummary;
use fascicle::surface::inspect::InspectReport;
use fascicle::surface::inspect_with_auto as inspect;

use super::{Context, SurfaceInput};

/// Arguments of `fascicle inspect`.
#[derive(Debug, Args)]
#[command(after_help = "\
Reports vertices, triangles, connected components, boundary loops (holes) with their perimeter,
non-manifold and inconsistently oriented edges, degenerate and duplicate triangles,
self-intersecting triangle pairs, bounding box, area, enclosed volume, principal axes and
whether the surface is watertight. `--json` prints the same as JSON.

Examples:
  fascicle inspect scan.stl
  fascicle inspect biceps.obj --json")]
pub struct InspectArgs {
    #[command(flatten)]
    pub input: SurfaceInput,
}

/// Runs `fascicle inspect`.
pub fn run(args: InspectArgs, ctx: &Context) -> Result<()> {
    let mesh = args.input.read(ctx)?;
    let report = inspect(&mesh, &ctx.progress)?;
    ctx.finish_progress();
    ctx.print_summary(&report, || {
        format!(
            "{}\n{}\n",
            args.input.path.display(),
            inspect_table(&report)
        )
    })
}

/// One line: the origin and insertion `auto` would choose, or why it fails.
fn auto_line(a: &AutoAttachmentSummary) -> String {
    match (&a.origin, &a.insertion, &a.error) {
        (Some(o), Some(i), None) => format!(
            "origin {} faces, area {:.3} at {}; insertion {} faces, area {:.3} at {} ({})",
            o.faces,
            o.area,
            fmt_point(o.centroid),
            i.faces,
            i.area,
            fmt_point(i.centroid),
            a.resolved.first().map(String::as_str).unwrap_or("auto")
        ),
        (_, _, Some(e)) => format!("fails: {e}"),
        _ => "fails".to_string(),
    }
}

/// One end `auto` found: `tip N  origin, tendon at (x, y, z), 3.2 across, 41 faces, …`.
fn tip_line(t: &fascicle::surface::auto_attach::TipReport) -> String {
    let kind = match t.kind {
        EndKind::Cap => "flat cap",
        EndKind::Tendon => "tendon tip",
        EndKind::Border => "border",
    };
    let persistence = t
        .persistence
        .map(|p| format!(", persistence {p:.2}"))
        .unwrap_or_default();
    let length = t
        .length
        .map(|l| format!(", {l:.1} long"))
        .unwrap_or_default();
    format!(
        "{}, {kind} at {}, {:.2} across{length}, {} faces, area {:.3}{persistence} (spec tip:{})",
        t.role,
        fmt_point(t.position),
        t.cross_section,
        t.faces,
        t.area,
        t.number
    )
}

fn yes_no(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

fn fmt_vec(v: [f64; 3]) -> String {
    format!("({:.4}, {:.4}, {:.4})", v[0], v[1], v[2])
}

fn fmt_point(v: [f64; 3]) -> String {
    format!("({:.3}, {:.3}, {:.3})", v[0], v[1], v[2])
}

/// The report as an aligned table, one finding per line (what `fascicle inspect` prints).
pub fn inspect_table(r: &InspectReport) -> String {
    let mut out = String::new();
    write_table(r, &mut out).expect("writing to a String cannot fail");
    out
}

fn write_table(r: &InspectReport, out: &mut String) -> fmt::Result {
    {
        let rows: Vec<(&str, String)> = vec![
            ("vertices", r.vertices.to_string()),
            ("triangles", r.triangles.to_string()),
            ("unreferenced vertices", r.unreferenced_vertices.to_string()),
            ("coincident vertices", r.coincident_vertices.to_string()),
            ("components", r.components.to_string()),
            ("edges", r.edges.to_string()),
            ("boundary edges", r.boundary_edges.to_string()),
            ("boundary loops (holes)", r.boundary_loops.to_string()),
            ("non-manifold edges", r.non_manifold_edges.to_string()),
            ("non-manifold vertices", r.non_manifold_vertices.to_string()),
            ("inconsistent edges", r.inconsistent_edges.to_string()),
            ("degenerate triangles", r.degenerate_triangles.to_string()),
            ("duplicate triangles", r.duplicate_triangles.to_string()),
            ("self-intersections", r.self_intersections.to_string()),
            ("bbox min", fmt_point(r.bbox.min)),
            ("bbox max", fmt_point(r.bbox.max)),
            ("bbox size", fmt_point(r.bbox.size)),
            ("area", format!("{:.6}", r.area)),
            (
                "volume",
                if r.volume_meaningful {
                    format!("{:.6}", r.volume)
                } else {
                    format!(
                        "{:.6} (not meaningful: surface not closed and oriented)",
                        r.volume
                    )
                },
            ),
            ("closed", yes_no(r.closed).to_string()),
            ("outward", yes_no(r.outward).to_string()),
            ("watertight", yes_no(r.watertight).to_string()),
            ("principal axis", fmt_vec(r.principal_axis)),
            ("second axis", fmt_vec(r.principal_axes[1])),
            ("third axis", fmt_vec(r.principal_axes[2])),
            ("extent along axis", format!("{:.3}", r.extent_along_axis)),
            (
                if r.auto_attachment.after_repair {
                    "auto (after repair)"
                } else {
                    "auto attachment"
                },
                crate::flags::render("run", &auto_line(&r.auto_attachment)),
            ),
        ];
        let mut rows = rows;
        if let Some(w) = &r.unit_warning {
            rows.push(("units", crate::flags::render("inspect", w)));
        }
        let width = rows.iter().map(|(k, _)| k.len()).max().unwrap_or(0);
        for (k, v) in &rows {
            writeln!(out, "{k:<width$}  {v}")?;
        }
        for c in &r.auto_attachment.components {
            for t in &c.tips {
                writeln!(
                    out,
                    "{:<width$}  {}",
                    format!("tip {}", t.number),
                    tip_line(t)
                )?;
            }
            writeln!(
                out,
                "{:<width$}  {}",
                "auto rule",
                crate::flags::render("run", &c.rule)
            )?;
        }
        for g in &r.groups {
            let name = if g.name.is_empty() {
                "(unnamed)"
            } else {
                &g.name
            };
            writeln!(
                out,
                "{:<width$}  {} triangles",
                format!("group {name}"),
                g.triangles
            )?;
        }
        for (i, l) in r.loops.iter().take(10).enumerate() {
            writeln!(
                out,
                "{:<width$}  {} vertices, perimeter {:.3}, at {}{}",
                format!("loop {}", i + 1),
                l.vertices,
                l.perimeter,
                fmt_point(l.centroid),
                if l.closed { "" } else { " (open chain)" }
            )?;
        }
        if r.boundary_loops > 10 {
            writeln!(out, "{:<width$}  ... {} more", "", r.boundary_loops - 10)?;
        }
        for p in &r.self_intersection_examples {
            writeln!(
                out,
                "{:<width$}  triangles {} and {}",
                "intersecting pair", p[0], p[1]
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use fascicle::surface::phantom::{phantom, PhantomKind, PhantomOptions};
    use fascicle::{Silent, TriMesh};

    use super::*;

    #[test]
    fn the_table_shows_every_finding_and_what_auto_would_choose() {
        let mut m = phantom(PhantomKind::Cylinder, &PhantomOptions::default()).unwrap();
        let table = inspect_table(&inspect(&m, &Silent).unwrap());
        assert!(
            table
                .lines()
                .any(|l| l.starts_with("watertight") && l.ends_with("yes")),
            "{table}"
        );
        for row in [
            "volume",
            "principal axis",
            "group origin",
            "group insertion",
        ] {
            assert!(table.lines().any(|l| l.starts_with(row)), "{row}:\n{table}");
        }
        let auto = table
            .lines()
            .find(|l| l.starts_with("auto attachment"))
            .unwrap();
        assert!(
            auto.contains("origin ") && auto.contains("faces") && auto.contains("group:origin"),
            "{auto}"
        );
        // Without groups or a second end, auto fails and the table says why.
        m.triangles.truncate(1);
        m.face_groups.truncate(1);
        let table = inspect_table(&inspect(&m, &Silent).unwrap());
        // (A single triangle is not watertight: auto runs on it as repair would make it.)
        let auto = table
            .lines()
            .find(|l| l.starts_with("auto (after repair)"))
            .unwrap();
        assert!(auto.contains("fails: "), "{auto}");
        let empty = inspect_table(&inspect(&TriMesh::default(), &Silent).unwrap());
        assert!(empty
            .lines()
            .any(|l| l.starts_with("watertight") && l.ends_with("no")));
    }
}
