//! Helpers for driving the `fascicle` binary in tests.

#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output};

/// The result of one `fascicle` invocation.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

impl Run {
    /// Parses stdout as JSON.
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.stdout)
            .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", self.stdout))
    }
}

fn finish(out: Output) -> Run {
    Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Runs `fascicle ARGS` in `dir`.
pub fn fascicle(dir: &Path, args: &[&str]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_fascicle"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the fascicle binary runs");
    finish(out)
}

/// Runs `fascicle ARGS` and asserts success.
pub fn ok(dir: &Path, args: &[&str]) -> Run {
    let r = fascicle(dir, args);
    assert_eq!(
        r.code, 0,
        "fascicle {args:?} failed:\n{}\n{}",
        r.stdout, r.stderr
    );
    r
}

/// Runs `fascicle` with a command line of words separated by single spaces (no quoting) and
/// asserts success.
pub fn ok_words(dir: &Path, line: &str) -> Run {
    ok(dir, &line.split(' ').collect::<Vec<_>>())
}

/// The rows of a CSV table written by `summarize`, by header (quoted fields may hold commas).
pub fn read_table(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    lines
        .map(|line| {
            let fields = split_csv(line);
            assert_eq!(fields.len(), header.len(), "{line}");
            header.iter().cloned().zip(fields).collect()
        })
        .collect()
}

/// The fields of one CSV line (quoted fields may hold commas and doubled quotes).
pub fn split_csv(line: &str) -> Vec<String> {
    let (mut fields, mut field, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => fields.push(std::mem::take(&mut field)),
            _ => field.push(c),
        }
    }
    fields.push(field);
    fields
}
