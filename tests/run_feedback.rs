//! What `granlog run` tells its user while and after it runs: thermo lines,
//! progress with elapsed time and ETA when stderr is not a terminal, the
//! `--json` summary's `status` and `dt_s`, and the provenance in the log's
//! `run` metadata; and `analyze eos --json`, whose points are the CSV's.

mod common;
use common::granlog;
use common::reliability::SMALL;

fn run(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["run"];
    args.extend_from_slice(SMALL);
    args.extend_from_slice(&["--output", out.to_str().unwrap()]);
    args.extend_from_slice(extra);
    granlog(&args)
}

#[test]
fn thermo_progress_json_and_provenance() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("run.mcap");
    // SMALL is --quiet: thermo lines are printed all the same.
    let o = run(&log, &["--duration", "0.1", "--thermo", "0.03", "--json"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.starts_with("granlog:")).collect();
    let header: Vec<&str> = lines[0].split_whitespace().collect();
    assert_eq!(header, ["step", "time_s", "temperature_j", "p_pa", "kinetic_energy_j", "max_overlap_d"], "{err}");
    // Every line has its columns at the header's right edges (LAMMPS-style alignment).
    let edges = |l: &str| l.char_indices().filter(|&(i, c)| c != ' ' && l[i + 1..].starts_with(' ') || i + 1 == l.len()).count();
    let times: Vec<f64> = lines[1..].iter().map(|l| l.split_whitespace().nth(1).unwrap().parse().unwrap()).collect();
    for l in &lines[1..] {
        assert_eq!(l.len(), lines[0].len(), "{l:?} not aligned with {:?}", lines[0]);
        assert_eq!(edges(l), 6, "{l:?}");
    }
    // t = 0, then the first window end at or after each multiple of 0.03 s (window 1/60 s).
    let window = 1.0 / 60.0;
    assert_eq!(times[0], 0.0, "{err}");
    for (k, t) in times[1..].iter().enumerate() {
        let due = 0.03 * (k + 1) as f64;
        assert!(*t >= due - 1e-9 && *t < due + window + 1e-6, "line {k}: t = {t}, due {due}: {err}");
    }
    assert!(times.len() >= 4, "{err}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["status"], "complete");
    assert!(v["dt_s"].as_f64().unwrap() > 0.0);
    let info = granlog(&["info", "--json", log.to_str().unwrap()]);
    let info: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    let meta = &info["metadata"]["run"];
    for k in ["git_commit", "host_cpu", "host_l2"] {
        assert!(meta[k].as_str().is_some_and(|s| !s.is_empty()), "{k}: {meta}");
    }
    assert_eq!(meta["dt_s"].as_str().unwrap().parse::<f64>().unwrap(), v["dt_s"].as_f64().unwrap());

    // Without --quiet and with stderr a pipe: a plain progress line per 10% with
    // elapsed time and ETA (the last 10% may end between two progress calls).
    let args: Vec<&str> = SMALL.iter().copied().filter(|a| *a != "--quiet").collect();
    let log2 = dir.path().join("run2.mcap");
    let mut full = vec!["run"];
    full.extend(args);
    full.extend(["--output", log2.to_str().unwrap(), "--duration", "0.02"]);
    let o = granlog(&full);
    let err = String::from_utf8_lossy(&o.stderr);
    let progress: Vec<&str> = err.lines().filter(|l| l.contains("% ") && l.contains("ETA")).collect();
    assert!(progress.len() >= 9, "{err}");
    assert!(progress.iter().all(|l| l.contains("elapsed 0:00:")), "{err}");
    assert!(progress[0].contains(" 10%  t = "), "{err}");

    // analyze eos --json: the CSV's points, keys as its columns, empty fields as null.
    let csv = dir.path().join("eos.csv");
    let o = granlog(&["analyze", "eos", log.to_str().unwrap(), "--skip", "0.05", "--output", csv.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut rows = text.lines();
    let head: Vec<&str> = rows.next().unwrap().split(',').collect();
    let row: Vec<&str> = rows.next().unwrap().split(',').collect();
    let point = &j["points"][0];
    for (k, x) in head.iter().zip(&row) {
        if x.is_empty() {
            assert!(point[*k].is_null(), "{k}: {point}");
        } else {
            assert_eq!(point[*k].as_f64().unwrap(), x.parse::<f64>().unwrap(), "{k}");
        }
    }
    assert_eq!(head[2..4], ["p_pa", "p_err_pa"]);
    assert_eq!(j["runs"], 1);
    // One run: no seed error, so an empty field and a null.
    assert!(point["p_err_seeds_pa"].is_null());
}

/// `reproduce --json`: stdout is one JSON object (the plan with --plan-only;
/// protocol, dir, report and collect at the end), the plan's lines on stderr.
#[test]
fn reproduce_json_is_one_object_on_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("rq");
    let d = d.to_str().unwrap();
    let o = granlog(&["reproduce", "--protocol", "quick", "--dir", d, "--plan-only", "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let plan: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(plan["array_commands"].as_array().is_some_and(|a| !a.is_empty()), "{plan}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("sbatch"));
    // Nothing has run: collect reports every task missing (exit 1), after its JSON.
    let o = granlog(&["reproduce", "--protocol", "quick", "--dir", d, "--report-only", "--json"]);
    assert_eq!(o.status.code(), Some(1));
    let r: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(r["protocol"], "quick");
    assert!(r["report"].as_str().unwrap().ends_with("REPORT.md"));
    assert_eq!(r["collect"]["status"]["complete"], 0, "{}", r["collect"]["status"]);
}
