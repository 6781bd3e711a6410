//! `sweep collect` through its analyzer seam: a stand-in `granlog analyze`
//! (GRANLOG_ANALYZE_BIN) records every call, so the pipeline's contract with
//! the analyzers (subcommands, flags, inputs, order, dependencies) is tested
//! now; a failing analyzer is reported, and REPORT.md carries the results.

mod common;
use common::sweeps::*;

/// The stand-in analyzers' options and JSON answer.
const OPTIONS: &str = "--skip <S> --json --plot <P> --output <O> --eos <E> --phi-max <F>";
const JSON: &str = r#""{\"analyzer\": \"$sub\", \"p_coex\": 1.25, \"nested\": {\"phi_gas\": 0.016}}""#;

fn spec(dir: &std::path::Path) -> std::path::PathBuf {
    let text = format!(
        "name = \"pipe\"\n\
         [[group]]\nname = \"eos\"\nrole = \"eos\"\npreset = \"small-cell\"\n{TINY_SETS}\nskip_s = 0.0\neos_phi_max = 0.25\n[group.axes]\nvolume_fraction = [0.01, 0.02]\n\
         [[group]]\nname = \"long\"\nrole = \"coexistence\"\npreset = \"long-cell\"\n\
         set = [\"contact.contact_time_s=1e-4\", \"run.duration_s=0.02\", \"cell.size_d=[24, 4, 16.4]\", \"sampling.snapshot_interval_s=0.01\"]\n\
         skip_s = 0.005\n[group.axes]\nvolume_fraction = [0.03, 0.05]\n\
         [[group]]\nname = \"sz\"\nrole = \"sizes\"\npreset = \"small-cell\"\n{TINY_SETS}\n[group.axes]\ncell_side = [6, 8]\n\
         [report]\nprotocol = \"quick\"\ncommand = \"granlog reproduce --protocol quick --dir X\"\n"
    );
    let p = dir.join("pipe.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn collect_drives_the_analyzer_pipeline() {
    let tmp = tempfile::tempdir().unwrap();
    let fake = fake_analyzers(tmp.path(), OPTIONS, JSON);
    let calls = tmp.path().join("calls.log");
    let dir = tmp.path().join("s");
    plan(&spec(tmp.path()), &dir, &[]);
    let d = dir.to_str().unwrap();
    ok(granlog(&["sweep", "run", d, "--jobs", "2", "--quiet"]));
    let env = [("GRANLOG_ANALYZE_BIN", fake.to_str().unwrap()), ("FAKE_LOG", calls.to_str().unwrap()), ("FAKE_MAXWELL_FAILS", "")];
    let out = ok(granlog_env(&["sweep", "collect", d, "--json", "--quiet"], &env));
    let c: serde_json::Value = serde_json::from_str(&out).unwrap();
    let canon = std::fs::canonicalize(&dir).unwrap();
    let runs = |ids: &[usize]| ids.iter().map(|i| format!("{}/runs/{i:05}-", canon.display())).collect::<Vec<_>>();

    let log = std::fs::read_to_string(&calls).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    let subs: Vec<&str> = lines.iter().map(|l| l.split(' ').next().unwrap()).collect();
    // eos before maxwell; long cells: coexistence, lever, compare, then per log phases, correlate, work.
    assert_eq!(subs, ["eos", "maxwell", "coexistence", "lever", "compare", "phases", "correlate", "work", "phases", "correlate", "work"], "{log}");
    let eos_csv = format!("{}/collect/eos-eos.csv", canon.display());
    assert!(lines[0].ends_with(&format!("--output {eos_csv} --plot {}/collect/eos-eos.png --skip 0", canon.display())), "{}", lines[0]);
    for r in runs(&[0, 1]) {
        assert!(lines[0].contains(&r), "eos gets the small-cell logs: {}", lines[0]);
    }
    assert!(!lines[0].contains("-long.mcap"));
    // The group's eos_phi_max bounds the equal areas.
    assert_eq!(lines[1], format!("maxwell {eos_csv} --json --plot {}/collect/maxwell-eos.png --phi-max 0.25", canon.display()));
    assert!(lines[4].starts_with(&format!("compare {eos_csv} ")) && lines[4].contains(" --json"), "{}", lines[4]);
    for r in runs(&[2, 3]) {
        assert!(lines[2].contains(&r) && lines[3].contains(&r) && lines[4].contains(&r));
    }
    assert!(lines[5].contains("--eos ") && lines[5].contains("--output ") && lines[7].contains(&format!("--eos {eos_csv}")), "{log}");
    // Every analyzer that reads the EOS fits it over the equal areas' range.
    for i in [4, 5, 7] {
        assert!(lines[i].contains(" --phi-max 0.25"), "{}", lines[i]);
    }
    assert!(!lines[6].contains("--phi-max"), "{}", lines[6]);
    // phases keeps its JSON (breathing period, P_l - P_g) for the summary.
    assert!(lines[5].contains(" --json") && dir.join("collect/phases-2.json").exists(), "{log}");
    // The long-cell analyzers that take --skip get the group's transient.
    for l in &lines[2..] {
        assert!(l.ends_with("--skip 0.005") || l.contains("--skip 0.005 "), "{l}");
    }

    let states: std::collections::BTreeMap<String, String> =
        c["steps"].as_array().unwrap().iter().map(|s| (s["id"].as_str().unwrap().to_string(), s["state"].as_str().unwrap().to_string())).collect();
    assert_eq!(states["sizes:sz"], "awaiting-analyzer");
    assert_eq!(states["maxwell:eos"], "ok");
    assert_eq!(c["curves"].as_array().unwrap().iter().find(|x| x["id"] == "long").unwrap()["eos_curve"], "eos");
    let mx: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("collect/maxwell-eos.json")).unwrap()).unwrap();
    assert_eq!(mx["p_coex"], 1.25);
    let report = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    // The stand-in's answer is not a maxwell result: REPORT.md says so and
    // shows it as written, rather than a table of its own type's nulls.
    assert!(report.contains("`collect/maxwell-eos.json` does not read as `analyze maxwell` output (none of its keys is one of the result's: analyzer, p_coex, nested)"), "{report}");
    assert!(report.contains(r#""p_coex": 1.25"#), "{report}");
    assert!(report.contains("awaiting the analyzer"), "the sizes step is shown as awaiting");
    assert!(report.contains("granlog reproduce --protocol quick --dir X"));
    assert!(report.contains("## Where this departs from the paper"));

    // A failing analyzer: maxwell exits 1 with its message; collect reports it and exits 1.
    std::fs::remove_file(&calls).unwrap();
    let env = [("GRANLOG_ANALYZE_BIN", fake.to_str().unwrap()), ("FAKE_LOG", calls.to_str().unwrap()), ("FAKE_MAXWELL_FAILS", "1")];
    let o = granlog_env(&["sweep", "collect", d, "--quiet"], &env);
    assert_eq!(o.status.code(), Some(1));
    let (stdout, stderr) = text(&o);
    assert!(stdout.contains("failed maxwell:eos: exit 1: granlog: error: no van der Waals loop"), "{stdout}");
    assert!(stderr.contains("maxwell:eos"), "{stderr}");
}

#[test]
fn without_analyzers_collect_still_tabulates() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    plan(&tiny_spec(tmp.path(), "na", "volume_fraction = [0.01]"), &dir, &[]);
    let d = dir.to_str().unwrap();
    ok(granlog(&["sweep", "run", d, "--quiet"]));
    // No analyzers at all (a program without `analyze`): every step awaits them.
    let out = ok(granlog_env(&["sweep", "collect", d], &[("GRANLOG_ANALYZE_BIN", "/bin/false")]));
    assert!(out.contains("1 of 1 tasks complete"), "{out}");
    assert!(out.contains("0 ok, 0 failed, 2 awaiting `granlog analyze`"), "{out}");
    assert!(std::fs::read_to_string(dir.join("collect/runs.csv")).unwrap().lines().count() == 2);
}

#[test]
fn collect_keeps_the_rows_and_results_of_runs_whose_logs_are_gone() {
    let tmp = tempfile::tempdir().unwrap();
    let fake = fake_analyzers(tmp.path(), OPTIONS, JSON);
    let calls = tmp.path().join("calls.log");
    let dir = tmp.path().join("s");
    plan(&spec(tmp.path()), &dir, &[]);
    let d = dir.to_str().unwrap();
    ok(granlog(&["sweep", "run", d, "--jobs", "2", "--quiet"]));
    let env = [("GRANLOG_ANALYZE_BIN", fake.to_str().unwrap()), ("FAKE_LOG", calls.to_str().unwrap()), ("FAKE_MAXWELL_FAILS", "")];
    ok(granlog_env(&["sweep", "collect", d, "--json", "--quiet"], &env));
    let rows = |dir: &std::path::Path| -> serde_json::Value { serde_json::from_str(&std::fs::read_to_string(dir.join("collect/runs.json")).unwrap()).unwrap() };
    let before = rows(&dir);
    // Task 2 is a long cell: its log feeds coexistence, lever, compare and its own phases, correlate, work.
    let log = dir.join(before[2]["output"].as_str().unwrap());
    std::fs::remove_file(&log).unwrap();
    std::fs::write(&calls, "").unwrap();
    let out = granlog_env(&["sweep", "collect", d, "--json", "--quiet"], &env);
    let (stdout, stderr) = text(&out);
    // The kept row is a result: the collect is complete, and the task is
    // not among those to run again.
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("the logs of 1 complete task(s) are gone (tasks 2)"), "{stderr}");
    let after = rows(&dir);
    assert_eq!(after[2]["state"], "complete");
    assert_eq!(after[2]["measured"], before[2]["measured"], "the run's measured P and T are kept");
    assert_eq!(after[2]["metadata"], before[2]["metadata"]);
    assert!(after[2]["reason"].as_str().unwrap().contains("log gone"));
    let c: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!((c["status"]["complete"].as_u64(), c["status"]["kept"].as_u64(), c["status"]["tasks"].as_u64()), (Some(6), Some(1), Some(6)));
    assert_eq!(c["status"]["array"], "", "{}", c["status"]);
    assert_eq!(c["status"]["counts"]["missing"], 0);
    // `sweep status` reads the logs alone: there the task is missing.
    let st = granlog(&["sweep", "status", d]);
    assert!(!st.status.success() && text(&st).0.contains("--array=2"), "{}", text(&st).0);
    let step = |id: &str| c["steps"].as_array().unwrap().iter().find(|s| s["id"] == id).unwrap().clone();
    for id in ["coexistence:long", "phases:2", "correlate:2", "work:2"] {
        assert_eq!(step(id)["state"], "ok", "{id}: {}", step(id));
        assert!(step(id)["message"].as_str().unwrap().contains("kept from the earlier collect"), "{id}");
    }
    assert!(dir.join("collect/phases-2.json").exists() && dir.join("collect/corr-2.json").exists());
    // Task 3's own steps still run, on its log.
    let name = |p: &str| std::path::Path::new(p).file_name().unwrap().to_string_lossy().into_owned();
    let calls_now = std::fs::read_to_string(&calls).unwrap();
    let third = name(before[3]["output"].as_str().unwrap());
    assert!(calls_now.lines().any(|l| l.starts_with("phases ") && l.contains(&third)), "{calls_now}");
    let gone = name(before[2]["output"].as_str().unwrap());
    assert!(!calls_now.lines().any(|l| l.contains(&gone)), "no analyzer is given the gone log: {calls_now}");
}

/// A reproduction on a machine without its logs (a folder copied with its
/// collect/): `reproduce` runs only the tasks that have no row, keeps the
/// others' rows, and counts them as complete in the summary and the report.
#[test]
fn reproduce_does_not_rerun_tasks_whose_rows_are_kept() {
    let tmp = tempfile::tempdir().unwrap();
    let proto = tmp.path().join("tiny.toml");
    std::fs::write(
        &proto,
        "name = \"tiny\"\nsummary = \"three small cells of a few ms\"\ncontact_time_s = 1e-4\nsnapshot_interval_s = 0.01\n\
         slab_phi_liquid = 0.2\nslab_phi_gas = 0.02\n\
         [[stage]]\ngroup = \"eos\"\nrole = \"eos\"\npreset = \"small-cell\"\namplitudes_d = [2.1]\nvolume_fractions = [0.01, 0.02, 0.03]\n\
         seeds = 1\nrelaxation_s = 0.005\naveraging_s = 0.015\nplacement = \"random\"\nset = [\"cell.size_d=[6, 6, 16.4]\"]\n",
    )
    .unwrap();
    let dir = tmp.path().join("r");
    let (p, d) = (proto.to_str().unwrap(), dir.to_str().unwrap());
    let env = [("GRANLOG_ANALYZE_BIN", "/bin/false")];
    let args = ["reproduce", "--protocol", p, "--dir", d, "--refine", "0"];
    granlog_env(&args, &env);
    let log = |i: usize| dir.join(format!("runs/{i:05}-eos.mcap"));
    assert!((0..3).all(|i| log(i).exists()));
    // Task 0's log is gone, task 2 never ran (its log and row removed).
    std::fs::remove_file(log(0)).unwrap();
    std::fs::remove_file(log(2)).unwrap();
    let runs = dir.join("collect/runs.json");
    let mut rows: Vec<serde_json::Value> = serde_json::from_str(&std::fs::read_to_string(&runs).unwrap()).unwrap();
    rows[2]["state"] = "missing".into();
    std::fs::write(&runs, serde_json::to_string(&rows).unwrap()).unwrap();
    let out = granlog_env(&args, &env);
    let (stdout, stderr) = text(&out);
    assert!(stderr.contains("1 tasks to run") && stderr.contains("1 tasks without a log not run"), "{stderr}");
    assert!(stdout.contains("ran 1, already complete 1, kept from an earlier collect (logs gone, not rerun) 1"), "{stdout}");
    assert!(!log(0).exists() && log(2).exists(), "task 2 ran, task 0 did not");
    assert!(stdout.contains("3 of 3 tasks complete (1 of them kept from the earlier collect, their logs gone)"), "{stdout}");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["tasks_complete"], 3);
    let report = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    assert!(report.contains("3 of 3 tasks complete (1 of them rows kept from an earlier collect, their logs gone)"), "{report}");
    // `sweep run` makes the gone log again.
    ok(granlog(&["sweep", "run", d, "--quiet"]));
    assert!(log(0).exists());
}

