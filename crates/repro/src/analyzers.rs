//! How `sweep collect` reaches the analyzers: `granlog analyze SUB ...` as a
//! subprocess of the same binary, behind a small trait so tests can stand in
//! a fake, and so an in-process implementation is one more `impl`.
//!
//! Which subcommands exist and which flags each takes come from the
//! program's own clap definitions, as JSON (`PROGRAM analyzer-flags`, a
//! hidden verb that walks clap's `Command` metadata), never from its help
//! text. Until an analyzer exists, collect records every step it would run,
//! with its exact command line, as "awaiting-analyzer"; optional flags (such
//! as `--skip` on the long-cell analyzers) are passed only to analyzers that
//! take them.

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

/// The hidden verb that prints `{SUB: [--flag, ...]}` for every analyzer.
pub const FLAGS_VERB: &str = "analyzer-flags";

/// Env var naming the program collect calls as `PROGRAM analyze SUB ...`
/// (default: this granlog binary).
pub const ANALYZE_BIN_ENV: &str = "GRANLOG_ANALYZE_BIN";

/// The analyzer subcommands collect and reproduce use.
pub const SUBCOMMANDS: &[&str] = &["eos", "maxwell", "coexistence", "lever", "phases", "correlate", "work", "compare", "sizes"];

#[derive(Debug, Clone)]
pub struct AnalyzerOutput {
    pub stdout: String,
    pub stderr: String,
}

pub trait Analyzers: Sync {
    /// Whether `analyze SUB` exists.
    fn available(&self, sub: &str) -> bool;
    /// Whether `analyze SUB` takes `flag`.
    fn supports(&self, sub: &str, flag: &str) -> bool;
    /// Runs `analyze SUB ARGS...`; Err carries the analyzer's own message.
    fn run(&self, sub: &str, args: &[String]) -> Result<AnalyzerOutput, String>;
    /// How the step reads as a command line (for logs and the report).
    fn command_line(&self, sub: &str, args: &[String]) -> String;
}

pub struct Subprocess {
    pub program: PathBuf,
    /// Each analyzer's long flags, from `PROGRAM analyzer-flags`; None when
    /// that failed (an older or foreign program: no analyzer is available).
    flags: OnceLock<Option<HashMap<String, Vec<String>>>>,
}

impl Subprocess {
    pub fn new(program: PathBuf) -> Self {
        Subprocess { program, flags: OnceLock::new() }
    }

    /// `$GRANLOG_ANALYZE_BIN`, else this executable.
    pub fn from_env() -> Self {
        let program = std::env::var_os(ANALYZE_BIN_ENV)
            .map(PathBuf::from)
            .or_else(|| std::env::current_exe().ok())
            .unwrap_or_else(|| PathBuf::from("granlog"));
        Subprocess::new(program)
    }

    fn flags(&self, sub: &str) -> Option<&Vec<String>> {
        let all = self.flags.get_or_init(|| {
            let o = Command::new(&self.program).arg(FLAGS_VERB).stderr(std::process::Stdio::null()).output().ok()?;
            if !o.status.success() {
                return None;
            }
            serde_json::from_slice(&o.stdout).ok()
        });
        all.as_ref()?.get(sub)
    }
}

impl Analyzers for Subprocess {
    fn available(&self, sub: &str) -> bool {
        self.flags(sub).is_some()
    }

    fn supports(&self, sub: &str, flag: &str) -> bool {
        self.flags(sub).is_some_and(|f| f.iter().any(|x| x == flag))
    }

    fn run(&self, sub: &str, args: &[String]) -> Result<AnalyzerOutput, String> {
        let out = Command::new(&self.program)
            .arg("analyze")
            .arg(sub)
            .args(args)
            .output()
            .map_err(|e| format!("cannot start {}: {e}", self.program.display()))?;
        let o = AnalyzerOutput {
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        };
        if out.status.success() {
            Ok(o)
        } else {
            let last = o.stderr.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("").trim().to_string();
            Err(format!("exit {}: {last}", out.status.code().map_or("signal".into(), |c| c.to_string())))
        }
    }

    fn command_line(&self, sub: &str, args: &[String]) -> String {
        let mut v = vec!["granlog".to_string(), "analyze".into(), sub.into()];
        v.extend(args.iter().map(|a| super::slurm::sh_quote(a)));
        v.join(" ")
    }
}
