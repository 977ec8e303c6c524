//! How a run's rows reach the disk: [`RunWriter`] creates a run folder and writes its files,
//! as its [`Durability`] says (a person's recording: each tick as it is flown, synced once a
//! second; simulated pilots: a trial at its end). The rows themselves are `log`'s.
use crate::error::{Error, Result};

use super::files::fresh_dir;
use super::lines::{CsvRow, csv_line, header_line};
use super::log::{STARTED_FILE, STEPS_FILE, StepRow, TRIALS_FILE, TrialRow};
use super::outbox::{self, Item, Outbox};
use bevy::platform::time::Instant;
use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// How a writer's rows reach the disk.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Durability {
    /// A person's recording: each tick's row is handed to the operating system as it is
    /// flown (a killed process loses nothing flown), each trial's start goes to
    /// `started.csv` (so a trial cut short by a crash is known whole: seed, phase, start) and
    /// the files are synced to the device at least once every [`SYNC_EVERY`] of flight and
    /// at every trial's end (a power cut loses at most that second).
    Flight,
    /// Simulated pilots: rows are buffered and written when the trial ends (a killed study is
    /// finished by `--resume`, which flies unfinished participants again).
    Batch,
    /// A person's recording in a browser: the rows go to the thread's [`Outbox`] (see
    /// `outbox`), each trial's start at once, its ticks at least every [`SYNC_EVERY`] of
    /// flight, its row at its end; the study server writes them as [`Durability::Flight`].
    Remote,
}

/// A person's recording is synced to the device at least this often while a trial is flown.
pub const SYNC_EVERY: Duration = Duration::from_secs(1);

/// One CSV file written a whole line at a time: a row is serialised to memory first, so what
/// reaches the file is always whole lines, except when the process dies inside a write (the
/// reader drops such a cut last line, with a note).
struct LineFile {
    file: File,
    pending: Vec<u8>,
}

impl LineFile {
    fn create(path: PathBuf, header: &[u8]) -> Result<Self> {
        let mut file = File::create_new(&path).map_err(Error::io("create", &path))?;
        file.write_all(header).map_err(Error::io("write", &path))?;
        Ok(Self {
            file,
            pending: Vec::new(),
        })
    }

    /// Adds a row to what is pending (a row is ~150 bytes).
    fn push<R: CsvRow>(&mut self, r: &R) -> io::Result<()> {
        r.push_line(&mut self.pending)
    }

    /// Hands what is pending to the operating system.
    fn write_out(&mut self) -> io::Result<()> {
        if !self.pending.is_empty() {
            self.file.write_all(&self.pending)?;
            self.pending.clear();
        }
        Ok(())
    }

    fn sync(&mut self) -> io::Result<()> {
        self.write_out()?;
        self.file.sync_data()
    }
}

/// Where a writer's rows go.
enum Store {
    Files {
        steps: LineFile,
        trials: LineFile,
        /// `started.csv`, for [`Durability::Flight`].
        started: Option<LineFile>,
    },
    /// [`Durability::Remote`]: the run folder's name inside the participant's folder, and
    /// whether its `Open` item was sent (with the first trial, so a run that records nothing
    /// leaves nothing on the server).
    Remote {
        outbox: Outbox,
        run: String,
        opened: bool,
    },
}

/// Writes a run's files, as its [`Durability`] says.
pub struct RunWriter {
    dir: PathBuf,
    durability: Durability,
    store: Store,
    last_sync: Instant,
    /// Rows written so far (any file).
    rows: u64,
}

impl RunWriter {
    /// Create `dir` (its parents may exist; `dir` itself must not) and its files, for
    /// simulated pilots ([`Durability::Batch`]).
    pub fn create(dir: &Path) -> Result<Self> {
        Self::create_with(dir, Durability::Batch)
    }

    /// As [`RunWriter::create`], for a person's recording ([`Durability::Flight`]).
    pub fn create_for_person(dir: &Path) -> Result<Self> {
        Self::create_with(dir, Durability::Flight)
    }

    pub fn create_with(dir: &Path, durability: Durability) -> Result<Self> {
        if let Some(outbox) = outbox::installed() {
            return Self::remote(outbox, dir);
        }
        if durability == Durability::Remote {
            return Err(Error::refused(format!(
                "{}: a remote recording needs an outbox (the browser's page installs it)",
                dir.display()
            )));
        }
        if dir.exists() {
            return Err(Error::refused(format!(
                "output folder {} already exists; recorded data is never overwritten, so choose a new folder",
                dir.display()
            )));
        }
        if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
            fs::create_dir_all(parent).map_err(Error::io("create", parent))?;
        }
        fs::create_dir(dir).map_err(Error::io("create output folder", dir))?;
        // Each file gets its header now, so a run stopped before its first trial ends still
        // leaves readable (empty) tables.
        let trial_header = header_line(&TrialRow::<f32>::blank());
        let mut w = Self {
            dir: dir.to_path_buf(),
            durability,
            store: Store::Files {
                steps: LineFile::create(
                    dir.join(STEPS_FILE),
                    &header_line(&StepRow::<f32>::blank()),
                )?,
                trials: LineFile::create(dir.join(TRIALS_FILE), &trial_header)?,
                started: match durability {
                    Durability::Flight => {
                        Some(LineFile::create(dir.join(STARTED_FILE), &trial_header)?)
                    }
                    _ => None,
                },
            },
            last_sync: Instant::now(),
            rows: 0,
        };
        if durability == Durability::Flight {
            w.sync_all().map_err(Error::io("write", dir))?;
        }
        Ok(w)
    }

    /// A person's recording of run folder `dir` (`ID/intro` under the sessions root) sent to
    /// `outbox` ([`Durability::Remote`]).
    pub fn remote(outbox: Outbox, dir: &Path) -> Result<Self> {
        let run = outbox.inside(dir)?;
        // One folder inside the participant's (the server checks its name against the
        // participant folder's: `experiment::participant_folder::check_upload`).
        if run.is_empty() || run.contains(['/', '\\']) || run.starts_with('.') {
            return Err(Error::refused(format!(
                "{}: not a run folder a recording sends",
                dir.display()
            )));
        }
        Ok(Self {
            dir: dir.to_path_buf(),
            durability: Durability::Remote,
            store: Store::Remote {
                outbox,
                run,
                opened: false,
            },
            last_sync: Instant::now(),
            rows: 0,
        })
    }

    /// A person's recording going on in run folder `dir`, which the study server already
    /// holds (a page reloaded mid-part, `session::going_on`): it is not opened again, and its
    /// trials follow those recorded.
    pub fn go_on_remote(dir: &Path) -> Result<Self> {
        let outbox = outbox::installed().ok_or_else(|| {
            Error::config(format!(
                "{}: only a page goes on with a recorded run folder (the study server holds it)",
                dir.display()
            ))
        })?;
        let mut w = Self::remote(outbox, dir)?;
        if let Store::Remote { opened, .. } = &mut w.store {
            *opened = true;
        }
        Ok(w)
    }

    /// A fresh folder under `root` named after the current UTC time (see [`fresh_dir`]), for
    /// the game ([`Durability::Flight`]).
    pub fn create_timestamped(root: &Path, prefix: &str) -> Result<Self> {
        Self::create_for_person(&fresh_dir(root, prefix)?)
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn durability(&self) -> Durability {
        self.durability
    }

    /// Whether no row was written yet (the files hold their headers only).
    pub fn is_empty(&self) -> bool {
        self.rows == 0
    }

    /// Removes the folder this writer created, when it holds nothing but headers; refuses
    /// otherwise (recorded data is never removed).
    pub fn discard_empty(self) -> Result<()> {
        if !self.is_empty() {
            return Err(Error::refused(format!(
                "{} holds recorded trials and is kept",
                self.dir.display()
            )));
        }
        let dir = self.dir.clone();
        if let Store::Remote { .. } = self.store {
            return Ok(());
        }
        drop(self);
        for f in [STEPS_FILE, TRIALS_FILE, STARTED_FILE] {
            let p = dir.join(f);
            if p.exists() {
                fs::remove_file(&p).map_err(Error::io("remove", p))?;
            }
        }
        fs::remove_dir(&dir).map_err(Error::io("remove", dir))
    }

    /// A trial begins: under [`Durability::Flight`], the row `trials.csv` would get were it
    /// aborted goes to `started.csv` at once.
    pub fn begin_trial(&mut self, row: &TrialRow) -> io::Result<()> {
        self.rows += 1;
        match &mut self.store {
            Store::Files { started, .. } => {
                if let Some(s) = started.as_mut() {
                    s.push(row)?;
                    s.sync()?;
                }
            }
            Store::Remote {
                outbox,
                run,
                opened,
            } => {
                if !*opened {
                    outbox.push(Item::Open { run: run.clone() });
                    *opened = true;
                }
                outbox.begin_trial(run, row.clone(), csv_line(row));
                self.last_sync = Instant::now();
            }
        }
        Ok(())
    }

    /// One tick's row.
    pub fn write_step(&mut self, row: &StepRow) -> io::Result<()> {
        self.rows += 1;
        // (The clock is read only where a sync may be due: not for simulated pilots' files.)
        let due = |last: &Instant| last.elapsed() >= SYNC_EVERY;
        match &mut self.store {
            Store::Files { steps, .. } => {
                steps.push(row)?;
                if self.durability == Durability::Flight {
                    steps.write_out()?;
                    if due(&self.last_sync) {
                        steps.file.sync_data()?;
                        self.last_sync = Instant::now();
                    }
                }
            }
            Store::Remote { outbox, .. } => {
                outbox.step(csv_line(row).as_bytes());
                if due(&self.last_sync) {
                    outbox.send_steps();
                    self.last_sync = Instant::now();
                }
            }
        }
        Ok(())
    }

    /// A trial ends: its steps are all out, then its row (so a row on disk always has its
    /// steps), both handed to the operating system and, for a person, synced.
    pub fn end_trial(&mut self, row: &TrialRow) -> io::Result<()> {
        self.rows += 1;
        match &mut self.store {
            Store::Files { steps, trials, .. } => {
                steps.write_out()?;
                trials.push(row)?;
                match self.durability {
                    Durability::Flight => self.sync_all(),
                    _ => trials.write_out(),
                }
            }
            Store::Remote { outbox, .. } => {
                outbox.end_trial(row.trial, csv_line(row));
                Ok(())
            }
        }
    }

    fn sync_all(&mut self) -> io::Result<()> {
        if let Store::Files {
            steps,
            trials,
            started,
        } = &mut self.store
        {
            steps.sync()?;
            trials.sync()?;
            if let Some(s) = started.as_mut() {
                s.sync()?;
            }
        }
        self.last_sync = Instant::now();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn existing_folder_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let err = RunWriter::create(tmp.path()).err().unwrap();
        assert!(err.to_string().contains("already exists"), "{err}");
        let w = RunWriter::create(&tmp.path().join("a/b")).unwrap();
        // Both headers are on disk before any trial, and a header-only file reads as no rows.
        let steps = fs::read_to_string(w.dir().join("steps.csv")).unwrap();
        assert!(
            steps.starts_with("trial,step,x,y,theta,xdot,ydot,thetadot,u1,u2,"),
            "{steps}"
        );
        assert!(steps.ends_with("condition\n"), "{steps}");
        let trials = fs::read_to_string(w.dir().join("trials.csv")).unwrap();
        assert!(
            trials.starts_with("trial,condition,phase,pilot,outcome,ticks,seed,"),
            "{trials}"
        );
        assert!(
            trials.ends_with(
                ",mda_rule,aborted_by,dominant_hand,invert_side_axis,dead_zone,input_device,online_learner,online_samples,online_cut_main,online_cut_side,hidden_seconds,unfocused_seconds,fullscreen_exits\n"
            ),
            "{trials}"
        );
        let rows: Vec<TrialRow<f64>> = csv::Reader::from_path(w.dir().join("trials.csv"))
            .unwrap()
            .deserialize()
            .collect::<Result<_, _>>()
            .unwrap();
        assert!(rows.is_empty());
    }
}
