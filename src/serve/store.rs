//! What `mbsc serve` keeps, and how: the participants' folders in the sessions layout (what
//! `mbsc report --in DATA/sessions` reads, written by the native writers), and beside them,
//! under `DATA/server/`, each participant's page token and contacts and a ledger of the
//! uploads applied.
//!
//! An upload is acknowledged only once it is on the device (synced). Each one changes one
//! thing: it appends to one of a run folder's files, creates a run folder or a file, or moves
//! a part aside. The ledger says `begin` (with the file's length) before, and `done` (with the
//! content hash) after; a `begin` with no `done` after it, left by a server that stopped in
//! between, is undone when the participant's ledger is next read (the file cut back to its
//! length, the folder or file it created removed), so the page's retry applies it once.
use crate::error::{Error, Result};

use super::budget::Budget;
use super::contact::{Contact, Standing};
use super::disk::write_atomic;
use super::ledger::{Ledger, Line};
use super::refusal::Refusal;
use super::study::DeviceLimits;
use crate::bookkeeping::outbox::{Item, ItemKey};
use crate::bookkeeping::run_folder::read_run_folder;
use crate::config::SceneConfig;
use crate::experiment::ParticipantFolder;
use crate::experiment::participant_folder::{CheckedUpload, check_participant_id};
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};
use std::fs::{self, OpenOptions};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The longest upload body the server reads (a second of ticks is ~10 kB).
pub const MAX_BODY: usize = 1 << 20;

/// What an upload did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Applied {
    /// Written now.
    Written,
    /// The same upload was applied before: acknowledged, nothing written.
    Repeat,
}

/// What the study file decides for every participant (`serve::study`).
#[derive(Debug, Clone)]
pub struct Rules {
    pub max_participants: u32,
    /// The consent text's hash, when the study asks for consent.
    pub consent_hash: Option<String>,
    pub device: DeviceLimits,
    /// Whether a page may start without a device report (the tests' clients, never a study).
    pub test_options: bool,
    pub budget: Budget,
    /// The Latin square's rows.
    pub rows: usize,
}

/// Everything `mbsc serve` keeps.
pub struct Store {
    pub sessions: PathBuf,
    pub(super) server: PathBuf,
    pub scene: SceneConfig,
    pub rules: Rules,
    /// One lock per participant: their uploads are applied one at a time, others' at once.
    locks: Mutex<HashMap<String, Arc<Mutex<Option<Ledger>>>>>,
    /// Taken while a participant is given a row and a place: arrivals one at a time.
    pub(super) arrivals: Mutex<()>,
}

pub(super) fn now_secs() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

impl Store {
    /// Opens (or creates) the data folder `data`.
    pub fn open(data: &Path, scene: SceneConfig, rules: Rules) -> Result<Self> {
        let sessions = data.join("sessions");
        let server = data.join("server");
        for d in [
            sessions.clone(),
            server.join("participants"),
            server.join("ledger"),
        ] {
            fs::create_dir_all(&d).map_err(Error::io("create", d))?;
        }
        Ok(Self {
            sessions,
            server,
            scene,
            rules,
            locks: Mutex::new(HashMap::new()),
            arrivals: Mutex::new(()),
        })
    }

    pub fn server_dir(&self) -> &Path {
        &self.server
    }

    pub(super) fn contact_path(&self, id: &str) -> PathBuf {
        self.server.join("participants").join(format!("{id}.ron"))
    }

    fn ledger_path(&self, id: &str) -> PathBuf {
        self.server.join("ledger").join(format!("{id}.csv"))
    }

    pub(super) fn lock(&self, id: &str) -> Arc<Mutex<Option<Ledger>>> {
        self.locks
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .entry(id.to_string())
            .or_default()
            .clone()
    }

    /// The participant's record of contact, if the server has one.
    pub fn contact(&self, id: &str) -> Option<Contact> {
        let text = fs::read_to_string(self.contact_path(id)).ok()?;
        ron::from_str(&text).ok()
    }

    /// Every participant the server has heard from, by ID.
    pub fn contacts(&self) -> BTreeMap<String, Contact> {
        let Ok(dir) = fs::read_dir(self.server.join("participants")) else {
            return BTreeMap::new();
        };
        dir.flatten()
            .filter_map(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                let id = name.strip_suffix(".ron")?.to_string();
                Some((id.clone(), self.contact(&id)?))
            })
            .collect()
    }

    /// The token must be `id`'s (an upload for another participant, or before the page
    /// started, is refused).
    fn check_token(&self, id: &str, token: &str) -> Result<Contact, Refusal> {
        check_participant_id(id)?;
        match self.contact(id) {
            Some(c) if !c.token.is_empty() && c.token == token => match &c.standing {
                Standing::Taking => Ok(c),
                other => Err(Refusal::new(
                    403,
                    format!(
                        "participant {id} has {}: nothing more is recorded",
                        other.label()
                    ),
                )),
            },
            Some(_) => Err(Refusal::new(
                403,
                format!("this page's token is not participant {id}'s"),
            )),
            None => Err(Refusal::new(
                403,
                format!("participant {id} has not started: the page starts first"),
            )),
        }
    }

    /// Applies `items` for `id`, in order, each once; stops at the first refusal (what came
    /// before it stays applied, and is acknowledged as a repeat if sent again).
    pub fn upload(
        &self,
        id: &str,
        token: &str,
        items: &[CheckedUpload],
    ) -> Result<Vec<Applied>, Refusal> {
        let contact = self.check_token(id, token)?;
        let lock = self.lock(id);
        let mut guard = lock.lock().unwrap_or_else(|p| p.into_inner());
        self.load_ledger(id, &mut guard)?;
        let ledger = guard.as_mut().expect("loaded");
        let mut out = Vec::with_capacity(items.len());
        for item in items {
            out.push(self.apply(id, ledger, item)?);
        }
        // Re-read: a refusal past the bound noted it meanwhile.
        let c = Contact {
            last_contact: now_secs(),
            ..self.contact(id).unwrap_or(contact)
        };
        self.write_contact(id, &c)?;
        Ok(out)
    }

    /// Reads the participant's ledger once per process, undoing what a stop left half done.
    pub(super) fn load_ledger(&self, id: &str, slot: &mut Option<Ledger>) -> Result<(), Refusal> {
        if slot.is_some() {
            return Ok(());
        }
        let path = self.ledger_path(id);
        let text = match fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
            Err(e) => return Err(Error::io("read", &path)(e).into()),
        };
        let (mut ledger, open) = Ledger::of(&Line::read_all(&text));
        if let Some(Line::Begin {
            key,
            target,
            len,
            hash,
        }) = open
        {
            let dir = ParticipantFolder::of(&self.sessions, id)
                .dir()
                .to_path_buf();
            if matches!(key, ItemKey::Aside { .. }) && !dir.join(&target).exists() {
                // A part moved aside (a rename is whole or not done): done, since it is gone.
                let done = Line::Done {
                    key,
                    hash,
                    ticks: 0,
                    bytes: 0,
                };
                self.ledger_line(id, &done)?;
                if let Line::Done { key, hash, .. } = &done {
                    ledger.note_done(key, hash, 0, 0);
                }
            } else {
                self.undo(&dir, &key, &target, len)?;
                self.ledger_line(id, &Line::Void { key })?;
            }
        }
        *slot = Some(ledger);
        Ok(())
    }

    /// Undoes upload `key`'s change to `target` (inside participant folder `dir`), begun at
    /// `len` bytes (-1: created), that the server stopped inside.
    fn undo(&self, dir: &Path, key: &ItemKey, target: &str, len: i64) -> Result<(), Refusal> {
        let path = dir.join(target);
        match key {
            // A folder it began to create: removed if it holds no more than its headers.
            ItemKey::Open { .. } => {
                if path.exists() && read_run_folder(&path).is_ok_and(|r| r.trials.is_empty()) {
                    fs::remove_dir_all(&path).map_err(Error::io("remove", &path))?;
                }
            }
            ItemKey::File { .. } => {
                if len < 0 && path.exists() {
                    fs::remove_file(&path).map_err(Error::io("remove", &path))?;
                }
            }
            // Not moved (see `load_ledger`): nothing to undo.
            ItemKey::Aside { .. } => {}
            ItemKey::Started { .. } | ItemKey::Steps { .. } | ItemKey::Trial { .. } => {
                if len >= 0 && path.exists() {
                    let f = OpenOptions::new()
                        .write(true)
                        .open(&path)
                        .map_err(Error::io("open", &path))?;
                    f.set_len(len as u64)
                        .and_then(|()| f.sync_all())
                        .map_err(Error::io("cut back", &path))?;
                }
            }
        }
        Ok(())
    }

    fn ledger_line(&self, id: &str, line: &Line) -> Result<(), Refusal> {
        Ok(line.append_to(&self.ledger_path(id))?)
    }

    /// Applies one item (see the module's text): a repeat is acknowledged, a change is checked
    /// against the participant's bound and its kind's rules, then made between the ledger's
    /// `begin` and `done`.
    fn apply(
        &self,
        id: &str,
        ledger: &mut Ledger,
        upload: &CheckedUpload,
    ) -> Result<Applied, Refusal> {
        let CheckedUpload {
            item,
            key,
            hash,
            bytes,
        } = upload;
        match ledger.done.get(key) {
            Some(h) if h == hash => return Ok(Applied::Repeat),
            Some(_) => {
                return Err(Refusal::new(
                    409,
                    format!(
                        "{key} was uploaded before with other content; recorded data is never overwritten"
                    ),
                ));
            }
            None => {}
        }
        self.within_budget(id, ledger, upload)?;
        let change = super::change::Change {
            folder: ParticipantFolder::of(&self.sessions, id),
            ledger_file: self.ledger_path(id),
            id,
            key,
            hash,
            ledger,
        };
        let ticks = match item {
            Item::Open { run } => change.open(run)?,
            Item::Started { run, trial, row } => change.started(run, *trial, row)?,
            Item::Steps {
                run,
                trial,
                from,
                lines,
            } => change.steps(run, *trial, *from, lines)?,
            Item::Trial { run, trial, row } => change.trial(run, *trial, row)?,
            Item::File { path, text } => change.file(path, text)?,
            Item::SetAside { part, .. } => change.set_aside(part)?,
        };
        self.ledger_line(
            id,
            &Line::Done {
                key: key.clone(),
                hash: hash.clone(),
                ticks,
                bytes: *bytes,
            },
        )?;
        ledger.note_done(key, hash, ticks, *bytes);
        Ok(Applied::Written)
    }

    /// Refuses an item that would take the participant past their bound (and notes it for the
    /// status page): a new trial past the trials (422), bytes past the bytes (413).
    fn within_budget(
        &self,
        id: &str,
        ledger: &Ledger,
        upload: &CheckedUpload,
    ) -> Result<(), Refusal> {
        let b = self.rules.budget;
        let over = if matches!(upload.item, Item::Started { .. }) && ledger.started + 1 > b.trials {
            Some(Refusal::new(
                422,
                format!(
                    "participant {id} has started {} trials, the most this study's protocol allows (limits.margin)",
                    ledger.started
                ),
            ))
        } else if ledger.bytes + upload.bytes > b.bytes {
            Some(Refusal::new(
                413,
                format!(
                    "participant {id} has uploaded {} bytes; this upload would pass the {} this study's protocol allows (limits)",
                    ledger.bytes, b.bytes
                ),
            ))
        } else {
            None
        };
        let Some(r) = over else { return Ok(()) };
        if let Some(mut c) = self.contact(id)
            && c.over_budget.is_none()
        {
            c.over_budget = Some(r.why.clone());
            self.write_contact(id, &c)?;
        }
        Err(r)
    }

    pub(super) fn write_contact(&self, id: &str, c: &Contact) -> Result<(), Refusal> {
        Ok(write_atomic(
            &self.contact_path(id),
            &ron::to_string(c).expect("a contact serialises"),
        )?)
    }
}

/// A page load's name: 48 random bits, as hex.
pub fn new_attempt() -> String {
    new_token()[..12].to_string()
}

/// 128 random bits from the operating system, as hex.
pub(super) fn new_token() -> String {
    let v: u128 = rand::random();
    format!("{v:032x}")
}

#[cfg(test)]
mod tests {
    use super::super::disk::append;
    use super::*;
    use crate::bookkeeping::log::STEPS_FILE;
    use crate::bookkeeping::writer::RunWriter;
    use crate::experiment::participant_folder::INTRO;

    fn store(data: &Path) -> Store {
        let rules = Rules {
            max_participants: 10,
            consent_hash: None,
            device: DeviceLimits::default(),
            test_options: true,
            budget: Budget {
                trials: 100,
                bytes: 1 << 30,
            },
            rows: 4,
        };
        Store::open(data, SceneConfig::default(), rules).unwrap()
    }

    #[test]
    fn a_start_after_a_kill_finishes_a_move_aside_and_undoes_a_half_append() {
        let tmp = tempfile::tempdir().unwrap();
        let s = store(tmp.path());
        let p01 = ParticipantFolder::of(&s.sessions, "P01");
        // The server was killed after moving P01's introduction aside, before `done`.
        fs::create_dir_all(p01.aside_dir(INTRO).join(INTRO)).unwrap();
        let aside = "begin,aside/intro/a1,intro,-1,h1\n";
        fs::write(
            s.ledger_path("P01"),
            format!("done,open/intro,h0,0,0\n{aside}"),
        )
        .unwrap();
        let mut slot = None;
        s.load_ledger("P01", &mut slot).unwrap();
        let ledger = slot.unwrap();
        assert_eq!(
            ledger
                .done
                .get(&"aside/intro/a1".parse().unwrap())
                .map(String::as_str),
            Some("h1")
        );
        assert!(
            !ledger.done.contains_key(&"open/intro".parse().unwrap()),
            "the part's uploads are forgotten"
        );
        let text = fs::read_to_string(s.ledger_path("P01")).unwrap();
        assert!(
            text.ends_with(&format!("{aside}done,aside/intro/a1,h1,0,0\n")),
            "{text}"
        );
        // Killed inside an append to P02's steps: cut back to the length noted, and void.
        let p02 = ParticipantFolder::of(&s.sessions, "P02");
        RunWriter::create_for_person(&p02.intro()).unwrap();
        let steps = p02.intro().join(STEPS_FILE);
        let len = fs::metadata(&steps).unwrap().len();
        append(&steps, b"0,0,half a line").unwrap();
        fs::write(
            s.ledger_path("P02"),
            format!("done,open/intro,h0,0,0\nbegin,steps/intro/0/0,intro/{STEPS_FILE},{len},h2\n"),
        )
        .unwrap();
        let mut slot = None;
        s.load_ledger("P02", &mut slot).unwrap();
        assert_eq!(fs::metadata(&steps).unwrap().len(), len);
        assert!(
            fs::read_to_string(s.ledger_path("P02"))
                .unwrap()
                .ends_with("void,steps/intro/0/0\n")
        );
    }
}
