//! How `sweep collect` reaches the analyzers: `granlog analyze SUB ...` as a
//! subprocess of the same binary, behind a small trait so tests can stand in
//! a fake, and so an in-process implementation is one more `impl`.
//!
//! A subcommand counts as available when `granlog analyze SUB --help`
//! succeeds; until the analyzers exist, collect records every step it would
//! run, with its exact command line, as "awaiting-analyzer". Flags beyond the
//! issue-3 contract (such as `--skip` on the long-cell analyzers) are passed
//! only when that help text lists them.

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::Command;
use std::sync::Mutex;

/// Env var naming the program collect calls as `PROGRAM analyze SUB ...`
/// (default: this granlog binary).
pub const ANALYZE_BIN_ENV: &str = "GRANLOG_ANALYZE_BIN";

/// The analyzer subcommands collect and reproduce use (issue 3).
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
    /// `analyze SUB --help` output, None when it failed.
    help: Mutex<HashMap<String, Option<String>>>,
}

impl Subprocess {
    pub fn new(program: PathBuf) -> Self {
        Subprocess { program, help: Mutex::new(HashMap::new()) }
    }

    /// `$GRANLOG_ANALYZE_BIN`, else this executable.
    pub fn from_env() -> Self {
        let program = std::env::var_os(ANALYZE_BIN_ENV)
            .map(PathBuf::from)
            .or_else(|| std::env::current_exe().ok())
            .unwrap_or_else(|| PathBuf::from("granlog"));
        Subprocess::new(program)
    }

    fn help_text(&self, sub: &str) -> Option<String> {
        if let Some(h) = self.help.lock().unwrap().get(sub) {
            return h.clone();
        }
        let h = Command::new(&self.program)
            .args(["analyze", sub, "--help"])
            .stderr(std::process::Stdio::null())
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).into_owned());
        self.help.lock().unwrap().insert(sub.to_string(), h.clone());
        h
    }
}

/// Whether help text lists `flag` as a whole word (`--skip`, not `--skip-x`).
pub fn mentions_flag(help: &str, flag: &str) -> bool {
    help.match_indices(flag).any(|(i, _)| {
        let next = help[i + flag.len()..].chars().next();
        let prev = help[..i].chars().next_back();
        !next.is_some_and(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') && !prev.is_some_and(|c| c.is_ascii_alphanumeric() || c == '-')
    })
}

impl Analyzers for Subprocess {
    fn available(&self, sub: &str) -> bool {
        self.help_text(sub).is_some()
    }

    fn supports(&self, sub: &str, flag: &str) -> bool {
        self.help_text(sub).is_some_and(|h| mentions_flag(&h, flag))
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

#[cfg(test)]
mod tests {
    #[test]
    fn flags_are_matched_as_words() {
        let h = "Options:\n      --skip <S>  Transient\n      --skip-periods <N>\n  -o, --output <eos.csv>\n";
        assert!(super::mentions_flag(h, "--skip"));
        assert!(super::mentions_flag(h, "--output"));
        assert!(!super::mentions_flag(h, "--json"));
        assert!(!super::mentions_flag("--skip-periods", "--skip"));
    }
}
