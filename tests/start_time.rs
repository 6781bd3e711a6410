//! `granlog run --start-time`: log times and viewer timestamps count from
//! the given wall-clock time, the `run` metadata says so, and every reader
//! and analyzer of granlog sees the same simulated times as without it.

mod common;
use granlog::schema::foxglove as fg;
use prost::Message;
use std::path::Path;
use std::process::Command;

const START: &str = "2026-12-17T09:30:00Z";
const START_NS: u64 = 1_797_499_800_000_000_000;

fn run(out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(common::bin())
        .args(["run", "--preset", "small-cell", "--duration", "0.1", "--set", "contact.contact_time_s=1e-4", "--quiet", "--output"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// (topic, log time, data) of a message, as stored.
type Stored = (String, u64, Vec<u8>);

/// Every message as stored, and the `run` metadata.
fn raw(path: &Path) -> (Vec<Stored>, std::collections::BTreeMap<String, String>) {
    let bytes = std::fs::read(path).unwrap();
    let mut msgs = Vec::new();
    let mut meta = Default::default();
    for r in mcap::read::LinearReader::new(&bytes).unwrap() {
        match r.unwrap() {
            mcap::records::Record::Metadata(m) if m.name == "run" => meta = m.metadata,
            _ => {}
        }
    }
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        msgs.push((m.channel.topic.clone(), m.log_time, m.data.to_vec()));
    }
    (msgs, meta)
}

#[test]
fn start_time_shifts_log_times_and_stamps_and_readers_undo_it() {
    let dir = tempfile::tempdir().unwrap();
    let (plain, shifted) = (dir.path().join("plain.mcap"), dir.path().join("shifted.mcap"));
    assert!(run(&plain, &[]).status.success());
    let o = run(&shifted, &["--start-time", START]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let (a, meta_a) = raw(&plain);
    let (b, meta_b) = raw(&shifted);
    assert!(!meta_a.contains_key("start_time_ns"), "no origin without --start-time");
    assert_eq!(meta_b["start_time_ns"], START_NS.to_string());
    assert!(meta_b["start_time"].starts_with("2026-12-17T09:30:00"), "{}", meta_b["start_time"]);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.0, y.0);
        assert_eq!(y.1, x.1 + START_NS, "{} log time", x.0);
        // Data messages carry simulated time only: unchanged.
        if ["/particles", "/wall", "/pressure", "/density"].contains(&x.0.as_str()) {
            assert!(x.2 == y.2, "{} data changed", x.0);
        }
    }
    // Viewer header timestamps follow the log time.
    let (_, t, data) = b.iter().rfind(|m| m.0 == "/points").unwrap();
    let stamp = fg::PointCloud::decode(&data[..]).unwrap().timestamp.unwrap();
    assert_eq!(stamp.seconds as u64 * 1_000_000_000 + stamp.nanos as u64, *t);
    assert!(stamp.seconds as u64 >= START_NS / 1_000_000_000);

    // granlog's readers see simulated time: info and the analyzers agree.
    let info = |p: &Path| -> serde_json::Value {
        let o = Command::new(common::bin()).args(["info", "--json"]).arg(p).output().unwrap();
        assert!(o.status.success());
        let mut v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        // Times and counts, not sizes: larger timestamps take more bytes.
        let mut topics = v["topics"].take();
        topics.as_array_mut().unwrap().iter_mut().for_each(|t| t["payload_bytes"] = serde_json::Value::Null);
        topics
    };
    assert_eq!(info(&plain), info(&shifted));
    let eos = |p: &Path, name: &str| -> String {
        let csv = dir.path().join(name);
        let o = Command::new(common::bin()).args(["analyze", "eos", "--skip", "0.03", "--output"]).arg(&csv).arg(p).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(csv).unwrap()
    };
    let table = eos(&plain, "a.csv");
    assert!(table.lines().count() >= 2, "an empty table is no test: {table}");
    assert_eq!(table, eos(&shifted, "b.csv"));
}

#[test]
fn a_bad_start_time_is_refused_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.mcap");
    for bad in ["yesterday", "2026-12-17", "1969-12-31T23:59:59Z"] {
        let o = run(&out, &["--start-time", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", String::from_utf8_lossy(&o.stderr));
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--start-time") && err.contains(bad), "{err}");
        assert!(!out.exists(), "{bad} left a file");
    }
}
