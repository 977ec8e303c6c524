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

use crate::bookkeeping::log::{STARTED_FILE, STEPS_FILE, StepRow, TRIALS_FILE, TrialRow};
use crate::bookkeeping::outbox::Item;
use crate::bookkeeping::run_folder::read_run_folder;
use crate::bookkeeping::lines::{parse_line, parse_lines};
use crate::bookkeeping::writer::RunWriter;
use crate::config::SceneConfig;
use crate::experiment::ParticipantRecord;
use crate::learning::model_file::LearnedModel;
use crate::session::menu_model::check_participant_id;
use crate::session::recording;
use super::budget::Budget;
use super::contact::{Contact, Standing};
use super::study::DeviceLimits;
use serde::Serialize;
use super::disk::{append, sync_dir, write_atomic};
use super::refusal::{Refusal, io};
use super::ledger::Ledger;
use std::collections::{BTreeMap, HashMap};
use std::fs::{self, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// The longest upload body the server reads (a second of ticks is ~10 kB).
pub const MAX_BODY: usize = 1 << 20;
/// The most ticks one trial may have (the longest trial the scenes allow, with room).
pub const MAX_TICKS: u32 = 100_000;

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
    pub fn open(data: &Path, scene: SceneConfig, rules: Rules) -> Result<Self, String> {
        let sessions = data.join("sessions");
        let server = data.join("server");
        for d in [
            sessions.clone(),
            server.join("participants"),
            server.join("ledger"),
        ] {
            fs::create_dir_all(&d).map_err(|e| format!("cannot create {}: {e}", d.display()))?;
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
        check_participant_id(id).map_err(|e| Refusal::new(400, e))?;
        match self.contact(id) {
            Some(c) if !c.token.is_empty() && c.token == token => match &c.standing {
                Standing::Taking => Ok(c),
                other => Err(Refusal::new(
                    403,
                    format!("participant {id} has {}: nothing more is recorded", other.label()),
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
    pub fn upload(&self, id: &str, token: &str, items: &[Item]) -> Result<Vec<Applied>, Refusal> {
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
            Err(e) => return Err(io(&path.display().to_string(), e)),
        };
        let mut ledger = Ledger::default();
        let mut open: Option<Vec<String>> = None;
        for line in text.lines() {
            let f: Vec<String> = line.split(',').map(str::to_string).collect();
            match f.first().map(String::as_str) {
                Some("begin") => open = Some(f),
                Some("done") if f.len() >= 4 => {
                    open = None;
                    ledger.note_done(&f[1], &f[2], f[3].parse().unwrap_or(0));
                    // Ledgers older than the bound have no bytes: the files' sizes count.
                    ledger.note_bytes(&f[1], f.get(4).and_then(|b| b.parse().ok()).unwrap_or(0));
                }
                Some("void") => open = None,
                _ => {}
            }
        }
        if let Some(b) = open {
            let dir = recording::participant_dir(&self.sessions, id);
            match (b.get(1), b.get(2), b.get(5)) {
                // A part moved aside (a rename is whole or not done): done if it is gone.
                (Some(key), Some(part), Some(hash))
                    if key.starts_with("aside/") && !dir.join(part).exists() =>
                {
                    self.ledger_line(id, &format!("done,{key},{hash},0,0\n"))?;
                    ledger.note_done(key, hash, 0);
                }
                _ => {
                    self.undo(id, &b)?;
                    self.ledger_line(id, &format!("void,{}\n", b.get(1).map_or("", String::as_str)))?;
                }
            }
        }
        *slot = Some(ledger);
        Ok(())
    }

    /// Undoes a `begin,key,target,length` the server stopped inside.
    fn undo(&self, id: &str, b: &[String]) -> Result<(), Refusal> {
        let (Some(key), Some(target), Some(len)) = (b.get(1), b.get(2), b.get(3)) else {
            return Ok(());
        };
        let dir = recording::participant_dir(&self.sessions, id);
        let path = dir.join(target);
        let len: i64 = len.parse().unwrap_or(-1);
        if key.starts_with("open/") {
            // A folder it began to create: removed if it holds no more than its headers.
            if path.exists()
                && read_run_folder(&path).is_ok_and(|r| r.trials.is_empty())
            {
                fs::remove_dir_all(&path).map_err(|e| io(target, e))?;
            }
        } else if key.starts_with("file/") {
            if len < 0 && path.exists() {
                fs::remove_file(&path).map_err(|e| io(target, e))?;
            }
        } else if key.starts_with("aside/") {
            // Not moved (see `load_ledger`): nothing to undo.
        } else if len >= 0 && path.exists() {
            let f = OpenOptions::new()
                .write(true)
                .open(&path)
                .map_err(|e| io(target, e))?;
            f.set_len(len as u64)
                .and_then(|()| f.sync_all())
                .map_err(|e| io(target, e))?;
        }
        Ok(())
    }

    fn ledger_line(&self, id: &str, line: &str) -> Result<(), Refusal> {
        let path = self.ledger_path(id);
        let mut f = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|e| io(&path.display().to_string(), e))?;
        f.write_all(line.as_bytes())
            .and_then(|()| f.sync_data())
            .map_err(|e| io(&path.display().to_string(), e))
    }

    /// Applies one item (see the module's text).
    fn apply(&self, id: &str, ledger: &mut Ledger, item: &Item) -> Result<Applied, Refusal> {
        item.check_names().map_err(|e| Refusal::new(400, e))?;
        let key = item.key();
        let hash = item.hash();
        match ledger.done.get(&key) {
            Some(h) if *h == hash => return Ok(Applied::Repeat),
            Some(_) => {
                return Err(Refusal::new(
                    409,
                    format!("{key} was uploaded before with other content; recorded data is never overwritten"),
                ));
            }
            None => {}
        }
        self.within_budget(id, ledger, item)?;
        let dir = recording::participant_dir(&self.sessions, id);
        let opened = |run: &str| {
            if ledger.done.contains_key(&format!("open/{run}")) {
                Ok(())
            } else {
                Err(Refusal::new(409, format!("{key}: run {run} was not opened first")))
            }
        };
        let not_ended = |run: &str, trial: u32| {
            if ledger.ended.contains_key(&(run.to_string(), trial)) {
                Err(Refusal::new(409, format!("{key}: trial {trial} of {run} has ended")))
            } else {
                Ok(())
            }
        };
        let bad = |e: String| Refusal::new(422, format!("{key}: {e}"));
        // What it writes: (file inside the participant's folder, bytes, ticks).
        let (target, count) = match item {
            Item::Open { run } => {
                let path = dir.join(run);
                if path.exists() {
                    return Err(Refusal::new(
                        409,
                        format!("{key}: {id}/{run} exists already; recorded data is never overwritten"),
                    ));
                }
                self.begin(id, &key, run, -1, &hash)?;
                RunWriter::create_for_person(&path).map_err(|e| Refusal::new(500, e))?;
                (None, 0)
            }
            Item::Started { run, trial, row } => {
                opened(run)?;
                not_ended(run, *trial)?;
                let r: TrialRow<f64> = parse_line(row).map_err(bad)?;
                if r.trial != *trial {
                    return Err(bad(format!("the row is trial {}'s", r.trial)));
                }
                (Some((format!("{run}/{STARTED_FILE}"), row.as_bytes())), 0)
            }
            Item::Steps {
                run,
                trial,
                from,
                lines,
            } => {
                opened(run)?;
                not_ended(run, *trial)?;
                let have = ledger.ticks.get(&(run.clone(), *trial)).copied().unwrap_or(0);
                if *from != have {
                    return Err(Refusal::new(
                        409,
                        format!("{key}: ticks from {from} sent, the server has {have} of trial {trial}"),
                    ));
                }
                let rows: Vec<StepRow<f64>> = parse_lines(lines).map_err(bad)?;
                for (i, r) in rows.iter().enumerate() {
                    if r.trial != *trial || r.step != from + i as u32 {
                        return Err(bad(format!(
                            "row {} is trial {}'s tick {}, not trial {trial}'s tick {}",
                            i + 1,
                            r.trial,
                            r.step,
                            from + i as u32
                        )));
                    }
                }
                if have as usize + rows.len() > MAX_TICKS as usize {
                    return Err(bad(format!("a trial has at most {MAX_TICKS} ticks")));
                }
                (
                    Some((format!("{run}/{STEPS_FILE}"), lines.as_bytes())),
                    rows.len() as u32,
                )
            }
            Item::Trial { run, trial, row } => {
                opened(run)?;
                not_ended(run, *trial)?;
                let r: TrialRow<f64> = parse_line(row).map_err(bad)?;
                let have = ledger.ticks.get(&(run.clone(), *trial)).copied().unwrap_or(0);
                if r.trial != *trial {
                    return Err(bad(format!("the row is trial {}'s", r.trial)));
                }
                if r.ticks != have {
                    return Err(bad(format!(
                        "the row says {} ticks; the server has {have}",
                        r.ticks
                    )));
                }
                (Some((format!("{run}/{TRIALS_FILE}"), row.as_bytes())), 0)
            }
            Item::File { path, text } => {
                let check = if path == "participant.ron" {
                    ParticipantRecord::parse(text).and_then(|r| {
                        if r.participant.as_deref() == Some(id) {
                            Ok(())
                        } else {
                            Err(format!("it is not participant {id}'s record"))
                        }
                    })
                } else {
                    LearnedModel::from_ron_str(text, path).map(drop)
                };
                check.map_err(bad)?;
                let full = dir.join(path);
                if full.exists() {
                    return Err(Refusal::new(
                        409,
                        format!("{key}: {id}/{path} exists already; recorded data is never overwritten"),
                    ));
                }
                self.begin(id, &key, path, -1, &hash)?;
                crate::bookkeeping::files::write_new_file(&full, text)
                    .map_err(|e| Refusal::new(500, e))?;
                if let Ok(f) = fs::File::open(&full) {
                    let _ = f.sync_all();
                }
                (None, 0)
            }
            Item::SetAside { part, .. } => {
                if !dir.join(part).exists() {
                    return Err(Refusal::new(409, format!("{key}: {id} has no {part} to set aside")));
                }
                self.begin(id, &key, part, -1, &hash)?;
                recording::set_aside(&dir, part).map_err(|e| Refusal::new(500, e))?;
                sync_dir(&dir);
                (None, 0)
            }
        };
        if let Some((file, bytes)) = target {
            let path = dir.join(&file);
            let len = fs::metadata(&path)
                .map_err(|e| Refusal::new(409, format!("{key}: {file}: {e}")))?
                .len();
            self.begin(id, &key, &file, len as i64, &hash)?;
            append(&path, bytes)?;
        }
        let bytes = item.payload_bytes();
        self.ledger_line(id, &format!("done,{key},{hash},{count},{bytes}\n"))?;
        ledger.note_done(&key, &hash, count);
        ledger.note_bytes(&key, bytes);
        Ok(Applied::Written)
    }

    /// Refuses an item that would take the participant past their bound (and notes it for the
    /// status page): a new trial past the trials (422), bytes past the bytes (413).
    fn within_budget(&self, id: &str, ledger: &Ledger, item: &Item) -> Result<(), Refusal> {
        let b = self.rules.budget;
        let over = if matches!(item, Item::Started { .. }) && ledger.started + 1 > b.trials {
            Some(Refusal::new(
                422,
                format!("participant {id} has started {} trials, the most this study's protocol allows (limits.margin)", ledger.started),
            ))
        } else if ledger.bytes + item.payload_bytes() > b.bytes {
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
        write_atomic(
            &self.contact_path(id),
            &ron::to_string(c).expect("a contact serialises"),
        )
    }

    fn begin(&self, id: &str, key: &str, target: &str, len: i64, hash: &str) -> Result<(), Refusal> {
        self.ledger_line(id, &format!("begin,{key},{target},{len},{hash}\n"))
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
