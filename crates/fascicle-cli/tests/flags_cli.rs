//! Every flag an error message names exists on the command that prints it. Each subcommand
//! runs in-process with bad values for each of its value-taking flags (and a few bad
//! combinations), and the flags named by the message it would print must all be its own, one
//! of them the flag given. The library names options, never flags; `fascicle_cli::flags`
//! renders them per command.

use std::collections::BTreeSet;
use std::fs;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use clap::FromArgMatches;
use fascicle_cli::cli::{self, Cli};
use fascicle_cli::commands::{self, error_message, Context};

/// The `--name`s a message mentions.
fn flags_named(text: &str) -> Vec<String> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    for i in 0..b.len().saturating_sub(2) {
        let before = if i == 0 { b' ' } else { b[i - 1] };
        if &b[i..i + 2] == b"--" && b[i + 2].is_ascii_lowercase() && !before.is_ascii_alphanumeric()
        {
            let end = (i + 2..b.len())
                .find(|&j| !(b[j].is_ascii_lowercase() || b[j] == b'-'))
                .unwrap_or(b.len());
            out.push(text[i + 2..end].trim_end_matches('-').to_string());
        }
    }
    out
}

/// The message `fascicle ARGS` prints when it fails (`None` when clap refuses the arguments,
/// whose messages name clap's own flags, or when the command succeeds).
fn error_of(args: &[String]) -> Option<(String, String)> {
    let matches = cli::command().try_get_matches_from(args).ok()?;
    let cli = Cli::from_arg_matches(&matches).ok()?;
    let name = cli.command.name();
    let ctx = Context::new(&cli.global, name, Arc::new(AtomicBool::new(false)));
    let e = commands::run(cli.command, &ctx).err()?;
    Some((name.to_string(), error_message(name, &e)))
}

#[test]
fn every_flag_an_error_names_exists_on_the_command_that_prints_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A tiny closed surface, and a run folder whose files exist but cannot be read.
    let tet = d.join("tet.obj");
    fs::write(
        &tet,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n",
    )
    .unwrap();
    let folder = d.join("folder");
    fs::create_dir(&folder).unwrap();
    fs::write(folder.join("surface.stl"), "").unwrap();
    fs::write(folder.join("fascicles.vtp"), "").unwrap();
    let p = |name: &str| d.join(name).display().to_string();
    let missing = p("missing");
    let bases: Vec<(&str, Vec<String>)> = vec![
        ("run", vec![missing.clone(), "-o".into(), p("run_out")]),
        ("phantom", vec!["cylinder".into(), "-o".into(), p("p.stl")]),
        ("inspect", vec![tet.display().to_string()]),
        (
            "repair",
            vec![tet.display().to_string(), "-o".into(), p("r.stl")],
        ),
        ("mesh", vec![missing.clone(), "-o".into(), p("m.msh")]),
        ("solve", vec![missing.clone(), "-o".into(), p("f.vtu")]),
        ("trace", vec![missing.clone(), "-o".into(), p("f.vtp")]),
        ("tubes", vec![missing.clone(), "-o".into(), p("t.stl")]),
        (
            "render",
            vec![folder.display().to_string(), "-o".into(), p("r.png")],
        ),
        (
            "print",
            vec![folder.display().to_string(), "-o".into(), p("print")],
        ),
        (
            "export",
            vec![
                missing.clone(),
                "--to".into(),
                "febio".into(),
                "-o".into(),
                p("e.feb"),
            ],
        ),
    ];
    let bad = [
        "0",
        "-1",
        "nan",
        "1e999",
        "x",
        "2",
        "0x0",
        "99999999999",
        "w<=1",
    ];
    let combinations: [&[&str]; 3] = [
        &["--grid", "3x3", "--seeding", "flux"],
        &["--origin-potential", "1", "--insertion-potential", "1"],
        &["--conductivity", "Body"],
    ];
    let mut cli = cli::command();
    cli.build();
    let mut checked = 0;
    let mut problems = Vec::new();
    for (name, base) in &bases {
        let sub = cli.find_subcommand(name).unwrap();
        let own: BTreeSet<String> = sub
            .get_arguments()
            .filter_map(|a| a.get_long())
            .map(String::from)
            .collect();
        let mut trials: Vec<Vec<String>> = Vec::new();
        for arg in sub.get_arguments() {
            let Some(long) = arg.get_long() else { continue };
            let takes_value = arg.get_num_args().is_some_and(|n| n.takes_values());
            // Hidden flags are aliases (`trace --trace-tolerance` for `--tolerance`).
            if !takes_value
                || arg.is_hide_set()
                || ["output", "config", "threads", "to"].contains(&long)
            {
                continue;
            }
            for v in bad {
                // `--flag=-1`: a separate `-1` would read as a flag.
                trials.push(vec![format!("--{long}={v}")]);
            }
        }
        for c in combinations {
            if c.iter().step_by(2).all(|f| own.contains(&f[2..])) {
                trials.push(c.iter().map(|s| s.to_string()).collect());
            }
        }
        for extra in trials {
            let mut args = vec!["fascicle".to_string(), name.to_string()];
            args.extend(base.iter().cloned());
            args.extend(["-q".to_string(), "--force".to_string()]);
            args.extend(extra.iter().cloned());
            let Some((command, message)) = error_of(&args) else {
                continue;
            };
            checked += 1;
            let named = flags_named(&message);
            let given = flags_named(&extra.join(" "));
            // Every flag named is the command's own, and a message about an option names the
            // flag that was given (`run --trace-tolerance -1` once said `--tolerance`).
            let foreign = named.iter().any(|f| !own.contains(f));
            let elsewhere = !named.is_empty() && !named.iter().any(|f| given.contains(f));
            if foreign || elsewhere {
                problems.push(format!(
                    "`fascicle {command} {}`: {message}",
                    extra.join(" ")
                ));
            }
        }
    }
    assert!(checked > 100, "only {checked} messages were checked");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// A few bad values given to the real binary: the message names the flag given, as the
/// command spells it (`run`'s step tolerance is --trace-tolerance, `trace`'s is --tolerance).
#[test]
fn the_binary_names_the_flag_it_was_given() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("missing").display().to_string();
    let out = dir.path().join("out").display().to_string();
    for (args, expected) in [
        (
            vec!["run", &missing, "--trace-tolerance=-1"],
            "error: --trace-tolerance must be a positive length in mm, not -1",
        ),
        (
            // A negative number is a value, given with `=` or without.
            vec!["run", &missing, "--trace-tolerance", "-1"],
            "error: --trace-tolerance must be a positive length in mm, not -1",
        ),
        (
            vec!["trace", &missing, "--tolerance", "-0.001"],
            "error: --tolerance must be a positive length in mm, not -0.001",
        ),
        (
            vec!["mesh", &missing, "--cell-size", "-2"],
            "error: --cell-size must be a positive length, not -2",
        ),
        (
            vec!["trace", &missing, "--tolerance=-1"],
            "error: --tolerance must be a positive length in mm, not -1",
        ),
        (
            vec!["run", &missing, "--tolerance=2"],
            "error: --tolerance must be between 0 and 1, not 2",
        ),
        (
            vec!["mesh", &missing, "--cell-size=0"],
            "error: --cell-size must be a positive length, not 0",
        ),
        (
            vec!["run", &missing, "--seeds", "0"],
            "error: --seeds must ask for at least 1 fascicle",
        ),
        (
            vec!["run", "--phantom", "cylinder", "--phantom-resolution", "0"],
            "error: --phantom-resolution must be from 4 to 256, not 0",
        ),
    ] {
        let output = std::process::Command::new(env!("CARGO_BIN_EXE_fascicle"))
            .args(&args)
            .args(["-o", &out])
            .output()
            .unwrap();
        assert!(!output.status.success(), "{args:?}");
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(stderr.trim_end(), expected, "{args:?}");
    }
}
