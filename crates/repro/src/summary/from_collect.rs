//! A collected sweep read back from the tables `sweep collect` wrote
//! (DIR/collect/{collected.json, runs.json}), so that summary.json and the
//! reports can be written again where the logs are gone: a reproduction
//! folder copied into a repository keeps its collect/ tables, never its logs.
//! `granlog reproduce --dir DIR --from-collect` calls it. The tables read
//! into collect's own types ([`Collected`], [`RunRow`]); a run or step state
//! this granlog does not know is an error, not silently dropped.

use crate::Simulator;
use crate::check::State;
use granlog_schema::error::with_causes;
use crate::collect::{COLLECT_DIR, Collected, RunRow, task_settings};
use crate::error::{Error, Result};
use crate::manifest::Sweep;
use serde::Deserialize;
use std::path::Path;

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| Error::ConfigFile { path: path.to_path_buf(), message: format!("not a table of `sweep collect`: {e}") })
}

/// The rows of DIR/collect/runs.json, as an earlier collect wrote them.
pub(crate) fn read_rows(sweep: &Sweep) -> Result<Vec<RunRow>> {
    read_json(&sweep.dir.join(COLLECT_DIR).join("runs.json"))
}

/// The `Collected` that `collect` returned when it wrote DIR/collect, read
/// from its tables (the analyzers' JSON stays in DIR/collect, where the
/// summary reads it).
pub fn read_collected(sweep: &Sweep, sim: &dyn Simulator) -> Result<Collected> {
    let dir = sweep.dir.join(COLLECT_DIR);
    let (cpath, rpath) = (dir.join("collected.json"), dir.join("runs.json"));
    let c: Collected = read_json(&cpath)?;
    let rows = read_rows(sweep)?;
    if rows.len() != sweep.manifest.tasks.len() || rows.iter().enumerate().any(|(i, r)| r.index != i) {
        return Err(Error::ConfigFile { path: rpath, message: format!("{} rows for the {} tasks of the manifest, or out of order", rows.len(), sweep.manifest.tasks.len()) });
    }
    // A complete task whose config no longer resolves (a base config not
    // copied with the tables) would drop out of the summary without a word.
    let settings = task_settings(sweep, sim);
    if let Some(i) = (0..rows.len()).find(|&i| rows[i].state == State::Complete && settings[i].is_none()) {
        let t = &sweep.manifest.tasks[i];
        let why = sim.task_settings(sweep, t).err().map_or_else(String::new, |e| with_causes(e.as_ref()));
        return Err(Error::ConfigFile {
            path: sweep.dir.join("manifest.json"),
            message: format!("task {i} (group {}) is complete, but its config does not resolve here ({why}); copy the sweep's base configs (base-*.toml) beside its tables", t.group),
        });
    }
    Ok(Collected { rows, settings, ..c })
}
