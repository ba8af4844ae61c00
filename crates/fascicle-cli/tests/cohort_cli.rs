//! Cohorts: `fascicle summarize` and the Snakemake workflow of `workflows/cohort` (run where
//! snakemake is installed; `.ci/run` pip-installs it).

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::SystemTime;

use common::{fascicle, read_table};
use serde_json::Value;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn report(folder: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(folder.join("report.json")).unwrap()).unwrap()
}

/// A number cell equals the report's value exactly.
fn same_number(cell: &str, value: &Value) {
    let expected = value
        .as_f64()
        .unwrap_or_else(|| panic!("{value} is not a number"));
    assert_eq!(cell.parse::<f64>().unwrap(), expected, "{cell} vs {value}");
}

fn check_row(row: &BTreeMap<String, String>, folder: &Path) {
    let r = report(folder);
    assert_eq!(row["status"], "ok", "{row:?}");
    for (column, pointer) in [
        ("tets", "/mesh/tets"),
        ("solver_residual", "/solve/residual"),
        ("seeded", "/fascicles/seeded"),
        ("reached_insertion", "/fascicles/reached_insertion"),
        ("length_mean_mm", "/fascicles/length_mm/mean"),
        ("length_max_mm", "/fascicles/length_mm/max"),
        ("pennation_mean_deg", "/fascicles/pennation_deg/mean"),
        (
            "insertion_pennation_mean_deg",
            "/fascicles/attachment_pennation_deg/insertion/mean",
        ),
        ("pcsa_mm2", "/fascicles/pcsa_mm2"),
        ("coverage_p95_mm", "/fascicles/coverage_mm/p95"),
    ] {
        same_number(&row[column], r.pointer(pointer).unwrap());
    }
    assert_eq!(row["input"], r["input"]["source"].as_str().unwrap());
    assert_eq!(
        row["fascicle_version"],
        r["fascicle_version"].as_str().unwrap()
    );
    let words: Vec<&str> = r["input"]["command_line"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    assert!(
        words.contains(&"run") && words.contains(&"--seeds"),
        "{words:?}"
    );
    assert_eq!(row["command_line"], words.join(" "));
}

#[test]
fn summarize_reads_every_folder_and_reports_the_ones_that_are_not_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = fascicle(
        d,
        &[
            "run",
            "--phantom",
            "spindle",
            "--resolution",
            "20",
            "--seeds",
            "50",
            "-o",
            "good",
            "-q",
        ],
    );
    assert_eq!(run.code, 0, "{}", run.stderr);
    std::fs::create_dir_all(d.join("failed")).unwrap();
    std::fs::write(d.join("failed/error.txt"), "no tendon tips found\n").unwrap();
    std::fs::create_dir_all(d.join("photos")).unwrap();
    let s = fascicle(
        d,
        &[
            "summarize",
            "good",
            "failed",
            "photos",
            "missing",
            "-o",
            "table.csv",
        ],
    );
    assert_eq!(s.code, 0, "{}", s.stderr);
    assert!(
        s.stderr.contains("warning: failed: no tendon tips found"),
        "{}",
        s.stderr
    );
    assert!(
        s.stderr.contains("photos: not a run folder"),
        "{}",
        s.stderr
    );
    assert!(s.stderr.contains("missing: not a folder"), "{}", s.stderr);
    let rows = read_table(&d.join("table.csv"));
    assert_eq!(rows.len(), 4);
    check_row(&rows[0], &d.join("good"));
    // Every number of the row is written as report.json holds it, to the last digit (a read
    // that lost an ulp printed 1.5725258184957292e-14 for 1.572525818495729e-14).
    let report = std::fs::read_to_string(d.join("good/report.json")).unwrap();
    let decimals: Vec<&String> = rows[0]
        .values()
        .filter(|v| v.contains('.') && v.parse::<f64>().is_ok())
        .collect();
    assert!(decimals.len() > 10, "{:?}", rows[0]);
    for v in decimals {
        assert!(report.contains(v.as_str()), "{v} is not in report.json");
    }
    assert_eq!(rows[1]["status"], "failed");
    assert_eq!(rows[1]["error"], "no tendon tips found");
    assert!(rows[1]["tets"].is_empty());
    // An existing table needs --force.
    let again = fascicle(d, &["summarize", "good", "-o", "table.csv"]);
    assert_ne!(again.code, 0);
    assert!(again.stderr.contains("--force"), "{}", again.stderr);
}

fn snakemake_available() -> bool {
    Command::new("snakemake")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

fn modified(path: &Path) -> SystemTime {
    std::fs::metadata(path).unwrap().modified().unwrap()
}

/// Every file of a run folder but report.json, and report.json without its timings.
fn run_contents(folder: &Path) -> (BTreeMap<String, Vec<u8>>, Value) {
    let mut files = BTreeMap::new();
    for entry in std::fs::read_dir(folder).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if path.is_file() && name != "report.json" {
            files.insert(name, std::fs::read(&path).unwrap());
        }
    }
    (files, untimed(report(folder)))
}

fn untimed(v: Value) -> Value {
    match v {
        Value::Object(map) => Value::Object(
            map.into_iter()
                .filter(|(k, _)| !(k.ends_with("seconds") || k == "timings_s"))
                .map(|(k, v)| (k, untimed(v)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.into_iter().map(untimed).collect()),
        other => other,
    }
}

#[test]
fn the_cohort_workflow_runs_a_manifest_summarizes_it_and_reruns_only_what_is_missing() {
    if !snakemake_available() {
        eprintln!("snakemake is not installed (pip install snakemake): skipped");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // Three shapes times two seeds, one run that fails, and the paper's cut biceps where the
    // data is beside the repository.
    let mut manifest = String::from("subject,muscle,surface,origin,insertion,options\n");
    for seed in [1, 2] {
        for shape in ["spindle", "fan", "cylinder"] {
            manifest.push_str(&format!(
                "s{seed},{shape},phantom:{shape},,,--seeds 60 --random-seed {seed} --resolution 24\n"
            ));
        }
    }
    manifest.push_str("s3,cylinder,phantom:cylinder,group:nothing,bottom,--seeds 60\n");
    let data = repo().join("../shared/data/biceps-cut.stl");
    let with_data = data.is_file();
    if with_data {
        manifest.push_str(&format!(
            "paper,biceps,{},,,--seeds 200\n",
            data.canonicalize().unwrap().display()
        ));
    } else {
        eprintln!(
            "{} not present: the real scan's row is left out",
            data.display()
        );
    }
    std::fs::write(d.join("manifest.csv"), manifest).unwrap();
    let snakefile = repo().join("workflows/cohort/Snakefile");
    let snakemake = |extra: &[&str]| {
        let out = Command::new("snakemake")
            .arg("-s")
            .arg(&snakefile)
            .args(["-j", "2", "--config"])
            .arg(format!("fascicle={}", env!("CARGO_BIN_EXE_fascicle")))
            .args(["threads=1", "mem_mb=3000"])
            .args(extra)
            .current_dir(d)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "snakemake failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    snakemake(&[]);
    let results = d.join("results");
    let rows = read_table(&results.join("summary.csv"));
    assert_eq!(rows.len(), 7 + usize::from(with_data));
    for row in &rows {
        let folder = d.join(&row["folder"]);
        if row["folder"].ends_with("s3/cylinder") {
            assert_eq!(row["status"], "failed");
            assert!(row["error"].contains("group:nothing"), "{row:?}");
            assert!(folder.join("error.txt").is_file());
        } else {
            check_row(row, &folder);
        }
    }
    // The two seeds give different fascicles of the same shape.
    let fan = |s: &str| {
        rows.iter()
            .find(|r| r["folder"] == format!("results/{s}/fan"))
            .unwrap()
    };
    assert_ne!(fan("s1")["length_mean_mm"], fan("s2")["length_mean_mm"]);
    assert_eq!(fan("s1")["tets"], fan("s2")["tets"]);

    // A deleted result is made again, alone, and the same; the others stay untouched.
    let gone = results.join("s2/fan");
    let before = run_contents(&gone);
    let others: Vec<(PathBuf, SystemTime)> = ["s1/spindle", "s2/spindle", "s1/fan", "s1/cylinder"]
        .iter()
        .map(|f| {
            let p = results.join(f).join("report.json");
            (p.clone(), modified(&p))
        })
        .collect();
    std::fs::remove_dir_all(&gone).unwrap();
    snakemake(&[]);
    assert!(gone.join("report.json").is_file());
    for (p, t) in &others {
        assert_eq!(modified(p), *t, "{} was made again", p.display());
    }
    assert_eq!(run_contents(&gone), before);
    // Nothing left to do: a second call changes nothing.
    let table = modified(&results.join("summary.csv"));
    snakemake(&[]);
    assert_eq!(modified(&results.join("summary.csv")), table);
}
