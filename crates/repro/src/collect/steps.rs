//! The analyzer steps of `sweep collect`: planned per curve from each
//! group's role, then run in order, each only once what it needs is ok.

use super::{COLLECT_DIR, Curve, Step, StepState};
use crate::error::Result;
use crate::analyzers::Analyzers;
use crate::manifest::{Role, Sweep};
use granlog_analysis::analysis::coexistence::{CoexistenceJson as CoexistenceRun, CoexistenceReport};
use std::collections::BTreeMap;

struct Planner<'a> {
    sweep: &'a Sweep,
    an: &'a dyn Analyzers,
    curves: &'a [Curve],
    steps: Vec<Step>,
}

impl Planner<'_> {
    fn abs(&self, rel: &str) -> String {
        self.sweep.dir.join(rel).display().to_string()
    }
    fn logs(&self, tasks: &[usize]) -> Vec<String> {
        tasks.iter().map(|&i| self.abs(&self.sweep.manifest.tasks[i].output)).collect()
    }
    #[allow(clippy::too_many_arguments)]
    fn add(&mut self, id: String, curve: &str, sub: &str, args: Vec<String>, stdout_file: Option<String>, outputs: Vec<String>, needs: Vec<String>, has_input: bool) {
        let command = self.an.command_line(sub, &args);
        self.steps.push(Step {
            id,
            curve: curve.to_string(),
            subcommand: sub.to_string(),
            args,
            command,
            stdout_file,
            outputs,
            needs,
            state: if has_input { StepState::Blocked } else { StepState::NoInput },
            message: None,
        });
    }
}

fn c(rel: &str) -> String {
    format!("{COLLECT_DIR}/{rel}")
}

/// `--skip S` (seconds of transient) for analyzers beyond `eos` that take it.
fn skip_arg(an: &dyn Analyzers, sub: &str, args: &mut Vec<String>, skip: Option<f64>) {
    if let Some(s) = skip
        && an.supports(sub, "--skip")
    {
        args.extend(["--skip".into(), format!("{s}")]);
    }
}

pub(super) fn plan_steps(sweep: &Sweep, an: &dyn Analyzers, curves: &[Curve]) -> Vec<Step> {
    let mut p = Planner { sweep, an, curves, steps: Vec::new() };
    for cv in curves {
        let logs = p.logs(&cv.complete);
        match cv.role {
            Role::Eos => p.eos(cv, &logs),
            Role::Sizes => p.sizes(cv, &logs),
            Role::Coexistence => p.coexistence(cv, &logs),
            Role::None => {}
        }
    }
    p.steps
}

/// The steps of each role, in the order they run.
impl Planner<'_> {
    /// The transient to skip in a group's runs: its own, else the collect's.
    fn skip_of(&self, group: &str) -> Option<f64> {
        self.sweep.manifest.group(group).and_then(|g| g.skip_s).or(self.sweep.manifest.collect.skip_s)
    }

    /// `--phi-max` of the EOS curve of long-cell curve `cv`, for analyzer
    /// `sub` that reads that EOS: the range its equal areas were fitted over.
    fn eos_range(&self, sub: &str, cv: &Curve, args: &mut Vec<String>) {
        let eos = self.curves.iter().find(|e| Some(&e.id) == cv.eos_curve.as_ref());
        if let Some(phi) = eos.and_then(|e| self.sweep.manifest.group(&e.group)).and_then(|g| g.eos_phi_max)
            && self.an.supports(sub, "--phi-max")
        {
            args.extend(["--phi-max".into(), format!("{phi}")]);
        }
    }

    /// `eos` of the curve's runs, then `maxwell` on its table.
    fn eos(&mut self, cv: &Curve, logs: &[String]) {
        let (id, any) = (&cv.id, !logs.is_empty());
        let (csv, png) = (c(&format!("eos-{id}.csv")), c(&format!("eos-{id}.png")));
        let mut args = logs.to_vec();
        args.extend(["--output".into(), self.abs(&csv), "--plot".into(), self.abs(&png)]);
        if let Some(s) = self.skip_of(&cv.group) {
            args.extend(["--skip".into(), format!("{s}")]);
        }
        self.add(format!("eos:{id}"), id, "eos", args, None, vec![csv.clone(), png], vec![], any);
        let (json, png) = (c(&format!("maxwell-{id}.json")), c(&format!("maxwell-{id}.png")));
        let mut args = vec![self.abs(&csv), "--json".into(), "--plot".into(), self.abs(&png)];
        // Where new runs would most sharpen P_EA, for the report.
        if self.an.supports("maxwell", "--suggest") {
            args.extend(["--suggest".into(), "4".into()]);
        }
        if let Some(phi) = self.sweep.manifest.group(&cv.group).and_then(|g| g.eos_phi_max) {
            args.extend(["--phi-max".into(), format!("{phi}")]);
        }
        self.add(format!("maxwell:{id}"), id, "maxwell", args, Some(json), vec![png], vec![format!("eos:{id}")], any);
    }

    /// `sizes` of the curve's runs.
    fn sizes(&mut self, cv: &Curve, logs: &[String]) {
        let (id, any) = (&cv.id, !logs.is_empty());
        // The contract is `sizes RUN.mcap...`; richer outputs when this analyzer has them.
        let mut args = logs.to_vec();
        let mut outputs = vec![];
        let mut stdout = c(&format!("sizes-{id}.txt"));
        if self.an.supports("sizes", "--output") {
            args.extend(["--output".into(), self.abs(&c(&format!("sizes-{id}.csv")))]);
            outputs.push(c(&format!("sizes-{id}.csv")));
        }
        if self.an.supports("sizes", "--plot") {
            args.extend(["--plot".into(), self.abs(&c(&format!("sizes-{id}.png")))]);
            outputs.push(c(&format!("sizes-{id}.png")));
        }
        if self.an.supports("sizes", "--json") {
            args.push("--json".into());
            stdout = c(&format!("sizes-{id}.json"));
        }
        skip_arg(self.an, "sizes", &mut args, self.skip_of(&cv.group));
        self.add(format!("sizes:{id}"), id, "sizes", args, Some(stdout), outputs, vec![], any);
    }

    /// `coexistence`, `lever` and `compare` of the curve's runs, then each
    /// run's own steps.
    fn coexistence(&mut self, cv: &Curve, logs: &[String]) {
        let (id, any) = (&cv.id, !logs.is_empty());
        let skip = self.skip_of(&cv.group);
        let (json, png) = (c(&format!("coexistence-{id}.json")), c(&format!("profile-{id}.png")));
        let mut args = logs.to_vec();
        args.extend(["--json".into(), "--plot".into(), self.abs(&png)]);
        let mut outputs = vec![png];
        if self.an.supports("coexistence", "--plot-interface") {
            let f = c(&format!("interface-{id}.png"));
            args.extend(["--plot-interface".into(), self.abs(&f)]);
            outputs.push(f);
        }
        skip_arg(self.an, "coexistence", &mut args, skip);
        self.add(format!("coexistence:{id}"), id, "coexistence", args, Some(json), outputs, vec![], any);
        let (json, png) = (c(&format!("lever-{id}.json")), c(&format!("lever-{id}.png")));
        let mut args = logs.to_vec();
        args.extend(["--json".into(), "--plot".into(), self.abs(&png)]);
        skip_arg(self.an, "lever", &mut args, skip);
        self.add(format!("lever:{id}"), id, "lever", args, Some(json), vec![png], vec![], any);
        let eos = cv.eos_curve.as_ref().map(|e| (format!("eos:{e}"), self.abs(&c(&format!("eos-{e}.csv")))));
        if let Some((need, csv)) = &eos {
            let mut args = vec![csv.clone()];
            args.extend(logs.iter().cloned());
            args.push("--json".into());
            skip_arg(self.an, "compare", &mut args, skip);
            self.eos_range("compare", cv, &mut args);
            self.add(format!("compare:{id}"), id, "compare", args, Some(c(&format!("compare-{id}.json"))), vec![], vec![need.clone()], any);
        }
        for &i in &cv.complete {
            self.long_run(cv, i, skip, eos.as_ref());
        }
    }

    /// `phases`, `correlate` and (given the curve's EOS: its step id and
    /// table) `work` of long run `i`.
    fn long_run(&mut self, cv: &Curve, i: usize, skip: Option<f64>, eos: Option<&(String, String)>) {
        let id = &cv.id;
        let log = self.abs(&self.sweep.manifest.tasks[i].output);
        let (csv, png) = (c(&format!("phases-{i}.csv")), c(&format!("phases-{i}.png")));
        let mut args = vec![log.clone(), "--output".into(), self.abs(&csv), "--plot".into(), self.abs(&png)];
        let mut needs = vec![];
        if let Some((need, e)) = eos {
            args.extend(["--eos".into(), e.clone()]);
            self.eos_range("phases", cv, &mut args);
            needs.push(need.clone());
        }
        skip_arg(self.an, "phases", &mut args, skip);
        // Its JSON (breathing period, P_l - P_g) feeds the summary's long runs.
        let stdout = self.an.supports("phases", "--json").then(|| {
            args.push("--json".into());
            c(&format!("phases-{i}.json"))
        });
        self.add(format!("phases:{i}"), id, "phases", args, stdout, vec![csv, png], needs, true);
        let png = c(&format!("corr-{i}.png"));
        let mut args = vec![log.clone(), "--json".into(), "--plot".into(), self.abs(&png)];
        skip_arg(self.an, "correlate", &mut args, skip);
        self.add(format!("correlate:{i}"), id, "correlate", args, Some(c(&format!("corr-{i}.json"))), vec![png], vec![], true);
        if let Some((need, e)) = eos {
            let png = c(&format!("work-{i}.png"));
            let mut args = vec![log, "--eos".into(), e.clone(), "--json".into(), "--plot".into(), self.abs(&png)];
            skip_arg(self.an, "work", &mut args, skip);
            self.eos_range("work", cv, &mut args);
            self.add(format!("work:{i}"), id, "work", args, Some(c(&format!("work-{i}.json"))), vec![png], vec![need.clone()], true);
        }
    }
}

/// A step some of whose input logs are gone (runs whose rows collect kept
/// from its earlier tables) is not run: its earlier result stands if every
/// file of it is there (ok, the message says so), else it failed. False
/// when every input log is there.
fn keep_if_logs_gone(sweep: &Sweep, step: &mut Step) -> bool {
    let gone = step.args.iter().filter(|a| a.ends_with(".mcap") && !std::path::Path::new(a).exists()).count();
    if gone == 0 || step.state == StepState::NoInput {
        return false;
    }
    let whole = step.outputs.iter().chain(step.stdout_file.iter()).all(|f| sweep.dir.join(f).exists());
    (step.state, step.message) = if whole {
        (StepState::Ok, Some(format!("{} {gone} input log(s) gone", super::KEPT_WHOLE)))
    } else {
        (StepState::Failed, Some(format!("{gone} input log(s) gone, and no earlier result to keep")))
    };
    true
}

fn is_gone_log(a: &str) -> bool {
    a.ends_with(".mcap") && !std::path::Path::new(a).exists()
}

fn file_name(p: &str) -> &str {
    p.rsplit('/').next().unwrap_or(p)
}

/// How a step with some logs gone and some here is run on the logs here
/// and merged with its earlier result.
enum Merge {
    /// `coexistence`: the earlier runs of the gone logs, and every input
    /// log's file name in order.
    Coexistence(Vec<CoexistenceRun>, Vec<String>),
    /// `eos`: the earlier table (restored if the rerun fails) and its rows
    /// at the gone logs' densities, none of which has a log here.
    Eos { table: String, path: std::path::PathBuf, kept: Vec<String> },
}

/// The densities of an EOS table's rows are the same when within this
/// relative distance (`analyze eos`'s pooling tolerance is 1e-3 too).
const PHI_TOL: f64 = 1e-3;

/// Column `i` of an EOS table's row (`v,phi,…`) as a number.
fn column(row: &str, i: usize) -> Option<f64> {
    row.split(',').nth(i)?.parse().ok()
}

fn same_phi(a: f64, b: f64) -> bool {
    (a - b).abs() <= PHI_TOL * a.abs().max(b.abs())
}

/// A step some of whose logs are gone and some here, whose earlier result
/// holds every gone log: it runs on the logs here and its result is merged
/// with the earlier one. `coexistence`: the report's runs, pooled again.
/// `eos`: the table's rows, where no density has logs both gone and here
/// (a density's row pools its seeds, which cannot be split again). None
/// for any other step (kept as it was, `keep_if_logs_gone`).
fn merge_plan(sweep: &Sweep, step: &Step, phi_of: &BTreeMap<String, f64>) -> Option<Merge> {
    if step.state == StepState::NoInput {
        return None;
    }
    let logs: Vec<&String> = step.args.iter().filter(|a| a.ends_with(".mcap")).collect();
    let (gone, here): (Vec<&str>, Vec<&str>) = {
        let (g, h): (Vec<&&String>, Vec<&&String>) = logs.iter().partition(|a| is_gone_log(a));
        (g.into_iter().map(|a| file_name(a)).collect(), h.into_iter().map(|a| file_name(a)).collect())
    };
    if gone.is_empty() || here.is_empty() {
        return None;
    }
    match step.subcommand.as_str() {
        "coexistence" => {
            let text = std::fs::read_to_string(sweep.dir.join(step.stdout_file.as_ref()?)).ok()?;
            let earlier: CoexistenceReport = serde_json::from_str(&text).ok()?;
            let kept: Vec<CoexistenceRun> = earlier.runs.into_iter().filter(|r| gone.contains(&file_name(&r.path))).collect();
            (kept.len() == gone.len()).then(|| Merge::Coexistence(kept, logs.iter().map(|a| file_name(a).to_string()).collect()))
        }
        "eos" => {
            let phis = |names: &[&str]| -> Option<Vec<f64>> { names.iter().map(|n| phi_of.get(*n).copied()).collect() };
            let (gone_phi, here_phi) = (phis(&gone)?, phis(&here)?);
            if gone_phi.iter().any(|g| here_phi.iter().any(|h| same_phi(*g, *h))) {
                return None;
            }
            let path = sweep.dir.join(step.outputs.first()?);
            let table = std::fs::read_to_string(&path).ok()?;
            let kept: Vec<String> = table
                .lines()
                .skip(1)
                .filter(|l| column(l, 1).is_some_and(|phi| gone_phi.iter().any(|g| same_phi(*g, phi))))
                .map(str::to_string)
                .collect();
            let covered = gone_phi.iter().all(|g| kept.iter().any(|l| column(l, 1).is_some_and(|phi| same_phi(*g, phi))));
            covered.then_some(Merge::Eos { table, path, kept })
        }
        _ => None,
    }
}

/// The merged report of a `coexistence` merge: the earlier runs and those
/// of `stdout` (the analyzer's report on the logs here), in the input order.
fn merged(kept: Vec<CoexistenceRun>, order: &[String], stdout: &str) -> std::result::Result<String, String> {
    let now: CoexistenceReport = serde_json::from_str(stdout).map_err(|e| format!("its report does not read back: {e}"))?;
    let mut runs: Vec<CoexistenceRun> = kept.into_iter().chain(now.runs).collect();
    runs.sort_by_key(|r| order.iter().position(|o| o == file_name(&r.path)));
    serde_json::to_string_pretty(&CoexistenceReport::merged(runs)).map(|s| s + "\n").map_err(|e| e.to_string())
}

/// The merged table of an `eos` merge: the new table's rows and the kept
/// ones, sorted by v as `analyze eos` sorts them.
fn merged_table(new: &str, earlier: &str, kept: &[String]) -> std::result::Result<String, String> {
    let (Some(head), Some(earlier_head)) = (new.lines().next(), earlier.lines().next()) else { return Err("an empty table".into()) };
    if head != earlier_head {
        return Err(format!("its columns changed ({head} against {earlier_head})"));
    }
    let v = |l: &str| column(l, 0).unwrap_or(f64::NAN);
    let mut rows: Vec<&str> = new.lines().skip(1).chain(kept.iter().map(String::as_str)).collect();
    rows.sort_by(|a, b| v(a).total_cmp(&v(b)));
    Ok(std::iter::once(head).chain(rows).map(|l| format!("{l}\n")).collect())
}

/// Writes what a step's run gave: its stdout, or the merge of its new
/// result with the earlier one; on failure a merged table is restored.
fn finish_step(sweep: &Sweep, step: &mut Step, ran: std::result::Result<String, String>, merge: Option<Merge>) -> Result<()> {
    let stdout = match (ran, &merge) {
        (Ok(out), _) => out,
        (Err(e), m) => {
            if let Some(Merge::Eos { table, path, .. }) = m {
                super::write(path, table)?;
            }
            (step.state, step.message) = (StepState::Failed, Some(e));
            return Ok(());
        }
    };
    if let Some(Merge::Eos { table, path, kept }) = &merge {
        match std::fs::read_to_string(path).map_err(|e| e.to_string()).and_then(|new| merged_table(&new, table, kept)) {
            Ok(t) => {
                super::write(path, &t)?;
                step.state = StepState::Ok;
            }
            Err(e) => {
                super::write(path, table)?;
                (step.state, step.message) = (StepState::Failed, Some(format!("merging with the earlier rows: {e}; the earlier table stands")));
            }
        }
        return Ok(());
    }
    let text = match merge {
        Some(Merge::Coexistence(kept, order)) => merged(kept, &order, &stdout),
        _ => Ok(stdout),
    };
    match (text, &step.stdout_file) {
        (Ok(text), Some(f)) => {
            super::write(&sweep.dir.join(f), &text)?;
            step.state = StepState::Ok;
        }
        (Ok(_), None) => step.state = StepState::Ok,
        (Err(e), _) => (step.state, step.message) = (StepState::Failed, Some(format!("merging with the earlier runs: {e}"))),
    }
    Ok(())
}

pub(super) fn run_steps(sweep: &Sweep, an: &dyn Analyzers, steps: &mut [Step], phi_of: &BTreeMap<String, f64>, quiet: bool) -> Result<()> {
    for k in 0..steps.len() {
        let merge = merge_plan(sweep, &steps[k], phi_of);
        if let Some(m) = &merge {
            steps[k].args.retain(|a| !is_gone_log(a));
            steps[k].message = Some(match m {
                Merge::Coexistence(kept, _) => format!("{} run(s) kept from the earlier collect (logs gone) beside those analysed now; the figures show these", kept.len()),
                Merge::Eos { kept, .. } => format!("{} row(s) kept from the earlier collect (logs gone) beside those analysed now; the figure shows these", kept.len()),
            });
        } else if keep_if_logs_gone(sweep, &mut steps[k]) {
            continue;
        }
        // collect owns DIR/collect/: a result must not outlive a rerun that did
        // not reproduce it (and analyzers refuse to overwrite without --force).
        // (A merged report is replaced only by its successor: it holds the
        // runs of logs that are gone.)
        let report = steps[k].stdout_file.iter().filter(|_| !matches!(merge, Some(Merge::Coexistence(..))));
        let table = match &merge {
            Some(Merge::Eos { path, .. }) => Some(path.clone()),
            _ => None,
        };
        for f in steps[k].outputs.iter().chain(report) {
            if table.as_deref() != Some(sweep.dir.join(f).as_path()) {
                let _ = std::fs::remove_file(sweep.dir.join(f));
            }
        }
        if steps[k].state == StepState::NoInput {
            steps[k].message = Some("no complete input log".into());
            continue;
        }
        let unmet: Vec<String> =
            steps[k].needs.iter().filter(|n| steps.iter().find(|s| &s.id == *n).is_none_or(|s| s.state != StepState::Ok)).cloned().collect();
        let step = &mut steps[k];
        if !an.available(&step.subcommand) {
            step.state = StepState::AwaitingAnalyzer;
            step.message = Some(format!("`granlog analyze {}` is not in this granlog yet", step.subcommand));
            continue;
        }
        if !unmet.is_empty() {
            step.state = StepState::Blocked;
            step.message = Some(format!("needs {}", unmet.join(", ")));
            continue;
        }
        if !quiet {
            eprintln!("granlog: collect: {}", step.command);
        }
        // The merged table is removed only now, for the analyzer to write
        // it again (it holds rows of gone logs; restored if the run fails).
        if let Some(t) = &table {
            let _ = std::fs::remove_file(t);
        }
        let ran = an.run(&step.subcommand, &step.args);
        finish_step(sweep, step, ran.map(|o| o.stdout), merge)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two real reports of one run each (A 2.1 d, φ̄ 0.05: a near slab
    /// and a random start): merged as if the first's log were gone and the
    /// second analysed now, in the curve's order, pooled again over both.
    #[test]
    fn a_report_of_new_runs_merges_with_the_kept_ones() {
        let near = include_str!("../../../../reproduction/paper-amplitudes/collect/coexistence-long-near-a2p1.json");
        let random = include_str!("../../../../reproduction/paper-amplitudes/collect/coexistence-long-random-a2p1.json");
        // One run of each (the committed reports grow as cells finish).
        let one = |text: &str| -> CoexistenceReport {
            let r: CoexistenceReport = serde_json::from_str(text).unwrap();
            CoexistenceReport::merged(r.runs.into_iter().take(1).collect())
        };
        let (kept, now) = (one(near), one(random));
        let (a, b) = (file_name(&kept.runs[0].path).to_string(), file_name(&now.runs[0].path).to_string());
        // The curve lists the random start's log first.
        let text = merged(kept.runs.clone(), &[b.clone(), a.clone()], &serde_json::to_string(&now).unwrap()).unwrap();
        let m: CoexistenceReport = serde_json::from_str(&text).unwrap();
        let names: Vec<&str> = m.runs.iter().map(|r| file_name(&r.path)).collect();
        assert_eq!(names, [b.as_str(), a.as_str()]);
        assert_eq!(m.pooled.runs, 2);
        // Inverse-variance mean of the two runs' P*.
        let (p, q) = ((m.runs[0].p_star_pa.0, m.runs[0].p_star_err_pa.0), (m.runs[1].p_star_pa.0, m.runs[1].p_star_err_pa.0));
        let w = |e: f64| 1.0 / (e * e);
        let want = (p.0 * w(p.1) + q.0 * w(q.1)) / (w(p.1) + w(q.1));
        assert!((m.pooled.p_star - want).abs() < 1e-12, "{} {want}", m.pooled.p_star);
        assert!(merged(kept.runs, &[a], "not a report").unwrap_err().contains("does not read back"));
    }

    /// An EOS table from the logs here and the earlier rows of the gone
    /// logs' densities: every row once, sorted by v; a table whose columns
    /// changed is not merged.
    #[test]
    fn an_eos_table_merges_with_the_kept_rows() {
        let head = "v,phi,p_pa,p_err_pa";
        let earlier = format!("{head}\n3.125,0.32,367.5,0.4\n50,0.02,9.1,0.1\n");
        let new = format!("{head}\n10,0.1,20.5,0.2\n100,0.01,5.2,0.1\n");
        let kept = vec!["3.125,0.32,367.5,0.4".to_string()];
        let t = merged_table(&new, &earlier, &kept).unwrap();
        assert_eq!(t, format!("{head}\n3.125,0.32,367.5,0.4\n10,0.1,20.5,0.2\n100,0.01,5.2,0.1\n"));
        assert!(merged_table("v,phi\n1,1\n", &earlier, &kept).unwrap_err().contains("columns changed"));
        assert!(same_phi(0.3199858980752409, 0.32) && !same_phi(0.30, 0.32));
    }
}
