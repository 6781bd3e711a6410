//! Records the source's git commit for the run metadata (`git_commit`):
//! `GRANLOG_BUILD_COMMIT` if set (a packager's own id), else `git rev-parse`
//! with `-dirty` when tracked files differ from the commit, else `unknown`
//! (a source tarball without .git).

use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let o = Command::new("git").args(args).output().ok()?;
    o.status.success().then(|| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

fn main() {
    println!("cargo:rerun-if-env-changed=GRANLOG_BUILD_COMMIT");
    let commit = std::env::var("GRANLOG_BUILD_COMMIT").ok().filter(|s| !s.is_empty()).or_else(|| {
        // Rebuild when HEAD moves or the index changes (a commit, a checkout).
        if let Some(dir) = git(&["rev-parse", "--git-dir"]) {
            for f in ["HEAD", "index"] {
                println!("cargo:rerun-if-changed={dir}/{f}");
            }
        }
        if let Some(common) = git(&["rev-parse", "--git-common-dir"]) {
            println!("cargo:rerun-if-changed={common}/packed-refs");
            println!("cargo:rerun-if-changed={common}/refs/heads");
        }
        let head = git(&["rev-parse", "--short=12", "HEAD"])?;
        let dirty = git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
        Some(if dirty { format!("{head}-dirty") } else { head })
    });
    println!("cargo:rustc-env=GRANLOG_GIT_COMMIT={}", commit.unwrap_or_else(|| "unknown".into()));
}
