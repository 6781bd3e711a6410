//! `reproduce --from-collect` regenerates the committed reproductions from
//! their collect/ tables alone (no logs) to the same bytes: summary.json,
//! REPRODUCTION.md and REPORT.md. A change to the summary, the claims or the
//! report shows here, and the committed files are regenerated with it.

mod common;
use common::*;
use std::path::Path;

/// Copies DIR's files and collect/ into `to` (REPORT.md links a figure
/// only where its file is there).
fn copy_tables(from: &Path, to: &Path) {
    std::fs::create_dir_all(to.join("collect")).unwrap();
    for sub in ["", "collect"] {
        for e in std::fs::read_dir(from.join(sub)).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                std::fs::copy(&p, to.join(sub).join(p.file_name().unwrap())).unwrap();
            }
        }
    }
}

#[test]
fn committed_reproductions_regenerate_byte_identically_from_their_tables() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("reproduction");
    for name in ["quick", "standard"] {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join(name);
        copy_tables(&root.join(name), &dir);
        let out = granlog(&["reproduce", "--protocol", name, "--dir", dir.to_str().unwrap(), "--from-collect"]);
        assert!(out.status.success(), "{name}: {}", String::from_utf8_lossy(&out.stderr));
        for f in ["summary.json", "REPRODUCTION.md", "REPORT.md"] {
            let (want, got) = (std::fs::read_to_string(root.join(name).join(f)).unwrap(), std::fs::read_to_string(dir.join(f)).unwrap());
            let first = want.lines().zip(got.lines()).position(|(a, b)| a != b);
            let line = |s: &str| first.and_then(|i| s.lines().nth(i)).unwrap_or("").to_string();
            assert!(want == got, "{name}/{f}: line {first:?}: committed {:?}, regenerated {:?}", line(&want), line(&got));
        }
    }
}

/// A complete task whose base config was not copied with the tables is an
/// error naming the task and the file, not a run the summary leaves out.
#[test]
fn a_missing_base_config_is_named_not_dropped() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("reproduction");
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("quick");
    copy_tables(&root.join("quick"), &dir);
    std::fs::remove_file(dir.join("base-long.toml")).unwrap();
    let out = granlog(&["reproduce", "--protocol", "quick", "--dir", dir.to_str().unwrap(), "--from-collect"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("(group long) is complete, but its config does not resolve here") && err.contains("base-long.toml"), "{err}");
    assert!(!dir.join("summary.json").exists() || std::fs::read(dir.join("summary.json")).unwrap() == std::fs::read(root.join("quick/summary.json")).unwrap());
}
