//! A recording that goes to a study server instead of the disk (the game in a browser, where
//! there is no file system): the one definition of what the page sends (`Item`) and of how
//! `mbsc serve` names and checks it (`Item::key`, `Item::check_names`).
//!
//! The game's recording writes through three functions: [`RunWriter`](super::writer) (the
//! run folders' CSV files), `files::write_new_file` (`participant.ron`, the models) and the
//! menu's `set_aside`. When an [`Outbox`] is installed on the thread ([`install`]), each of
//! them puts an [`Item`] in it instead of touching the disk, with the bytes the file would
//! get. The page's script takes the items ([`Outbox::take`]) and uploads them in order;
//! the server applies each to the participant's folder with the native writers, so the
//! folder is the one `mbsc report --in` reads (the names an upload may use are the
//! participant folder's: `experiment::participant_folder::check_upload`). While a trial is flown its ticks leave in
//! chunks of at most [`super::writer::SYNC_EVERY`] of flight, as a person's recording is synced
//! to the disk; when the page is closed, [`Outbox::abort_in_flight`] gives the trial's last
//! ticks and its row as the native game writes it at exit (`aborted`, the program ended).
use crate::error::{Error, Result};

use super::log::{AbortCause, TrialRow};
use crate::state::Outcome;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::sync::{Arc, Mutex};

/// One upload: a piece of a participant's recording. Paths are relative to the participant's
/// folder (`intro`, `nonlinear`, `models/individual.ron`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Item {
    /// A run folder with its (empty) tables: sent before its first trial.
    Open { run: String },
    /// A trial begins: the row `started.csv` gets (a CSV line).
    Started {
        run: String,
        trial: u32,
        row: String,
    },
    /// Ticks `from`, `from + 1`, ... of a trial: lines of `steps.csv`.
    Steps {
        run: String,
        trial: u32,
        from: u32,
        lines: String,
    },
    /// A trial's row of `trials.csv`, once all its ticks are sent.
    Trial {
        run: String,
        trial: u32,
        row: String,
    },
    /// A file written once: `participant.ron`, a model.
    File { path: String, text: String },
    /// A part (`intro`, a variant's folder) moved aside before "Run protocol" restarts it;
    /// `attempt` names the page load that asked, so a repeat is known.
    SetAside { part: String, attempt: String },
}

/// What an upload is, whatever it holds: `open/RUN`, `started/RUN/TRIAL`,
/// `steps/RUN/TRIAL/FROM`, `trial/RUN/TRIAL`, `file/PATH`, `aside/PART/ATTEMPT`. A second
/// upload with the same key is a repeat (acknowledged when its content is the same, refused
/// when it is not). The one grammar of the keys: the page's items make them ([`Item::key`]),
/// and the study server's ledger writes and reads them back (`Display`, `FromStr`).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ItemKey {
    Open { run: String },
    Started { run: String, trial: u32 },
    Steps { run: String, trial: u32, from: u32 },
    Trial { run: String, trial: u32 },
    File { path: String },
    Aside { part: String, attempt: String },
}

impl ItemKey {
    /// The run folder (or the part moved aside) it writes to; `None` for a file.
    pub fn run(&self) -> Option<&str> {
        match self {
            ItemKey::Open { run }
            | ItemKey::Started { run, .. }
            | ItemKey::Steps { run, .. }
            | ItemKey::Trial { run, .. } => Some(run),
            ItemKey::Aside { part, .. } => Some(part),
            ItemKey::File { .. } => None,
        }
    }
}

impl std::fmt::Display for ItemKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ItemKey::Open { run } => write!(f, "open/{run}"),
            ItemKey::Started { run, trial } => write!(f, "started/{run}/{trial}"),
            ItemKey::Steps { run, trial, from } => write!(f, "steps/{run}/{trial}/{from}"),
            ItemKey::Trial { run, trial } => write!(f, "trial/{run}/{trial}"),
            ItemKey::File { path } => write!(f, "file/{path}"),
            ItemKey::Aside { part, attempt } => write!(f, "aside/{part}/{attempt}"),
        }
    }
}

impl std::str::FromStr for ItemKey {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        let bad = || Error::refused(format!("`{s}` is not an upload's key"));
        let n = |t: &str| t.parse::<u32>().map_err(|_| bad());
        let (kind, rest) = s.split_once('/').ok_or_else(bad)?;
        if rest.is_empty() {
            return Err(bad());
        }
        if kind == "file" {
            return Ok(ItemKey::File {
                path: rest.to_string(),
            });
        }
        let f: Vec<&str> = rest.split('/').collect();
        if f.iter().any(|p| p.is_empty()) {
            return Err(bad());
        }
        let run = |r: &str| r.to_string();
        Ok(match (kind, f.as_slice()) {
            ("open", [r]) => ItemKey::Open { run: run(r) },
            ("started", [r, t]) => ItemKey::Started {
                run: run(r),
                trial: n(t)?,
            },
            ("steps", [r, t, from]) => ItemKey::Steps {
                run: run(r),
                trial: n(t)?,
                from: n(from)?,
            },
            ("trial", [r, t]) => ItemKey::Trial {
                run: run(r),
                trial: n(t)?,
            },
            ("aside", [p, a]) => ItemKey::Aside {
                part: run(p),
                attempt: run(a),
            },
            _ => return Err(bad()),
        })
    }
}

impl Item {
    /// What the upload is ([`ItemKey`]).
    pub fn key(&self) -> ItemKey {
        match self {
            Item::Open { run } => ItemKey::Open { run: run.clone() },
            Item::Started { run, trial, .. } => ItemKey::Started {
                run: run.clone(),
                trial: *trial,
            },
            Item::Steps {
                run, trial, from, ..
            } => ItemKey::Steps {
                run: run.clone(),
                trial: *trial,
                from: *from,
            },
            Item::Trial { run, trial, .. } => ItemKey::Trial {
                run: run.clone(),
                trial: *trial,
            },
            Item::File { path, .. } => ItemKey::File { path: path.clone() },
            Item::SetAside { part, attempt } => ItemKey::Aside {
                part: part.clone(),
                attempt: attempt.clone(),
            },
        }
    }

    /// The bytes it writes into the participant's folder (a folder's headers, a move: none).
    pub fn payload_bytes(&self) -> u64 {
        match self {
            Item::Open { .. } | Item::SetAside { .. } => 0,
            Item::Started { row, .. } | Item::Trial { row, .. } => row.len() as u64,
            Item::Steps { lines, .. } => lines.len() as u64,
            Item::File { text, .. } => text.len() as u64,
        }
    }

    /// The content hash a repeat is compared by (BLAKE3 of the item as JSON).
    pub fn hash(&self) -> String {
        let json = serde_json::to_string(self).expect("an item serialises");
        blake3::hash(json.as_bytes()).to_hex().to_string()
    }
}

/// The trial being flown: its start row and the ticks not sent yet.
#[derive(Debug)]
struct InFlight {
    run: String,
    started: TrialRow,
    /// Ticks sent so far.
    sent: u32,
    /// Ticks recorded and not sent (whole CSV lines).
    pending: Vec<u8>,
    pending_ticks: u32,
}

#[derive(Debug, Default)]
struct State {
    queue: Vec<Item>,
    in_flight: Option<InFlight>,
    /// This page load's name (the set-asides it asks for are named by it).
    attempt: String,
    /// The one participant this outbox records (a page records its URL's participant only).
    participant: Option<String>,
    asides: u32,
}

/// The items a recording has made and not yet handed out. Clones share one queue.
#[derive(Debug, Clone, Default)]
pub struct Outbox(Arc<Mutex<State>>);

thread_local! {
    static INSTALLED: RefCell<Option<Outbox>> = const { RefCell::new(None) };
}

/// From now on, the recording made on this thread goes to `outbox` (the browser build does
/// this once, a test per participant's thread).
pub fn install(outbox: Outbox) {
    INSTALLED.with(|o| *o.borrow_mut() = Some(outbox));
}

/// The recording made on this thread goes to the disk again.
pub fn uninstall() {
    INSTALLED.with(|o| *o.borrow_mut() = None);
}

/// The outbox installed on this thread, if any.
pub fn installed() -> Option<Outbox> {
    INSTALLED.with(|o| o.borrow().clone())
}

/// The participant folder's name and the rest of a path the game names under its sessions
/// root ("" in a browser): `P01/intro` -> (`P01`, `intro`).
pub fn split_participant(path: &std::path::Path) -> Result<(String, String)> {
    let text = path.to_string_lossy().replace('\\', "/");
    let text = text.trim_start_matches("./");
    match text.split_once('/') {
        Some((p, rest)) if !p.is_empty() && !rest.is_empty() => Ok((p.into(), rest.into())),
        _ => Err(Error::refused(format!(
            "{}: not a path inside a participant's folder",
            path.display()
        ))),
    }
}

impl Outbox {
    fn state(&self) -> std::sync::MutexGuard<'_, State> {
        // A panic elsewhere while holding the lock leaves whole items: keep going.
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// An outbox for `participant`'s recording in the page load named `attempt` (letters,
    /// digits and `-`).
    pub fn for_participant(participant: &str, attempt: &str) -> Self {
        let o = Self::default();
        {
            let mut s = o.state();
            s.attempt = attempt.to_string();
            s.participant = Some(participant.to_string());
        }
        o
    }

    /// The path's part inside the participant's folder, refusing another participant's.
    pub fn inside(&self, path: &std::path::Path) -> Result<String> {
        let (p, rest) = split_participant(path)?;
        match &self.state().participant {
            Some(me) if *me != p => Err(Error::refused(format!(
                "this page records participant {me}, not {p}"
            ))),
            _ => Ok(rest),
        }
    }

    /// `part` is set aside before a restart.
    pub(crate) fn set_aside(&self, part: &str) {
        let mut s = self.state();
        s.asides += 1;
        let attempt = format!("{}-{}", s.attempt, s.asides);
        s.queue.push(Item::SetAside {
            part: part.into(),
            attempt,
        });
    }

    /// Adds an item.
    pub fn push(&self, item: Item) {
        self.state().queue.push(item);
    }

    /// Hands out every item made so far, oldest first.
    pub fn take(&self) -> Vec<Item> {
        std::mem::take(&mut self.state().queue)
    }

    /// A trial of `run` begins.
    pub(crate) fn begin_trial(&self, run: &str, row: TrialRow, line: String) {
        let mut s = self.state();
        s.queue.push(Item::Started {
            run: run.into(),
            trial: row.trial,
            row: line,
        });
        s.in_flight = Some(InFlight {
            run: run.into(),
            started: row,
            sent: 0,
            pending: Vec::new(),
            pending_ticks: 0,
        });
    }

    /// One tick's line of the trial in flight.
    pub(crate) fn step(&self, line: &[u8]) {
        if let Some(f) = self.state().in_flight.as_mut() {
            f.pending.extend_from_slice(line);
            f.pending_ticks += 1;
        }
    }

    /// The ticks recorded and not sent go out as one item.
    pub(crate) fn send_steps(&self) {
        let mut s = self.state();
        let s = &mut *s;
        if let Some(f) = s.in_flight.as_mut()
            && let Some(item) = f.take_steps()
        {
            s.queue.push(item);
        }
    }

    /// The trial in flight ends with `line` as its row.
    pub(crate) fn end_trial(&self, trial: u32, line: String) {
        let mut s = self.state();
        let s = &mut *s;
        let run = match s.in_flight.take() {
            Some(mut f) => {
                if let Some(item) = f.take_steps() {
                    s.queue.push(item);
                }
                f.run
            }
            None => return,
        };
        s.queue.push(Item::Trial {
            run,
            trial,
            row: line,
        });
    }

    /// The page is closing with a trial in flight: its last ticks, and its row as the native
    /// game writes it when it ends mid-trial (`aborted`, the program ended). Then everything
    /// not handed out yet.
    pub fn abort_in_flight(&self) -> Vec<Item> {
        let mut s = self.state();
        let s = &mut *s;
        if let Some(mut f) = s.in_flight.take() {
            if let Some(item) = f.take_steps() {
                s.queue.push(item);
            }
            let mut row = f.started;
            row.outcome = Outcome::Aborted;
            row.aborted_by = Some(AbortCause::Exit);
            row.ticks = f.sent;
            s.queue.push(Item::Trial {
                run: f.run,
                trial: row.trial,
                row: super::lines::csv_line(&row),
            });
        }
        std::mem::take(&mut s.queue)
    }
}

impl InFlight {
    fn take_steps(&mut self) -> Option<Item> {
        if self.pending_ticks == 0 {
            return None;
        }
        let item = Item::Steps {
            run: self.run.clone(),
            trial: self.started.trial,
            from: self.sent,
            lines: String::from_utf8_lossy(&self.pending).into_owned(),
        };
        self.sent += self.pending_ticks;
        self.pending.clear();
        self.pending_ticks = 0;
        Some(item)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_uploads_key_reads_back_as_it_was_written() {
        let keys = [
            "open/intro",
            "started/nonlinear/12",
            "steps/linear/3/120",
            "trial/free-play-20261221-233405/0",
            "file/models/individual-20261221-233405.ron",
            "aside/intro/a1-b2",
        ];
        for k in keys {
            let key: ItemKey = k.parse().unwrap();
            assert_eq!(key.to_string(), k);
        }
        for bad in [
            "",
            "open",
            "open/",
            "started/intro",
            "steps/intro/x/0",
            "trial/intro/1/2",
            "done/x",
        ] {
            assert!(bad.parse::<ItemKey>().is_err(), "{bad}");
        }
        let item = Item::Steps {
            run: "linear".into(),
            trial: 3,
            from: 120,
            lines: String::new(),
        };
        assert_eq!(item.key(), "steps/linear/3/120".parse().unwrap());
    }

    #[test]
    fn a_closed_page_aborts_the_trial_with_the_ticks_it_flew() {
        let o = Outbox::default();
        let mut row = TrialRow::<f32>::blank();
        row.trial = 3;
        o.begin_trial("linear", row.clone(), "start\n".into());
        o.step(b"a\n");
        o.step(b"b\n");
        o.send_steps();
        o.step(b"c\n");
        let items = o.abort_in_flight();
        assert_eq!(items.len(), 4, "{items:?}");
        assert!(matches!(&items[1], Item::Steps { from: 0, lines, .. } if lines == "a\nb\n"));
        assert!(matches!(&items[2], Item::Steps { from: 2, lines, .. } if lines == "c\n"));
        let Item::Trial { row, trial: 3, .. } = &items[3] else {
            panic!("{items:?}")
        };
        let parsed: TrialRow<f64> = super::super::lines::parse_line(row).unwrap();
        assert_eq!(parsed.outcome, Outcome::Aborted);
        assert_eq!(parsed.aborted_by, Some(AbortCause::Exit));
        assert_eq!(parsed.ticks, 3);
        assert!(o.take().is_empty() && o.abort_in_flight().is_empty());
    }

    #[test]
    fn keys_name_the_upload_and_hashes_its_content() {
        let a = Item::Trial {
            run: "linear".into(),
            trial: 2,
            row: "x\n".into(),
        };
        let b = Item::Trial {
            run: "linear".into(),
            trial: 2,
            row: "y\n".into(),
        };
        assert_eq!(a.key(), b.key());
        assert_ne!(a.hash(), b.hash());
        let json = serde_json::to_string(&a).unwrap();
        assert_eq!(
            json,
            r#"{"kind":"trial","run":"linear","trial":2,"row":"x\n"}"#
        );
    }
}
