//! The one error type of the shared crate. Every variant names the file, key or column
//! involved, so a message printed on one line tells the user what to fix and where.

use std::path::PathBuf;

/// Errors from loading scenes and reading or writing tables.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read, created, synced or renamed.
    #[error("{path}: {source}")]
    Io {
        /// The file involved.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The scene file is not valid TOML or does not match the scene's structure.
    #[error("{path}:{line}:{column}: {message}")]
    SceneSyntax {
        /// The scene file (or `<embedded>`).
        path: String,
        /// 1-based line of the offending text.
        line: usize,
        /// 1-based column of the offending text.
        column: usize,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A scene value is outside its allowed range.
    #[error("scene key `{key}` = {value}: {limit}")]
    Invalid {
        /// Dotted key, e.g. `fluid.tau`.
        key: String,
        /// The offending value, as written.
        value: String,
        /// The limit it breaks.
        limit: String,
    },
    /// A table file lacks a required column.
    #[error("{path}: table `{table}` has no column `{column}`")]
    MissingColumn {
        /// The file read.
        path: PathBuf,
        /// The table kind expected.
        table: &'static str,
        /// The missing column.
        column: String,
    },
    /// A table column has the wrong Arrow type or holds nulls where none are allowed.
    #[error("{path}: column `{column}` of table `{table}` {problem}")]
    BadColumn {
        /// The file read.
        path: PathBuf,
        /// The table kind expected.
        table: &'static str,
        /// The offending column.
        column: String,
        /// What is wrong with it.
        problem: String,
    },
    /// A table's contents are inconsistent (e.g. columns of different lengths).
    #[error("{path}: table `{table}`: {message}")]
    BadTable {
        /// The file involved.
        path: PathBuf,
        /// The table kind.
        table: &'static str,
        /// What is wrong.
        message: String,
    },
    /// Another process holds the run directory's lock ([`crate::lock::RunLock`]).
    #[error("{dir} is in use by {holder}; wait for it or choose another --out")]
    InUse {
        /// The run directory.
        dir: PathBuf,
        /// Who holds it, as the lock file says (`pid N (started …)`).
        holder: String,
    },
    /// An input implies more memory than the budget allows, or the limit is unreadable
    /// ([`crate::budget`]).
    #[error("{message}")]
    Memory {
        /// The input, the estimate and the limit, on one line.
        message: String,
    },
    /// The Parquet or Arrow library reported an error.
    #[error("{path}: {message}")]
    Format {
        /// The file involved.
        path: PathBuf,
        /// The library's message.
        message: String,
    },
}

impl Error {
    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }

    /// An [`Error::Invalid`] for a scene key.
    pub fn invalid(key: impl Into<String>, value: impl ToString, limit: impl Into<String>) -> Self {
        Error::Invalid { key: key.into(), value: value.to_string(), limit: limit.into() }
    }

    /// An [`Error::Format`] for `path`. The message of a library that quotes the file
    /// (a field name, a value) may hold control characters: they are escaped, so the
    /// error stays on one line.
    pub fn format(path: impl Into<PathBuf>, message: impl ToString) -> Self {
        Error::Format { path: path.into(), message: escape_controls(&message.to_string()) }
    }
}

/// `text` with every control character written as its escape (`\n`, `\u{5}`).
pub fn escape_controls(text: &str) -> String {
    text.chars().map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() }).collect()
}

/// Result with the shared crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
