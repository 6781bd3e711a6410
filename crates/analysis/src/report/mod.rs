//! Writing results: CSV tables, JSON, and paper-style figures (PNG/SVG).
//! Knows nothing of the simulator; takes plain numbers.

pub mod figures;
pub mod plot;
pub mod pm;
pub mod table;

use crate::error::{Error, Result};
use std::path::Path;

/// Refuses to replace an existing output unless `force`.
pub fn check_output(path: &Path, force: bool) -> Result<()> {
    Ok(granlog_schema::atomic::check_output(path, force)?)
}

/// Writes `text` to `path` through a temporary file and a rename, so that a
/// failed write never leaves a partial file under the final name.
pub fn write_atomic(path: &Path, bytes: &[u8], force: bool) -> Result<()> {
    check_output(path, force)?;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}
