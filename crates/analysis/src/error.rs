//! The analysis wing's errors. Each keeps what caused it as its `source`, so
//! that anyhow's `{:#}` and [`with_causes`] print the whole chain. Exit
//! codes are the binary's (`granlog::error`), not ours.
use std::path::PathBuf;

pub use granlog_schema::error::with_causes;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An analysis could not produce an answer from its input: what is missing.
    #[error("{0}")]
    Analysis(String),

    /// `recover` asked to write over the log it reads.
    #[error("OUTPUT {} is the input: recover writes a new log beside the damaged one; give another OUTPUT file", .0.display())]
    OutputIsInput(PathBuf),

    /// I/O failure on a named file.
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// The MCAP writer failed (`recover`).
    #[error("{path}: MCAP error")]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },

    /// A log or table that is not what the analysis needs: where, and what.
    #[error("{path}: {message}")]
    BadLog { path: PathBuf, message: String },

    /// Reading a log (granlog-schema's reader) or writing a file atomically.
    #[error(transparent)]
    Log(#[from] granlog_schema::Error),
}

impl Error {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
