//! Checks and per-run statistics shared by every analyzer that pools
//! several logs: refusing the same run given twice, and the error of a run's
//! mean from its correlated per-window series.

use crate::error::{Error, Result};
use crate::replay::typed::Log;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Run-metadata keys that do not change the trajectory: two logs that agree
/// on every other key (seed included) hold the same trajectory, or a prefix
/// of it (a shorter duration, a run resumed into a new log), so pooling them
/// as independent samples would count the same data twice.
const NON_PHYSICAL_KEYS: [&str; 14] = [
    "granlog_version",
    "git_commit",
    "host_cpu",
    "host_l2",
    "threads",
    "viewer",
    "duration_s",
    "steps_total",
    "checkpoint_file",
    "checkpoint_every_s",
    "resumed_from_checkpoint",
    "resumed_from_log",
    "resumed_at_step",
    "resumed_at_time_s",
];

fn same_contents(a: &Path, b: &Path) -> Result<bool> {
    let (ma, mb) = (std::fs::metadata(a).map_err(|e| Error::io(a, e))?, std::fs::metadata(b).map_err(|e| Error::io(b, e))?);
    if ma.len() != mb.len() {
        return Ok(false);
    }
    let mut fa = std::io::BufReader::new(std::fs::File::open(a).map_err(|e| Error::io(a, e))?);
    let mut fb = std::io::BufReader::new(std::fs::File::open(b).map_err(|e| Error::io(b, e))?);
    let (mut ba, mut bb) = (vec![0u8; 1 << 16], vec![0u8; 1 << 16]);
    loop {
        let na = read_full(&mut fa, &mut ba).map_err(|e| Error::io(a, e))?;
        let nb = read_full(&mut fb, &mut bb).map_err(|e| Error::io(b, e))?;
        if na != nb || ba[..na] != bb[..nb] {
            return Ok(false);
        }
        if na == 0 {
            return Ok(true);
        }
    }
}

fn read_full(r: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match r.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}

/// Fails (exit code 1) when two of `paths` are the same run: the same file
/// (equal canonical paths), byte-identical files, or logs whose run metadata
/// agree on the seed and every key that shapes the trajectory. The error
/// names both files. Logs without a recorded seed are compared by file only.
pub fn check_distinct(paths: &[PathBuf]) -> Result<()> {
    let canon: Vec<PathBuf> = paths.iter().map(|p| std::fs::canonicalize(p).map_err(|e| Error::io(p, e))).collect::<Result<_>>()?;
    for i in 0..paths.len() {
        for j in i + 1..paths.len() {
            if canon[i] == canon[j] {
                return Err(Error::Analysis(format!(
                    "{} and {} are the same file given twice; each run may be pooled once",
                    paths[i].display(),
                    paths[j].display()
                )));
            }
        }
    }
    for i in 0..paths.len() {
        for j in i + 1..paths.len() {
            if same_contents(&paths[i], &paths[j])? {
                return Err(Error::Analysis(format!(
                    "{} and {} have identical contents (a copy of the same log); each run may be pooled once",
                    paths[i].display(),
                    paths[j].display()
                )));
            }
        }
    }
    let metas: Vec<_> = paths
        .iter()
        .map(|p| {
            Log::open(p).map(|l| {
                let mut raw = l.meta().raw.clone();
                for k in NON_PHYSICAL_KEYS {
                    raw.remove(k);
                }
                raw
            })
        })
        .collect::<Result<_>>()?;
    for i in 0..paths.len() {
        for j in i + 1..paths.len() {
            if metas[i].contains_key("seed") && metas[i] == metas[j] {
                return Err(Error::Analysis(format!(
                    "{} and {} record the same configuration and seed ({}): the same run twice, not independent samples; \
                     give each run once",
                    paths[i].display(),
                    paths[j].display(),
                    metas[i]["seed"]
                )));
            }
        }
    }
    Ok(())
}

/// A run's error of the mean is the shared blocked estimator (stats::block).
pub use crate::stats::{RunError, run_error};
