//! The sweep crate's errors. Each keeps what caused it as its `source`, so
//! that `{:#}` (anyhow) and [`granlog_schema::error::with_causes`] print the
//! whole chain. Exit codes are the binary's (`granlog::error`), not ours.
use std::path::PathBuf;

/// An error of the host's [`TaskConfig`](crate::TaskConfig) or
/// [`TaskRunner`](crate::TaskRunner), kept as the source of ours.
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A setting given on the command line or in the environment is invalid.
    #[error("invalid config: {key}: {message}")]
    Setting { key: String, message: String },

    /// A spec or manifest that is not valid.
    #[error("invalid config file {path}: {message}")]
    File { path: PathBuf, message: String },

    /// A group's or task's config that the host refused: where, and why.
    #[error("invalid config file {path}: {context}")]
    Config {
        path: PathBuf,
        context: String,
        #[source]
        source: BoxError,
    },

    /// DIR/manifest.json is not a manifest.
    #[error("invalid config file {path}: not a granlog sweep manifest")]
    Manifest {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },

    /// The output already exists and --force was not given.
    #[error("{0} already exists; pass --force to overwrite it")]
    OutputExists(PathBuf),

    /// I/O failure on a named file.
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// Joining a stopped run's logs (granlog-analysis's replay) failed.
    #[error(transparent)]
    Join(#[from] granlog_analysis::Error),

    /// Reading a log (granlog-schema's reader).
    #[error(transparent)]
    Log(#[from] granlog_schema::Error),

    /// The host's task runner failed (its error as it is).
    #[error(transparent)]
    Run(BoxError),
}

impl Error {
    pub(crate) fn setting(key: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Setting { key: key.into(), message: message.into() }
    }
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
    pub(crate) fn file(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::File { path: path.into(), message: message.into() }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
