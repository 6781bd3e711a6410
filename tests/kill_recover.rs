//! Kill -9 at random moments of a real `granlog run`; every killed log is
//! read as unfinished by `info` and the reader, and `granlog recover` turns
//! it into a finished log whose messages are a prefix of the uninterrupted
//! run's. The wall time lost is bounded by the flush interval.
//!
//! Lost wall time is bounded from above from the log itself: each /stats
//! window carries steps_per_wall_s, so the wall time the run needed to reach
//! its last recovered window is Σ steps_per_window / steps_per_wall_s. The
//! kill came (t_kill − t_banner) after the run's banner line; the difference
//! over-estimates the loss (it also counts recording and the partly done
//! window) and must stay below flush interval + the longest window + 0.25 s
//! (scheduling slack on a loaded machine).

mod common;
use common::reliability::*;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const FLUSH_S: f64 = 0.15;
const KILLS: usize = 20;

fn run_args(out: &str) -> Vec<String> {
    let mut v: Vec<String> = ["run"].iter().chain(SMALL).map(|s| s.to_string()).collect();
    for s in [
        "--set",
        "sampling.window_s=0.002",
        "--set",
        &format!("sampling.flush_interval_s={FLUSH_S}"),
        "--duration",
        "0.15",
        "--output",
        out,
    ] {
        v.push(s.to_string());
    }
    v
}

/// Starts a run and returns it once its banner is on stderr.
fn spawn(out: &str) -> (std::process::Child, Instant) {
    let mut child = Command::new(bin())
        .args(run_args(out))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn granlog");
    let err = child.stderr.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            if line.contains("writing") {
                let _ = tx.send(Instant::now());
            }
        }
    });
    let t0 = rx.recv_timeout(Duration::from_secs(60)).expect("banner of granlog run");
    (child, t0)
}

struct XorShift(u64);
impl XorShift {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `recover` of the killed log `out` into `rec`: a finished log, everything
/// intact (run metadata, config attachment, the `n` readable messages), a
/// prefix of the full run. The number of messages recovered.
///
/// A kill can land after the run wrote its `run_end` record (status
/// complete) but before the MCAP footer: the log is unfinished, yet the run
/// had completed, so recovery keeps that status and every message.
fn recover_and_check(out: &str, rec: &str, n: u64, full: &[Msg]) -> usize {
    let o = granlog(&["recover", "--json", out, rec]);
    assert!(o.status.success(), "recover {out}: {}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let ended = report["had_run_end"] == true;
    let o = granlog(&["info", "--json", rec]);
    assert!(o.status.success(), "{}", stderr(&o));
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(info["finished"], true);
    if ended {
        assert_eq!(info["status"], "complete", "{info}");
        assert_eq!(n as usize, full.len(), "a run that wrote run_end lost messages");
    } else {
        assert_eq!(info["status"], "recovered", "{info}");
    }
    let log = read_log(rec.as_ref());
    assert!(log.outcome.finished);
    assert!(log.metadata.contains_key("run"), "run metadata lost");
    assert_eq!(log.attachments.len(), 1, "config.toml attachment lost");
    assert_eq!(log.metadata["recovery"]["messages"], n.to_string());
    let got: Vec<Msg> = log.messages.iter().map(canonical).collect();
    assert_eq!(got.len() as u64, n);
    assert_eq!(&full[..got.len()], &got[..], "recovered messages are not a prefix of the full run");
    got.len()
}

/// Wall time lost by a kill at `t_kill` s (an upper bound, see the module
/// docs), and the longest wall time of one window of the recovered `log`.
fn lost_wall_s(log: &Log, t_kill: f64) -> (f64, f64) {
    let st = stats(log);
    let run = &log.metadata["run"];
    let spw = (run["window_s"].parse::<f64>().unwrap() / run["dt_s"].parse::<f64>().unwrap()).round();
    let walls: Vec<f64> = st.iter().filter(|s| s.steps_per_wall_s > 0.0).map(|s| spw / s.steps_per_wall_s).collect();
    let reached = walls.iter().sum::<f64>();
    let longest = walls.iter().cloned().fold(0.0, f64::max);
    (t_kill - reached, longest)
}

#[test]
fn twenty_kills_are_all_recovered() {
    let dir = tempfile::tempdir().unwrap();
    let full_path = dir.path().join("full.mcap").display().to_string();
    let t = Instant::now();
    let o = Command::new(bin()).args(run_args(&full_path)).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let wall_full = t.elapsed().as_secs_f64();
    let full: Vec<Msg> = read_log(full_path.as_ref()).messages.iter().map(canonical).collect();

    let seed = std::env::var("GRANLOG_KILL_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(0x9e3779b97f4a7c15u64);
    let mut rng = XorShift(seed);
    let (mut kills, mut attempts) = (0, 0);
    let mut report = Vec::new();
    while kills < KILLS {
        attempts += 1;
        assert!(attempts <= 3 * KILLS, "runs kept finishing before their kill");
        let path = dir.path().join(format!("k{attempts}.mcap"));
        let out = path.display().to_string();
        let (mut child, t0) = spawn(&out);
        // 20 ms after the banner up to 90% of an uninterrupted run's wall time.
        let delay = 0.02 + rng.unit() * (0.9 * wall_full - 0.02).max(0.05);
        std::thread::sleep(Duration::from_secs_f64(delay));
        if child.try_wait().unwrap().is_some() {
            std::fs::remove_file(&path).ok();
            continue;
        }
        child.kill().expect("SIGKILL");
        let t_kill = t0.elapsed().as_secs_f64();
        let status = child.wait().unwrap();
        // The run may have finished between try_wait and the kill.
        use std::os::unix::process::ExitStatusExt;
        if status.signal() != Some(9) {
            std::fs::remove_file(&path).ok();
            continue;
        }
        let size = std::fs::metadata(&path).unwrap().len();

        // info: unfinished, exit 0.
        let o = granlog(&["info", "--json", &out]);
        assert!(o.status.success(), "info on killed log {out}: {}", stderr(&o));
        let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        if info["finished"] == true && info["status"] == "complete" {
            // Killed after its footer was written: the run had completed.
            continue;
        }
        kills += 1;
        assert_eq!(info["status"], "unfinished", "{info}");
        assert_eq!(info["finished"], false);
        // The reader (what analyzers use) reads it as a truncated granlog log.
        let mut r = granlog::replay::LogReader::open(&path).unwrap();
        let mut n = 0u64;
        let outcome = r.read_granlog(|_| { n += 1; Ok(()) }).expect("read_granlog on killed log");
        assert!(!outcome.finished);
        assert_eq!(outcome.damage, granlog::replay::Damage::Truncated);

        let rec = dir.path().join(format!("k{attempts}.recovered.mcap")).display().to_string();
        let got = recover_and_check(&out, &rec, n, &full);
        let (lost, longest) = lost_wall_s(&read_log(rec.as_ref()), t_kill);
        report.push((t_kill, size, got, full.len(), lost));
        assert!(
            lost <= FLUSH_S + longest + 0.25,
            "kill at {t_kill:.3} s lost up to {lost:.3} s of wall time (flush interval {FLUSH_S} s, window {longest:.3} s)"
        );
    }
    let max_lost = report.iter().map(|r| r.4).fold(f64::MIN, f64::max);
    let mean_lost = report.iter().map(|r| r.4.max(0.0)).sum::<f64>() / report.len() as f64;
    eprintln!("kill test: {kills} kills in {attempts} runs, all recovered; uninterrupted run {wall_full:.2} s wall");
    eprintln!("kill test: wall time lost (upper bound) max {max_lost:.3} s, mean {mean_lost:.3} s; flush interval {FLUSH_S} s");
    for (t, size, got, total, lost) in &report {
        eprintln!("  kill at {t:.3} s: {size} bytes on disk, {got}/{total} messages recovered, lost <= {lost:.3} s");
    }
}

/// The case the random kills hit only now and then, made certain: a log cut
/// after its last data record (the `run_end` is written) but before the
/// MCAP DataEnd, summary and footer. `info` calls it unfinished; `recover`
/// keeps every message and the run's own `complete` status.
#[test]
fn a_kill_after_run_end_keeps_the_complete_status() {
    let dir = tempfile::tempdir().unwrap();
    let full_path = dir.path().join("full.mcap");
    let o = Command::new(bin()).args(run_args(&full_path.display().to_string())).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&full_path).unwrap();
    // Footer record: opcode 0x02, u64 length 20, u64 summary_start, u64
    // summary_offset_start, u32 crc; then the 8-byte magic.
    let footer = bytes.len() - 8 - 29;
    assert_eq!(bytes[footer], 0x02, "not an MCAP footer");
    let summary_start = u64::from_le_bytes(bytes[footer + 9..footer + 17].try_into().unwrap()) as usize;
    // DataEnd (opcode 0x0F, u64 length 4, u32 crc) sits just before the summary.
    let data_end = summary_start - 13;
    assert_eq!(bytes[data_end], 0x0f, "no DataEnd before the summary");
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..data_end]).unwrap();
    let cut = cut.display().to_string();

    let o = granlog(&["info", "--json", &cut]);
    assert!(o.status.success(), "{}", stderr(&o));
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(info["status"], "unfinished", "{info}");
    let full: Vec<Msg> = read_log(&full_path).messages.iter().map(canonical).collect();
    let rec = dir.path().join("rec.mcap").display().to_string();
    let o = granlog(&["recover", "--json", &cut, &rec]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(report["had_run_end"], true, "{report}");
    assert_eq!(recover_and_check(&cut, &format!("{rec}.2"), full.len() as u64, &full), full.len());
}
