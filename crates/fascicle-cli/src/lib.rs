//! The `fascicle` command line as a library: argument definitions (clap), the TOML config,
//! progress bars and one module per subcommand. The binary (`src/main.rs`) only parses and
//! dispatches; the library form lets the fuzzers and tests drive the config reader directly.

pub mod cli;
pub mod commands;
pub mod config;
pub mod flags;
pub mod progress;
pub mod view;
