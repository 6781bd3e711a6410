//! Bad output locations: a full disk or an unwritable place gives a clear
//! error (exit 1) naming the file, and never leaves a file that looks
//! complete. The full-disk case runs on a real 64 kB tmpfs when this process
//! may mount one (root in CI), and always on /dev/full. Where it cannot
//! mount one, the tmpfs cases are skipped with a message, unless
//! GRANLOG_REQUIRE_TMPFS=1 (set by .ci/run where a tmpfs can be mounted), which
//! makes them fail.

mod common;
use common::reliability::*;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A tmpfs mounted for one test, unmounted on drop.
struct Mount(PathBuf);
impl Mount {
    fn new(dir: &Path, opts: &str) -> Option<Mount> {
        std::fs::create_dir_all(dir).ok()?;
        let ok = Command::new("mount").args(["-t", "tmpfs", "-o", opts, "tmpfs"]).arg(dir).output().ok()?.status.success();
        if ok { Some(Mount(dir.to_path_buf())) } else { None }
    }
}
/// Whether a case that needs a tmpfs may be skipped here: not when
/// GRANLOG_REQUIRE_TMPFS=1, where a skip would hide that it never ran.
fn skip_without_tmpfs(case: &str) {
    let required = std::env::var("GRANLOG_REQUIRE_TMPFS").as_deref() == Ok("1");
    assert!(!required, "GRANLOG_REQUIRE_TMPFS=1 but this process cannot mount a tmpfs, so {case} cannot run");
    eprintln!("SKIPPED {case}: cannot mount a tmpfs here (set GRANLOG_REQUIRE_TMPFS=1 to fail instead)");
}

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

fn run_into(out: &str, extra: &[&str]) -> std::process::Output {
    let mut a = vec!["run"];
    a.extend_from_slice(SMALL);
    a.extend_from_slice(&["--duration", "0.05", "--output", out]);
    a.extend_from_slice(extra);
    granlog(&a)
}

#[test]
fn dev_full_is_a_clear_error() {
    let o = run_into("/dev/full", &["--force"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("/dev/full") && e.contains("No space left on device"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
}

#[test]
fn full_disk_leaves_an_unfinished_log_not_a_complete_one() {
    let dir = tempfile::tempdir().unwrap();
    let Some(_m) = Mount::new(&dir.path().join("tiny"), "size=64k") else {
        // /dev/full (above) still covers the error path.
        skip_without_tmpfs("the full-disk case");
        return;
    };
    let out = dir.path().join("tiny/x.mcap").display().to_string();
    let o = run_into(&out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains(&out) && e.contains("No space left on device"), "{e}");
    // What is left is an honest, unfinished log that recover can finish.
    let o = granlog(&["info", "--json", &out]);
    assert!(o.status.success(), "{}", stderr(&o));
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(info["finished"], false, "{info}");
    assert_eq!(info["status"], "unfinished");
    let rec = dir.path().join("rec.mcap").display().to_string();
    let o = granlog(&["recover", &out, &rec]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_log(rec.as_ref()).metadata["run_end"]["status"], "recovered");

    // recover into the full disk: error, and neither OUT nor a temporary file left.
    let big = dir.path().join("big.mcap").display().to_string();
    assert!(run_into(&big, &[]).status.success());
    let into = dir.path().join("tiny/rec.mcap").display().to_string();
    let o = granlog(&["recover", &big, &into]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("No space left on device"), "{}", stderr(&o));
    let left: Vec<_> = std::fs::read_dir(dir.path().join("tiny")).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, vec![std::ffi::OsString::from("x.mcap")], "recover left files behind");
}

#[test]
fn unwritable_locations_are_clear_errors_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    // A directory that does not exist.
    let out = dir.path().join("no/such/dir/x.mcap").display().to_string();
    let o = run_into(&out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains(&out) && stderr(&o).contains("No such file or directory"), "{}", stderr(&o));
    // A parent that is a file.
    std::fs::write(dir.path().join("file"), b"x").unwrap();
    let out = dir.path().join("file/x.mcap").display().to_string();
    let o = run_into(&out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains(&out) && stderr(&o).contains("Not a directory"), "{}", stderr(&o));
    // The output is a directory.
    let out = dir.path().display().to_string();
    let o = run_into(&out, &["--force"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("Is a directory"), "{}", stderr(&o));
    // A read-only directory (root ignores mode bits, so a read-only mount).
    let ro = dir.path().join("ro");
    let mounted = Mount::new(&ro, "size=64k,ro");
    if mounted.is_none() {
        std::fs::create_dir_all(&ro).unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
    }
    let out = ro.join("x.mcap").display().to_string();
    let o = run_into(&out, &[]);
    if mounted.is_none() && o.status.success() {
        // Root ignores the mode bits, so only a read-only mount tests this.
        skip_without_tmpfs("the read-only case");
        return;
    }
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains(&out) && (e.contains("Read-only file system") || e.contains("Permission denied")), "{e}");
    assert!(!Path::new(&out).exists());
}
