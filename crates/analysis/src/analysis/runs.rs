//! Checks and per-run statistics shared by every analyzer that pools
//! several logs: refusing the same run given twice, and the error of a run's
//! mean from its correlated per-window series.

use crate::math::numeric::autocorrelation_time;
use crate::error::{Error, Result};
use crate::math::stats::{mean, std_error};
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

/// The error of the mean of one run's correlated per-window series.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct RunError {
    /// Standard error of the mean, in the series' units.
    pub err: f64,
    /// Integrated autocorrelation time, windows (Sokal's window).
    pub tau: f64,
    /// Block length used, windows (0 when the τ formula was used).
    pub block: usize,
}

/// Fewest blocks a Flyvbjerg–Petersen level may keep: with fewer, the
/// block variance itself is uncertain by more than ~25%.
const MIN_BLOCKS: usize = 8;

/// The error of the mean of `xs`: Flyvbjerg–Petersen blocking restricted to
/// block lengths ≥ 2τ_int (shorter blocks are correlated with their
/// neighbours and understate the error), taking the largest estimate among
/// those levels that keep at least 8 blocks (the plateau). When no such level
/// exists (a short or very correlated run), the asymptotic formula
/// sqrt(2 τ_int s² / n) is used instead. τ_int is floored at ½, so
/// uncorrelated data give the naive standard error; fewer than 4 windows
/// give the naive error (NaN for one window).
pub fn run_error(xs: &[f64]) -> RunError {
    let n = xs.len();
    let tau = autocorrelation_time(xs);
    if !tau.is_finite() {
        return RunError { err: std_error(xs), tau: f64::NAN, block: 1 };
    }
    let mut level: Vec<f64> = xs.to_vec();
    let mut size = 1usize;
    let mut best: Option<(f64, usize)> = None;
    while level.len() >= MIN_BLOCKS {
        if size as f64 >= 2.0 * tau {
            let e = std_error(&level);
            if best.is_none_or(|(b, _)| e > b) {
                best = Some((e, size));
            }
        }
        level = level.chunks_exact(2).map(|p| 0.5 * (p[0] + p[1])).collect();
        size *= 2;
    }
    match best {
        Some((err, block)) => RunError { err, tau, block },
        None => {
            let m = mean(xs);
            let s2 = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
            RunError { err: (2.0 * tau * s2 / n as f64).sqrt(), tau, block: 0 }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_noise_gets_about_the_naive_error() {
        let mut g = crate::math::numeric::Normal::new(3);
        let xs: Vec<f64> = (0..4096).map(|_| g.sample()).collect();
        let e = run_error(&xs);
        assert!((e.err / std_error(&xs) - 1.0).abs() < 0.3, "{e:?}");
    }

    #[test]
    fn short_series_fall_back() {
        assert!(run_error(&[1.0]).err.is_nan());
        let e = run_error(&[1.0, 2.0, 1.5, 1.2, 0.9]);
        assert!(e.err > 0.0 && e.block == 0, "{e:?}");
    }
}
