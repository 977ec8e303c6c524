//! A participant's folder, named in this one place: every writer and reader of one (the game,
//! `mbsc study`, the report, `mbsc fit`, replay, the completeness check and the study server)
//! takes its paths from [`ParticipantFolder`], and the page's uploads are checked against the
//! same names ([`check_upload`]).
//!
//! `ROOT/ID/` (a person's ID, or `participant-07` for simulated participant 7) holds:
//! - `participant.ron`: the record ([`super::ParticipantRecord`]);
//! - `intro/`: training and the data collection;
//! - `nonlinear/`, `linear/`: a variant's session (the blocks, then Online);
//! - `models/`: `individual.ron` (a second fit beside it as `individual-<UTC time>.ron`),
//!   `general.ron`, `expert.ron`;
//! - `free-play-<UTC time>/`: one start of free play;
//! - `intro-interrupted-N/`, `<variant>-interrupted-N/`: a part set aside before "Run protocol"
//!   restarted it (the introduction with the record and the models), which no reader counts.
use crate::error::{Error, Result};

use crate::bookkeeping::files::fresh_dir;
use crate::bookkeeping::outbox::{self, Item, ItemKey};
use crate::config::{Condition, Named, Variant};
use std::path::{Path, PathBuf};

/// The introduction's run folder.
pub const INTRO: &str = "intro";
/// The participant's record.
pub const RECORD: &str = "participant.ron";
/// The models' folder.
const MODELS: &str = "models";
/// A start of free play: `free-play-<UTC time>`.
const FREE_PLAY: &str = "free-play";

/// The parts of a participant's folder a recording writes in the protocol: the introduction
/// and each variant's session.
pub const PARTS: [&str; 3] = [INTRO, "nonlinear", "linear"];

/// The files a page may write once, besides the Individual model's time-stamped names.
pub const FILES: [&str; 4] = [
    RECORD,
    "models/individual.ron",
    "models/general.ron",
    "models/expert.ron",
];

/// Longest participant ID (a longer one is refused, not cut).
pub const MAX_ID_LEN: usize = 24;

/// A participant ID names a folder: 1-24 letters, digits, `-` or `_`, starting with a letter or
/// digit (the game's menu, `mbsc rehearse`, the page and the study server all check it so).
pub fn check_participant_id(id: &str) -> Result<()> {
    if id.is_empty() {
        return Err(Error::config("enter a participant ID first"));
    }
    if id.chars().count() > MAX_ID_LEN {
        return Err(Error::config(format!(
            "a participant ID has at most {MAX_ID_LEN} characters; this one has {} (shorten it: it names the participant's folder)",
            id.chars().count()
        )));
    }
    if !id.chars().next().is_some_and(|c| c.is_ascii_alphanumeric())
        || !id
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        return Err(Error::config(format!(
            "`{id}` is not a usable participant ID: use letters, digits, - and _ (it names a folder)"
        )));
    }
    Ok(())
}

/// One participant's folder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParticipantFolder(PathBuf);

impl ParticipantFolder {
    /// Participant `id`'s folder under `root` (a study's `--out`, the game's sessions root).
    pub fn of(root: &Path, id: &str) -> Self {
        Self(root.join(id))
    }

    /// Simulated participant `q`'s folder under a study's root.
    pub fn simulated(root: &Path, q: usize) -> Self {
        Self::of(root, &simulated_name(q))
    }

    /// The folder at `dir`.
    pub fn at(dir: &Path) -> Self {
        Self(dir.to_path_buf())
    }

    pub fn dir(&self) -> &Path {
        &self.0
    }

    /// `intro/`.
    pub fn intro(&self) -> PathBuf {
        self.0.join(INTRO)
    }

    /// A variant's session.
    pub fn session(&self, v: Variant) -> PathBuf {
        self.0.join(v.as_str())
    }

    /// A part by name (`intro`, `nonlinear`, `linear`).
    pub fn part(&self, part: &str) -> PathBuf {
        self.0.join(part)
    }

    /// `participant.ron`.
    pub fn record(&self) -> PathBuf {
        self.0.join(RECORD)
    }

    /// `models/`.
    pub fn models(&self) -> PathBuf {
        self.0.join(MODELS)
    }

    /// The model condition `c` flew with (`models/individual.ron`, `general.ron`,
    /// `expert.ron`); `None` for a condition without a saved model.
    pub fn model(&self, c: Condition) -> Option<PathBuf> {
        let name = match c {
            Condition::Individual => "individual.ron",
            Condition::General => "general.ron",
            Condition::Expert => "expert.ron",
            Condition::UserOnly | Condition::Online => return None,
        };
        Some(self.models().join(name))
    }

    /// The Individual model's file.
    pub fn individual_model(&self) -> PathBuf {
        self.models().join("individual.ron")
    }

    /// A new folder for one start of free play.
    pub fn free_play(&self) -> Result<PathBuf> {
        fresh_dir(&self.0, FREE_PLAY)
    }

    /// Whether `dir` is a participant's folder: it holds the record or an introduction (a
    /// folder with free play alone is not a participant of a study).
    pub fn is_one(dir: &Path) -> bool {
        dir.join(RECORD).is_file() || dir.join(INTRO).is_dir()
    }

    /// The first free `part-interrupted-N/`, where `part` would be set aside.
    pub fn aside_dir(&self, part: &str) -> PathBuf {
        (1..)
            .map(|n| self.0.join(format!("{part}-interrupted-{n}")))
            .find(|d| !d.exists())
            .expect("a free name")
    }

    /// Moves `part` (and, for the introduction, the participant's models and record) into the
    /// first free `part-interrupted-N/`; returns that folder. In a browser the study server
    /// moves it, the same way, when the page's outbox asks.
    pub fn set_aside(&self, part: &str) -> Result<PathBuf> {
        if let Some(outbox) = outbox::installed() {
            outbox.set_aside(part);
            return Ok(self.0.join(format!("{part}-interrupted")));
        }
        let to = self.aside_dir(part);
        let moved = |name: &str| {
            let from = self.0.join(name);
            std::fs::rename(&from, to.join(name)).map_err(Error::io("move aside", &from))
        };
        std::fs::create_dir_all(&to).map_err(Error::io("create", &to))?;
        moved(part)?;
        if part == INTRO {
            for extra in [MODELS, RECORD] {
                if self.0.join(extra).exists() {
                    moved(extra)?;
                }
            }
        }
        Ok(to)
    }
}

/// The folder name of simulated participant `q`: `participant-07`.
pub fn simulated_name(q: usize) -> String {
    format!("participant-{q:02}")
}

/// `free-play-20261221-233405` or `free-play-20261221-233405-2`; `individual-<stamp>.ron`.
fn is_stamped(name: &str, prefix: &str, suffix: &str) -> bool {
    let Some(rest) = name
        .strip_prefix(prefix)
        .and_then(|r| r.strip_suffix(suffix))
    else {
        return false;
    };
    let (stamp, n) = rest.split_at(rest.len().min(15));
    stamp.len() == 15
        && stamp
            .char_indices()
            .all(|(i, c)| if i == 8 { c == '-' } else { c.is_ascii_digit() })
        && (n.is_empty()
            || n.strip_prefix('-').is_some_and(|d| {
                !d.is_empty() && d.len() <= 3 && d.chars().all(|c| c.is_ascii_digit())
            }))
}

/// Whether `run` names a run folder a page may write: a part, or a free play's folder.
pub fn is_run_name(run: &str) -> bool {
    PARTS.contains(&run) || is_stamped(run, "free-play-", "")
}

/// Whether `path` names a file a page may write once.
pub fn is_file_name(path: &str) -> bool {
    FILES.contains(&path) || is_stamped(path, "models/individual-", ".ron")
}

/// Whether an upload's names stay inside the participant's folder: the run, file and part
/// names a recording writes, nothing else.
pub fn check_upload(item: &Item) -> Result<()> {
    let ok = match item {
        Item::Open { run }
        | Item::Started { run, .. }
        | Item::Steps { run, .. }
        | Item::Trial { run, .. } => is_run_name(run),
        Item::File { path, .. } => is_file_name(path),
        Item::SetAside { part, attempt } => {
            PARTS.contains(&part.as_str())
                && !attempt.is_empty()
                && attempt.len() <= 64
                && attempt
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '-')
        }
    };
    if ok {
        Ok(())
    } else {
        Err(Error::refused(format!(
            "{}: not a name a participant's recording has (a run folder, one of {}, or a part moved aside)",
            item.key(),
            FILES.join(", ")
        )))
    }
}

/// An upload checked to stay inside the participant's folder ([`check_upload`]), with what the
/// store keeps of it: its key, its content's hash and its payload's size.
#[derive(Debug, Clone)]
pub struct CheckedUpload {
    pub item: Item,
    pub key: ItemKey,
    pub hash: String,
    pub bytes: u64,
}

impl CheckedUpload {
    /// `item`, checked; refused if a name would leave the participant's folder.
    pub fn new(item: Item) -> Result<Self> {
        check_upload(&item)?;
        Ok(Self {
            key: item.key(),
            hash: item.hash(),
            bytes: item.payload_bytes(),
            item,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_stay_inside_the_participants_folder() {
        for ok in [
            INTRO,
            "linear",
            "nonlinear",
            "free-play-20261221-233405",
            "free-play-20261221-233405-2",
        ] {
            assert!(is_run_name(ok), "{ok}");
        }
        for bad in [
            "",
            "..",
            "../x",
            "intro/..",
            "free-play-",
            "free-play-2026122a-233405",
            MODELS,
            "/etc",
            "intro-interrupted-1",
        ] {
            assert!(!is_run_name(bad), "{bad}");
        }
        assert!(is_file_name("models/individual-20261221-233405.ron"));
        for bad in [
            "models/../../x.ron",
            "participant.ron/..",
            "models/x.ron",
            "steps.csv",
        ] {
            assert!(!is_file_name(bad), "{bad}");
        }
        let aside = |part: &str, attempt: &str| {
            check_upload(&Item::SetAside {
                part: part.into(),
                attempt: attempt.into(),
            })
        };
        assert!(aside(INTRO, "a1-b2").is_ok());
        assert!(aside(INTRO, "../x").is_err());
        assert!(aside(MODELS, "a").is_err());
    }

    #[test]
    fn a_folder_names_its_paths_and_sets_a_part_aside_whole() {
        let tmp = tempfile::tempdir().unwrap();
        let p = ParticipantFolder::of(tmp.path(), "P01");
        assert_eq!(p.record(), tmp.path().join("P01/participant.ron"));
        assert_eq!(
            p.model(Condition::General),
            Some(tmp.path().join("P01/models/general.ron"))
        );
        assert_eq!(p.model(Condition::Online), None);
        assert_eq!(
            ParticipantFolder::simulated(tmp.path(), 7).dir(),
            tmp.path().join("participant-07")
        );
        assert!(!ParticipantFolder::is_one(p.dir()));
        std::fs::create_dir_all(p.intro()).unwrap();
        std::fs::create_dir_all(p.models()).unwrap();
        std::fs::write(p.record(), "()").unwrap();
        assert!(ParticipantFolder::is_one(p.dir()));
        let to = p.set_aside(INTRO).unwrap();
        assert_eq!(to, tmp.path().join("P01/intro-interrupted-1"));
        assert!(to.join(INTRO).is_dir() && to.join(MODELS).is_dir() && to.join(RECORD).is_file());
        assert!(!ParticipantFolder::is_one(p.dir()));
        assert_eq!(
            p.aside_dir(INTRO),
            tmp.path().join("P01/intro-interrupted-2")
        );
    }
}
