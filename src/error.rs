//! The one error type of the library.
//!
//! Every variant names what went wrong *where* (file, row, column, config key,
//! section) and, where it helps, what to do about it. The binary prints the
//! `Display` form as its one-paragraph error.

use std::path::PathBuf;

/// Everything that can go wrong in evroute's library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file involved.
        path: PathBuf,
        /// The operating system's error.
        error: std::io::Error,
    },

    /// The configuration file is not valid TOML or does not fit the schema.
    #[error("{path}: {message}")]
    ConfigParse {
        /// The configuration file (or `--set` for an override).
        path: PathBuf,
        /// The parser's message, which names the key and line.
        message: String,
    },

    /// A configuration value is out of its allowed range or inconsistent.
    #[error("config key `{key}`: {message}")]
    ConfigValue {
        /// The dotted key, e.g. `vehicle.cg_height_m`.
        key: String,
        /// What was wrong and what is expected.
        message: String,
    },

    /// A `--set key=value` override could not be applied.
    #[error("--set {spec}: {message}")]
    Override {
        /// The override as given.
        spec: String,
        /// What was wrong.
        message: String,
    },

    /// A table (CSV) is malformed.
    #[error("{path}: {location}{message}")]
    Table {
        /// The file.
        path: PathBuf,
        /// `row N, column C: ` or empty when the whole file is at fault.
        location: String,
        /// What was wrong and what is expected.
        message: String,
    },

    /// The road cannot be driven by this vehicle (stall on a grade, no braking
    /// possible on a descent, a start faster than allowed).
    #[error("section {section_id} (s = {chainage_m:.1} m): {message}")]
    Infeasible {
        /// The section's id as in the table.
        section_id: u32,
        /// Where along the road it happens.
        chainage_m: f64,
        /// What happens and how to change the design or the road.
        message: String,
    },

    /// An argument of a library call is unusable (not from a file or the
    /// config: those errors name their source).
    #[error("{what}: {message}")]
    Argument {
        /// The call and argument, e.g. `chain_bound vertices`.
        what: &'static str,
        /// What was wrong and what is expected.
        message: String,
    },

    /// A numerical procedure failed to converge (a bug or a pathological input).
    #[error("numerical failure in {what}: {message}")]
    Numerical {
        /// The procedure.
        what: &'static str,
        /// Details.
        message: String,
    },
}

impl Error {
    /// Shorthand for an I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error: source,
        }
    }

    /// Shorthand for a config value error.
    pub fn config(key: impl Into<String>, message: impl Into<String>) -> Self {
        Error::ConfigValue {
            key: key.into(),
            message: message.into(),
        }
    }
}

/// The library's result type.
pub type Result<T> = std::result::Result<T, Error>;
