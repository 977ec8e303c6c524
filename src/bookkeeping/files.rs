//! Files that are never written over, and new folder names (a run folder's parameters file is
//! the experiment layer's: `experiment::claim`).
use crate::error::{Error, Result};

use std::fs;
use std::path::{Path, PathBuf};

/// Writes `text` to a file that must not exist yet (its folder is created if needed): model
/// files, reports and participant files are never written over.
/// Under an installed outbox (a browser), the file goes to the study server instead, which
/// writes it once the same way.
pub(crate) fn write_new_file(path: &Path, text: &str) -> Result<()> {
    use std::io::Write;
    if let Some(outbox) = super::outbox::installed() {
        let rel = outbox.inside(path)?;
        // Inside the participant's folder (the server checks the name against the folder's:
        // `experiment::participant_folder::check_upload`).
        if rel.is_empty()
            || rel.starts_with('/')
            || rel.split('/').any(|p| p.is_empty() || p == "..")
        {
            return Err(Error::refused(format!(
                "{}: not a file inside the participant's folder",
                path.display()
            )));
        }
        outbox.push(super::outbox::Item::File {
            path: rel,
            text: text.to_string(),
        });
        return Ok(());
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(Error::io("create", dir))?;
    }
    let mut f = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(Error::io("create", path))?;
    f.write_all(text.as_bytes())
        .map_err(Error::io("write", path))
}

/// A folder name under `root` that does not exist yet, after the current UTC time:
/// `<prefix>-20261212-063405`, with `-2`, `-3`, ... if that exists.
pub(crate) fn fresh_dir(root: &Path, prefix: &str) -> Result<PathBuf> {
    let stamp = utc_stamp(now());
    (1..1000)
        .map(|n| {
            root.join(if n == 1 {
                format!("{prefix}-{stamp}")
            } else {
                format!("{prefix}-{stamp}-{n}")
            })
        })
        .find(|p| !p.exists())
        .ok_or_else(|| Error::stopped(format!("no free folder name under {}", root.display())))
}

/// The wall clock (in a browser, the page's: the standard library has none there).
pub(crate) fn now() -> std::time::SystemTime {
    #[cfg(target_arch = "wasm32")]
    {
        std::time::UNIX_EPOCH + std::time::Duration::from_millis(js_sys::Date::now() as u64)
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        std::time::SystemTime::now()
    }
}

/// `YYYYmmdd-HHMMSS` in UTC (a time before 1970 or past jiff's range reads as 1970).
pub(crate) fn utc_stamp(t: std::time::SystemTime) -> String {
    jiff::Timestamp::try_from(t)
        .unwrap_or(jiff::Timestamp::UNIX_EPOCH)
        .strftime("%Y%m%d-%H%M%S")
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamp_of_a_known_time() {
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_797_057_245);
        assert_eq!(utc_stamp(t), "20261212-063405");
        assert_eq!(utc_stamp(std::time::UNIX_EPOCH), "19700101-000000");
    }
}
