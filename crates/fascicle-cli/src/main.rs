//! The `fascicle` command-line tool: a thin layer over the library that owns flags, progress
//! bars and printing. Exit codes: 0 ok, 1 the input could not be processed, 2 usage error.

use fascicle_cli::{cli, commands, config, progress};

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches};

use cli::Cli;

fn main() -> ExitCode {
    let mut command = Cli::command();
    command.build();
    let args = match config::apply_config(&command, std::env::args_os().collect()) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("error: {e:#}");
            return ExitCode::from(2);
        }
    };
    let matches = match command.try_get_matches_from(args) {
        Ok(m) => m,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(2);
        }
    };
    if let Some(n) = cli.global.threads {
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            eprintln!("error: cannot start {n} threads: {e}");
            return ExitCode::from(1);
        }
    }
    let cancelled = progress::install_ctrlc();
    let ctx = commands::Context::new(&cli.global, cancelled);
    match commands::run(cli.command, &ctx) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            ctx.finish_progress();
            match e.downcast_ref::<fascicle::Error>() {
                // The library's messages are complete (path, record, cause): no chain.
                Some(fascicle::Error::Cancelled) => {
                    eprintln!("error: interrupted; no output was changed");
                    return ExitCode::from(130);
                }
                Some(lib) => eprintln!("error: {lib}"),
                None => eprintln!("error: {e:#}"),
            }
            ExitCode::from(1)
        }
    }
}
