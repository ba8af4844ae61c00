//! The one table from the library's option names to this command line's flags.
//!
//! The library names an option by its [`OptionName`] and writes it into messages as its key in
//! backticks (`` `mesh.cell_size` ``); [`render`] replaces every key with the flag that sets
//! the option on the command that prints the message (`--cell-size`), or, where that command
//! has none, with a plain description ("the largest segment length"). So a message never names
//! a flag its command does not have; a test walks [`FLAGS`] against the clap definitions.

use fascicle::options::OptionName;

/// Every subcommand (for options whose flag is global).
const ALL_COMMANDS: &[&str] = &[
    "run",
    "phantom",
    "inspect",
    "repair",
    "mesh",
    "solve",
    "trace",
    "tubes",
    "render",
    "print",
    "export",
    "summarize",
    "compare",
    "view",
    "formats",
];

/// One option's flag on some commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    pub option: OptionName,
    /// The long flag, with its dashes.
    pub flag: &'static str,
    /// The subcommands that have it.
    pub commands: &'static [&'static str],
}

const fn on(option: OptionName, flag: &'static str, commands: &'static [&'static str]) -> Binding {
    Binding {
        option,
        flag,
        commands,
    }
}

const REPAIR: &[&str] = &["repair", "run"];
const ATTACH: &[&str] = &["mesh", "solve", "run"];
const MESH: &[&str] = &["mesh", "run"];
const SOLVE: &[&str] = &["solve", "run"];
const TRACE: &[&str] = &["trace", "run"];
const TUBES: &[&str] = &["tubes", "print", "run"];
const RENDER: &[&str] = &["render", "run"];

/// Which flag sets each library option, on which commands. An option missing here (or from a
/// command's entry) has no flag there and is described in words.
pub const FLAGS: &[Binding] = &[
    on(
        OptionName::Scale,
        "--scale",
        &["run", "inspect", "repair", "mesh", "tubes"],
    ),
    on(OptionName::Cuts, "--cut", REPAIR),
    on(OptionName::Smooth, "--smooth", REPAIR),
    on(OptionName::Components, "--components", REPAIR),
    on(OptionName::Origin, "--origin", ATTACH),
    on(OptionName::Insertion, "--insertion", ATTACH),
    on(OptionName::CellSize, "--cell-size", MESH),
    on(OptionName::Resolution, "--resolution", MESH),
    on(OptionName::Grading, "--grading", MESH),
    on(OptionName::MinCellSize, "--min-cell-size", MESH),
    on(OptionName::CellsAcross, "--cells-across", MESH),
    on(OptionName::Refine, "--refine", MESH),
    on(OptionName::Mesher, "--mesher", MESH),
    on(OptionName::Solver, "--solver", SOLVE),
    on(OptionName::Tolerance, "--tolerance", SOLVE),
    on(OptionName::Bc, "--bc", SOLVE),
    on(OptionName::OriginPotential, "--origin-potential", SOLVE),
    on(
        OptionName::InsertionPotential,
        "--insertion-potential",
        SOLVE,
    ),
    on(OptionName::Conductivity, "--conductivity", SOLVE),
    on(OptionName::Seeding, "--seeding", TRACE),
    on(OptionName::Seeds, "--seeds", TRACE),
    on(OptionName::Grid, "--grid", TRACE),
    // `run` also has the solver's --tolerance, so the step tolerance is --trace-tolerance
    // there (and, hidden, on `trace` too).
    on(OptionName::TraceTolerance, "--tolerance", &["trace"]),
    on(OptionName::TraceTolerance, "--trace-tolerance", &["run"]),
    on(OptionName::MaxLength, "--max-length", TRACE),
    on(OptionName::TraceMemory, "--max-memory", &["run"]),
    on(OptionName::MaxMemory, "--max-memory", &["run"]),
    on(OptionName::Outputs, "--outputs", &["run"]),
    on(OptionName::TubeRadius, "--tube-radius", TUBES),
    on(OptionName::TubeSides, "--tube-sides", TUBES),
    on(OptionName::MaxFibers, "--max-fibers", TUBES),
    on(OptionName::Fit, "--fit", TUBES),
    on(OptionName::Width, "--size", RENDER),
    on(OptionName::Height, "--size", RENDER),
    on(OptionName::View, "--view", RENDER),
    on(OptionName::PhantomResolution, "--resolution", &["phantom"]),
    on(
        OptionName::PhantomResolution,
        "--phantom-resolution",
        &["run"],
    ),
    on(OptionName::Holes, "--holes", &["phantom"]),
    on(OptionName::Noise, "--noise", &["phantom"]),
    on(OptionName::PhantomAngle, "--angle", &["phantom"]),
    on(OptionName::Force, "--force", ALL_COMMANDS),
    on(OptionName::DtiConvention, "--dti-convention", &["compare"]),
    on(OptionName::DtiFrame, "--dti-frame", &["compare"]),
    on(OptionName::MinFa, "--min-fa", &["compare"]),
    on(OptionName::Tendon, "--tendon", &["run", "trace"]),
    on(
        OptionName::TendonFraction,
        "--tendon-fraction",
        &["run", "trace"],
    ),
    on(OptionName::ModelStrain, "--strain", &["export"]),
    on(OptionName::ModelElements, "--elements", &["export"]),
    on(OptionName::ModelMaterial, "--material", &["export"]),
    on(OptionName::ModelMuscle, "--muscle-material", &["export"]),
    on(OptionName::ModelTendon, "--tendon-material", &["export"]),
];

/// The flag that sets `option` on `command`, if it has one.
pub fn flag(command: &str, option: OptionName) -> Option<&'static str> {
    FLAGS
        .iter()
        .find(|b| b.option == option && b.commands.contains(&command))
        .map(|b| b.flag)
}

/// `message` as `command` prints it: every option key in backticks replaced by the command's
/// flag for it, or by the option's description where the command has none.
pub fn render(command: &str, message: &str) -> String {
    fascicle::settings::name_options(message, |option| flag(command, option).map(str::to_string))
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    use super::*;
    use crate::cli::Cli;

    #[test]
    fn every_flag_of_the_table_exists_on_its_commands() {
        let mut cli = Cli::command();
        cli.build();
        let names: Vec<&str> = cli
            .get_subcommands()
            .map(|c| c.get_name())
            .filter(|&n| n != "help")
            .collect();
        assert_eq!(
            {
                let mut n = names.clone();
                n.sort_unstable();
                n
            },
            {
                let mut a = ALL_COMMANDS.to_vec();
                a.sort_unstable();
                a
            },
            "ALL_COMMANDS lists every subcommand"
        );
        for b in FLAGS {
            for &command in b.commands {
                let sub = cli
                    .find_subcommand(command)
                    .unwrap_or_else(|| panic!("no subcommand {command}"));
                let long = b.flag.strip_prefix("--").expect("flags start with --");
                assert!(
                    sub.get_arguments().any(|a| a.get_long() == Some(long)),
                    "{:?}: `fascicle {command}` has no {}",
                    b.option,
                    b.flag
                );
            }
        }
        // One flag per option and command.
        for &option in OptionName::ALL {
            for &command in ALL_COMMANDS {
                let n = FLAGS
                    .iter()
                    .filter(|b| b.option == option && b.commands.contains(&command))
                    .count();
                assert!(n <= 1, "{option:?} has {n} flags on {command}");
            }
        }
    }

    #[test]
    fn every_option_an_error_can_name_is_a_flag_of_the_command_or_words() {
        // Each option of each stage's options, as each subcommand would print an error about
        // it: the flag it names is one of the subcommand's own, and no key is left.
        let mut cli = Cli::command();
        cli.build();
        for &command in ALL_COMMANDS {
            let sub = cli.find_subcommand(command).unwrap();
            for &option in OptionName::ALL {
                let e = fascicle::Error::option(option, "must be at least 1");
                let text = render(command, &e.to_string());
                assert!(!text.contains('`'), "`fascicle {command}`: {text}");
                match flag(command, option) {
                    Some(f) => {
                        assert_eq!(text, format!("{f} must be at least 1"));
                        let long = f.strip_prefix("--").unwrap();
                        assert!(
                            sub.get_arguments().any(|a| a.get_long() == Some(long)),
                            "`fascicle {command}` has no {f} for {option:?}"
                        );
                    }
                    None => {
                        assert!(!text.contains("--"), "`fascicle {command}`: {text}");
                        assert!(text.starts_with(option.description()), "{text}");
                    }
                }
            }
        }
    }

    #[test]
    fn messages_name_the_flag_of_their_command_or_describe_the_option() {
        let m = format!(
            "raise {}, or lower {} ({} here)",
            OptionName::MaxSegment,
            OptionName::Seeds,
            OptionName::TraceTolerance
        );
        assert_eq!(
            render("trace", &m),
            "raise the largest segment length, or lower --seeds (--tolerance here)"
        );
        assert_eq!(
            render("run", &m),
            "raise the largest segment length, or lower --seeds (--trace-tolerance here)"
        );
        assert_eq!(render("mesh", "no `keys` here"), "no `keys` here");
    }
}
