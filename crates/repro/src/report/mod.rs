//! DIR/REPORT.md of a reproduction: the protocol and its departures from the
//! paper, what ran, the pooled small-cell points, and every analyzer result
//! (P_EA against P*, binodals both ways, lever fit, per-phase figure) as the
//! analyzers wrote them, or the exact command still awaiting its analyzer.

mod cells;

use super::check::State;
use super::collect::{Collected, Step, StepState, write};
use super::manifest::{Role, Sweep};
use super::reproduce;
use super::summary::Summary;
use std::fmt::Write as _;
use crate::error::Result;
use cells::Node;
use serde::Serialize;
use serde::de::DeserializeOwned;
use std::path::Path;

/// Writes DIR/summary.json, DIR/REPORT.md and DIR/REPRODUCTION.md from a
/// collected sweep that came from `reproduce` (nothing for other sweeps).
pub fn write_reports(sweep: &Sweep, collected: &Collected) -> Result<()> {
    let Some(rep) = &sweep.manifest.report else { return Ok(()) };
    let proto = protocol_of(&sweep.dir, &rep.protocol);
    let tc = proto.as_ref().map_or(f64::NAN, |p| p.reference_contact_time_s());
    let summary = super::summary::build(sweep, collected, tc);
    write(&sweep.dir.join("summary.json"), &summary.to_json())?;
    super::figures::write(&sweep.dir, &summary)?;
    let text = render(sweep, collected, &summary);
    write(&sweep.dir.join("REPORT.md"), &text)?;
    write(&sweep.dir.join("REPRODUCTION.md"), &reproduction(sweep, &summary))?;
    Ok(())
}

/// A step's JSON read into its analyzer's result type.
struct StepJson {
    cells: Node,
    /// Keys of the file the type does not have (dotted paths): written by
    /// another version of the analyzer, and left out of the table.
    unknown: Vec<String>,
}

/// `text` as `T`. A JSON object none of whose keys `T` has is not `T`,
/// although every field of `T` may have a default.
fn read_as<T: DeserializeOwned + Serialize>(text: &str) -> std::result::Result<StepJson, String> {
    let mut unknown = Vec::new();
    let mut de = serde_json::Deserializer::from_str(text);
    let t: T = serde_ignored::deserialize(&mut de, |path| unknown.push(path.to_string())).map_err(|e| e.to_string())?;
    de.end().map_err(|e| e.to_string())?;
    let top: Option<std::collections::BTreeMap<String, serde::de::IgnoredAny>> = serde_json::from_str(text).ok();
    if let Some(top) = top
        && !top.is_empty()
        && top.keys().all(|k| unknown.contains(k))
    {
        return Err(format!("none of its keys is one of the result's: {}", unknown.join(", ")));
    }
    Ok(StepJson { cells: Node::of(&t).map_err(|e| e.to_string())?, unknown })
}

/// Something done with an analyzer's JSON read as its result type `T`.
pub(super) trait WithResult {
    type Out;
    fn with<T: DeserializeOwned + Serialize>(self, text: &str) -> Self::Out;
}

/// `f` on `text` as the result type of `analyze SUBCOMMAND`
/// (granlog-analysis); None for an analyzer without JSON (`eos` writes a CSV).
pub(super) fn with_result_of<F: WithResult>(subcommand: &str, text: &str, f: F) -> Option<F::Out> {
    use granlog_analysis::analysis as an;
    Some(match subcommand {
        "maxwell" => f.with::<an::maxwell::MaxwellJson>(text),
        "coexistence" => f.with::<an::coexistence::CoexistenceReport>(text),
        "lever" => f.with::<an::coexistence::LeverJson>(text),
        "compare" => f.with::<an::compare::Comparison>(text),
        "correlate" => f.with::<an::correlate::Correlation>(text),
        "work" => f.with::<an::work::Work>(text),
        "sizes" => f.with::<Vec<an::sizes::SizePoint>>(text),
        "phases" => f.with::<an::phases::PhasesReport>(text),
        _ => return None,
    })
}

/// A step's JSON read into its analyzer's result type, as display cells.
fn result_cells(subcommand: &str, text: &str) -> Option<std::result::Result<StepJson, String>> {
    struct ReadAs;
    impl WithResult for ReadAs {
        type Out = std::result::Result<StepJson, String>;
        fn with<T: DeserializeOwned + Serialize>(self, text: &str) -> Self::Out {
            read_as::<T>(text)
        }
    }
    with_result_of(subcommand, text, ReadAs)
}

/// A step's command with paths relative to DIR and long log lists elided.
fn short_command(sweep: &Sweep, step: &Step) -> String {
    let prefix = format!("{}/", sweep.dir.display());
    let logs = step.args.iter().filter(|a| a.ends_with(".mcap")).count();
    let mut words = vec!["granlog".to_string(), "analyze".into(), step.subcommand.clone()];
    let mut shown = 0;
    for a in &step.args {
        let a = a.strip_prefix(&prefix).unwrap_or(a);
        if a.ends_with(".mcap") && logs > 3 {
            shown += 1;
            if shown == 1 {
                words.push(format!("{a} ... ({logs} logs)"));
            }
            continue;
        }
        words.push(super::slurm::sh_quote(a));
    }
    words.join(" ")
}

/// A step's JSON output as a key/value table, or why there is none.
fn step_result(sweep: &Sweep, step: Option<&Step>) -> String {
    let Some(step) = step else { return "_not planned (no matching input)_\n".into() };
    match step.state {
        StepState::Ok => {
            let Some(f) = &step.stdout_file else { return "done.\n".into() };
            let text = std::fs::read_to_string(sweep.dir.join(f)).unwrap_or_default();
            match result_cells(&step.subcommand, &text) {
                Some(Ok(r)) => {
                    let mut s = format!("From `{f}`:\n\n{}", cells::markdown(&r.cells));
                    if !r.unknown.is_empty() {
                        let keys = r.unknown.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", ");
                        let _ = writeln!(s, "\nKeys this granlog's `analyze {}` result does not have (left out): {keys}.", step.subcommand);
                    }
                    s
                }
                Some(Err(e)) => format!("`{f}` does not read as `analyze {}` output ({e}):\n\n```\n{}\n```\n", step.subcommand, text.trim_end()),
                None => format!("From `{f}`:\n\n```\n{}\n```\n", text.trim_end()),
            }
        }
        _ => format!(
            "_{}_: {}\n\n```\n{}\n```\n",
            match step.state {
                StepState::AwaitingAnalyzer => "awaiting the analyzer",
                StepState::Failed => "failed",
                StepState::Blocked => "blocked",
                StepState::NoInput => "no input",
                StepState::Ok => unreachable!(),
            },
            step.message.as_deref().unwrap_or(""),
            short_command(sweep, step)
        ),
    }
}

fn figure(sweep: &Sweep, rel: &str, caption: &str) -> String {
    if Path::new(&sweep.dir.join(rel)).exists() {
        format!("![{caption}]({rel})\n\n")
    } else {
        format!("_{caption}: `{rel}` not written yet._\n\n")
    }
}

fn num(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".into(), |v| format!("{v:.digits$}"))
}

/// The protocol a reproduction ran: its own copy in DIR (a protocol read
/// from a file), else the built-in protocol of that name.
pub fn protocol_of(dir: &Path, name: &str) -> Option<reproduce::Protocol> {
    let copy = dir.join(reproduce::PROTOCOL_COPY);
    if copy.is_file() {
        return reproduce::read(&copy).ok();
    }
    reproduce::builtin(name)
}

/// DIR/REPRODUCTION.md: each claim of the paper, what the runs found and
/// the verdict, every number read from summary.json.
pub fn reproduction(sweep: &Sweep, summary: &Summary) -> String {
    let m = &sweep.manifest;
    let rep = m.report.clone().expect("report options");
    let mut s = format!(
        "# Clewett et al. against granlog: protocol `{}`\n\nGenerated by `granlog reproduce --protocol {} --dir DIR` from DIR/summary.json \
         (every number below is a value of that file); do not edit by hand. {} of {} tasks complete, {:.3e} particle-steps.\n\n",
        rep.protocol, rep.protocol, summary.tasks_complete, summary.tasks, summary.particle_steps
    );
    s.push_str(&super::summary::claims_markdown(summary, &rep.protocol));
    if !summary.missing.is_empty() {
        s.push_str("\nNot yet measurable:\n\n");
        for x in &summary.missing {
            let _ = writeln!(s, "- {x}");
        }
    }
    for (rel, caption) in [
        (super::figures::PHASE_DIAGRAM, "Phase diagram: binodals (filled) and spinodals (open) against A, with the plateaus of the separated ε 0.8 long cells at the protocol's contact time (grey: no flat T_x, left out of the binodal row)"),
        (super::figures::P_STAR, "P*/P_EA − 1 of each separated long cell (filled, by start) at each amplitude, with P_EA's own error (open) and the paper's ±3 % bound"),
        (super::figures::SIZES, "Size series: P against cell length at fixed mean density, with the small-cell tie line"),
    ] {
        if sweep.dir.join(rel).exists() {
            let _ = write!(s, "\n![{caption}]({rel})\n");
        }
    }
    // The evidence for where the binodals are read: the reference long
    // cells seen from their interface.
    if let Some(lever) = &summary.lever {
        let rel = format!("collect/interface-{}.png", lever.curve);
        if sweep.dir.join(&rel).exists() {
            let _ = write!(
                s,
                "\n![The {:.0} d cells seen from their interface: density, and kinetic temperature over each bulk's value; the plateaus are read where it is flat]({rel})\n",
                lever.length_d
            );
        }
    }
    s.push_str("\nThe full generated report, with every analyzer's JSON and figure, is REPORT.md beside this file.\n");
    s
}

/// The title, what made the report and what is incomplete.
fn intro(s: &mut String, sweep: &Sweep, c: &Collected, rep: &super::manifest::ReportOptions) {
    let m = &sweep.manifest;
    s.push_str(&format!("# granlog reproduction: protocol `{}`\n\n", rep.protocol));
    let _ = writeln!(
        s,
        "Clewett et al., \"A Maxwell construction for phase separation in vibrated granular matter\", reproduced from granlog logs alone.\n"
    );
    if let Some(cmd) = &rep.command {
        let _ = writeln!(s, "Made by:\n\n```\n{cmd}\n```\n");
    }
    let kept = if c.status.kept > 0 { format!(" ({} of them rows kept from an earlier collect, their logs gone)", c.status.kept) } else { String::new() };
    let _ = writeln!(s, "granlog {}; sweep `{}`: {} of {} tasks complete{kept}.", m.granlog_version, m.name, c.status.complete, c.status.tasks);
    if !c.status.array.is_empty() {
        let _ = writeln!(s, "**Incomplete:** tasks `--array={}` are missing, broken or stale; `granlog sweep status` lists them.", c.status.array);
    }
    let unstable = c.status.counts.get("unstable").copied().unwrap_or(0);
    if unstable > 0 {
        let _ = writeln!(s, "{unstable} run(s) stopped on a numerical instability and are left out.");
    }
    let awaiting = c.steps.iter().filter(|x| x.state == StepState::AwaitingAnalyzer).count();
    if awaiting > 0 {
        let _ = writeln!(
            s,
            "\n**{awaiting} analyzer steps await `granlog analyze`** (not in this build): their exact commands are listed below; rerun `granlog sweep collect {}` once the analyzers exist.",
            sweep.dir.display()
        );
    }
}

/// The protocol's stages, contact times and refinement.
fn protocol_section(s: &mut String, sweep: &Sweep, p: &reproduce::Protocol) {
    let _ = writeln!(s, "\n## Protocol\n\n{}.\n", p.summary);
    let _ = writeln!(s, "| stage | role | cell | A [d] | phi | seeds | relaxation [s] | averaged [s] | start |\n|---|---|---|---|---|---|---|---|---|");
    for st in &p.stages {
        let mut cell = match (&st.size_d, st.cell_sides_d.is_empty()) {
            (Some(z), _) => format!("{} x {} x {} d", z[0], z[1], z[2]),
            (None, false) => format!("L x L x 16.4 d, L = {:?}", st.cell_sides_d),
            (None, true) => format!("preset {}", st.preset),
        };
        // The stage's own axes besides A and phi.
        if !st.cell_lengths_d.is_empty() {
            cell.push_str(&format!(", length L = {:?} d", st.cell_lengths_d));
        }
        if !st.restitutions.is_empty() {
            cell.push_str(&format!(", eps = {:?}", st.restitutions));
        }
        if !st.contact_times_s.is_empty() {
            cell.push_str(&format!(", t_c = {:?} s", st.contact_times_s));
        }
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:?} | {:?} | {} | {} | {} | {} |",
            st.group,
            st.role.as_str(),
            cell,
            st.amplitudes_d,
            st.volume_fractions,
            st.seeds,
            st.relaxation_s,
            st.averaging_s,
            st.placement
        );
    }
    if p.stages.iter().any(|st| !st.contact_times_s.is_empty()) {
        let _ = writeln!(s, "\nContact duration t_c = {:e} s for every run but the stages that set their own (listed in the cell column); eps = 0.8 unless listed.\n", p.contact_time_s);
    } else {
        let _ = writeln!(s, "\nContact duration t_c = {:e} s for every run.\n", p.contact_time_s);
    }
    if let Ok(Some(plan)) = super::refine::RefinePlan::read(&sweep.dir) {
        for r in &plan.curves {
            let _ = writeln!(
                s,
                "Refinement (`{}`): curve `{}` gained φ = {:?} × seeds {:?}, the densities `analyze maxwell --suggest {}` chose from σ(P_EA) = {:.3} Pa.\n",
                super::refine::REFINE_FILE,
                r.curve,
                r.suggest_phi,
                r.seeds,
                plan.points_per_curve,
                r.p_coex_err_pa_before
            );
        }
        for k in &plan.skipped {
            let _ = writeln!(s, "Refinement: curve `{}` not refined: {}.\n", k.curve, k.reason);
        }
    }
}

/// Fig. 2: the small-cell EOS and the equal-areas construction, and the size series.
fn eos_section(s: &mut String, sweep: &Sweep, c: &Collected) {
    let _ = writeln!(s, "## Small-cell equation of state and equal areas (paper Fig. 2)\n");
    for cv in c.curves.iter().filter(|x| x.role == Role::Eos) {
        let _ = writeln!(s, "### Curve `{}` {}\n", cv.id, serde_json::to_string(&cv.parameters).unwrap_or_default());
        let _ = writeln!(
            s,
            "Pooled run means ({} of {} runs complete; mean over seeds, error = standard error over seeds; `analyze eos` is the reference):\n",
            cv.complete.len(),
            cv.tasks.len()
        );
        let _ = writeln!(s, "| phi | v | runs | P [Pa] | P err [Pa] | T [J] |\n|---|---|---|---|---|---|");
        for p in c.points.iter().filter(|p| p.curve == cv.id) {
            let _ = writeln!(
                s,
                "| {:.5} | {:.3} | {} | {} | {} | {} |",
                p.volume_fraction,
                p.v,
                p.n_runs,
                num(p.p_mean_pa, 5),
                num(p.p_err_pa, 5),
                p.temperature_mean_j.map_or("-".into(), |t| format!("{t:.4e}"))
            );
        }
        let _ = writeln!(s, "\nEqual-areas construction (`analyze maxwell`):\n");
        s.push_str(&step_result(sweep, c.step(&format!("maxwell:{}", cv.id))));
        s.push('\n');
        s.push_str(&figure(sweep, &format!("collect/maxwell-{}.png", cv.id), "P(v) with the equal-areas tie line"));
        s.push_str(&figure(sweep, &format!("collect/eos-{}.png", cv.id), "small-cell P(v)"));
    }
    for cv in c.curves.iter().filter(|x| x.role == Role::Sizes) {
        let _ = writeln!(s, "### Cell-size convergence `{}`\n", cv.id);
        s.push_str(&step_result(sweep, c.step(&format!("sizes:{}", cv.id))));
        s.push('\n');
    }
}

/// Fig. 1 and the headline comparison: the long cells, curve by curve.
fn long_section(s: &mut String, sweep: &Sweep, c: &Collected) {
    for cv in c.curves.iter().filter(|x| x.role == Role::Coexistence) {
        let _ = writeln!(s, "## Long cells `{}` {} (paper Fig. 1)\n", cv.id, serde_json::to_string(&cv.parameters).unwrap_or_default());
        let _ = writeln!(s, "| task | phi | start | state | P [Pa] | P err [Pa] | windows used |\n|---|---|---|---|---|---|---|");
        for &i in &cv.tasks {
            let r = &c.rows[i];
            let me = r.measured.clone().unwrap_or_default();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} |",
                i,
                r.metadata.get("volume_fraction").map_or("-".into(), |v| v.parse::<f64>().map_or(v.clone(), |x| format!("{x:.4}"))),
                r.metadata.get("placement").cloned().unwrap_or("-".into()),
                r.state.as_str(),
                num(me.p_mean_pa, 5),
                num(me.p_err_pa, 5),
                if r.state == State::Complete { me.windows_used.to_string() } else { "-".into() }
            );
        }
        let _ = writeln!(s, "\nBinodals, P* and interface (`analyze coexistence`):\n");
        s.push_str(&step_result(sweep, c.step(&format!("coexistence:{}", cv.id))));
        s.push('\n');
        s.push_str(&figure(sweep, &format!("collect/profile-{}.png", cv.id), "density and pressure profiles"));
        let _ = writeln!(s, "Lever rule (`analyze lever`):\n");
        s.push_str(&step_result(sweep, c.step(&format!("lever:{}", cv.id))));
        s.push('\n');
        s.push_str(&figure(sweep, &format!("collect/lever-{}.png", cv.id), "liquid fraction against phi with the lever fit"));
        let _ = writeln!(s, "### P_EA against P*, and the binodals both ways (`analyze compare`)\n");
        match &cv.eos_curve {
            Some(e) => {
                let _ = writeln!(s, "Against small-cell curve `{e}` (same amplitude, frequency, restitution and contacts).\n");
                s.push_str(&step_result(sweep, c.step(&format!("compare:{}", cv.id))));
            }
            None => {
                let _ = writeln!(s, "_No small-cell curve with the same drive and contacts in this sweep._");
            }
        }
        s.push('\n');
        let _ = writeln!(s, "### Per-phase pressure against v (paper Fig. 4), correlations, work\n");
        for &i in &cv.complete {
            let _ = writeln!(s, "#### Task {i}\n");
            s.push_str(&figure(sweep, &format!("collect/phases-{i}.png"), "per-phase P against v on the small-cell curve"));
            if let Some(st) = c.step(&format!("phases:{i}"))
                && st.state != StepState::Ok
            {
                s.push_str(&step_result(sweep, Some(st)));
            }
            let _ = writeln!(s, "\nCross-correlation (`analyze correlate`):\n");
            s.push_str(&step_result(sweep, c.step(&format!("correlate:{i}"))));
            let _ = writeln!(s, "\nWork model (`analyze work`):\n");
            s.push_str(&step_result(sweep, c.step(&format!("work:{i}"))));
            s.push('\n');
        }
    }
}

/// Each departure from the paper with its expected effect.
fn departures(s: &mut String, p: &reproduce::Protocol) {
    let _ = writeln!(s, "## Where this departs from the paper, and why\n");
    let _ = writeln!(s, "| choice | paper | here | expected effect |\n|---|---|---|---|");
    for ch in &p.choices {
        let _ = writeln!(s, "| {} | {} | {} | {} |", ch.what, ch.paper, ch.here, ch.effect);
    }
    let _ = writeln!(
        s,
        "\nCommon to both protocols, and to the paper's own simulations: frictionless linear spring-dashpot spheres with the \
         clipped-force restitution (Schwager-Pöschel); tangential forces and rotation, present in the experiment, are neglected \
         (the paper cites their minor impact).\n"
    );
}

/// Every analyzer step with its state and command.
fn steps_table(s: &mut String, sweep: &Sweep, c: &Collected) {
    let _ = writeln!(s, "## Analyzer steps\n\n| step | state | command |\n|---|---|---|");
    for st in &c.steps {
        let state = match st.state {
            StepState::Ok => "ok",
            StepState::Failed => "failed",
            StepState::AwaitingAnalyzer => "awaiting analyzer",
            StepState::Blocked => "blocked",
            StepState::NoInput => "no input",
        };
        let _ = writeln!(s, "| {} | {} | `{}` |", st.id, state, short_command(sweep, st));
    }
}

pub fn render(sweep: &Sweep, c: &Collected, summary: &Summary) -> String {
    let rep = sweep.manifest.report.clone().expect("report options");
    let proto = protocol_of(&sweep.dir, &rep.protocol);
    let mut s = String::new();
    intro(&mut s, sweep, c, &rep);
    if let Some(p) = &proto {
        protocol_section(&mut s, sweep, p);
    }
    let _ = writeln!(s, "## The paper's claims (from summary.json)\n");
    s.push_str(&super::summary::claims_markdown(summary, &rep.protocol));
    s.push('\n');
    eos_section(&mut s, sweep, c);
    long_section(&mut s, sweep, c);
    if let Some(p) = &proto {
        departures(&mut s, p);
    }
    steps_table(&mut s, sweep, c);
    s
}

#[cfg(test)]
#[path = "report_tests.rs"]
mod tests;
