//! The simulation wing's errors. Each keeps what caused it as its `source`,
//! so that anyhow's `{:#}` and [`with_causes`] print the whole chain. Which
//! of them are bad input (exit 2) or an unstable run (exit 3) is the
//! binary's to say (`granlog::error`).
use std::path::PathBuf;

pub use granlog_schema::error::with_causes;

/// A source of any type, kept as it is.
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is missing, malformed or outside its allowed range.
    #[error("invalid config: {key}: {message}")]
    Config { key: String, message: String },

    /// A configuration value another library refused (TOML, a distribution, the thread team).
    #[error("invalid config: {key}")]
    ConfigSource {
        key: String,
        #[source]
        source: BoxError,
    },

    /// A config file whose content is wrong: where, and what.
    #[error("invalid config file {path}: {message}")]
    ConfigFile { path: PathBuf, message: String },

    /// A config file that cannot be read: bad input (exit 2), like a malformed one.
    #[error("invalid config file {path}: cannot read it")]
    ConfigUnreadable {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// A config file that is not TOML.
    #[error("invalid config file {path}")]
    ConfigParse {
        path: PathBuf,
        #[source]
        source: Toml,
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

    /// The MCAP writer failed (mcap's error says "I/O error from writing",
    /// its source "No space left on device").
    #[error("{path}: MCAP error")]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },

    /// A write after the log was finished: a bug in the caller.
    #[error("{path}: MCAP error: writer already finished")]
    Finished { path: PathBuf },

    /// A checkpoint file is damaged, foreign or of another version.
    #[error("{path}: bad checkpoint: {message}")]
    BadCheckpoint { path: PathBuf, message: String },

    /// Serialising a checkpoint or an engine's state failed.
    #[error("{what} encoding")]
    Encode {
        what: &'static str,
        #[source]
        source: postcard::Error,
    },

    /// The integration became unstable; the log was finished up to that point.
    #[error("numerical instability at t = {time_s:.6e} s (step {step}): {message}")]
    Unstable { step: u64, time_s: f64, message: String },

    /// Reading a log (a start state, a checkpoint's log) or writing a file atomically.
    #[error(transparent)]
    Log(#[from] granlog_schema::Error),
}

impl Error {
    pub fn config(key: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Config { key: key.into(), message: message.into() }
    }
    pub fn config_source(key: impl Into<String>, source: impl Into<BoxError>) -> Self {
        Error::ConfigSource { key: key.into(), source: source.into() }
    }
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
}

/// A TOML error as its message without the trailing newline toml puts
/// there, so that the CLI's one-line error stays one line; the error itself
/// stays reachable as the source.
#[derive(Debug)]
pub struct Toml(pub BoxError);

impl std::fmt::Display for Toml {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.0.to_string().trim())
    }
}

impl std::error::Error for Toml {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.0.source()
    }
}

impl Toml {
    pub fn new(e: impl Into<BoxError>) -> Toml {
        Toml(e.into())
    }
    pub fn boxed(e: impl Into<BoxError>) -> BoxError {
        Box::new(Toml::new(e))
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
