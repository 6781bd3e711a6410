//! The CLI's errors and its exit codes (docs/reliability.md, "Exit codes").
//!
//! Each library crate has its own error type that keeps its sources; this
//! one holds them as they are (transparent variants: the wording is theirs,
//! the chain of sources too) beside the errors the CLI itself finds in its
//! arguments. [`exit_code`] says which of them all are bad input (2), an
//! unstable run (3), or anything else (1).
use std::error::Error as StdError;
use std::path::PathBuf;

pub use granlog_schema::error::with_causes;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A flag or setting is missing, malformed or outside its allowed range.
    #[error("invalid config: {key}: {message}")]
    Config { key: String, message: String },

    /// A file of settings (a protocol, a refinement plan) is not valid.
    #[error("invalid config file {path}: {message}")]
    ConfigFile { path: PathBuf, message: String },

    /// Command-line arguments that cannot go together (not a config value):
    /// the message names the arguments and the fix.
    #[error("{0}")]
    Usage(String),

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

    /// A log that is not what the command needs: where, and what.
    #[error("{path}: {message}")]
    BadLog { path: PathBuf, message: String },

    /// A command that could not produce an answer from its input.
    #[error("{0}")]
    Analysis(String),

    #[error(transparent)]
    Sim(#[from] granlog_sim::Error),

    #[error(transparent)]
    Analyzers(#[from] granlog_analysis::Error),

    #[error(transparent)]
    Schema(#[from] granlog_schema::Error),

    #[error(transparent)]
    Sweep(#[from] granlog_sweep::Error),

    #[error(transparent)]
    Repro(#[from] granlog_repro::error::Error),
}

impl Error {
    pub fn config(key: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Config { key: key.into(), message: message.into() }
    }
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
    /// The process exit code for this error: 2 for invalid input, 3 for an
    /// unstable run, 1 for everything else.
    pub fn exit_code(&self) -> i32 {
        code_of(self).unwrap_or(1)
    }
    /// Whether the run stopped on a numerical instability (its log is
    /// finished up to that point, and the run is reported, not retried).
    pub fn is_unstable(&self) -> bool {
        self.exit_code() == UNSTABLE
    }
}

const BAD_INPUT: i32 = 2;
const UNSTABLE: i32 = 3;

/// The exit code of the first error in `e`'s chain that is one of the
/// workspace's (an anyhow context says nothing of the kind): 1 if none is.
pub fn exit_code(e: &anyhow::Error) -> i32 {
    e.chain().find_map(code_of).unwrap_or(1)
}

/// The exit code of `e` if it is one of the workspace's errors. Transparent
/// variants hide the error they wrap from `source()`, so the wrapped error
/// is asked here, variant by variant.
fn code_of(e: &(dyn StdError + 'static)) -> Option<i32> {
    if let Some(e) = e.downcast_ref::<Error>() {
        return Some(match e {
            Error::Config { .. } | Error::ConfigFile { .. } | Error::Usage(_) | Error::OutputExists(_) => BAD_INPUT,
            Error::Io { .. } | Error::BadLog { .. } | Error::Analysis(_) => 1,
            Error::Sim(e) => sim_code(e),
            Error::Analyzers(e) => analysis_code(e),
            Error::Schema(e) => schema_code(e),
            Error::Sweep(e) => sweep_code(e),
            Error::Repro(e) => repro_code(e),
        });
    }
    if let Some(e) = e.downcast_ref::<granlog_repro::error::Error>() {
        return Some(repro_code(e));
    }
    if let Some(e) = e.downcast_ref::<granlog_sim::Error>() {
        return Some(sim_code(e));
    }
    if let Some(e) = e.downcast_ref::<granlog_analysis::Error>() {
        return Some(analysis_code(e));
    }
    if let Some(e) = e.downcast_ref::<granlog_schema::Error>() {
        return Some(schema_code(e));
    }
    e.downcast_ref::<granlog_sweep::Error>().map(sweep_code)
}

fn schema_code(e: &granlog_schema::Error) -> i32 {
    use granlog_schema::Error as E;
    match e {
        E::OutputExists(_) => BAD_INPUT,
        E::Io { .. } | E::BadLog { .. } => 1,
    }
}

fn sim_code(e: &granlog_sim::Error) -> i32 {
    use granlog_sim::Error as E;
    match e {
        E::Config { .. } | E::ConfigSource { .. } | E::ConfigFile { .. } | E::ConfigUnreadable { .. } | E::ConfigParse { .. } => BAD_INPUT,
        E::OutputExists(_) => BAD_INPUT,
        E::Unstable { .. } => UNSTABLE,
        E::Log(e) => schema_code(e),
        E::Io { .. } | E::Mcap { .. } | E::Finished { .. } | E::BadCheckpoint { .. } | E::Encode { .. } => 1,
    }
}

fn analysis_code(e: &granlog_analysis::Error) -> i32 {
    use granlog_analysis::Error as E;
    match e {
        E::OutputIsInput(_) => BAD_INPUT,
        E::Log(e) => schema_code(e),
        E::Analysis(_) | E::Io { .. } | E::Mcap { .. } | E::BadLog { .. } => 1,
    }
}

fn sweep_code(e: &granlog_sweep::Error) -> i32 {
    use granlog_sweep::Error as E;
    match e {
        E::Setting { .. } | E::File { .. } | E::Config { .. } | E::Manifest { .. } | E::OutputExists(_) => BAD_INPUT,
        E::Log(e) => schema_code(e),
        // The host's task runner's error, as it is (a run that went unstable is 3).
        E::Run(b) => code_of(&**b).unwrap_or(1),
        E::Join(e) => analysis_code(e),
        E::Io { .. } => 1,
    }
}

fn repro_code(e: &granlog_repro::error::Error) -> i32 {
    use granlog_repro::error::Error as E;
    match e {
        E::Config { .. } | E::ConfigFile { .. } => BAD_INPUT,
        E::Io { .. } => 1,
        E::Schema(e) => schema_code(e),
        E::Analysis(e) => analysis_code(e),
        E::Sweep(e) => sweep_code(e),
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
