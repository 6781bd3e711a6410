//! Library errors. Each variant maps to one process exit code (see docs/reliability.md, "Exit codes").
use std::path::PathBuf;

/// Everything that can go wrong in granlog's library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is missing, malformed or outside its allowed range.
    #[error("invalid config: {key}: {message}")]
    Config { key: String, message: String },

    /// A TOML file could not be parsed.
    #[error("invalid config file {path}: {message}")]
    ConfigFile { path: PathBuf, message: String },

    /// Command-line arguments that cannot go together (not a config value):
    /// the message names the arguments and the fix.
    #[error("{0}")]
    Usage(String),

    /// The output already exists and --force was not given.
    #[error("{0} already exists; pass --force to overwrite it")]
    OutputExists(PathBuf),

    /// I/O failure on a named file. (Not a `#[source]`: the message already
    /// says it, and anyhow's `{:#}` would print it twice.)
    #[error("{path}: {cause}")]
    Io { path: PathBuf, cause: std::io::Error },

    /// The MCAP writer or reader failed.
    #[error("{path}: MCAP error: {message}")]
    Mcap { path: PathBuf, message: String },

    /// A log is not one granlog can read (foreign, corrupt, wrong schema version).
    #[error("{path}: {message}")]
    BadLog { path: PathBuf, message: String },

    /// A checkpoint file is damaged, foreign or of another version.
    #[error("{path}: bad checkpoint: {message}")]
    BadCheckpoint { path: PathBuf, message: String },

    /// The integration became unstable; the log was finished up to that point.
    #[error("numerical instability at t = {time_s:.6e} s (step {step}): {message}")]
    Unstable { step: u64, time_s: f64, message: String },

    /// An analysis could not produce an answer from its input.
    #[error("{0}")]
    Analysis(String),
}

impl Error {
    pub fn config(key: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Config { key: key.into(), message: message.into() }
    }
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), cause: source }
    }
    /// The process exit code for this error: 2 for invalid input, 3 for an
    /// unstable run, 1 for everything else.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::Config { .. } | Error::ConfigFile { .. } | Error::Usage(_) | Error::OutputExists(_) => 2,
            Error::Unstable { .. } => 3,
            _ => 1,
        }
    }
}

/// `e` and its chain of sources as one line.
pub fn with_causes(e: &dyn std::error::Error) -> String {
    let mut message = e.to_string();
    let mut src = e.source();
    while let Some(s) = src {
        message.push_str(": ");
        message.push_str(&s.to_string());
        src = s.source();
    }
    message
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
