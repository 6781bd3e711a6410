//! A protocol written out as a sweep spec (DIR/sweep.toml).

use super::{Protocol, Stage};
use crate::refine::{self, CurveRefinement, RefinePlan};
use std::fmt::Write as _;
fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

/// One `[[group]]` of the spec: the stage's settings, under `name`, with
/// `axes` written as given (the stage's own, or a refinement's).
fn write_group(s: &mut String, p: &Protocol, st: &Stage, name: &str, refines: Option<&str>, axes: &str) {
    let duration = st.relaxation_s + st.averaging_s;
    let _ = writeln!(s, "[[group]]\nname = \"{name}\"\nrole = \"{}\"\npreset = \"{}\"", st.role.as_str(), st.preset);
    if let Some(r) = refines {
        let _ = writeln!(s, "refines = \"{r}\"");
    }
    let _ = writeln!(s, "skip_s = {:?}  # relaxation, skipped by collect and the analyzers", st.relaxation_s);
    if let Some(phi) = st.eos_phi_max {
        let _ = writeln!(s, "eos_phi_max = {phi:?}  # densest phi of the equal-areas construction");
    }
    if let Some(t) = &st.slurm_time {
        let _ = writeln!(s, "slurm_time = \"{t}\"");
    }
    let mut sets = vec![];
    if st.contact_times_s.is_empty() {
        sets.push(format!("contact.contact_time_s={:e}", p.contact_time_s));
    }
    sets.extend([
        format!("run.duration_s={duration:?}"),
        format!("run.threads={}", st.threads),
        format!("sampling.snapshot_interval_s={:?}", p.snapshot_interval_s),
        format!("init.placement={}", st.placement),
    ]);
    if let Some(sz) = st.size_d {
        sets.push(format!("cell.size_d={}", list(&sz)));
    }
    if st.placement == "slab" {
        sets.push(format!("init.slab_phi_liquid={:?}", p.slab_phi_liquid));
        sets.push(format!("init.slab_phi_gas={:?}", p.slab_phi_gas));
    }
    sets.extend(st.sets.iter().cloned());
    let quoted: Vec<String> = sets.iter().map(|x| format!("  \"{x}\",")).collect();
    let _ = writeln!(s, "set = [\n{}\n]", quoted.join("\n"));
    let _ = writeln!(s, "[group.axes]\n{axes}");
}

fn stage_axes(st: &Stage) -> String {
    let mut s = format!("amplitude = {}\nvolume_fraction = {}\n", list(&st.amplitudes_d), list(&st.volume_fractions));
    if !st.cell_sides_d.is_empty() {
        let _ = writeln!(s, "cell_side = {}", list(&st.cell_sides_d));
    }
    if !st.cell_lengths_d.is_empty() {
        let _ = writeln!(s, "cell_length = {}", list(&st.cell_lengths_d));
    }
    if !st.restitutions.is_empty() {
        let _ = writeln!(s, "restitution = {}", list(&st.restitutions));
    }
    if !st.contact_times_s.is_empty() {
        let items: Vec<String> = st.contact_times_s.iter().map(|x| format!("{x:e}")).collect();
        let _ = writeln!(s, "contact_time = [{}]", items.join(", "));
    }
    match st.first_seed {
        Some(f) => {
            let seeds: Vec<String> = (f..f + u64::from(st.seeds)).map(|x| x.to_string()).collect();
            let _ = writeln!(s, "seeds = [{}]", seeds.join(", "));
        }
        None => {
            let _ = writeln!(s, "seeds = {}", st.seeds);
        }
    }
    s
}

/// A refinement's axes: the curve's fixed parameters (one value each), the
/// suggested densities and the refinement's own seeds.
fn refine_axes(r: &CurveRefinement) -> String {
    let mut s = String::new();
    for (k, v) in &r.parameters {
        let v = toml::Value::try_from(v).map(|t| t.to_string()).unwrap_or_else(|_| v.to_string());
        let _ = writeln!(s, "{} = [{v}]", toml::Value::String(k.clone()));
    }
    let _ = writeln!(s, "volume_fraction = {}", list(&r.suggest_phi));
    let seeds: Vec<String> = r.seeds.iter().map(u64::to_string).collect();
    let _ = writeln!(s, "seeds = [{}]", seeds.join(", "));
    s
}

/// The protocol as a sweep spec (what DIR/sweep.toml holds), with the
/// refinement groups of `refine` (DIR/refine.json). The groups already in
/// DIR's plan (`planned`, in plan order) keep their places, and the others
/// follow in protocol order, then the refinement: so a stage added to a
/// protocol, or a refinement decided later, only appends to a plan, and
/// no task that has run changes its index.
pub fn spec_text(p: &Protocol, command: &str, refine: Option<&RefinePlan>, planned: &[String]) -> String {
    let name = &p.name;
    let mut s = format!(
        "# Sweep spec of `granlog reproduce --protocol {name}` ({}).\n# Plan it elsewhere with `granlog sweep plan sweep.toml DIR`.\nname = \"reproduce-{name}\"\n\n",
        p.summary
    );
    let mut groups: Vec<(String, String)> = Vec::new();
    for st in &p.stages {
        let mut g = String::new();
        write_group(&mut g, p, st, &st.group, st.refines.as_deref(), &stage_axes(st));
        groups.push((st.group.clone(), g));
    }
    if let Some(plan) = refine
        && let Some(st) = p.stages.iter().find(|st| st.group == plan.from_group)
    {
        for r in &plan.curves {
            let mut g = format!("# Densities where P_EA of curve {} needed points ({}).\n", r.curve, refine::REFINE_FILE);
            write_group(&mut g, p, st, &r.group, Some(&st.group), &refine_axes(r));
            groups.push((r.group.clone(), g));
        }
    }
    let rank = |name: &str| planned.iter().position(|g| g == name).unwrap_or(usize::MAX);
    // A stable sort: new groups keep their protocol order after the planned ones.
    groups.sort_by_key(|(name, _)| rank(name));
    for (_, g) in &groups {
        s += g;
    }
    let _ = writeln!(s, "[report]\nprotocol = \"{name}\"\ncommand = {}", toml::Value::String(command.to_string()));
    s
}
