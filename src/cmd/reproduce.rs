//! `granlog reproduce --protocol NAME|PATH.toml --dir DIR`: the paper's
//! pipeline as one sweep (plan, local pool or Slurm, refinement, collect,
//! reports); the protocol is data (reproduction/protocols/).

use super::sweep::{Lines, collect_and_report_as, default_jobs, granlog_exe, plan_summary, print_plan, report_pool_to, submit_lines};
use clap::Args;
use granlog::error::{Error, Result};
use granlog::sweep::analyzers::Subprocess;
use granlog::sweep::refine::{self, RefinePlan};
use granlog::sweep::{self, SimConfig, collect, pool, reproduce, slurm, status};
use std::path::Path;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// A built-in protocol (quick: <= 60 min on 2 cores; standard: a few
    /// hours; paper: the full protocol, for a cluster) or a protocol file
    /// (PATH.toml, e.g. a copy of reproduction/protocols/quick.toml).
    #[arg(long, value_name = "NAME|PATH.toml")]
    pub protocol: String,
    /// Sweep directory; REPORT.md is written there.
    #[arg(long)]
    pub dir: PathBuf,
    /// Local tasks at once (default: the number of cores).
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Write the sweep and print the sbatch commands; run nothing (for Slurm).
    #[arg(long)]
    pub plan_only: bool,
    /// Skip the runs: collect, analyse and write REPORT.md from the logs in DIR.
    #[arg(long, conflicts_with = "plan_only")]
    pub report_only: bool,
    /// Without the logs: write summary.json, REPORT.md and REPRODUCTION.md
    /// again from the tables of an earlier collect (DIR/collect), as in a
    /// reproduction folder copied without its runs.
    #[arg(long, conflicts_with_all = ["plan_only", "report_only"])]
    pub from_collect: bool,
    /// The cluster's MaxArraySize (for the Slurm scripts of --plan-only).
    #[arg(long, value_name = "N", default_value_t = 1000)]
    pub max_array_size: usize,
    /// Replace a different plan already in DIR.
    #[arg(long)]
    pub force: bool,
    /// Densities added to each EOS curve, where `analyze maxwell --suggest`
    /// says σ(P_EA) gains most, once the EOS runs are done (0: no refinement).
    /// Decided once, into DIR/refine.json, which later runs replay.
    #[arg(long, value_name = "N", default_value_t = 4)]
    pub refine: usize,
    /// No progress on stderr.
    #[arg(long)]
    pub quiet: bool,
    /// The result as one JSON object on stdout (protocol, dir, report,
    /// collect; or the plan with --plan-only); the plan and pool lines go
    /// to stderr.
    #[arg(long)]
    pub json: bool,
}

/// A protocol read from a file is copied into DIR (DIR/protocol.toml), where
/// the reports and a later `--report-only` find it; the built-in ones are
/// in the binary.
fn keep_protocol_file(args: &ReproduceArgs, dir: &Path) -> Result<()> {
    if reproduce::BUILTIN.iter().any(|(n, _)| *n == args.protocol) {
        return Ok(());
    }
    let copy = dir.join(reproduce::PROTOCOL_COPY);
    let src = Path::new(&args.protocol);
    if std::fs::canonicalize(src).ok() == std::fs::canonicalize(&copy).ok() {
        return Ok(());
    }
    let text = std::fs::read_to_string(src).map_err(|e| Error::io(src, e))?;
    if std::fs::read_to_string(&copy).ok().as_deref() == Some(text.as_str()) {
        return Ok(());
    }
    Ok(granlog::schema::atomic::write_atomic(&copy, text.as_bytes(), args.force)?)
}

/// Plans DIR from the protocol (and its refinement, once decided), and
/// prints the plan. A plan that only appends to DIR's is accepted: that is
/// how the refinement joins, including after an interruption between
/// writing refine.json and planning.
fn plan_reproduction(args: &ReproduceArgs, proto: &reproduce::Protocol, refine: Option<&RefinePlan>) -> Result<sweep::Sweep> {
    let dir: &Path = &args.dir;
    // The command as recorded: protocol and DIR only, so a rerun with other
    // --jobs resumes the same plan.
    let cmd = format!("granlog reproduce --protocol {} --dir {}", slurm::sh_quote(&args.protocol), slurm::sh_quote(&dir.to_string_lossy()));
    // The groups DIR already has keep their order (and so their tasks' indices).
    let planned: Vec<String> = sweep::Sweep::open(dir).map(|sw| sw.manifest.groups.iter().map(|g| g.name.clone()).collect()).unwrap_or_default();
    let text = reproduce::spec_text(proto, &cmd, refine, &planned);
    let spec_path = dir.join("sweep.toml");
    let planned = sweep::spec::plan_text(&spec_path, &text, args.max_array_size)?;
    let opts = sweep::PlanOptions { max_array_size: args.max_array_size, force: args.force, extend: true, granlog: granlog_exe() };
    let r = sweep::plan_planned(&spec_path, planned, dir, &opts)?;
    std::fs::write(&spec_path, &text).map_err(|e| Error::io(&spec_path, e))?;
    let sweep = sweep::Sweep::open(dir)?;
    if r.appended_tasks > 0 {
        eprintln!("granlog: sweep {}: {} task(s) appended to the plan (refinement or new stages)", sweep.manifest.name, r.appended_tasks);
    }
    if args.json {
        // stdout holds the one JSON result: the submit lines are diagnostics here.
        plan_summary(&r, &sweep.manifest);
        for l in submit_lines(&r) {
            eprintln!("{l}");
        }
        if args.plan_only {
            println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
        }
    } else {
        print_plan(&r, &sweep.manifest, false);
    }
    Ok(sweep)
}

fn run_local(sweep: &sweep::Sweep, args: &ReproduceArgs) {
    // Tasks whose rows an earlier collect kept (their logs gone, e.g. a
    // reproduction folder on a new machine) are results already.
    let skip = collect::kept_tasks(sweep, &SimConfig);
    let pr = pool::run_pool(
        sweep,
        &pool::PoolOptions { jobs: args.jobs.unwrap_or_else(default_jobs), quiet: args.quiet, force: false, granlog: pool::task_executable(), skip },
    );
    if let Err(e) = report_pool_to(sweep, &pr, if args.json { Lines::Stderr } else { Lines::Stdout }) {
        eprintln!("granlog: {e}; collecting what finished");
    }
}

/// True when every task of `group` has ended (complete, or unstable, which a
/// rerun would not change, or kept from an earlier collect).
fn group_finished(sweep: &sweep::Sweep, group: &str) -> bool {
    let st = status::status(sweep, None, false);
    let kept = collect::kept_tasks(sweep, &SimConfig);
    st.per_task.iter().filter(|t| t.group == group).all(|t| {
        matches!(t.inspection.state, sweep::check::State::Complete | sweep::check::State::Unstable) || kept.binary_search(&t.index).is_ok()
    })
}

/// Decides the refinement once the protocol's EOS group has ended: writes
/// DIR/refine.json and appends its groups to the plan. None while the EOS
/// runs are still to finish (or when there is nothing to refine).
fn refine_now(args: &ReproduceArgs, proto: &reproduce::Protocol, sweep: &sweep::Sweep) -> Result<Option<sweep::Sweep>> {
    let Some(group) = proto.refine_group.as_deref().filter(|_| args.refine > 0) else { return Ok(None) };
    if !group_finished(sweep, group) {
        return Ok(None);
    }
    let seeds = proto.stages.iter().find(|s| s.group == group).map_or(1, |s| s.seeds as usize);
    let c = collect::collect(sweep, &Subprocess::from_env(), &SimConfig, args.quiet)?;
    sweep::report::write_reports(sweep, &c)?;
    let plan = refine::decide(&sweep.dir, &c.curves, group, args.refine, seeds);
    plan.write(&args.dir)?;
    for r in &plan.curves {
        eprintln!(
            "granlog: refine {}: P_EA = {:.3} ± {:.3} Pa; adding phi = {:?} x {} seeds (expected error after: {})",
            r.curve,
            r.p_coex_pa_before,
            r.p_coex_err_pa_before,
            r.suggest_phi,
            r.seeds.len(),
            r.expected_p_coex_err_pa_after.map_or("n/a".into(), |e| format!("{e:.3} Pa")),
        );
    }
    for k in &plan.skipped {
        eprintln!("granlog: refine {}: not refined: {}", k.curve, k.reason);
    }
    plan_reproduction(args, proto, Some(&plan)).map(Some)
}

/// `--from-collect`: the reports from DIR/collect's tables alone.
fn report_from_collect(dir: &Path) -> Result<()> {
    let sweep = sweep::Sweep::open(dir)?;
    if sweep.manifest.report.is_none() {
        return Err(Error::config("--dir", format!("{} holds a sweep that is not a reproduction (no [report] in its spec)", dir.display())));
    }
    let c = sweep::summary::read_collected(&sweep, &SimConfig)?;
    sweep::report::write_reports(&sweep, &c)?;
    println!("report: {}", sweep.dir.join("REPORT.md").display());
    Ok(())
}

pub fn run(args: &ReproduceArgs) -> Result<()> {
    let dir: &Path = &args.dir;
    if args.from_collect {
        return report_from_collect(dir);
    }
    if !args.report_only {
        let proto = reproduce::protocol(&args.protocol, &SimConfig)?;
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        keep_protocol_file(args, dir)?;
        let decided = RefinePlan::read(dir)?;
        let mut sweep = plan_reproduction(args, &proto, decided.as_ref())?;
        let mut pending = decided.is_none();
        // EOS runs already done (a rerun, or Slurm arrays that finished):
        // refine before running the rest.
        if pending && let Some(s) = refine_now(args, &proto, &sweep)? {
            sweep = s;
            pending = false;
        }
        if !args.plan_only {
            run_local(&sweep, args);
            if pending && let Some(s) = refine_now(args, &proto, &sweep)? {
                run_local(&s, args);
                pending = false;
            }
        }
        if pending && proto.refine_group.is_some() && args.refine > 0 {
            eprintln!(
                "granlog: the EOS is refined once its runs have finished ({} is not written yet); run this command again then",
                refine::REFINE_FILE
            );
        }
        if args.plan_only {
            return Ok(());
        }
    }
    let sweep = sweep::Sweep::open(dir)?;
    if sweep.manifest.report.is_none() {
        return Err(Error::config("--dir", format!("{} holds a sweep that is not a reproduction (no [report] in its spec)", dir.display())));
    }
    let name = sweep.manifest.report.as_ref().map(|r| r.protocol.clone()).unwrap_or_default();
    collect_and_report_as(&sweep, args.json, args.quiet, Some(&name))
}
