//! The reproduction's errors: a protocol, refinement plan or collect table
//! that is not valid, a named file that cannot be read or written, and the
//! other crates' errors kept whole. Exit codes are the binary's
//! (`granlog::error`), not ours.
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A setting is missing, malformed or outside its allowed range.
    #[error("invalid config: {key}: {message}")]
    Config { key: String, message: String },

    /// A file of settings or tables (a protocol, a refinement plan, a
    /// collect table) is not valid.
    #[error("invalid config file {path}: {message}")]
    ConfigFile { path: PathBuf, message: String },

    /// I/O failure on a named file.
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    #[error(transparent)]
    Schema(#[from] granlog_schema::Error),

    #[error(transparent)]
    Analysis(#[from] granlog_analysis::Error),

    #[error(transparent)]
    Sweep(#[from] granlog_sweep::Error),
}

impl Error {
    pub fn config(key: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Config { key: key.into(), message: message.into() }
    }
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
