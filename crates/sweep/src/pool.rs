//! `sweep run DIR --jobs N`: the sweep's tasks on a local pool, each task in
//! a process of its own, `granlog sweep task DIR --index I`, the command a
//! Slurm array task runs. One progress bar for the whole sweep, weighted by
//! particle-steps, fed by the tasks' JSON progress lines.
//!
//! Why processes and not threads of this one: a task that aborts, overflows
//! its stack or is killed by the kernel for memory takes only itself down;
//! each run's memory goes back to the system when it ends; and a task is
//! the same command as on Slurm. Processes cost no speed that can be
//! measured against threads (0.998x over 10 paired rounds, 0.934-1.067;
//! 13-19 ms per task from start to exit outside the run; BENCHMARKS.md,
//! "Ensemble mode").

use crate::TaskConfig;
use crate::check::State;
use crate::manifest::Sweep;
use crate::status;
use crate::task::{ReportedOutcome, TaskProgress, TaskReport};
use std::io::{BufRead, BufReader, IsTerminal, Read};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct PoolReport {
    pub ran: Vec<usize>,
    pub already_complete: Vec<usize>,
    pub failed: Vec<(usize, String)>,
    /// What tasks wrote on stderr before their result (warnings), by task.
    pub warnings: Vec<(usize, String)>,
    /// Unstable outputs left from earlier runs, not run again.
    pub unstable: Vec<usize>,
    /// Tasks another live process is writing, not started here.
    pub running_elsewhere: Vec<usize>,
    /// Tasks without a log that were not run because their results stand
    /// elsewhere ([`PoolOptions::skip`]).
    pub skipped: Vec<usize>,
    pub wall_time_s: f64,
    pub particle_steps: f64,
}

pub struct PoolOptions {
    pub jobs: usize,
    pub quiet: bool,
    pub force: bool,
    /// The granlog executable that runs each task: `task_executable()`, or
    /// another program that speaks `sweep task --json --progress-json`.
    pub granlog: PathBuf,
    /// Tasks not to run though their logs are missing, sorted: a
    /// reproduction's rows kept from an earlier collect, whose logs are gone
    /// (rerunning one gives the same log again, at its full cost).
    pub skip: Vec<usize>,
}

/// The executable the pool starts its tasks with: this very binary, even if
/// the file has since been rebuilt or removed (Linux's /proc/self/exe; in
/// the child, where it is resolved, it names the same program).
pub fn task_executable() -> PathBuf {
    let own = PathBuf::from("/proc/self/exe");
    if cfg!(target_os = "linux") && own.exists() {
        return own;
    }
    std::env::current_exe().unwrap_or_else(|_| PathBuf::from("granlog"))
}

/// A task's index, how it ended, and its warnings.
type TaskEnd = (usize, Result<Finished, String>, Vec<String>);

/// How a task process ended well.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Finished {
    Ran,
    AlreadyComplete,
}

/// Prepares each task's command before it starts (the binary makes the
/// task end with the pool: granlog's `os::stop_with_parent`).
pub type Prepare<'a> = &'a (dyn Fn(&mut Command) + Sync);

/// `sweep run`: every task that is not complete, unstable or running
/// elsewhere (all of them with `force`), longest first, `opts.jobs` at once.
pub fn run_pool(sweep: &Sweep, config: &dyn TaskConfig, opts: &PoolOptions, prepare: Prepare<'_>) -> PoolReport {
    let started = Instant::now();
    let (mut report, pending) = sort_tasks(sweep, config, opts);
    let jobs = opts.jobs.max(1).min(pending.len().max(1));
    if !opts.quiet {
        announce(sweep, config, &report, &pending, jobs);
    }
    if !pending.is_empty() {
        let results = run_workers(sweep, opts, prepare, &pending, report.particle_steps, jobs);
        gather(&mut report, results);
    }
    report.wall_time_s = started.elapsed().as_secs_f64();
    report
}

/// The tasks to run, longest first, and the report of those left alone.
fn sort_tasks(sweep: &Sweep, config: &dyn TaskConfig, opts: &PoolOptions) -> (PoolReport, Vec<usize>) {
    let st = status::status(sweep, config, None, false);
    let mut report = PoolReport::default();
    let mut pending = Vec::new();
    for t in &st.per_task {
        match t.inspection.state {
            State::Complete if !opts.force => report.already_complete.push(t.index),
            State::Unstable if !opts.force => report.unstable.push(t.index),
            State::Running if !opts.force => report.running_elsewhere.push(t.index),
            State::Missing if opts.skip.binary_search(&t.index).is_ok() => report.skipped.push(t.index),
            _ => pending.push(t.index),
        }
    }
    let tasks = &sweep.manifest.tasks;
    // Longest first: the makespan of a greedy pool is shortest that way.
    pending.sort_by(|a, b| tasks[*b].cost().total_cmp(&tasks[*a].cost()).then(a.cmp(b)));
    report.particle_steps = pending.iter().map(|&i| tasks[i].cost()).fold(0.0, |a, c| a + c);
    (report, pending)
}

/// `run.threads` of a task's config (1 when it is unset or unreadable).
fn threads(sweep: &Sweep, config: &dyn TaskConfig, task: &crate::Task) -> usize {
    let table = sweep.task_table(config, task).ok();
    let threads = table.as_ref().and_then(|t| t.get("run")?.get("threads")?.as_integer());
    threads.map_or(1, |n| n as usize)
}

/// What the pool is about to do, and a warning when it oversubscribes the cores.
fn announce(sweep: &Sweep, config: &dyn TaskConfig, report: &PoolReport, pending: &[usize], jobs: usize) {
    let tasks = &sweep.manifest.tasks;
    let threads_per_task = pending.iter().map(|&i| threads(sweep, config, &tasks[i])).max().unwrap_or(1);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    eprintln!(
        "granlog: sweep {}: {} tasks to run ({:.3e} particle-steps), {} already complete, {} jobs",
        sweep.manifest.name,
        pending.len(),
        report.particle_steps,
        report.already_complete.len(),
        jobs
    );
    if !report.skipped.is_empty() {
        eprintln!(
            "granlog: sweep {}: {} tasks without a log not run: their rows are kept from an earlier collect (`granlog sweep run` makes their logs again)",
            sweep.manifest.name,
            report.skipped.len()
        );
    }
    if jobs * threads_per_task > cores {
        eprintln!("granlog: warning: {jobs} jobs x {threads_per_task} threads exceed the {cores} cores here");
    }
}

/// The bar counts thousands of particle-steps (u64 headroom for any sweep).
fn progress_bar(quiet: bool, terminal: bool, total_cost: f64) -> indicatif::ProgressBar {
    if quiet || !terminal {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new((total_cost / 1e3).ceil() as u64);
    b.set_style(
        indicatif::ProgressStyle::with_template("{spinner} [{elapsed_precise}] {wide_bar} {percent:>3}%  {msg}  ETA {eta}").expect("valid template"),
    );
    b
}

/// The shared state of the pool's worker threads.
struct Workers<'a> {
    sweep: &'a Sweep,
    opts: &'a PoolOptions,
    prepare: Prepare<'a>,
    pending: &'a [usize],
    bar: indicatif::ProgressBar,
    terminal: bool,
    total_cost: f64,
    next: AtomicUsize,
    done: AtomicUsize,
    results: Mutex<Vec<TaskEnd>>,
}

impl Workers<'_> {
    fn say(&self, msg: String) {
        if self.opts.quiet {
            return;
        }
        if self.bar.is_hidden() { eprintln!("{msg}") } else { self.bar.println(msg) }
    }

    /// Takes the next task until none is left.
    fn work(&self) {
        let n = self.pending.len();
        loop {
            let k = self.next.fetch_add(1, Ordering::SeqCst);
            let Some(&index) = self.pending.get(k) else { break };
            let t0 = Instant::now();
            let (r, diagnostics) = self.run_one(index);
            for line in &diagnostics {
                self.say(format!("granlog: task {index}: {line}"));
            }
            let k_done = self.done.fetch_add(1, Ordering::SeqCst) + 1;
            match &r {
                Ok(_) if !self.terminal => self.say(format!(
                    "granlog: task {index} done in {:.1} s ({k_done}/{n}, {:.0}% of the work)",
                    t0.elapsed().as_secs_f64(),
                    100.0 * bar_fraction(&self.bar, self.total_cost)
                )),
                Ok(_) => {}
                Err(e) => self.say(format!("granlog: task {index} failed: {e}")),
            }
            let mut results = self.results.lock().unwrap_or_else(|p| p.into_inner());
            results.push((index, r, diagnostics));
            let failed = results.iter().filter(|r| r.1.is_err()).count();
            self.bar.set_message(format!("{k_done}/{n} tasks{}", if failed > 0 { format!(", {failed} failed") } else { String::new() }));
        }
    }

    /// Runs one task process, crediting the bar with its progress, and in
    /// full when it ends.
    fn run_one(&self, index: usize) -> (Result<Finished, String>, Vec<String>) {
        let t = &self.sweep.manifest.tasks[index];
        let mut credited = 0u64;
        let np = t.n_particles;
        let mut progress = |steps: u64| {
            let now = steps.saturating_mul(np) / 1000;
            if now > credited {
                self.bar.inc(now - credited);
                credited = now;
            }
        };
        let r = run_task_process(&self.opts.granlog, &self.sweep.dir, index, self.opts.force, self.prepare, &mut progress);
        let full = (t.cost() / 1e3) as u64;
        if full > credited {
            self.bar.inc(full - credited);
        }
        r
    }
}

/// Runs the pending tasks on `jobs` threads, each waiting for one task
/// process at a time.
fn run_workers(sweep: &Sweep, opts: &PoolOptions, prepare: Prepare<'_>, pending: &[usize], total_cost: f64, jobs: usize) -> Vec<TaskEnd> {
    let terminal = std::io::stderr().is_terminal();
    let w = Workers {
        sweep,
        opts,
        prepare,
        pending,
        bar: progress_bar(opts.quiet, terminal, total_cost),
        terminal,
        total_cost,
        next: AtomicUsize::new(0),
        done: AtomicUsize::new(0),
        results: Mutex::new(Vec::new()),
    };
    w.bar.set_message(format!("0/{} tasks", pending.len()));
    std::thread::scope(|s| {
        for _ in 0..jobs {
            s.spawn(|| w.work());
        }
    });
    w.bar.finish_and_clear();
    w.results.into_inner().unwrap_or_else(|p| p.into_inner())
}

/// The tasks' ends into the report, in index order.
fn gather(report: &mut PoolReport, mut results: Vec<TaskEnd>) {
    results.sort_by_key(|r| r.0);
    for (i, r, warnings) in results {
        report.warnings.extend(warnings.into_iter().map(|w| (i, w)));
        match r {
            Ok(Finished::Ran) => report.ran.push(i),
            Ok(Finished::AlreadyComplete) => report.already_complete.push(i),
            Err(e) => report.failed.push((i, e)),
        }
    }
    report.already_complete.sort_unstable();
}

/// Runs `granlog sweep task DIR --index I --quiet --json --progress-json`
/// and waits for it, passing its progress (steps done) to `progress`.
/// Returns how it ended and the warnings it wrote on stderr.
fn run_task_process(granlog: &Path, dir: &Path, index: usize, force: bool, prepare: Prepare<'_>, progress: &mut dyn FnMut(u64)) -> (Result<Finished, String>, Vec<String>) {
    let mut cmd = Command::new(granlog);
    #[cfg(unix)]
    std::os::unix::process::CommandExt::arg0(&mut cmd, "granlog");
    cmd.arg("sweep").arg("task").arg(dir).arg("--index").arg(index.to_string());
    cmd.args(["--quiet", "--json", "--progress-json"]);
    if force {
        cmd.arg("--force");
    }
    cmd.stdin(Stdio::null()).stdout(Stdio::piped()).stderr(Stdio::piped());
    prepare(&mut cmd);
    let mut child = match cmd.spawn() {
        Ok(c) => c,
        Err(e) => return (Err(format!("could not start {}: {e}", granlog.display())), Vec::new()),
    };
    // Drained on a thread of its own: a task that writes much to stderr
    // must not block on a full pipe while this one reads stdout.
    let stderr = child.stderr.take().map(|mut pipe| {
        std::thread::spawn(move || {
            // Bytes, then lossy: one byte that is not UTF-8 must not cost
            // the whole message.
            let mut bytes = Vec::new();
            let _ = pipe.read_to_end(&mut bytes);
            String::from_utf8_lossy(&bytes).into_owned()
        })
    });
    let mut result: Option<TaskReport> = None;
    if let Some(stdout) = child.stdout.take() {
        // Bytes, not lines of text: a line that is not UTF-8 is skipped, and
        // the pipe stays open until the task closes it.
        let mut stdout = BufReader::new(stdout);
        let mut line = Vec::new();
        while stdout.read_until(b'\n', &mut line).is_ok_and(|n| n > 0) {
            if let Ok(p) = serde_json::from_slice::<TaskProgress>(&line) {
                progress(p.progress_steps);
            } else if let Ok(r) = serde_json::from_slice::<TaskReport>(&line) {
                result = Some(r);
            }
            line.clear();
        }
    }
    let status = child.wait();
    let stderr = stderr.and_then(|h| h.join().ok()).unwrap_or_default();
    interpret(result.as_ref(), status, &stderr)
}

/// How a task process ended, from its JSON result (if it printed one), its
/// exit status and its stderr; and the lines of its stderr the user should
/// still see: with a result, what came before its error message (warnings);
/// without one, they go into the failure's message.
fn interpret(result: Option<&TaskReport>, status: std::io::Result<std::process::ExitStatus>, stderr: &str) -> (Result<Finished, String>, Vec<String>) {
    let finished = match result {
        Some(r) => {
            let error = || r.error.clone().unwrap_or_else(|| "no message".to_string());
            match r.outcome {
                ReportedOutcome::Ran => Ok(Finished::Ran),
                ReportedOutcome::AlreadyComplete => Ok(Finished::AlreadyComplete),
                ReportedOutcome::Unstable => Err(format!("unstable: {}", error())),
                ReportedOutcome::Failed => Err(error()),
            }
        }
        // No result: the process died (a panic, a signal, no memory), or
        // it is not the granlog it should be.
        None => {
            let (how, panicked) = match status {
                Ok(st) if st.code() == Some(101) => ("panicked".to_string(), true),
                Ok(st) => (exit_description(st), false),
                Err(e) => (format!("could not be waited for: {e}"), false),
            };
            let said = said_on_stderr(stderr, panicked);
            let said = if said.is_empty() { String::new() } else { format!(": {}", said.join(" | ")) };
            return (Err(format!("the task process {how}{said}")), Vec::new());
        }
    };
    let warnings = stderr_lines(stderr)
        .take_while(|l| !l.starts_with("granlog: error:"))
        .map(|l| l.strip_prefix("granlog: ").unwrap_or(l).to_string())
        .collect();
    (finished, warnings)
}

/// A task's stderr as trimmed lines, the empty ones left out.
fn stderr_lines(stderr: &str) -> impl Iterator<Item = &str> {
    stderr.lines().map(str::trim_end).filter(|l| !l.is_empty())
}

/// A dead task's stderr, shortened for a one-line message: prefixes off, a
/// panic's backtrace and hint left out, at most the last 6 lines.
fn said_on_stderr(stderr: &str, panicked: bool) -> Vec<String> {
    let mut lines: Vec<String> = stderr_lines(stderr)
        .take_while(|l| !(panicked && l.starts_with("stack backtrace:")))
        .filter(|l| !l.starts_with("note: run with `RUST_BACKTRACE"))
        .map(|l| l.strip_prefix("granlog: error: ").or_else(|| l.strip_prefix("granlog: ")).unwrap_or(l).to_string())
        .collect();
    if lines.len() > 6 {
        lines.drain(..lines.len() - 6);
    }
    lines
}

fn exit_description(status: std::process::ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(sig) = status.signal() {
            let name = match sig {
                6 => " (SIGABRT)",
                9 => " (SIGKILL: by a user, a scheduler or the kernel out of memory)",
                11 => " (SIGSEGV)",
                15 => " (SIGTERM)",
                _ => "",
            };
            return format!("was killed by signal {sig}{name}");
        }
    }
    match status.code() {
        Some(c) => format!("exited with code {c} and no result"),
        None => "ended without a result".to_string(),
    }
}

fn bar_fraction(bar: &indicatif::ProgressBar, total_cost: f64) -> f64 {
    // A hidden bar still counts its position.
    (bar.position() as f64 * 1e3 / total_cost.max(1.0)).min(1.0)
}
