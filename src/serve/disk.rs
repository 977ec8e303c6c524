//! The server's writes that are whole and on the device before an upload is acknowledged.

use super::refusal::{Refusal, io};
use std::fs::{self, OpenOptions};
use std::io::Write;
use std::path::Path;

/// Writes `text` to `path` whole or not at all (a temporary file synced, then renamed).
pub(super) fn write_atomic(path: &Path, text: &str) -> Result<(), Refusal> {
    let tmp = path.with_extension("tmp");
    let mut f = fs::File::create(&tmp).map_err(|e| io(&tmp.display().to_string(), e))?;
    f.write_all(text.as_bytes())
        .and_then(|()| f.sync_all())
        .map_err(|e| io(&tmp.display().to_string(), e))?;
    fs::rename(&tmp, path).map_err(|e| io(&path.display().to_string(), e))?;
    sync_dir(path.parent().unwrap_or(Path::new(".")));
    Ok(())
}

pub(super) fn sync_dir(dir: &Path) {
    if let Ok(d) = fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Appends `bytes` to `path` and syncs it.
pub(super) fn append(path: &Path, bytes: &[u8]) -> Result<(), Refusal> {
    let mut f = OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(|e| io(&path.display().to_string(), e))?;
    f.write_all(bytes)
        .and_then(|()| f.sync_data())
        .map_err(|e| io(&path.display().to_string(), e))
}

