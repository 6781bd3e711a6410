//! The resolved config a log carries (its `config.toml` attachment, written
//! before the first message, so a killed run's log has it too).

use super::reader::{LogReader, LogRecord};
use crate::error::{Error, Result};
use crate::schema::CONFIG_ATTACHMENT;
use std::path::Path;

/// The 8 bytes every MCAP file starts with.
pub const MCAP_MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";

/// True when `path` starts like an MCAP file (whatever its extension).
pub fn is_mcap(path: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 8];
    std::fs::File::open(path).and_then(|mut f| f.read_exact(&mut head)).is_ok() && &head == MCAP_MAGIC
}

/// The text of the log's `config.toml` attachment: the complete resolved
/// config of the run, which `granlog run --config` reads back.
pub fn embedded_config(path: &Path) -> Result<String> {
    let mut reader = LogReader::open(path)?;
    while let Some(r) = reader.next_record()? {
        if let LogRecord::Attachment { name, data, .. } = r {
            if name == CONFIG_ATTACHMENT {
                return String::from_utf8(data.to_vec()).map_err(|_| Error::BadLog {
                    path: path.to_path_buf(),
                    message: format!("its {CONFIG_ATTACHMENT} attachment is not UTF-8 text"),
                });
            }
        }
    }
    let outcome = reader.outcome();
    let why = if outcome.messages == 0 && !outcome.finished { " (the file ends before it)" } else { "" };
    Err(Error::BadLog { path: path.to_path_buf(), message: format!("no {CONFIG_ATTACHMENT} attachment: not a log written by granlog run{why}") })
}
