//! Fuzz harnesses, shared by the cargo-fuzz targets in fuzz/ and the
//! bounded mutation test in tests/fuzz_smoke.rs. Each takes arbitrary bytes
//! and must return without panicking; errors are the expected outcome.

use crate::replay::{LogReader, LogRecord};
use crate::schema::{topic, v1};
use prost::Message;
use std::path::Path;

const NAME: &str = "fuzz-input";

/// Any bytes as a log: every record, the messages decoded as an analyzer
/// would, then the granlog checks.
pub fn log_reader(data: &[u8]) {
    let mut r = LogReader::from_bytes(Path::new(NAME), data.to_vec());
    let mut decoded = 0u64;
    let outcome = r.read_records(|rec| -> granlog_schema::Result<()> {
        if let LogRecord::Message { channel, data, .. } = rec {
            let ok = match channel.topic.as_str() {
                topic::PARTICLES => v1::Particles::decode(data).is_ok(),
                topic::WALL => v1::Wall::decode(data).is_ok(),
                topic::PRESSURE => v1::Pressure::decode(data).is_ok(),
                topic::DENSITY => v1::Density::decode(data).is_ok(),
                topic::INTERFACE => v1::Interface::decode(data).is_ok(),
                topic::STATS => v1::Stats::decode(data).is_ok(),
                _ => false,
            };
            decoded += ok as u64;
        }
        Ok(())
    });
    if let Ok(o) = outcome {
        let _ = r.check_granlog(&o);
        assert!(decoded <= o.messages);
    }
}

/// Any bytes through `granlog info`.
pub fn info(data: &[u8]) {
    let _ = crate::replay::info::info_from(LogReader::from_bytes(Path::new(NAME), data.to_vec()));
}

/// Any text as a config file (lines starting `#set ` are `--set` overrides):
/// load and resolve; a config that resolves must print as TOML that reads
/// back to the same config.
pub fn config(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let sets: Vec<String> = text.lines().filter_map(|l| l.strip_prefix("#set ")).map(str::to_string).collect();
    let origin = Path::new("fuzz.toml");
    let Ok(raw) = crate::config::load_str(text, origin, &sets) else { return };
    let Ok(cfg) = crate::config::resolve(raw) else { return };
    let printed = crate::config::to_toml(&cfg).expect("a resolved config prints");
    let again = crate::config::load_str(&printed, origin, &[]).expect("printed config reads back");
    let again = crate::config::resolve(again).expect("printed config resolves");
    assert_eq!(printed, crate::config::to_toml(&again).expect("prints"), "config does not round-trip");
}

/// Any bytes as a restart file, and its config if it decodes; then the same
/// bytes as the payload of a well-formed file (valid header and CRC), so the
/// payload decoder sees hostile input too.
pub fn checkpoint(data: &[u8]) {
    let path = Path::new(NAME);
    let wrapped = {
        let mut w = Vec::with_capacity(data.len() + 35);
        w.extend_from_slice(crate::checkpoint::MAGIC);
        w.extend_from_slice(&crate::checkpoint::FORMAT_VERSION.to_le_bytes());
        w.extend_from_slice(&(data.len() as u64).to_le_bytes());
        w.extend_from_slice(data);
        w.extend_from_slice(&crc32fast::hash(data).to_le_bytes());
        w
    };
    for bytes in [data, &wrapped[..]] {
        if let Ok(p) = crate::checkpoint::decode(path, bytes) {
            if let Ok(raw) = crate::config::load_str(&p.config_toml, path, &[]) {
                let _ = crate::config::resolve(raw);
            }
        }
    }
}

/// A file for [`analyzers`], one per process and thread (the analyzers open
/// paths). In /dev/shm where it exists, so fuzzing does not wear a disk.
fn scratch_path() -> std::path::PathBuf {
    let dir = Path::new("/dev/shm");
    let dir = if dir.is_dir() { dir.to_path_buf() } else { std::env::temp_dir() };
    let thread = format!("{:?}", std::thread::current().id()).replace(|c: char| !c.is_ascii_alphanumeric(), "");
    dir.join(format!("granlog-fuzz-{}-{thread}.mcap", std::process::id()))
}

/// Any bytes as a log file through the analyzers that read logs: the EOS
/// reader, the long-cell pass, coexistence and the correlation.
pub fn analyzers(data: &[u8]) {
    let path = scratch_path();
    if std::fs::write(&path, data).is_err() {
        return;
    }
    // No transient cut: short inputs still reach the analysis proper.
    let _ = crate::analysis::eos::read_run(&path, Some(0.0));
    let opts = crate::analysis::long::LongOptions { skip: Some(0.0), ..Default::default() };
    if let Ok(run) = crate::analysis::long::read_long(&path, &opts) {
        let _ = crate::analysis::coexistence::coexistence(&run, opts.wall_margin_d);
        let _ = crate::analysis::correlate::correlate(&run, None);
    }
    let _ = std::fs::remove_file(&path);
}

/// Arbitrary numbers (little-endian f64s: the first half v, the second P)
/// through the EOS fit and the Maxwell construction.
pub fn maxwell(data: &[u8]) {
    let xs: Vec<f64> = data.chunks_exact(8).take(64).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect();
    let n = xs.len() / 2;
    let (v, p) = (&xs[..n], &xs[n..2 * n]);
    let _ = crate::analysis::maxwell::maxwell(v, p, None, 4, 1);
}
