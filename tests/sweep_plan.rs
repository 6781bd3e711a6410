//! `sweep plan`: the manifest, the job scripts, chunking under MaxArraySize
//! with the right OFFSET (the scripts are executed with stand-in sbatch and
//! granlog), re-plan safety, and the reproduce protocols' budgets.

mod common;
use granlog::sweep::{self, Sweep, SweepConfigs};
use std::collections::BTreeSet;
use std::f64::consts::PI;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use common::sweeps::*;

fn fake(dir: &Path, name: &str, body: &str) {
    let p = dir.join(name);
    std::fs::write(&p, format!("#!/bin/bash\n{body}\n")).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
}

#[test]
fn manifest_lists_every_combination_with_seeds_outermost() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tiny_spec(tmp.path(), "grid", "amplitude = [2.1, 2.4]\nvolume_fraction = [0.01, 0.02, 0.03]\nseeds = 2");
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &["--max-array-size", "5"]);
    let m = manifest(&dir);
    let tasks = m["tasks"].as_array().unwrap();
    assert_eq!(tasks.len(), 12);
    let mut outputs = BTreeSet::new();
    // The cell of the small-cell preset: 20 x 20 x 16.4 d.
    let v_cell = 20.0 * 20.0 * 16.4;
    let v_p = PI / 6.0;
    for (i, t) in tasks.iter().enumerate() {
        assert_eq!(t["index"], i);
        let (seed_k, point) = (i / 6, i % 6);
        assert_eq!(t["seed"], seed_k as u64 + 1, "seeds outermost");
        let a = [2.1, 2.4][point / 3];
        let phi = [0.01, 0.02, 0.03][point % 3];
        assert_eq!(t["parameters"]["drive.amplitude_d"], a);
        assert_eq!(t["parameters"]["particles.volume_fraction"], phi);
        assert_eq!(t["parameters"].as_object().unwrap().len(), 2);
        assert_eq!(t["n_particles"], (phi * v_cell / v_p).round() as u64);
        assert!(outputs.insert(t["output"].as_str().unwrap().to_string()));
        assert!(t["output"].as_str().unwrap().starts_with("runs/"));
    }
    // The configs a task runs are exactly the manifest's parameters.
    let sw = Sweep::open(&dir).unwrap();
    for t in &sw.manifest.tasks {
        let raw = sw.task_config(t).unwrap();
        assert_eq!(raw.drive.amplitude_d, t.parameters["drive.amplitude_d"].as_f64().unwrap());
        assert_eq!(raw.particles.volume_fraction, t.parameters["particles.volume_fraction"].as_f64());
        assert_eq!(raw.run.seed, t.seed);
        assert_eq!(raw.contact.contact_time_s, Some(1e-4));
        assert_eq!(raw.run.duration_s, 0.034);
    }
    for f in ["manifest.json", "array.sbatch", "collect.sbatch", "submit.sh", "sweep.toml", "base-main.toml"] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    assert!(dir.join("logs").is_dir() && dir.join("runs").is_dir());
}

#[test]
fn array_script_runs_offset_plus_task_id() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tiny_spec(tmp.path(), "off", "volume_fraction = [0.01, 0.02, 0.03]\nseeds = 3");
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &["--max-array-size", "4"]);
    let script = std::fs::read_to_string(dir.join("array.sbatch")).unwrap();
    let canon = std::fs::canonicalize(&dir).unwrap();
    assert!(script.contains(&format!("sweep task {} --index $((OFFSET + SLURM_ARRAY_TASK_ID))", canon.display())), "{script}");
    assert!(script.contains("#SBATCH --requeue"));
    // Execute it with a stand-in granlog that echoes its arguments.
    fake(tmp.path(), "echo-granlog", "echo \"$@\"");
    for (offset, id, want) in [("0", "3", 3), ("4", "0", 4), ("8", "0", 8), ("4", "3", 7)] {
        let o = std::process::Command::new("bash")
            .arg(dir.join("array.sbatch"))
            .env("GRANLOG", tmp.path().join("echo-granlog"))
            .env("OFFSET", offset)
            .env("SLURM_ARRAY_TASK_ID", id)
            .output()
            .unwrap();
        let out = String::from_utf8_lossy(&o.stdout);
        assert_eq!(out.trim(), format!("sweep task {} --index {want}", canon.display()));
    }
}

#[test]
fn submit_chunks_under_max_array_size_and_collect_waits_for_all() {
    let tmp = tempfile::tempdir().unwrap();
    // Two groups with different threads: chunks stay inside a group.
    let text = format!(
        "name = \"two\"\n[[group]]\nname = \"a\"\npreset = \"small-cell\"\n{TINY_SETS}\n[group.axes]\nvolume_fraction = [0.01, 0.02, 0.03, 0.04, 0.05]\nseeds = 2\n\
         [[group]]\nname = \"b\"\npreset = \"small-cell\"\nset = [\"run.threads=2\", \"run.duration_s=0.02\"]\n[group.axes]\nseeds = 3\n"
    );
    let spec = tmp.path().join("two.toml");
    std::fs::write(&spec, text).unwrap();
    let dir = tmp.path().join("s");
    let printed = plan(&spec, &dir, &["--max-array-size", "4"]);
    // A stand-in sbatch: records its arguments, answers job ids 101, 102, ...
    let log = tmp.path().join("sbatch.log");
    fake(
        tmp.path(),
        "sbatch",
        &format!("n=$(( $(wc -l < {0} 2>/dev/null || echo 0) + 101 )); echo \"$@\" >> {0}; echo \"$n;cluster\"", log.display()),
    );
    let path = format!("{}:{}", tmp.path().display(), std::env::var("PATH").unwrap());
    let o = std::process::Command::new("bash").arg(dir.join("submit.sh")).env("PATH", path).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let calls: Vec<String> = std::fs::read_to_string(&log).unwrap().lines().map(String::from).collect();
    // Group a: 10 tasks -> 4 + 4 + 2; group b: 3 tasks -> 3; then collect.
    assert_eq!(calls.len(), 5, "{calls:?}");
    let mut covered = Vec::new();
    let expect = [(0, 4, 1), (4, 4, 1), (8, 2, 1), (10, 3, 2)];
    for (call, (offset, count, cpus)) in calls.iter().zip(expect) {
        assert!(call.contains(&format!("--array=0-{} ", count - 1)), "{call}");
        assert!(call.contains(&format!("OFFSET={offset} ")), "{call}");
        assert!(call.contains(&format!("--cpus-per-task={cpus} ")), "{call}");
        // Every array index stays below MaxArraySize = 4.
        for id in 0..count {
            assert!(id < 4);
            covered.push(offset + id);
        }
    }
    assert_eq!(covered, (0..13).collect::<Vec<_>>(), "each sweep index exactly once");
    assert!(calls[4].starts_with("--parsable --dependency=afterany:101:102:103:104 "), "{}", calls[4]);
    assert!(calls[4].ends_with("collect.sbatch"));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("collect 105"), "{stdout}");
    // plan printed the same commands it wrote.
    assert_eq!(printed.matches("sbatch --parsable --array=").count(), 4);
    assert!(printed.contains("--dependency=afterany:$j0:$j1:$j2:$j3"));
}

#[test]
fn replanning_is_idempotent_and_refuses_a_different_plan() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tiny_spec(tmp.path(), "re", "volume_fraction = [0.01, 0.02]");
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &[]);
    let before = std::fs::read_to_string(dir.join("manifest.json")).unwrap();
    plan(&spec, &dir, &[]);
    assert_eq!(before, std::fs::read_to_string(dir.join("manifest.json")).unwrap());
    let spec2 = tiny_spec(tmp.path(), "re", "volume_fraction = [0.01, 0.03]");
    let o = granlog(&["sweep", "plan", spec2.to_str().unwrap(), "--dir", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).1.contains("--force"));
    assert_eq!(before, std::fs::read_to_string(dir.join("manifest.json")).unwrap(), "a refused plan writes nothing");
    plan(&spec2, &dir, &["--force"]);
    assert_eq!(manifest(&dir)["tasks"][1]["parameters"]["particles.volume_fraction"], 0.03);
}

#[test]
fn example_spec_plans() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/small-cell-sweep.toml");
    let out = plan(&spec, tmp.path(), &["--json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["tasks"], 36);
    let m = manifest(tmp.path());
    assert_eq!(m["groups"][0]["role"], "eos");
    assert_eq!(m["tasks"][35]["seed"], 3);
}

#[test]
fn cell_axes_keep_the_other_dimensions() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tiny_spec(tmp.path(), "cells", "cell_side = [20, 30]\nvolume_fraction = [0.01]");
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &[]);
    let sw = Sweep::open(&dir).unwrap();
    let sizes: Vec<[f64; 3]> = sw.manifest.tasks.iter().map(|t| sw.task_config(t).unwrap().cell.size_d).collect();
    assert_eq!(sizes, vec![[20.0, 20.0, 16.4], [30.0, 30.0, 16.4]]);
    let spec = tiny_spec(tmp.path(), "len", "cell_length = [40]");
    let dir = tmp.path().join("t");
    plan(&spec, &dir, &[]);
    let sw = Sweep::open(&dir).unwrap();
    assert_eq!(sw.task_config(&sw.manifest.tasks[0]).unwrap().cell.size_d, [40.0, 20.0, 16.4]);
}

fn sw_config(planned: &sweep::spec::Planned, t: &granlog::sweep::Task) -> granlog::config::RawConfig {
    let g = planned.manifest.group(&t.group).unwrap();
    let base = &planned.base_configs.iter().find(|b| b.0 == g.base_config).unwrap().1;
    sweep::spec::apply_overrides(toml::from_str(base).unwrap(), &t.set).unwrap()
}

#[test]
fn reproduce_protocols_plan_and_quick_fits_its_budget() {
    use granlog::sweep::reproduce::{protocol, spec_text};
    for name in ["quick", "standard", "paper"] {
        let p = protocol(name, &sweep::SimConfig).unwrap();
        let text = spec_text(&p, "granlog reproduce", None, &[]);
        let planned = sweep::spec::plan_text(Path::new("sweep.toml"), &text, 1000).unwrap();
        let m = &planned.manifest;
        let cost: f64 = m.tasks.iter().map(|t| t.cost()).sum();
        let expected: usize = p
            .stages
            .iter()
            .map(|s| {
                s.amplitudes_d.len()
                    * s.volume_fractions.len()
                    * s.cell_sides_d.len().max(1)
                    * s.cell_lengths_d.len().max(1)
                    * s.restitutions.len().max(1)
                    * s.contact_times_s.len().max(1)
                    * s.seeds as usize
            })
            .sum();
        assert_eq!(m.tasks.len(), expected);
        assert!(m.report.is_some());
        // Every long-cell run starts from a slab; every EOS run is homogeneous.
        for t in &m.tasks {
            let g = m.group(&t.group).unwrap();
            let base = &planned.base_configs.iter().find(|b| b.0 == g.base_config).unwrap().1;
            let raw = sweep::spec::apply_overrides(toml::from_str(base).unwrap(), &t.set).unwrap();
            let want = if t.group.starts_with("long") { granlog::config::Placement::Slab } else { granlog::config::Placement::Random };
            assert_eq!(raw.init.placement, want, "task {}", t.index);
            // Only the stages with their own contact-time axis leave the protocol's.
            if p.stages.iter().find(|s| s.group == t.group).is_some_and(|s| s.contact_times_s.is_empty()) {
                assert_eq!(raw.contact.contact_time_s, Some(p.contact_time_s), "task {}", t.index);
            }
        }
        match name {
            "quick" => {
                // <= 60 min on 2 cores at the reference rate (itself a conservative,
                // loaded-machine rate; measured per-task rates are 1.2-1.6e7).
                let wall_s = cost / (2.0 * sweep::REFERENCE_RATE);
                assert!(wall_s < 3600.0, "quick protocol needs {wall_s:.0} s on 2 cores");
                // The longest single task must not dominate the 2-core makespan.
                let longest = m.tasks.iter().map(|t| t.cost()).fold(0.0, f64::max) / sweep::REFERENCE_RATE;
                assert!(longest < 0.5 * wall_s, "longest task {longest:.0} s");
                assert!(m.tasks.iter().all(|t| t.steps > 0));
            }
            "standard" => {
                // The issue's budget, and the stages' own cost estimate agrees with the plan's.
                assert!(cost <= 3e12, "standard protocol costs {cost:.3e} particle-steps");
                let stated: f64 = p.stages.iter().map(|s| s.particle_steps(&sweep::SimConfig, p.contact_time_s, 50.0)).sum();
                assert!((stated / cost - 1.0).abs() < 0.02, "stated {stated:.3e} vs planned {cost:.3e}");
                for t in m.tasks.iter().filter(|t| t.group == "long") {
                    let c = sw_config(&planned, t);
                    assert_eq!(c.cell.size_d, [460.0, 20.0, 16.4]);
                    assert!(c.run.duration_s - m.group("long").unwrap().skip_s.unwrap() >= 10.0, "≥ 10 s averaged");
                    assert!(c.init.slab_velocity_std_liquid_m_per_s.unwrap() < c.init.slab_velocity_std_gas_m_per_s.unwrap());
                }
                let lengths: BTreeSet<String> =
                    m.tasks.iter().filter(|t| t.group == "sizes").map(|t| format!("{:?}", sw_config(&planned, t).cell.size_d)).collect();
                assert_eq!(lengths.len(), 3, "{lengths:?}");
                let tcs: BTreeSet<String> = m.tasks.iter().filter(|t| t.group == "stiff").map(|t| format!("{:?}", sw_config(&planned, t).contact.contact_time_s)).collect();
                assert_eq!(tcs.len(), 2, "{tcs:?}");
            }
            "paper" => {
                assert_eq!(m.groups.len(), 3);
                let amps: BTreeSet<String> = m.tasks.iter().map(|t| t.parameters["drive.amplitude_d"].to_string()).collect();
                assert_eq!(amps.len(), 8, "{amps:?}");
            }
            _ => unreachable!(),
        }
    }
}

#[test]
fn reproduce_plan_only_then_report_only() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("rq");
    let d = dir.to_str().unwrap();
    let out = ok(granlog(&["reproduce", "--protocol", "quick", "--dir", d, "--plan-only"]));
    assert!(out.contains("--dependency=afterany:$j0:$j1"), "{out}");
    assert!(dir.join("sweep.toml").is_file() && dir.join("array.sbatch").is_file());
    assert!(std::fs::read_dir(dir.join("runs")).unwrap().next().is_none(), "plan-only runs nothing");
    // Again with other local options: the same plan, resumed rather than refused.
    let o = granlog(&["reproduce", "--protocol", "quick", "--dir", d, "--plan-only", "--jobs", "1"]);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    ok(o);
    // No EOS run has ended, so the refinement waits, and says so.
    assert!(err.contains("refined once its runs have finished") && !dir.join("refine.json").exists(), "{err}");
    // The other protocol into the same DIR is a different plan: refused.
    let o = granlog(&["reproduce", "--protocol", "paper", "--dir", d, "--plan-only"]);
    assert_eq!(o.status.code(), Some(2));
    // Nothing ran: the report says so, lists the planned analyzer commands, exits 1.
    let o = granlog_env(&["reproduce", "--protocol", "quick", "--dir", d, "--report-only", "--quiet"], &[("GRANLOG_ANALYZE_BIN", "/bin/false")]);
    assert_eq!(o.status.code(), Some(1));
    let report = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    assert!(report.contains("0 of 46 tasks complete"), "{report}");
    assert!(report.contains("--array=0-45"));
    assert!(report.contains("granlog reproduce --protocol quick --dir"));
    assert!(report.contains("granlog analyze compare collect/eos-eos.csv --json"), "compare is planned against the matching EOS");
    assert!(report.contains("| contact duration t_c |"));
}

/// The committed reproductions' sweep.toml is what `reproduce` writes for
/// them: their protocol file (reproduction/protocols/), refinement
/// (refine.json) and plan order (manifest.json). The second line, a comment
/// naming the `sweep plan` command, changed after they were written and is
/// not compared.
#[test]
fn reproduce_writes_the_committed_reproductions_sweep_toml() {
    use granlog::sweep::reproduce::{protocol, spec_text};
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("reproduction");
    for name in ["quick", "standard"] {
        let dir = root.join(name);
        let committed = std::fs::read_to_string(dir.join("sweep.toml")).unwrap();
        let refine = sweep::refine::RefinePlan::read(&dir).unwrap();
        let planned: Vec<String> = sweep::Manifest::read(&dir).unwrap().groups.iter().map(|g| g.name.clone()).collect();
        let cmd = format!("granlog reproduce --protocol {name} --dir DIR");
        // By name (built in) and by path (the file in the repository): the same spec.
        let path = root.join("protocols").join(format!("{name}.toml"));
        for p in [protocol(name, &sweep::SimConfig).unwrap(), protocol(path.to_str().unwrap(), &sweep::SimConfig).unwrap()] {
            let text = spec_text(&p, &cmd, refine.as_ref(), &planned);
            let drop_line_2 = |s: &str| s.lines().enumerate().filter(|(i, _)| *i != 1).map(|(_, l)| l.to_string()).collect::<Vec<_>>();
            assert_eq!(drop_line_2(&text), drop_line_2(&committed), "{name}");
        }
    }
}

/// A user's own protocol: a copy of quick.toml with another name, one seed
/// and a choice of its own. The plan follows the file; the report, written
/// later with `--report-only`, reads the copy kept in DIR.
#[test]
fn reproduce_runs_a_protocol_file() {
    let tmp = tempfile::tempdir().unwrap();
    let quick = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("reproduction/protocols/quick.toml")).unwrap();
    let mine = quick.replacen("name = \"quick\"", "name = \"mine\"", 1).replace("seeds = 3\n", "seeds = 1\n")
        + "\n[[choice]]\nwhat = \"seeds\"\npaper = \"10\"\nhere = \"1\"\neffect = \"a look, not a result\"\n";
    let file = tmp.path().join("mine.toml");
    std::fs::write(&file, &mine).unwrap();
    let dir = tmp.path().join("r");
    let d = dir.to_str().unwrap();
    ok(granlog(&["reproduce", "--protocol", file.to_str().unwrap(), "--dir", d, "--plan-only", "--refine", "0"]));
    assert_eq!(std::fs::read_to_string(dir.join("protocol.toml")).unwrap(), mine);
    let spec = std::fs::read_to_string(dir.join("sweep.toml")).unwrap();
    assert!(spec.contains("name = \"reproduce-mine\"") && !spec.contains("seeds = 3"), "{spec}");
    assert!(spec.contains(&format!("command = \"granlog reproduce --protocol {} --dir", file.display())), "{spec}");
    // 14 small-cell densities x 1 seed + 4 long cells.
    assert_eq!(sweep::Manifest::read(&dir).unwrap().tasks.len(), 18);
    // The source file may change or go: the report reads DIR's copy.
    std::fs::remove_file(&file).unwrap();
    let o = granlog_env(&["reproduce", "--protocol", "mine", "--dir", d, "--report-only", "--quiet"], &[("GRANLOG_ANALYZE_BIN", "/bin/false")]);
    assert_eq!(o.status.code(), Some(1));
    let report = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    assert!(report.contains("protocol `mine`") && report.contains("| seeds | 10 | 1 | a look, not a result |"), "{report}");
}
