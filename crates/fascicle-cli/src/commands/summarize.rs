//! `fascicle summarize OUTDIR... -o table.csv`: one row per run folder, for cohorts.
//!
//! Each row is read from the folder's report.json (what the run chose, measured and warned);
//! a folder without one is a row with its error: the `error.txt` a workflow wrote when the run
//! failed, or "not a run folder". Numbers are written as report.json holds them (shortest
//! round-trip form), so a table and its reports agree exactly.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use serde::Serialize;
use serde_json::Value;

use super::Context;

/// Arguments of `fascicle summarize`.
#[derive(Debug, Args)]
#[command(after_help = "\
One row per folder: its status (ok or failed) and error, the input and its scale, the
attachments chosen (specs as resolved, faces, areas in mm^2), tets, nodes and minimum dihedral,
the solver, its iterations and residual, the fascicles seeded and how they ended, and the
fascicle metrics: length (mm: mean, sd, min, max), pennation to the line of action and at each
attachment (degrees), curvature (1/mm), volume (mm^3), PCSA (mm^2) and coverage (mm: mean, 95%,
max), the boundary condition and its rule, and where `fascicle compare` wrote compare.json
into the folder its angles to the tracts (mean, median, share within 20 degrees, the long
axis's mean), the share of tract points inside, the tracts' extended length (mm) and the
fascicles' length over it; then one column per kind of warning (the stage that warned) with its count, the version
and the command line. Units are in the headers.

A folder without report.json is a row with its error (the first line of its error.txt, which
the cohort workflow writes when a run fails, or \"not a run folder\"), and a warning; the exit
code stays 0.

Examples:
  fascicle summarize results/*/* -o summary.csv
  fascicle summarize out1 out2 --json")]
pub struct SummarizeArgs {
    /// Run folders (from `fascicle run`).
    #[arg(value_name = "OUTDIR", required = true)]
    pub folders: Vec<PathBuf>,
    /// The table to write (.csv).
    #[arg(short, long, value_name = "TABLE.csv")]
    pub output: PathBuf,
}

/// The fixed columns: header and where the value is in report.json.
const COLUMNS: &[(&str, &str)] = &[
    ("input", "/input/source"),
    ("scale", "/input/scale"),
    ("origin", ""),
    ("insertion", ""),
    ("origin_faces", "/attach/origin_faces"),
    ("insertion_faces", "/attach/insertion_faces"),
    ("origin_area_mm2", "/attach/origin_area"),
    ("insertion_area_mm2", "/attach/insertion_area"),
    ("tets", "/mesh/tets"),
    ("nodes", "/mesh/nodes"),
    ("min_dihedral_deg", "/mesh/min_dihedral_deg"),
    ("solver", "/solve/solver"),
    ("solver_iterations", "/solve/iterations"),
    ("solver_residual", "/solve/residual"),
    ("seeded", "/fascicles/seeded"),
    (
        "reached_insertion",
        "/fascicles/terminations/reached_insertion",
    ),
    ("left_volume", "/fascicles/terminations/left_volume"),
    ("stalled", "/fascicles/terminations/stalled"),
    ("too_long", "/fascicles/terminations/too_long"),
    ("length_mean_mm", "/fascicles/length_mm/mean"),
    ("length_sd_mm", "/fascicles/length_mm/sd"),
    ("length_min_mm", "/fascicles/length_mm/min"),
    ("length_max_mm", "/fascicles/length_mm/max"),
    ("muscle_length_mean_mm", "/fascicles/muscle_length_mm/mean"),
    ("muscle_length_sd_mm", "/fascicles/muscle_length_mm/sd"),
    ("tendon_volume_share", "/tendon/tendon_volume_share"),
    ("pennation_mean_deg", "/fascicles/pennation_deg/mean"),
    ("pennation_sd_deg", "/fascicles/pennation_deg/sd"),
    (
        "origin_pennation_mean_deg",
        "/fascicles/attachment_pennation_deg/origin/mean",
    ),
    (
        "origin_pennation_sd_deg",
        "/fascicles/attachment_pennation_deg/origin/sd",
    ),
    (
        "insertion_pennation_mean_deg",
        "/fascicles/attachment_pennation_deg/insertion/mean",
    ),
    (
        "insertion_pennation_sd_deg",
        "/fascicles/attachment_pennation_deg/insertion/sd",
    ),
    ("curvature_mean_per_mm", "/fascicles/curvature_per_mm/mean"),
    ("curvature_max_per_mm", "/fascicles/curvature_per_mm/max"),
    ("volume_mm3", "/fascicles/volume_mm3"),
    ("pcsa_mm2", "/fascicles/pcsa_mm2"),
    ("coverage_mean_mm", "/fascicles/coverage_mm/mean"),
    ("coverage_p95_mm", "/fascicles/coverage_mm/p95"),
    ("coverage_max_mm", "/fascicles/coverage_mm/max"),
    ("bc", "/solve/bc"),
    ("bc_rule", "/solve/bc_rule"),
    // From compare.json, where `fascicle compare` wrote one into the folder.
    ("compare_angle_mean_deg", "compare:/field/mean_deg"),
    ("compare_angle_median_deg", "compare:/field/median_deg"),
    ("compare_within_20", "compare:/field/within_20"),
    (
        "compare_long_axis_angle_mean_deg",
        "compare:/long_axis/mean_deg",
    ),
    ("compare_inside_share", "compare:/inside_share"),
    (
        "compare_tract_length_extended_mm",
        "compare:/length_mm/tracts_extended/mean",
    ),
    ("compare_length_ratio", "compare:/length_mm/ratio"),
];

/// One folder's row.
#[derive(Debug, Serialize)]
pub struct Row {
    pub folder: String,
    /// `ok` or `failed`.
    pub status: &'static str,
    pub error: String,
    /// The values of [`COLUMNS`], in order (empty where the report has none).
    pub values: Vec<String>,
    /// Warnings per kind (the stage that warned), sorted by kind.
    pub warnings: Vec<(String, usize)>,
    pub version: String,
    pub command_line: String,
}

/// A JSON value as a cell: numbers and strings as they are, nothing for null or missing.
fn cell(v: Option<&Value>) -> String {
    match v {
        None | Some(Value::Null) => String::new(),
        Some(Value::String(s)) => s.clone(),
        Some(other) => other.to_string(),
    }
}

/// The resolved specs of one side, joined by `+`.
fn specs(report: &Value, side: &str) -> String {
    report
        .pointer("/attach/specs")
        .and_then(Value::as_array)
        .map(|specs| {
            specs
                .iter()
                .filter(|s| s.get("side").and_then(Value::as_str) == Some(side))
                .filter_map(|s| s.get("resolved").and_then(Value::as_str))
                .collect::<Vec<_>>()
                .join("+")
        })
        .unwrap_or_default()
}

fn failed(folder: &Path, error: String) -> Row {
    Row {
        folder: folder.display().to_string(),
        status: "failed",
        error,
        values: vec![String::new(); COLUMNS.len()],
        warnings: Vec::new(),
        version: String::new(),
        command_line: String::new(),
    }
}

/// The row of one folder (never an error: a folder that is not a complete run is a failed
/// row saying why).
pub fn row(folder: &Path) -> Row {
    let report_path = folder.join("report.json");
    if !folder.is_dir() {
        return failed(folder, "not a folder".to_string());
    }
    if !report_path.is_file() {
        let error = std::fs::read_to_string(folder.join("error.txt"))
            .ok()
            .and_then(|t| t.lines().find(|l| !l.trim().is_empty()).map(str::to_string))
            .unwrap_or_else(|| "not a run folder: no report.json".to_string());
        return failed(folder, error);
    }
    let report: Value = match std::fs::read(&report_path)
        .map_err(anyhow::Error::from)
        .and_then(|b| serde_json::from_slice(&b).map_err(anyhow::Error::from))
    {
        Ok(v) => v,
        Err(e) => return failed(folder, format!("{}: {e}", report_path.display())),
    };
    let compare: Value = std::fs::read(folder.join(super::compare::COMPARE_JSON))
        .ok()
        .and_then(|b| serde_json::from_slice(&b).ok())
        .unwrap_or(Value::Null);
    let values = COLUMNS
        .iter()
        .map(
            |&(header, pointer)| match (header, pointer.strip_prefix("compare:")) {
                ("origin" | "insertion", _) => specs(&report, header),
                (_, Some(p)) => cell(compare.pointer(p)),
                _ => cell(report.pointer(pointer)),
            },
        )
        .collect();
    let mut warnings: Vec<(String, usize)> = Vec::new();
    for w in report
        .get("warnings")
        .and_then(Value::as_array)
        .into_iter()
        .flatten()
        .filter_map(Value::as_str)
    {
        let kind = w
            .split_once(':')
            .map_or("other", |(k, _)| k)
            .trim()
            .to_string();
        match warnings.iter_mut().find(|(k, _)| *k == kind) {
            Some((_, n)) => *n += 1,
            None => warnings.push((kind, 1)),
        }
    }
    warnings.sort();
    let command_line = report
        .pointer("/input/command_line")
        .and_then(Value::as_array)
        .map(|words| {
            words
                .iter()
                .filter_map(Value::as_str)
                .collect::<Vec<_>>()
                .join(" ")
        })
        .unwrap_or_default();
    Row {
        folder: folder.display().to_string(),
        status: "ok",
        error: String::new(),
        values,
        warnings,
        version: cell(report.get("fascicle_version")),
        command_line,
    }
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// The table: a header, then one line per row; one `warnings_KIND` column per kind seen.
pub fn table(rows: &[Row]) -> String {
    let kinds: BTreeSet<&str> = rows
        .iter()
        .flat_map(|r| r.warnings.iter().map(|(k, _)| k.as_str()))
        .collect();
    let mut header: Vec<String> = ["folder", "status", "error"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    header.extend(COLUMNS.iter().map(|(h, _)| h.to_string()));
    header.extend(kinds.iter().map(|k| format!("warnings_{k}")));
    header.extend(["fascicle_version".to_string(), "command_line".to_string()]);
    let mut out = header.join(",");
    out.push('\n');
    for r in rows {
        let mut fields: Vec<String> = vec![r.folder.clone(), r.status.to_string(), r.error.clone()];
        fields.extend(r.values.iter().cloned());
        for k in &kinds {
            let n = r
                .warnings
                .iter()
                .find(|(w, _)| w == k)
                .map_or(0, |(_, n)| *n);
            fields.push(if r.status == "ok" {
                n.to_string()
            } else {
                String::new()
            });
        }
        fields.push(r.version.clone());
        fields.push(r.command_line.clone());
        let line: Vec<String> = fields.iter().map(|f| csv_field(f)).collect();
        out.push_str(&line.join(","));
        out.push('\n');
    }
    out
}

/// Runs `fascicle summarize`.
pub fn run(args: SummarizeArgs, ctx: &Context) -> Result<()> {
    ctx.check_output(&args.output)?;
    let rows: Vec<Row> = args.folders.iter().map(|f| row(f)).collect();
    let problems: Vec<String> = rows
        .iter()
        .filter(|r| r.status != "ok")
        .map(|r| format!("{}: {}", r.folder, r.error))
        .collect();
    fascicle::io::write_bytes_atomic(&args.output, table(&rows).as_bytes())?;
    ctx.warn(&problems);
    let ok = rows.len() - problems.len();
    ctx.print_summary(&rows, || {
        format!(
            "{}: {} rows ({ok} runs, {} failed or not runs)\n",
            args.output.display(),
            rows.len(),
            problems.len()
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_are_quoted_only_when_needed() {
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
    }

    #[test]
    fn a_report_becomes_a_row_and_a_missing_one_a_failed_row() {
        let dir = tempfile::tempdir().unwrap();
        let run = dir.path().join("run");
        std::fs::create_dir(&run).unwrap();
        let report = serde_json::json!({
            "fascicle_version": "0.1.0",
            "input": {"source": "m.stl", "scale": 1.0, "command_line": ["fascicle", "run", "m.stl"]},
            "attach": {"specs": [
                {"side": "origin", "resolved": "tip:1"},
                {"side": "origin", "resolved": "tip:2"},
                {"side": "insertion", "resolved": "tip:3"}
            ], "origin_faces": 10},
            "mesh": {"tets": 1234},
            "fascicles": {"length_mm": {"mean": 100.25}},
            "warnings": ["mesh: a", "trace: b", "mesh: c"]
        });
        std::fs::write(run.join("report.json"), report.to_string()).unwrap();
        let failed_run = dir.path().join("failed");
        std::fs::create_dir(&failed_run).unwrap();
        std::fs::write(
            failed_run.join("error.txt"),
            "\nno attachment found\nmore\n",
        )
        .unwrap();
        let other = dir.path().join("other");
        std::fs::create_dir(&other).unwrap();
        let rows: Vec<Row> = [&run, &failed_run, &other].iter().map(|f| row(f)).collect();
        assert_eq!(rows[0].status, "ok");
        assert_eq!(
            rows[0].warnings,
            vec![("mesh".into(), 2), ("trace".into(), 1)]
        );
        assert_eq!(rows[1].error, "no attachment found");
        assert!(rows[2].error.contains("not a run folder"));
        let t = table(&rows);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 4);
        let header: Vec<&str> = lines[0].split(',').collect();
        let first: Vec<&str> = lines[1].split(',').collect();
        let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
        assert_eq!(first[col("origin")], "tip:1+tip:2");
        assert_eq!(first[col("tets")], "1234");
        assert_eq!(first[col("length_mean_mm")], "100.25");
        assert_eq!(first[col("warnings_mesh")], "2");
        assert_eq!(first[col("command_line")], "fascicle run m.stl");
        assert_eq!(first.len(), header.len());
        assert!(lines[2].contains("failed") && lines[2].contains("no attachment found"));
    }
}
