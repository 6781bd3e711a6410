//! Slurm side of a sweep: the array and collect job scripts, the submit
//! script, and `--array=` index lists.
//!
//! The collect job depends on the arrays with `afterany`, not `afterok`: with
//! afterok one failed task (an unstable run, a node failure, a time limit)
//! leaves collect pending forever with DependencyNeverSatisfied. collect is
//! built to work on a partial sweep: it tabulates what finished and names the
//! missing indices, so it should run whenever the arrays are over.

use crate::manifest::{Chunk, Manifest};
use crate::error::{Error, Result};
use std::path::Path;

pub const ARRAY_SCRIPT: &str = "array.sbatch";
pub const COLLECT_SCRIPT: &str = "collect.sbatch";
pub const SUBMIT_SCRIPT: &str = "submit.sh";

/// Formats sorted, distinct indices as a Slurm array list: `3,7-9`.
pub fn array_list(indices: &[usize]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < indices.len() {
        let start = indices[i];
        let mut end = start;
        while i + 1 < indices.len() && indices[i + 1] == end + 1 {
            i += 1;
            end = indices[i];
        }
        out.push(if start == end { start.to_string() } else { format!("{start}-{end}") });
        i += 1;
    }
    out.join(",")
}

/// Parses an array list (`3,7-9`) back into indices (used by tests and CI).
pub fn parse_array_list(s: &str) -> Option<Vec<usize>> {
    let mut v = Vec::new();
    for part in s.split(',').filter(|p| !p.is_empty()) {
        match part.split_once('-') {
            Some((a, b)) => {
                let (a, b): (usize, usize) = (a.parse().ok()?, b.parse().ok()?);
                if b < a {
                    return None;
                }
                v.extend(a..=b);
            }
            None => v.push(part.parse().ok()?),
        }
    }
    Some(v)
}

/// Single-quotes a word for sh.
pub fn sh_quote(s: &str) -> String {
    // shlex refuses only a NUL byte, which no path or argument can hold: drop it.
    shlex::try_quote(&s.replace('\0', "")).map(|q| q.into_owned()).unwrap_or_default()
}

/// `#SBATCH` lines cannot quote, so DIR must not need quoting there.
pub(crate) fn check_dir_for_slurm(dir: &Path) -> Result<()> {
    let s = dir.to_string_lossy();
    if s.chars().any(|c| c.is_whitespace() || c == '\'' || c == '"' || c == '\\' || c == '%') {
        return Err(Error::setting("--dir", format!("{s}: Slurm #SBATCH lines cannot carry a path with spaces, quotes, '\\' or '%'")));
    }
    Ok(())
}

/// One chunk's `sbatch` command; `ids` are array task ids within the chunk
/// (None: the whole chunk).
pub(crate) fn chunk_command(m: &Manifest, dir: &Path, c: &Chunk, ids: Option<&[usize]>) -> String {
    let list = match ids {
        Some(ids) => array_list(ids),
        None => format!("0-{}", c.count - 1),
    };
    let throttle = m.slurm.array_throttle.map(|t| format!("%{t}")).unwrap_or_default();
    let mut cmd = format!("sbatch --parsable --array={list}{throttle} --cpus-per-task={}", c.cpus_per_task);
    if let Some(t) = &c.time {
        cmd.push_str(&format!(" --time={}", sh_quote(t)));
    }
    cmd.push_str(&format!(
        " --job-name={} --export=ALL,OFFSET={} {}",
        sh_quote(&format!("granlog-{}-{}", m.name, c.group)),
        c.offset,
        sh_quote(&dir.join(ARRAY_SCRIPT).to_string_lossy())
    ));
    cmd
}

pub(crate) fn collect_command(dir: &Path, deps: &str) -> String {
    format!("sbatch --parsable --dependency=afterany:{deps} {}", sh_quote(&dir.join(COLLECT_SCRIPT).to_string_lossy()))
}

/// Commands that run `indices` again: one `sbatch` per chunk they fall in.
pub fn resubmit_commands(m: &Manifest, dir: &Path, indices: &[usize]) -> Vec<String> {
    let mut cmds = Vec::new();
    for c in &m.chunks {
        let ids: Vec<usize> = indices.iter().filter(|&&i| i >= c.offset && i < c.offset + c.count).map(|i| i - c.offset).collect();
        if !ids.is_empty() {
            cmds.push(chunk_command(m, dir, c, Some(&ids)));
        }
    }
    cmds
}

fn header(m: &Manifest, job: &str, output: &str) -> String {
    let mut s = String::from("#!/bin/bash\n");
    s.push_str(&format!("#SBATCH --job-name={job}\n#SBATCH --output={output}\n"));
    if let Some(p) = &m.slurm.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    if let Some(mem) = &m.slurm.mem {
        s.push_str(&format!("#SBATCH --mem={mem}\n"));
    }
    for e in &m.slurm.extra {
        s.push_str(&format!("#SBATCH {e}\n"));
    }
    s
}

fn body_prelude(m: &Manifest, granlog: &Path) -> String {
    let mut s = String::from("set -euo pipefail\n");
    for line in &m.slurm.setup {
        s.push_str(line);
        s.push('\n');
    }
    s.push_str(&format!("GRANLOG=${{GRANLOG:-{}}}\n", sh_quote(&granlog.to_string_lossy())));
    s
}

/// DIR/array.sbatch: array task i runs sweep task OFFSET + i.
pub(crate) fn array_script(m: &Manifest, dir: &Path, granlog: &Path) -> String {
    let d = dir.to_string_lossy();
    let mut s = header(m, &format!("granlog-{}", m.name), &format!("{d}/logs/%x-%A_%a.out"));
    // Requeue is safe: a task writes a temporary file and renames it on success.
    s.push_str("#SBATCH --requeue\n#SBATCH --open-mode=append\n");
    s.push_str(&format!(
        "# Written by `granlog sweep plan`; submit with {d}/{SUBMIT_SCRIPT}.\n\
         # Sweep index = OFFSET + SLURM_ARRAY_TASK_ID: the sweep is split into\n\
         # arrays of at most MaxArraySize = {} tasks, each with its own OFFSET;\n\
         # --cpus-per-task, --time and OFFSET come from the sbatch command line.\n",
        m.max_array_size
    ));
    s.push_str(&body_prelude(m, granlog));
    s.push_str("OFFSET=${OFFSET:-0}\n");
    s.push_str(&format!("exec \"$GRANLOG\" sweep task {} --index $((OFFSET + SLURM_ARRAY_TASK_ID))\n", sh_quote(&d)));
    s
}

/// DIR/collect.sbatch: tabulates and analyses the finished logs.
pub(crate) fn collect_script(m: &Manifest, dir: &Path, granlog: &Path) -> String {
    let d = dir.to_string_lossy();
    let mut s = header(m, &format!("granlog-{}-collect", m.name), &format!("{d}/logs/%x-%j.out"));
    if let Some(t) = &m.slurm.collect_time {
        s.push_str(&format!("#SBATCH --time={t}\n"));
    }
    s.push_str("#SBATCH --cpus-per-task=1\n");
    s.push_str("# Written by `granlog sweep plan`. Runs after every array (afterany), so it\n# also reports a partly failed sweep; it exits non-zero when tasks are missing.\n");
    s.push_str(&body_prelude(m, granlog));
    s.push_str(&format!("exec \"$GRANLOG\" sweep collect {}\n", sh_quote(&d)));
    s
}

/// DIR/submit.sh: every array chunk, then collect depending on all of them.
pub(crate) fn submit_script(m: &Manifest, dir: &Path) -> String {
    let mut s = String::from(
        "#!/bin/bash\n# Written by `granlog sweep plan`: submits the sweep's arrays and its collect job.\n# Prints the job ids: one line per array, then `collect JOBID`.\nset -euo pipefail\n",
    );
    let mut deps = Vec::new();
    for (k, c) in m.chunks.iter().enumerate() {
        s.push_str(&format!("j{k}=$({}); j{k}=${{j{k}%%;*}}\n", chunk_command(m, dir, c, None)));
        s.push_str(&format!("echo \"array $j{k} tasks {}-{}\"\n", c.offset, c.offset + c.count - 1));
        deps.push(format!("$j{k}"));
    }
    s.push_str(&format!("jc=$({}); jc=${{jc%%;*}}\n", collect_command(dir, &deps.join(":"))));
    s.push_str("echo \"collect $jc\"\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_lists_round_trip() {
        assert_eq!(array_list(&[3, 7, 8, 9]), "3,7-9");
        assert_eq!(array_list(&[]), "");
        assert_eq!(array_list(&[0, 1, 2, 5, 10, 11]), "0-2,5,10-11");
        assert_eq!(parse_array_list("3,7-9").unwrap(), vec![3, 7, 8, 9]);
        assert!(parse_array_list("9-7").is_none());
        for v in [vec![0usize], vec![1, 3, 5], (0..100).collect::<Vec<_>>()] {
            assert_eq!(parse_array_list(&array_list(&v)).unwrap(), v);
        }
    }

    #[test]
    fn quoting() {
        assert_eq!(sh_quote("/a/b"), "/a/b");
        // Whatever style shlex picks, the shell reads the word back unchanged.
        for w in ["a b", "it's", "$HOME", "a\"b'c", "", "x;rm -rf /"] {
            assert_eq!(shlex::split(&sh_quote(w)), Some(vec![w.to_string()]), "{w}");
        }
    }
}
