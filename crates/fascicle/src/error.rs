//! The one error type of the library.
//!
//! Every message names what went wrong in terms a user can act on: the file, the record or
//! line inside it, what was found and what was expected. Options are named by their
//! [`OptionName`], never by a command-line flag; the CLI prints `Display` with its flags in
//! place of the option keys.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::options::OptionName;

/// Result alias used throughout the library.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Where inside a file a problem was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Location {
    /// 1-based line of a text file.
    Line(usize),
    /// 0-based byte offset of a binary file.
    Byte(u64),
    /// A named record, e.g. "triangle 12" or "element 3 of block 2".
    Record(String),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::Line(n) => write!(f, "line {n}"),
            Location::Byte(n) => write!(f, "byte {n}"),
            Location::Record(r) => f.write_str(r),
        }
    }
}

/// Every failure the library reports.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The operating system refused a read or write.
    #[error("{path}: cannot {action}: {source}")]
    Io {
        path: PathBuf,
        /// "read", "write", "create", "rename", ...
        action: &'static str,
        #[source]
        source: std::io::Error,
    },

    /// A file's content does not follow its format.
    #[error("{}{}: {message}", display_path(.path), display_location(.location))]
    Format {
        /// The file, when known (readers also work on in-memory bytes).
        path: Option<PathBuf>,
        location: Option<Location>,
        message: String,
    },

    /// An option has a value the stage cannot use. `problem` says what is wrong and what is
    /// expected, and follows the option's name: "`mesh.cell_size` must be a positive length,
    /// not -1" (the command line shows its flag instead of the key).
    #[error("{option} {problem}")]
    Option { option: OptionName, problem: String },

    /// The input is well-formed but cannot be processed (an open surface, an empty
    /// attachment, a singular system, ...). The message says what to do.
    #[error("{0}")]
    Input(String),

    /// The request would exceed a resource limit; the message gives the estimate and the
    /// option that changes it.
    #[error("{0}")]
    Limit(String),

    /// An external program (gmsh) is missing or failed.
    #[error("{0}")]
    External(String),

    /// The user interrupted the work (Ctrl-C).
    #[error("interrupted")]
    Cancelled,
}

fn display_path(path: &Option<PathBuf>) -> String {
    match path {
        Some(p) => p.display().to_string(),
        None => "input".to_string(),
    }
}

fn display_location(location: &Option<Location>) -> String {
    match location {
        Some(l) => format!(", {l}"),
        None => String::new(),
    }
}

impl Error {
    /// A format error at a location, without a path yet (see [`Error::with_path`]).
    pub fn format(location: Option<Location>, message: impl Into<String>) -> Self {
        Error::Format {
            path: None,
            location,
            message: message.into(),
        }
    }

    /// A format error on a given line.
    pub fn at_line(line: usize, message: impl Into<String>) -> Self {
        Self::format(Some(Location::Line(line)), message)
    }

    /// A format error at a byte offset.
    pub fn at_byte(byte: u64, message: impl Into<String>) -> Self {
        Self::format(Some(Location::Byte(byte)), message)
    }

    /// A format error on a named record.
    pub fn at_record(record: impl Into<String>, message: impl Into<String>) -> Self {
        Self::format(Some(Location::Record(record.into())), message)
    }

    /// An error about the value of `option`; `problem` follows its name ("must be at least 1").
    pub fn option(option: OptionName, problem: impl Into<String>) -> Self {
        Error::Option {
            option,
            problem: problem.into(),
        }
    }

    /// An input error.
    pub fn input(message: impl Into<String>) -> Self {
        Error::Input(message.into())
    }

    /// An I/O error on a path.
    pub fn io(path: impl AsRef<Path>, action: &'static str, source: std::io::Error) -> Self {
        Error::Io {
            path: path.as_ref().to_path_buf(),
            action,
            source,
        }
    }

    /// Attaches a file path to a format error that has none (readers of in-memory bytes
    /// produce those); other errors pass unchanged.
    pub fn with_path(self, path: impl AsRef<Path>) -> Self {
        match self {
            Error::Format {
                path: None,
                location,
                message,
            } => Error::Format {
                path: Some(path.as_ref().to_path_buf()),
                location,
                message,
            },
            other => other,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_error_names_file_and_line() {
        let e = Error::at_line(12, "expected 3 vertex indices, found 2").with_path("a/b.obj");
        assert_eq!(
            e.to_string(),
            "a/b.obj, line 12: expected 3 vertex indices, found 2"
        );
    }

    #[test]
    fn format_error_without_path_says_input() {
        let e = Error::at_byte(84, "truncated");
        assert_eq!(e.to_string(), "input, byte 84: truncated");
    }

    #[test]
    fn with_path_keeps_an_existing_path() {
        let e = Error::at_line(1, "x")
            .with_path("first")
            .with_path("second");
        assert!(e.to_string().starts_with("first"));
    }
}
