//! Where a run was made, for its `run` metadata: the source's git commit
//! (from build.rs) and the host's CPU model and L2 cache. Facts of the
//! build and the host, not of the physics: the analyzers' duplicate-run
//! check ignores them.

use crate::schema::meta::Provenance;

/// The commit granlog was built from (`unknown` without git; `-dirty` with
/// uncommitted changes to tracked files).
pub const GIT_COMMIT: &str = env!("GRANLOG_GIT_COMMIT");

/// The first `model name` of /proc/cpuinfo (Linux), else `unknown`.
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| s.lines().find_map(|l| l.strip_prefix("model name").and_then(|r| r.split_once(':')).map(|(_, v)| v.trim().to_string())))
        .unwrap_or_else(|| "unknown".into())
}

/// CPU 0's level-2 cache size as sysfs gives it (`1024K`), else `unknown`.
pub fn l2_cache() -> String {
    let base = std::path::Path::new("/sys/devices/system/cpu/cpu0/cache");
    let read = |p: std::path::PathBuf| std::fs::read_to_string(p).ok().map(|s| s.trim().to_string());
    std::fs::read_dir(base)
        .ok()
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok())
        .find(|e| read(e.path().join("level")).as_deref() == Some("2") && read(e.path().join("type")).as_deref() != Some("Instruction"))
        .and_then(|e| read(e.path().join("size")))
        .unwrap_or_else(|| "unknown".into())
}

/// The metadata keys `git_commit`, `host_cpu` and `host_l2`.
pub fn provenance() -> Provenance {
    Provenance { git_commit: GIT_COMMIT.into(), host_cpu: cpu_model(), host_l2: l2_cache() }
}
