//! A sweep task that was stopped (a killed pool, a Slurm preemption, the
//! end of a session) continues from its last checkpoint instead of from
//! zero. The task left two files: `runs/.NAME.ckpt` and the temporary log
//! it was writing, which a kill leaves readable up to its last complete
//! chunk. The continuation is run into a segment of its own
//! (granlog-sim's `checkpoint`), and the two are joined into one log: every
//! message of the partial log up to the checkpoint's time, then every
//! message of the segment after it (the segment's preamble, written at
//! the checkpoint's time, is left out), one sequence count throughout, the
//! partial log's `run` metadata and config attachment, and the segment's
//! `run_end`. The messages are those of the uninterrupted run (but for
//! `/stats.steps_per_wall_s`, which measures the machine).

use crate::error::Result;
use std::path::Path;

pub use granlog_analysis::replay::join::Joined;

/// The latest log time among the readable messages of `path` (0 if none).
pub fn last_log_time_ns(path: &Path) -> Result<u64> {
    Ok(granlog_analysis::replay::join::last_log_time_ns(path)?)
}

/// Joins `partial` (messages with log time ≤ `t0_ns`) and `segment`
/// (messages after it) into `out` ([`granlog_analysis::replay::join::join`]).
pub fn join(partial: &Path, segment: &Path, t0_ns: u64, out: &Path, segment_must_finish: bool) -> Result<Joined> {
    Ok(granlog_analysis::replay::join::join(partial, segment, t0_ns, out, segment_must_finish)?)
}
