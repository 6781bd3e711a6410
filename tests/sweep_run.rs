//! A tiny sweep end to end on the local pool: plan, run with 2 jobs, rerun
//! (nothing to do), status, collect; collect's table and pooled points are
//! checked against pressures decoded here from the logs.

mod common;
use common::sweeps::*;

#[test]
fn local_sweep_end_to_end() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tiny_spec(tmp.path(), "e2e", "volume_fraction = [0.01, 0.02]\nseeds = 2");
    let dir = tmp.path().join("s");
    plan(&spec, &dir, &[]);
    let d = dir.to_str().unwrap();
    let o = granlog(&["sweep", "run", d, "--jobs", "2"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{out}\n{err}");
    assert!(out.contains("ran 4, already complete 0, failed 0"), "{out}");
    // Not a terminal here: one line per finished task instead of a bar.
    assert_eq!(err.matches(" done in ").count(), 4, "{err}");
    let o = ok(granlog(&["sweep", "run", d, "--jobs", "2"]));
    assert!(o.contains("ran 0, already complete 4"), "{o}");
    ok(granlog(&["sweep", "status", d]));

    // Two densities are too few for the equal-areas fit: collect runs eos,
    // reports maxwell's refusal in its JSON and exits 1, tables written.
    let o = granlog(&["sweep", "collect", d, "--json", "--quiet"]);
    let (out, err) = text(&o);
    let c: serde_json::Value = serde_json::from_str(&out).unwrap();
    for step in c["steps"].as_array().unwrap() {
        match step["subcommand"].as_str().unwrap() {
            "eos" => assert_eq!(step["state"], "ok", "{step}"),
            "maxwell" => {
                assert_eq!(step["state"], "failed", "{step}");
                assert!(step["message"].as_str().unwrap().contains("need at least 6 EOS points"), "{step}");
            }
            other => panic!("unexpected analyzer step {other}"),
        }
    }
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(c["status"]["complete"], 4);
    let m = manifest(&dir);
    let p: Vec<f64> = (0..4).map(|i| mean_pressure(&dir.join(m["tasks"][i]["output"].as_str().unwrap()))).collect();
    // Points pool seeds: tasks 0 and 2 are phi = 0.01, tasks 1 and 3 phi = 0.02.
    let points = c["points"].as_array().unwrap();
    assert_eq!(points.len(), 2);
    for (k, (a, b)) in [(0, 2), (1, 3)].into_iter().enumerate() {
        let want = 0.5 * (p[a] + p[b]);
        let got = points[k]["p_pa"].as_f64().unwrap();
        assert!((got - want).abs() <= 1e-12 * want.abs(), "point {k}: {got} vs {want}");
        // Standard error of two values: |a - b| / 2.
        let err = points[k]["p_err_pa"].as_f64().unwrap();
        assert!((err - 0.5 * (p[a] - p[b]).abs()).abs() <= 1e-9 * want.abs(), "point {k} err {err}");
        assert_eq!(points[k]["n_runs"], 2);
    }
    assert!(points[0]["volume_fraction"].as_f64().unwrap() < points[1]["volume_fraction"].as_f64().unwrap());
    let csv = std::fs::read_to_string(dir.join("collect/runs.csv")).unwrap();
    assert_eq!(csv.lines().count(), 5);
    assert!(csv.lines().next().unwrap().contains("p_pa"));
    // The pipeline's analyzer steps are planned with their exact commands.
    let steps = c["steps"].as_array().unwrap();
    let ids: Vec<&str> = steps.iter().map(|s| s["id"].as_str().unwrap()).collect();
    assert_eq!(ids, ["eos:main", "maxwell:main"]);
    assert!(steps[0]["command"].as_str().unwrap().starts_with("granlog analyze eos "));
    assert!(steps[0]["args"].as_array().unwrap().iter().filter(|a| a.as_str().unwrap().ends_with(".mcap")).count() == 4);
    assert!(dir.join("collect/analysis.json").is_file());
}

/// Two runs long enough to be caught mid-run (125 and 251 particles).
fn slow_sweep(root: &std::path::Path) -> std::path::PathBuf {
    let spec = slow_spec(root, "k", "volume_fraction = [0.01, 0.02]");
    let dir = root.join("s");
    plan(&spec, &dir, &[]);
    dir
}

/// The pids of the task processes writing into DIR/runs, from their
/// temporary files' names (`.NAME.HOST-PID.tmp`), once `count` exist.
fn task_pids(dir: &std::path::Path, count: usize) -> Vec<u32> {
    let t0 = std::time::Instant::now();
    loop {
        let pids: Vec<u32> = tmp_files(dir).iter().filter_map(|name| name.strip_suffix(".tmp")?.rsplit('-').next()?.parse().ok()).collect();
        if pids.len() >= count {
            return pids;
        }
        assert!(t0.elapsed() < std::time::Duration::from_secs(20), "the task processes did not start: {pids:?}");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

fn alive(pid: u32) -> bool {
    // A zombie has no cmdline left to read; a live process does.
    std::fs::read(format!("/proc/{pid}/cmdline")).is_ok_and(|c| !c.is_empty())
}

/// `granlog sweep run DIR ...` with stdout and stderr captured, and without
/// a Slurm job id from the environment (it would tag the temporary files as
/// a Slurm job's, which the rerun then takes for live).
fn pool_command(args: &[&str]) -> std::process::Command {
    let mut c = std::process::Command::new(bin());
    c.args(["sweep", "run"]).args(args).env_remove("SLURM_JOB_ID");
    c.stdout(std::process::Stdio::piped()).stderr(std::process::Stdio::piped());
    c
}

/// Waits for `child` at most `secs` seconds (then kills it and fails).
fn finish_within(mut child: std::process::Child, secs: u64) -> std::process::Output {
    let t0 = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > std::time::Duration::from_secs(secs) {
            child.kill().ok();
            panic!("granlog sweep run did not finish within {secs} s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[cfg(target_os = "linux")]
fn signal(pid: u32, sig: libc::c_int) {
    // SAFETY: kill(2) on a pid this test started; no memory is involved.
    let r = unsafe { libc::kill(pid as libc::pid_t, sig) };
    assert_eq!(r, 0, "kill({pid}, {sig}): {}", std::io::Error::last_os_error());
}

/// The signals pending for process `pid` (its own and its thread group's).
fn pending_signals(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status
        .lines()
        .filter(|l| l.starts_with("SigPnd:") || l.starts_with("ShdPnd:"))
        .filter_map(|l| u64::from_str_radix(l.split_whitespace().nth(1)?, 16).ok())
        .fold(0, |a, b| a | b)
}

#[test]
#[cfg(target_os = "linux")]
fn a_task_process_killed_fails_alone_and_reruns() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = slow_sweep(tmp.path());
    let d = dir.to_str().unwrap();
    let pool = pool_command(&[d, "--jobs", "2"]).spawn().unwrap();
    let pids = task_pids(&dir, 2);
    assert!(!pids.contains(&pool.id()), "each task runs in a process of its own");
    signal(pids[0], libc::SIGKILL);
    let o = finish_within(pool, 120);
    let (out, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{out}\n{err}");
    assert!(out.contains("ran 1, already complete 0, failed 1"), "the other task goes on: {out}");
    assert!(out.contains("killed by signal 9"), "{out}");
    // Its writer is dead, so the rerun takes the task up again.
    let o = finish_within(pool_command(&[d, "--jobs", "2"]).spawn().unwrap(), 120);
    let (out, err) = text(&o);
    assert!(o.status.success() && out.contains("ran 1, already complete 1, failed 0"), "{out}\n{err}");
    ok(granlog(&["sweep", "status", d]));
}

#[test]
#[cfg(target_os = "linux")]
fn killing_the_pool_signals_its_task_processes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = slow_sweep(tmp.path());
    let pool = pool_command(&[dir.to_str().unwrap(), "--jobs", "2", "--quiet"]).spawn().unwrap();
    // Whatever fails below, nothing is left running or stopped.
    struct Cleanup(std::process::Child, Vec<u32>);
    impl Drop for Cleanup {
        fn drop(&mut self) {
            let _ = self.0.kill();
            let _ = self.0.wait();
            for &p in &self.1 {
                // SAFETY: as in `signal`; a pid already gone just fails.
                unsafe { libc::kill(p as libc::pid_t, libc::SIGKILL) };
            }
        }
    }
    let mut guard = Cleanup(pool, Vec::new());
    let pids = task_pids(&dir, 2);
    guard.1 = pids.clone();
    // Stopped, the tasks cannot die from writing into a closed pipe: only
    // the parent-death signal (SIGTERM, bit 14) reaches them, and stays
    // pending where it can be seen.
    for &p in &pids {
        signal(p, libc::SIGSTOP);
    }
    guard.0.kill().unwrap();
    guard.0.wait().unwrap();
    let sigterm = 1u64 << (libc::SIGTERM - 1);
    let t0 = std::time::Instant::now();
    let mut waiting: Vec<u32> = pids.clone();
    while !waiting.is_empty() && t0.elapsed() < std::time::Duration::from_secs(10) {
        waiting.retain(|&p| alive(p) && pending_signals(p) & sigterm == 0);
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    drop(guard);
    assert!(waiting.is_empty(), "task processes {waiting:?} got no SIGTERM when their pool died");
}
