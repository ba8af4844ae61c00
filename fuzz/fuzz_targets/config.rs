//! The `--config FILE.toml` reader: any text, applied to a few subcommands, must give an error
//! or arguments that clap then parses or refuses; never a panic.
#![no_main]

use std::ffi::OsString;
use std::path::Path;

use clap::CommandFactory;
use libfuzzer_sys::fuzz_target;

thread_local! {
    static COMMAND: clap::Command = {
        let mut c = fascicle_cli::cli::Cli::command();
        c.build();
        c
    };
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    COMMAND.with(|cmd| {
        for sub in ["run", "mesh", "trace", "phantom"] {
            let args: Vec<OsString> = ["fascicle", sub, "input.stl"]
                .iter()
                .map(OsString::from)
                .collect();
            if let Ok(out) = fascicle_cli::config::apply_config_text(
                cmd,
                args,
                Path::new("fuzz.toml"),
                text,
            ) {
                let _ = cmd.clone().try_get_matches_from(out);
            }
        }
    });
});
