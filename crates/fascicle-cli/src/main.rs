//! The `fascicle` command-line tool: a thin layer over the library that owns flags, progress
//! bars and printing. Exit codes: 0 ok, 1 the input could not be processed, 2 usage error.

use fascicle_cli::{cli, commands, config, progress};

use std::process::ExitCode;

use clap::FromArgMatches;

use cli::Cli;

fn main() -> ExitCode {
    let mut command = cli::command();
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
    let command = cli.command.name();
    let ctx = commands::Context::new(&cli.global, command, cancelled);
    match commands::run(cli.command, &ctx) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            ctx.finish_progress();
            if let Some(fascicle::Error::Cancelled) = e.downcast_ref::<fascicle::Error>() {
                eprintln!("error: interrupted; no output was changed");
                return ExitCode::from(130);
            }
            eprintln!("error: {}", commands::error_message(command, &e));
            ExitCode::from(1)
        }
    }
}
