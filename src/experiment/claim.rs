//! A run folder's parameters file (`study.ron`, `power.ron`, ...), claimed by every shard and
//! resume: one run per folder, whatever the timing of the shards that start it.

use crate::error::{Error, Result};
use serde::Serialize;
use std::fs::{self, File};
use std::io::{self, Write};
use std::path::Path;

/// The prefix of a temporary file beside the file it becomes (a claim, a published summary).
pub(crate) const CLAIM_PREFIX: &str = ".claim-";

/// Creates `path` holding `text` in one step, or says it exists: the text goes to a temporary
/// file first, which is then linked to `path` (a link never replaces a file), so a reader
/// never sees `path` half-written, and of processes racing to create it exactly one does.
pub(crate) fn create_whole(path: &Path, bytes: &[u8]) -> io::Result<bool> {
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = path
        .file_name()
        .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!("{CLAIM_PREFIX}{name}-{}-{n}", std::process::id()));
    let mut f = File::create_new(&tmp)?;
    let written = f.write_all(bytes).and_then(|()| f.sync_data());
    drop(f);
    let linked = written.and_then(|()| fs::hard_link(&tmp, path));
    let _ = fs::remove_file(&tmp);
    match linked {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == io::ErrorKind::AlreadyExists => Ok(false),
        Err(e) => Err(e),
    }
}

/// A run folder's parameters file (`study.ron`, `power.ron`): `value` as pretty RON, written
/// when the file is new, accepted when it holds the same text, refused otherwise (`other`
/// says what differs, for the message), so every shard and resume writes one run into a folder.
/// Shards started at the same instant into a new folder agree: one creates the file whole,
/// and the others compare with it.
pub(crate) fn claim_parameters<T: Serialize>(path: &Path, value: &T, other: &str) -> Result<()> {
    let text =
        ron::ser::to_string_pretty(value, ron::ser::PrettyConfig::default().struct_names(false))
            .map_err(Error::stopped)?;
    let old: String = match fs::read_to_string(path) {
        Ok(old) => old,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                fs::create_dir_all(dir).map_err(Error::io("create", dir))?;
            }
            match create_whole(path, text.as_bytes()) {
                Ok(true) => return Ok(()),
                // Another process created it first: compare with what it wrote.
                Ok(false) => fs::read_to_string(path).map_err(Error::io("read", path))?,
                Err(e) => {
                    return Err(Error::io("create", path)(e));
                }
            }
        }
        Err(e) => {
            return Err(Error::io("read", path)(e));
        }
    };
    if old == text {
        return Ok(());
    }
    let name = path
        .file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned());
    Err(Error::OtherRun {
        folder: path.parent().unwrap_or(path).to_path_buf(),
        what: other.to_string(),
        difference: first_difference(&old, &text, &name),
    })
}

/// The first field in which two pretty-printed RON texts differ, by its dotted path, with both
/// values: "`scene.trial.timeout_ticks` is None in study.ron, Some(600) now".
pub(crate) fn first_difference(old: &str, new: &str, file: &str) -> String {
    let (o, n): (Vec<&str>, Vec<&str>) = (old.lines().collect(), new.lines().collect());
    let Some(k) = (0..o.len().max(n.len())).find(|&i| o.get(i) != n.get(i)) else {
        return "none in the fields (the files differ in layout only)".into();
    };
    // The structs that enclose line k: each `name: (` above it, until its closing line.
    let mut path: Vec<(usize, String)> = Vec::new();
    for l in &n[..k.min(n.len())] {
        let indent = l.len() - l.trim_start().len();
        path.retain(|(d, _)| *d < indent);
        if let Some((name, rest)) = l.trim().split_once(':') {
            let rest = rest.trim();
            if rest.ends_with('(') || rest.ends_with('[') {
                let name = name.trim();
                // `population: Operators((`: the variant is part of the path.
                let variant = rest.trim_end_matches(['(', '[']);
                let step = if variant.is_empty() {
                    name.to_string()
                } else {
                    format!("{name}.{variant}")
                };
                path.push((indent, step));
            }
        }
    }
    let split = |l: Option<&&str>| {
        let t = l.map_or("", |l| l.trim()).trim_end_matches(',');
        match t.split_once(": ") {
            Some((name, v)) => (name.to_string(), v.to_string()),
            None => (String::new(), t.to_string()),
        }
    };
    let ((name_o, was), (name_n, now)) = (split(o.get(k)), split(n.get(k)));
    let name = if name_n.is_empty() { name_o } else { name_n };
    let mut dotted: Vec<String> = path.into_iter().map(|(_, s)| s).collect();
    if !name.is_empty() {
        dotted.push(name);
    }
    let show = |v: String| {
        if v.is_empty() {
            "nothing".to_string()
        } else {
            v
        }
    };
    format!(
        "`{}` is {} in {file}, {} now",
        dotted.join("."),
        show(was),
        show(now)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_difference_names_the_field_by_its_path_with_both_values() {
        let old = "(\n    seed: 1,\n    scene: (\n        trial: (\n            timeout_ticks: None,\n        ),\n        population: Operators((\n            lead: 0.3,\n        )),\n    ),\n)";
        let new = old.replace("timeout_ticks: None", "timeout_ticks: Some(600)");
        assert_eq!(
            first_difference(old, &new, "study.ron"),
            "`scene.trial.timeout_ticks` is None in study.ron, Some(600) now"
        );
        let new = old.replace("lead: 0.3", "lead: 0.25");
        assert_eq!(
            first_difference(old, &new, "study.ron"),
            "`scene.population.Operators.lead` is 0.3 in study.ron, 0.25 now"
        );
        let new = old.replace("seed: 1", "seed: 2");
        assert!(first_difference(old, &new, "s").starts_with("`seed` is 1 in s, 2 now"));
    }

    #[test]
    fn claims_started_together_agree_or_name_the_difference() {
        for round in 0..20 {
            let tmp = tempfile::tempdir().unwrap();
            let path = tmp.path().join("new/study.ron");
            let results: Vec<Result<()>> = std::thread::scope(|s| {
                let handles: Vec<_> = (0..8)
                    .map(|k| {
                        let path = path.clone();
                        // Shards 0..6 claim the same run; shard 7 another seed.
                        let seed = if k == 7 { 2 } else { 1 };
                        s.spawn(move || claim_parameters(&path, &(seed, "x"), "another run"))
                    })
                    .collect();
                handles.into_iter().map(|h| h.join().unwrap()).collect()
            });
            let created = std::fs::read_to_string(&path).unwrap();
            let winner_seed = if created.contains('2') { 2 } else { 1 };
            for (k, r) in results.iter().enumerate() {
                let seed = if k == 7 { 2 } else { 1 };
                if seed == winner_seed {
                    assert!(r.is_ok(), "round {round}, shard {k}: {r:?}");
                } else {
                    let e = r.as_ref().unwrap_err();
                    assert!(matches!(e, Error::OtherRun { .. }), "round {round}: {e}");
                    assert!(
                        e.to_string().contains("first difference"),
                        "round {round}: {e}"
                    );
                }
            }
            // No temporary file is left behind.
            let names: Vec<_> = std::fs::read_dir(tmp.path().join("new"))
                .unwrap()
                .map(|e| e.unwrap().file_name())
                .collect();
            assert_eq!(names, ["study.ron"], "round {round}");
        }
    }
}
