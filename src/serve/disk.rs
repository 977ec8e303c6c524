//! The server's writes that are whole and on the device before an upload is acknowledged.

use crate::error::{Error, Result};
use std::fs::{self, OpenOptions};
use std::io::Write;
use std::path::Path;

/// Writes `text` to `path` whole or not at all (a temporary file synced, then renamed).
pub(super) fn write_atomic(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("tmp");
    let mut f = fs::File::create(&tmp).map_err(Error::io("create", &tmp))?;
    f.write_all(text.as_bytes())
        .and_then(|()| f.sync_all())
        .map_err(Error::io("write", &tmp))?;
    fs::rename(&tmp, path).map_err(Error::io("write", path))?;
    sync_dir(path.parent().unwrap_or(Path::new(".")));
    Ok(())
}

pub(super) fn sync_dir(dir: &Path) {
    if let Ok(d) = fs::File::open(dir) {
        let _ = d.sync_all();
    }
}

/// Appends `bytes` to `path` and syncs it.
pub(super) fn append(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = OpenOptions::new()
        .append(true)
        .open(path)
        .map_err(Error::io("open", path))?;
    f.write_all(bytes)
        .and_then(|()| f.sync_data())
        .map_err(Error::io("append to", path))
}
