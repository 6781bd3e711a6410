//! The schema crate's errors: reading logs and writing files atomically.
//! Each keeps what caused it as its `source`, so that anyhow's `{:#}` and
//! [`with_causes`] print the whole chain. Exit codes are the binary's
//! (`granlog::error`), not ours.
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum Error {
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

    /// A log is not one granlog can read (foreign, corrupt, wrong schema version).
    #[error("{path}: {message}")]
    BadLog { path: PathBuf, message: String },
}

impl Error {
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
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
