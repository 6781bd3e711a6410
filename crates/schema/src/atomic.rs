//! Files that appear complete or not at all: written under a temporary name
//! in the destination's directory, fsynced, then renamed over the
//! destination. A failure (or a kill) leaves at most the temporary file,
//! never a destination that looks complete but is not.

use crate::error::{Error, Result};
use std::fs::File;
use std::path::{Path, PathBuf};

/// Guard of a file being written; removes the temporary file unless committed.
#[derive(Debug)]
pub struct AtomicFile {
    tmp: PathBuf,
    dest: PathBuf,
    committed: bool,
}

fn temp_name(dest: &Path) -> PathBuf {
    let name = dest.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    dest.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

impl AtomicFile {
    /// Opens a temporary file next to `dest`. An existing `dest` is an
    /// error unless `force` (it is then replaced only at commit).
    pub fn create(dest: &Path, force: bool) -> Result<(AtomicFile, File)> {
        check_output(dest, force)?;
        let tmp = temp_name(dest);
        let file = File::options()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| Error::io(dest, e))?;
        Ok((AtomicFile { tmp, dest: dest.to_path_buf(), committed: false }, file))
    }

    pub fn temp_path(&self) -> &Path {
        &self.tmp
    }

    /// Makes `file` durable and moves it to the destination.
    pub fn commit(mut self, file: File) -> Result<()> {
        file.sync_all().map_err(|e| Error::io(&self.dest, e))?;
        drop(file);
        std::fs::rename(&self.tmp, &self.dest).map_err(|e| Error::io(&self.dest, e))?;
        self.committed = true;
        // The rename is durable once the directory is: best effort (not
        // every filesystem lets a directory be opened and synced).
        let dir = self.dest.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Checks an output path before any work is done for it: a file name (not
/// a directory), in a directory that exists, and not already there unless
/// `force`. Each fault gets its own message, naming the fix.
pub fn check_output(dest: &Path, force: bool) -> Result<()> {
    use std::io::{Error as IoError, ErrorKind};
    if dest.file_name().is_none() {
        return Err(Error::io(dest, IoError::new(ErrorKind::InvalidInput, "not a file path; give a file name for the output")));
    }
    match std::fs::metadata(dest) {
        Ok(m) if m.is_dir() => {
            let message = format!("Is a directory: the output must be a file; name one inside it ({}/NAME)", dest.display());
            return Err(Error::io(dest, IoError::new(ErrorKind::IsADirectory, message)));
        }
        Ok(_) if !force => return Err(Error::OutputExists(dest.to_path_buf())),
        _ => {}
    }
    let parent = dest.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    match std::fs::metadata(parent) {
        Ok(m) if !m.is_dir() => {
            let message = format!("Not a directory: {} is a file, not a directory", parent.display());
            Err(Error::io(dest, IoError::new(ErrorKind::NotADirectory, message)))
        }
        Ok(_) => Ok(()),
        Err(e) if e.kind() == ErrorKind::NotFound => {
            let message = format!("No such file or directory: the directory {} does not exist (create it first: mkdir -p {})", parent.display(), parent.display());
            Err(Error::io(dest, IoError::new(ErrorKind::NotFound, message)))
        }
        // A deeper fault (a path component that is a file, permissions): the OS says it best.
        Err(e) => Err(Error::io(dest, e)),
    }
}

/// Writes `bytes` to `dest` atomically (temp + fsync + rename).
pub fn write_atomic(dest: &Path, bytes: &[u8], force: bool) -> Result<()> {
    use std::io::Write;
    let (guard, mut file) = AtomicFile::create(dest, force)?;
    file.write_all(bytes).map_err(|e| Error::io(dest, e))?;
    guard.commit(file)
}
