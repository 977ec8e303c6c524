//! People's folders are closed to simulation: `study`, `compare`, `power` and `calibrate` write
//! only into a new folder, an empty one, or one that holds nothing but their own run.

use super::completeness::{ParticipantKind, participant_kind};
use std::path::Path;

/// What a command writes at the top of its `--out`: exact names, or prefixes ending in `*`.
pub struct OwnRun {
    /// The command, for messages (`study`).
    pub command: &'static str,
    pub entries: &'static [&'static str],
}

pub const STUDY_RUN: OwnRun = OwnRun {
    command: "study",
    entries: &["study.ron", "participant-*"],
};
pub const COMPARE_RUN: OwnRun = OwnRun {
    command: "compare",
    entries: &[
        "compare.ron",
        "participant-*",
        "peer-*",
        "compare.md",
        "compare.json",
        "*.png",
    ],
};
pub const POWER_RUN: OwnRun = OwnRun {
    command: "power",
    entries: &[
        "power.ron",
        "replicates",
        "work",
        "power.md",
        "power.json",
        "*.png",
    ],
};
pub const CALIBRATE_RUN: OwnRun = OwnRun {
    command: "calibrate",
    entries: &[
        "calibrate.ron",
        "evaluations",
        "work",
        "calibration.md",
        "calibration.json",
        "fitted-scene.ron",
        "*.png",
    ],
};

impl OwnRun {
    fn owns(&self, name: &str) -> bool {
        // A shard's claim of the parameters file in flight (see `log::claim_parameters`).
        if name.starts_with(crate::bookkeeping::log::CLAIM_PREFIX) {
            return true;
        }
        self.entries.iter().any(|e| {
            if let Some(prefix) = e.strip_suffix('*') {
                name.starts_with(prefix)
            } else if let Some(suffix) = e.strip_prefix('*') {
                name.ends_with(suffix)
            } else {
                name == *e
            }
        })
    }

    /// Refuses `out` when it holds a person's session, or anything this command does not
    /// write; a new or empty folder, or one of this command's runs, is accepted (its
    /// parameters file then decides whether the run is the same). Nothing is written.
    pub fn refuse_foreign(&self, out: &Path) -> Result<(), String> {
        let Ok(entries) = std::fs::read_dir(out) else {
            if out.exists() && !out.is_dir() {
                return Err(format!("{} is a file, not a folder", out.display()));
            }
            return Ok(());
        };
        let mut names: Vec<String> = entries
            .filter_map(Result::ok)
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        let people: Vec<&String> = names
            .iter()
            .filter(|n| {
                let d = out.join(n);
                (d.join("participant.ron").is_file() || d.join("intro").is_dir())
                    && participant_kind(&d) == ParticipantKind::Person
            })
            .collect();
        if !people.is_empty() {
            return Err(format!(
                "{} holds people's sessions ({}); `mbsc {}` writes simulated participants only into a folder of its own, never beside a person's data: choose a new --out",
                out.display(),
                join(&people),
                self.command
            ));
        }
        let foreign: Vec<&String> = names.iter().filter(|n| !self.owns(n)).collect();
        if !foreign.is_empty() {
            return Err(format!(
                "{} holds {} that `mbsc {}` did not write; it writes only into a new or empty folder or one of its own runs: choose a new --out",
                out.display(),
                join(&foreign),
                self.command
            ));
        }
        Ok(())
    }
}

fn join(names: &[&String]) -> String {
    const SHOWN: usize = 5;
    let mut s: Vec<&str> = names.iter().take(SHOWN).map(|n| n.as_str()).collect();
    let more = names.len().saturating_sub(SHOWN);
    let extra = format!("and {more} more");
    if more > 0 {
        s.push(&extra);
    }
    s.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_is_accepted_only_when_new_empty_or_the_commands_own() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        assert!(STUDY_RUN.refuse_foreign(&out).is_ok(), "new");
        std::fs::create_dir(&out).unwrap();
        assert!(STUDY_RUN.refuse_foreign(&out).is_ok(), "empty");
        std::fs::write(out.join("study.ron"), "()").unwrap();
        std::fs::create_dir(out.join("participant-00")).unwrap();
        assert!(STUDY_RUN.refuse_foreign(&out).is_ok(), "its own");
        let e = POWER_RUN.refuse_foreign(&out).unwrap_err();
        assert!(
            e.contains("study.ron") && e.contains("did not write"),
            "{e}"
        );
        // A person's folder: refused by name, whatever else the folder holds.
        std::fs::create_dir_all(out.join("P01/intro")).unwrap();
        let e = STUDY_RUN.refuse_foreign(&out).unwrap_err();
        assert!(e.contains("people's sessions (P01)"), "{e}");
    }
}
