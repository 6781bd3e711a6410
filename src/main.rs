#![forbid(unsafe_code)]
mod cli;
mod cmd;

use anyhow::Context;
use clap::Parser;
use cli::{Cli, Command};
use std::process::ExitCode;

fn main() -> ExitCode {
    granlog::os::default_sigpipe();
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Presets { json } => cmd::config::presets(*json),
        Command::Config { source, from_log, json } => cmd::config::show(source, from_log.as_deref(), *json),
        Command::Run(args) => cmd::run::run(args),
        Command::Bench(args) => cmd::bench::run(args),
        Command::Export(args) => cmd::export::run(args),
        Command::Recover { input, output, force, json } => cmd::recover::run(input, output, *force, *json),
        Command::Analyze { cmd } => cmd::analyze::run(cmd),
        Command::AnalyzerFlags => cmd::analyze::flags_json(),
        Command::Sweep(args) => cmd::sweep::run(args).map_err(Into::into),
        Command::Reproduce(args) => cmd::reproduce::run(args).map_err(Into::into),
        Command::Info { path, json } => cmd::info::run(path, *json).with_context(|| format!("reading {}", path.display())),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("granlog: error: {e:#}");
            let code = granlog::error::exit_code(&e);
            ExitCode::from(code as u8)
        }
    }
}
