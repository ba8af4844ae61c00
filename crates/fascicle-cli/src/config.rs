//! `--config FILE.toml`: every option of a subcommand also has a key; flags on the command line
//! win.
//!
//! Keys are the long flag names (`cell-size` or `cell_size`). Top-level keys apply to every
//! subcommand that has that option; a table named after a subcommand (`[mesh]`, `[trace]`)
//! applies to it alone and must only hold that subcommand's options. The config is applied by
//! inserting `--key value` arguments in front of the user's own, for every key whose flag the
//! user did not give (as `--key=value`, so that a negative number is a value), so parsing,
//! validation and help stay those of clap.

use std::ffi::OsString;
use std::path::Path;

use anyhow::{anyhow, bail, Context, Result};
use clap::Command;

/// Returns `args` with the options of the config file inserted after the subcommand name.
/// `args[0]` is the program; the subcommand is the first argument that names one.
pub fn apply_config(cmd: &Command, args: Vec<OsString>) -> Result<Vec<OsString>> {
    let Some(path) = config_path(&args) else {
        return Ok(args);
    };
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{}: cannot read the config file", path.display()))?;
    apply_config_text(cmd, args, &path, &text)
}

/// [`apply_config`] with the config file's `text` (read from `path`, named in errors) given.
pub fn apply_config_text(
    cmd: &Command,
    args: Vec<OsString>,
    path: &Path,
    text: &str,
) -> Result<Vec<OsString>> {
    let table: toml::Table = text
        .parse()
        .map_err(|e| anyhow!("{}: invalid TOML: {e}", path.display()))?;
    let Some((sub_index, sub)) = args
        .iter()
        .enumerate()
        .skip(1)
        .find_map(|(i, a)| cmd.find_subcommand(a.to_str()?).map(|s| (i, s)))
    else {
        return Ok(args);
    };
    let given: Vec<String> = args[sub_index + 1..]
        .iter()
        .filter_map(|a| a.to_str())
        .filter_map(|a| a.strip_prefix("--"))
        .map(|a| a.split('=').next().unwrap_or(a).to_string())
        .collect();
    let mut inserted = Vec::new();
    for (key, value) in &table {
        if let toml::Value::Table(section) = value {
            if key == sub.get_name() {
                for (k, v) in section {
                    push_option(sub, k, v, &given, &mut inserted, true, path)?;
                }
            } else if cmd.find_subcommand(key).is_none() {
                bail!("{}: [{key}] is not a fascicle subcommand", path.display());
            }
        } else {
            push_option(sub, key, value, &given, &mut inserted, false, path)?;
        }
    }
    let mut out = args[..=sub_index].to_vec();
    out.extend(inserted);
    out.extend_from_slice(&args[sub_index + 1..]);
    Ok(out)
}

/// Finds `--config PATH` or `--config=PATH` anywhere in the arguments.
fn config_path(args: &[OsString]) -> Option<std::path::PathBuf> {
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let s = a.to_str()?;
        if s == "--config" {
            return it.next().map(|p| Path::new(p).to_path_buf());
        }
        if let Some(p) = s.strip_prefix("--config=") {
            return Some(Path::new(p).to_path_buf());
        }
    }
    None
}

fn push_option(
    sub: &Command,
    key: &str,
    value: &toml::Value,
    given: &[String],
    out: &mut Vec<OsString>,
    strict: bool,
    path: &Path,
) -> Result<()> {
    let flag = key.replace('_', "-");
    if flag == "config" {
        return Ok(());
    }
    let Some(arg) = sub
        .get_arguments()
        .find(|a| a.get_long() == Some(flag.as_str()))
    else {
        if strict {
            bail!(
                "{}: `{key}` is not an option of `fascicle {}` (see `fascicle {} --help`)",
                path.display(),
                sub.get_name(),
                sub.get_name()
            );
        }
        return Ok(());
    };
    if given.iter().any(|g| g == &flag) {
        return Ok(());
    }
    let takes_value = arg.get_num_args().map(|n| n.takes_values()).unwrap_or(true)
        && !matches!(
            arg.get_action(),
            clap::ArgAction::SetTrue | clap::ArgAction::Count
        );
    let values: Vec<&toml::Value> = match value {
        toml::Value::Array(items) => items.iter().collect(),
        v => vec![v],
    };
    for v in values {
        match (takes_value, v) {
            (false, toml::Value::Boolean(true)) => out.push(format!("--{flag}").into()),
            (false, toml::Value::Boolean(false)) => {}
            (false, _) => bail!("{}: `{key}` is a switch: use true or false", path.display()),
            (true, toml::Value::String(s)) => out.push(format!("--{flag}={s}").into()),
            (true, toml::Value::Integer(i)) => out.push(format!("--{flag}={i}").into()),
            (true, toml::Value::Float(f)) => out.push(format!("--{flag}={f}").into()),
            (true, toml::Value::Boolean(b)) => out.push(format!("--{flag}={b}").into()),
            (true, _) => bail!(
                "{}: `{key}` must be a string, number or boolean",
                path.display()
            ),
        }
    }
    Ok(())
}
