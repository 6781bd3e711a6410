//! `granlog sweep plan|task|run|status|collect`: parse (clap), call the
//! library's sweep module, print.

use clap::{Args, Subcommand};
use granlog::error::{Error, Result};
use granlog::sweep::analyzers::Subprocess;
use granlog::run::RunSummary;
use granlog::sweep::{self, SimConfig, collect, pool, slurm, status, task};
use granlog_sweep::task::{Outcome, ReportedOutcome, TaskReport};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Duration;
#[derive(Args, Debug)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub command: SweepCommand,
}

#[derive(Subcommand, Debug)]
pub enum SweepCommand {
    /// Expand SWEEP.toml into DIR: manifest.json, array.sbatch, collect.sbatch, submit.sh, logs/.
    Plan {
        /// Sweep spec (see examples/small-cell-sweep.toml).
        spec: PathBuf,
        /// Sweep directory (created).
        #[arg(value_name = "DIR", required_unless_present = "dir_flag")]
        dir: Option<PathBuf>,
        /// The same as DIR (the older spelling, kept for existing scripts).
        #[arg(long = "dir", value_name = "DIR", conflicts_with = "dir")]
        dir_flag: Option<PathBuf>,
        /// The cluster's MaxArraySize: arrays are chunked so every array index stays below it.
        #[arg(long, value_name = "N", default_value_t = 1000)]
        max_array_size: usize,
        /// Replace a different plan already in DIR (outputs are kept and rechecked).
        #[arg(long)]
        force: bool,
        #[arg(long)]
        json: bool,
    },
    /// Run one task (what a Slurm array task runs); skips a complete output.
    Task {
        dir: PathBuf,
        #[arg(long)]
        index: usize,
        /// Run even when the output is complete.
        #[arg(long)]
        force: bool,
        /// No progress on stderr.
        #[arg(long)]
        quiet: bool,
        /// The result as JSON on stdout: `index`, `output`, `outcome`
        /// (ran | already_complete | unstable | failed), `exit_code`, `error`,
        /// `summary`.
        #[arg(long)]
        json: bool,
        /// Progress as JSON lines on stdout before the result (one compact
        /// line each), for `sweep run`'s pool of task processes.
        #[arg(long, hide = true, requires = "json")]
        progress_json: bool,
    },
    /// Run every unfinished task on a local pool, each task in a process of its own.
    Run {
        dir: PathBuf,
        /// Tasks at once (default: the number of cores).
        #[arg(long, short)]
        jobs: Option<usize>,
        /// Rerun complete and unstable tasks too.
        #[arg(long)]
        force: bool,
        #[arg(long)]
        quiet: bool,
        #[arg(long)]
        json: bool,
    },
    /// Which outputs are complete, missing or broken; exits 1 unless all are complete.
    Status {
        dir: PathBuf,
        #[arg(long)]
        json: bool,
        /// A temporary file untouched this long belongs to a dead run.
        #[arg(long, value_name = "S", default_value_t = 300)]
        stale_after: u64,
    },
    /// Tabulate the finished logs and run the analyzers over them (DIR/collect/).
    Collect {
        dir: PathBuf,
        #[arg(long)]
        json: bool,
        #[arg(long)]
        quiet: bool,
    },
}

pub(crate) fn granlog_exe() -> PathBuf {
    std::env::current_exe().ok().and_then(|p| std::fs::canonicalize(p).ok()).unwrap_or_else(|| PathBuf::from("granlog"))
}

pub(crate) fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

pub(crate) fn incomplete(msg: String) -> Error {
    Error::Analysis(msg)
}

fn core_time(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} core-s")
    } else if s < 7200.0 {
        format!("{:.0} core-min", s / 60.0)
    } else {
        format!("{:.1} core-hours", s / 3600.0)
    }
}

pub(crate) fn print_plan(r: &sweep::PlanResult, m: &sweep::Manifest, json: bool) {
    if json {
        println!("{}", serde_json::to_string_pretty(r).unwrap_or_default());
        return;
    }
    plan_summary(r, m);
    for l in submit_lines(r) {
        println!("{l}");
    }
}

pub(crate) fn plan_summary(r: &sweep::PlanResult, m: &sweep::Manifest) {
    eprintln!(
        "granlog: sweep {}: {} tasks in {} array(s) of at most {} (MaxArraySize), {:.3e} particle-steps (~{} at {:.0e} particle-steps/s per core){}",
        m.name,
        r.tasks,
        r.array_commands.len(),
        m.max_array_size,
        r.particle_steps,
        core_time(r.estimated_core_hours * 3600.0),
        sweep::REFERENCE_RATE,
        if r.unchanged { "; plan unchanged" } else { "" }
    );
}

/// The shell lines that submit the plan (stdout of `sweep plan`).
pub(crate) fn submit_lines(r: &sweep::PlanResult) -> Vec<String> {
    let mut v = vec![format!("# submit on Slurm (the same as: bash {}):", slurm::sh_quote(&r.submit_script.to_string_lossy()))];
    for (k, c) in r.array_commands.iter().enumerate() {
        v.push(format!("j{k}=$({c}); j{k}=${{j{k}%%;*}}"));
    }
    v.push(r.collect_command.clone());
    v.push(format!("# or locally: granlog sweep run {}", slurm::sh_quote(&r.dir.to_string_lossy())));
    v
}

pub fn run(args: &SweepArgs) -> Result<()> {
    match &args.command {
        SweepCommand::Plan { spec, dir, dir_flag, max_array_size, force, json } => {
            let dir = dir.as_ref().or(dir_flag.as_ref()).ok_or_else(|| Error::Usage("sweep plan: give the sweep directory DIR".into()))?;
            let opts = sweep::PlanOptions { max_array_size: *max_array_size, force: *force, extend: false, granlog: granlog_exe() };
            let r = sweep::plan(spec, dir, &opts)?;
            let sweep = sweep::Sweep::open(&r.dir)?;
            print_plan(&r, &sweep.manifest, *json);
            Ok(())
        }
        SweepCommand::Task { dir, index, force, quiet, json, progress_json } => {
            run_one_task(dir, *index, *force, *quiet, *json, *progress_json)
        }
        SweepCommand::Run { dir, jobs, force, quiet, json } => {
            let sweep = sweep::Sweep::open(dir)?;
            let r = pool::run_pool(
                &sweep,
                &pool::PoolOptions { jobs: jobs.unwrap_or_else(default_jobs), quiet: *quiet, force: *force, granlog: pool::task_executable(), skip: Vec::new() },
            );
            report_pool(&sweep, &r, *json)
        }
        SweepCommand::Status { dir, json, stale_after } => {
            let sweep = sweep::Sweep::open(dir)?;
            let st = status::status(&sweep, Some(Duration::from_secs(*stale_after)), false);
            if *json {
                println!("{}", serde_json::to_string_pretty(&st).unwrap_or_default());
            } else {
                print!("{}", status::render(&st));
            }
            if st.is_complete() {
                Ok(())
            } else {
                Err(incomplete(format!(
                    "sweep incomplete: {} of {} tasks not complete{}",
                    st.tasks - st.complete,
                    st.tasks,
                    if st.array.is_empty() { String::new() } else { format!(" (to run again: --array={})", st.array) }
                )))
            }
        }
        SweepCommand::Collect { dir, json, quiet } => {
            let sweep = sweep::Sweep::open(dir)?;
            collect_and_report(&sweep, *json, *quiet)
        }
    }
}

/// `sweep task`. With `json`, every outcome, failures before the run
/// included, ends in one JSON result on stdout; the exit code is the same
/// as without it.
fn run_one_task(dir: &Path, index: usize, force: bool, quiet: bool, json: bool, progress_json: bool) -> Result<()> {
    let started = std::time::Instant::now();
    let mut output: Option<String> = None;
    let mut attempt = || -> Result<Outcome<RunSummary>> {
        let sweep = sweep::Sweep::open(dir)?;
        let t = sweep.task(index)?;
        output = Some(t.output.clone());
        if !quiet {
            let job = std::env::var("SLURM_ARRAY_JOB_ID")
                .ok()
                .map(|j| format!(" (Slurm job {j}_{})", std::env::var("SLURM_ARRAY_TASK_ID").unwrap_or_default()));
            eprintln!("granlog: sweep task {index}{} -> {}", job.unwrap_or_default(), t.output);
        }
        let plain = !quiet && !std::io::stderr().is_terminal();
        let mut next = 0.1;
        let mut last_line = started;
        let mut progress = |done: u64, total: u64, t: f64| {
            let f = done as f64 / total.max(1) as f64;
            if plain && f >= next {
                eprintln!("granlog: task {index} {:>3.0}%  t = {t:.4} s", f * 100.0);
                next += 0.1;
            }
            // A few lines a second: enough for the pool's bar, nothing against the step.
            if progress_json && last_line.elapsed() >= Duration::from_millis(200) {
                last_line = std::time::Instant::now();
                let line = task::TaskProgress { progress_steps: done, total_steps: total, sim_time_s: t };
                println!("{}", serde_json::to_string(&line).unwrap_or_default());
            }
        };
        Ok(task::run_task(&sweep, &SimConfig, &mut super::sweep_task::SimRunner, index, force, &mut progress)?)
    };
    let result = attempt();
    if json {
        let report = task_report(index, output.clone(), &result);
        let text = if progress_json { serde_json::to_string(&report) } else { serde_json::to_string_pretty(&report) };
        println!("{}", text.unwrap_or_default());
    }
    let output = output.unwrap_or_default();
    match result? {
        _ if json => {}
        Outcome::AlreadyComplete => println!("task {index}: {output} is complete; nothing to do"),
        Outcome::Ran(s) => println!(
            "task {index}: wrote {output} ({} steps, {:.2} s wall, {:.3e} particle-steps/s)",
            s.steps,
            started.elapsed().as_secs_f64(),
            s.particle_steps_per_s
        ),
    }
    Ok(())
}

/// The result line of `sweep task --json`: an unstable run is its own
/// outcome, and the exit code is the one the task exits with.
fn task_report(index: usize, output: Option<String>, result: &Result<Outcome<RunSummary>>) -> TaskReport<RunSummary> {
    let (outcome, summary, error) = match result {
        Ok(Outcome::AlreadyComplete) => (ReportedOutcome::AlreadyComplete, None, None),
        Ok(Outcome::Ran(s)) => (ReportedOutcome::Ran, Some(RunSummary::clone(s)), None),
        Err(e) if e.is_unstable() => (ReportedOutcome::Unstable, None, Some(granlog::error::with_causes(e))),
        Err(e) => (ReportedOutcome::Failed, None, Some(granlog::error::with_causes(e))),
    };
    let exit_code = result.as_ref().err().map_or(0, Error::exit_code);
    TaskReport { index, output, outcome, exit_code, error, summary }
}

/// Where a verb's human-readable lines go: stdout, or stderr when the
/// verb's stdout is a JSON result of another shape (`reproduce --json`).
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Lines {
    Json,
    Stdout,
    Stderr,
}

fn say(to: Lines, line: &str) {
    match to {
        Lines::Stderr => eprintln!("{line}"),
        _ => println!("{line}"),
    }
}

fn report_pool(sweep: &sweep::Sweep, r: &pool::PoolReport, json: bool) -> Result<()> {
    report_pool_to(sweep, r, if json { Lines::Json } else { Lines::Stdout })
}

pub(crate) fn report_pool_to(sweep: &sweep::Sweep, r: &pool::PoolReport, to: Lines) -> Result<()> {
    if to == Lines::Json {
        println!("{}", serde_json::to_string_pretty(r).unwrap_or_default());
    } else {
        say(to, &format!(
            "sweep {}: ran {}, already complete {}{}, failed {}, unstable (not rerun) {}, running elsewhere {}; {:.1} s wall",
            sweep.manifest.name,
            r.ran.len(),
            r.already_complete.len(),
            if r.skipped.is_empty() { String::new() } else { format!(", kept from an earlier collect (logs gone, not rerun) {}", r.skipped.len()) },
            r.failed.len(),
            r.unstable.len(),
            r.running_elsewhere.len(),
            r.wall_time_s
        ));
        for (i, e) in &r.failed {
            say(to, &format!("  task {i} failed: {e}"));
        }
    }
    let bad: Vec<usize> = r.failed.iter().map(|f| f.0).chain(r.unstable.iter().copied()).collect::<Vec<_>>();
    if bad.is_empty() && r.running_elsewhere.is_empty() {
        Ok(())
    } else {
        let mut bad = bad;
        bad.sort_unstable();
        Err(incomplete(format!(
            "sweep incomplete: {} task(s) failed or unstable (--array={}), {} running elsewhere",
            bad.len(),
            slurm::array_list(&bad),
            r.running_elsewhere.len()
        )))
    }
}

fn collect_and_report(sweep: &sweep::Sweep, json: bool, quiet: bool) -> Result<()> {
    collect_and_report_as(sweep, json, quiet, None)
}

/// `sweep collect`, and the end of `reproduce` (whose `--json` wraps the
/// What `granlog reproduce --json` prints: the collected sweep and where its report is.
#[derive(serde::Serialize)]
pub(crate) struct ReproduceReport<'a> {
    protocol: &'a str,
    dir: String,
    report: String,
    collect: &'a collect::Collected,
}

/// collected sweep in a [`ReproduceReport`] of `protocol`).
pub(crate) fn collect_and_report_as(sweep: &sweep::Sweep, json: bool, quiet: bool, protocol: Option<&str>) -> Result<()> {
    let an = Subprocess::from_env();
    let c = collect::collect(sweep, &an, &SimConfig, quiet)?;
    sweep::report::write_reports(sweep, &c)?;
    if json && let Some(protocol) = protocol {
        let dir = sweep.dir.display().to_string();
        let report = sweep.dir.join("REPORT.md").display().to_string();
        let r = ReproduceReport { protocol, dir, report, collect: &c };
        println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
    } else if json {
        println!("{}", serde_json::to_string_pretty(&c).unwrap_or_default());
    } else {
        print!("{}", collect::render(&c));
        if sweep.manifest.report.is_some() {
            println!("  report: {}", sweep.dir.join("REPORT.md").display());
        }
    }
    let failed = c.failed_steps();
    if !c.is_complete() {
        // Unstable tasks are not rerun (they would end the same way), so
        // the list can be empty while the sweep is incomplete.
        let rerun = if c.status.array.is_empty() {
            "none to run again: they stopped as unstable or are running; `granlog sweep status` gives each".to_string()
        } else {
            format!("to run again: --array={}", c.status.array)
        };
        return Err(incomplete(format!(
            "sweep incomplete: {} of {} tasks not complete ({rerun}); collected what finished",
            c.status.tasks - c.status.complete,
            c.status.tasks,
        )));
    }
    if !failed.is_empty() {
        let ids: Vec<&str> = failed.iter().map(|s| s.id.as_str()).collect();
        return Err(incomplete(format!("analyzer steps failed: {}", ids.join(", "))));
    }
    Ok(())
}

