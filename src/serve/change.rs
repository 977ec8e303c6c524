//! One upload's change to a participant's folder (`Store::apply`): each kind of upload checked
//! by its own rules (a run opened first, a trial not ended, ticks numbered on from the server's,
//! a row whose ticks all arrived, a file the participant's own and never there before, a part
//! there to set aside), then made between the ledger's `begin` and `done`.

use super::disk::{append, sync_dir};
use super::ledger::{Ledger, Line};
use super::refusal::Refusal;
use crate::bookkeeping::lines::{parse_line, parse_lines};
use crate::bookkeeping::log::{STARTED_FILE, STEPS_FILE, StepRow, TRIALS_FILE, TrialRow};
use crate::bookkeeping::outbox::ItemKey;
use crate::bookkeeping::writer::RunWriter;
use crate::error::Error;
use crate::experiment::ParticipantFolder;
use crate::experiment::ParticipantRecord;
use crate::experiment::participant_folder::RECORD;
use crate::learning::model_file::LearnedModel;
use std::fs;
use std::path::PathBuf;

/// The most ticks one trial may have (the longest trial the scenes allow, with room).
pub const MAX_TICKS: u32 = 100_000;

/// One upload's change to a participant's folder, checked by its kind's rules and made
/// between the ledger's `begin` and `done` ([`Store::apply`]); each returns the ticks it adds.
pub(super) struct Change<'a> {
    /// The participant's folder.
    pub(super) folder: ParticipantFolder,
    /// Their ledger's file.
    pub(super) ledger_file: PathBuf,
    pub(super) id: &'a str,
    pub(super) key: &'a ItemKey,
    pub(super) hash: &'a str,
    pub(super) ledger: &'a Ledger,
}

impl Change<'_> {
    fn dir(&self) -> PathBuf {
        self.folder.dir().to_path_buf()
    }

    fn begin(&self, target: &str, len: i64) -> Result<(), Refusal> {
        let line = Line::Begin {
            key: self.key.clone(),
            target: target.to_string(),
            len,
            hash: self.hash.to_string(),
        };
        Ok(line.append_to(&self.ledger_file)?)
    }

    fn bad(&self, e: impl std::fmt::Display) -> Refusal {
        Refusal::new(422, format!("{}: {e}", self.key))
    }

    fn opened(&self, run: &str) -> Result<(), Refusal> {
        if self.ledger.done.contains_key(&ItemKey::Open {
            run: run.to_string(),
        }) {
            Ok(())
        } else {
            Err(Refusal::new(
                409,
                format!("{}: run {run} was not opened first", self.key),
            ))
        }
    }

    fn not_ended(&self, run: &str, trial: u32) -> Result<(), Refusal> {
        if self.ledger.ended.contains(&(run.to_string(), trial)) {
            Err(Refusal::new(
                409,
                format!("{}: trial {trial} of {run} has ended", self.key),
            ))
        } else {
            Ok(())
        }
    }

    /// The ticks the server has of trial `trial` of `run`.
    fn ticks_of(&self, run: &str, trial: u32) -> u32 {
        self.ledger
            .ticks
            .get(&(run.to_string(), trial))
            .copied()
            .unwrap_or(0)
    }

    /// Appends `bytes` to the run folder's `file`, its length noted first.
    fn append(&self, run: &str, file: &str, bytes: &[u8]) -> Result<(), Refusal> {
        let target = format!("{run}/{file}");
        let path = self.dir().join(&target);
        let len = fs::metadata(&path)
            .map_err(|e| Refusal::new(409, format!("{}: {target}: {e}", self.key)))?
            .len();
        self.begin(&target, len as i64)?;
        Ok(append(&path, bytes)?)
    }

    /// `rel`, a folder or file this upload creates inside the participant's: refused (409) if
    /// it exists, else begun in the ledger.
    fn create(&self, rel: &str) -> Result<PathBuf, Refusal> {
        let path = self.dir().join(rel);
        if path.exists() {
            return Err(Refusal::new(
                409,
                format!(
                    "{}: {}/{rel} exists already; recorded data is never overwritten",
                    self.key, self.id
                ),
            ));
        }
        self.begin(rel, -1)?;
        Ok(path)
    }

    /// A run folder with its (empty) tables.
    pub(super) fn open(&self, run: &str) -> Result<u32, Refusal> {
        let path = self.create(run)?;
        RunWriter::create_for_person(&path)?;
        Ok(0)
    }

    /// A trial's start: its row of `started.csv`.
    pub(super) fn started(&self, run: &str, trial: u32, row: &str) -> Result<u32, Refusal> {
        self.opened(run)?;
        self.not_ended(run, trial)?;
        let r: TrialRow<f64> = parse_line(row).map_err(|e| self.bad(e))?;
        if r.trial != trial {
            return Err(self.bad(format!("the row is trial {}'s", r.trial)));
        }
        self.append(run, STARTED_FILE, row.as_bytes())?;
        Ok(0)
    }

    /// Ticks `from`, `from + 1`, ... of a trial: lines of `steps.csv`, numbered on from the
    /// ticks the server has.
    pub(super) fn steps(
        &self,
        run: &str,
        trial: u32,
        from: u32,
        lines: &str,
    ) -> Result<u32, Refusal> {
        self.opened(run)?;
        self.not_ended(run, trial)?;
        let have = self.ticks_of(run, trial);
        if from != have {
            return Err(Refusal::new(
                409,
                format!(
                    "{}: ticks from {from} sent, the server has {have} of trial {trial}",
                    self.key
                ),
            ));
        }
        let rows: Vec<StepRow<f64>> = parse_lines(lines).map_err(|e| self.bad(e))?;
        for (i, r) in rows.iter().enumerate() {
            if r.trial != trial || r.step != from + i as u32 {
                return Err(self.bad(format!(
                    "row {} is trial {}'s tick {}, not trial {trial}'s tick {}",
                    i + 1,
                    r.trial,
                    r.step,
                    from + i as u32
                )));
            }
        }
        if have as usize + rows.len() > MAX_TICKS as usize {
            return Err(self.bad(format!("a trial has at most {MAX_TICKS} ticks")));
        }
        self.append(run, STEPS_FILE, lines.as_bytes())?;
        Ok(rows.len() as u32)
    }

    /// A trial's row of `trials.csv`, once the server has all its ticks.
    pub(super) fn trial(&self, run: &str, trial: u32, row: &str) -> Result<u32, Refusal> {
        self.opened(run)?;
        self.not_ended(run, trial)?;
        let r: TrialRow<f64> = parse_line(row).map_err(|e| self.bad(e))?;
        let have = self.ticks_of(run, trial);
        if r.trial != trial {
            return Err(self.bad(format!("the row is trial {}'s", r.trial)));
        }
        if r.ticks != have {
            return Err(self.bad(format!(
                "the row says {} ticks; the server has {have}",
                r.ticks
            )));
        }
        self.append(run, TRIALS_FILE, row.as_bytes())?;
        Ok(0)
    }

    /// A file written once: `participant.ron` (the participant's own), a model.
    pub(super) fn file(&self, path: &str, text: &str) -> Result<u32, Refusal> {
        let check = if path == RECORD {
            ParticipantRecord::parse(text).and_then(|r| {
                if r.participant.as_deref() == Some(self.id) {
                    Ok(())
                } else {
                    Err(Error::refused(format!(
                        "it is not participant {}'s record",
                        self.id
                    )))
                }
            })
        } else {
            LearnedModel::from_ron_str(text, path).map(drop)
        };
        check.map_err(|e| self.bad(e))?;
        let full = self.create(path)?;
        crate::bookkeeping::files::write_new_file(&full, text)?;
        if let Ok(f) = fs::File::open(&full) {
            let _ = f.sync_all();
        }
        Ok(0)
    }

    /// A part moved aside before "Run protocol" restarts it.
    pub(super) fn set_aside(&self, part: &str) -> Result<u32, Refusal> {
        let folder = &self.folder;
        if !folder.part(part).exists() {
            return Err(Refusal::new(
                409,
                format!("{}: {} has no {part} to set aside", self.key, self.id),
            ));
        }
        self.begin(part, -1)?;
        folder.set_aside(part)?;
        sync_dir(folder.dir());
        Ok(0)
    }
}
