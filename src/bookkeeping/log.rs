//! The run's CSV files: `steps.csv` (one row per tick), `trials.csv` (one row per trial) and,
//! for a person's recording, `started.csv` (one row per trial as it starts).
//!
//! `steps.csv` begins with SPEC section 10's columns, so every tool that reads the study's
//! trajectory format reads it. A run writes into a folder it creates itself: an existing folder
//! is refused, so no recorded data is ever overwritten. How rows reach the disk is the writer's
//! [`Durability`]; how a folder is read back, damaged or not, is `run_folder`.

use crate::config::{AllocationRule, Condition, Hand};
use crate::learning::data::Trajectory;
use crate::state::Outcome;
use crate::state::Phase;
use serde::{Deserialize, Serialize};
use std::fs::{self, File};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Why a trial ended as `aborted` (the `aborted_by` column; empty for other outcomes and in
/// logs from before the column).
#[derive(strum::IntoStaticStr, strum::EnumString, strum::VariantArray, strum::Display)]
#[strum(serialize_all = "kebab-case")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum AbortCause {
    /// "Restart trial" in the pause menu: the trial is flown again, and this attempt is left
    /// out of every count the protocol and the paper's analysis make.
    Restart,
    /// "Back to menu" in the pause menu: the session stops here (it is offered for a restart).
    Menu,
    /// The program ended with the trial in flight (a closed window, a signal): its rows were
    /// written by the exit systems.
    Exit,
    /// Never written: a reader gives this to a trial whose steps reached the disk but whose
    /// row did not (the process was killed, or the machine lost power), recovered after a
    /// crash. Left out of the counts, as the protocol never counted it.
    Crash,
}

impl crate::config::Named for AbortCause {}

impl AbortCause {
    /// For people: "restarted", "recovered after a crash", ...
    pub fn label(self) -> &'static str {
        match self {
            AbortCause::Restart => "restarted (flown again)",
            AbortCause::Menu => "stopped from the pause menu",
            AbortCause::Exit => "the program ended",
            AbortCause::Crash => "recovered after a crash",
        }
    }
}

/// What `trials.csv` records of a person's input settings for each trial (SPEC 4): empty for
/// simulated pilots.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InputRecord {
    pub dominant_hand: Option<Hand>,
    pub invert_side_axis: Option<bool>,
    pub dead_zone: Option<f64>,
}

impl InputRecord {
    /// The mapping in force.
    pub fn of(cfg: &crate::config::InputConfig) -> Self {
        Self {
            dominant_hand: Some(cfg.dominant_hand),
            invert_side_axis: Some(cfg.invert_side_axis),
            dead_zone: Some(cfg.dead_zone),
        }
    }
}

/// One tick: the goal-relative state at the tick, the human's input, then what the autonomy
/// wanted, what was applied, which axes MDA admitted, and the condition. It begins with SPEC
/// section 10's columns (`learning::data::TRAJECTORY_COLUMNS`). `F` is `f32` as written;
/// tools read it back as `f64`, so the text's numbers are taken exactly as written.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct StepRow<F = f32> {
    pub trial: u32,
    pub step: u32,
    pub x: F,
    pub y: F,
    pub theta: F,
    pub xdot: F,
    pub ydot: F,
    pub thetadot: F,
    pub u1: F,
    pub u2: F,
    /// The autonomy's control (empty under User Only).
    pub ua1: Option<F>,
    pub ua2: Option<F>,
    /// The control that reached the engines.
    pub applied1: F,
    pub applied2: F,
    /// 1 when the human's input on that axis was let through.
    pub admitted1: u8,
    pub admitted2: u8,
    #[serde(with = "crate::config::log_name")]
    pub condition: Condition,
}

/// One trial: how it started and how it ended.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct TrialRow<F = f32> {
    pub trial: u32,
    #[serde(with = "crate::config::log_name")]
    pub condition: Condition,
    /// The protocol phase (`training`, `data`, `block1`..`block4`, `online`), or `free`.
    #[serde(with = "crate::state::phase_column")]
    pub phase: Option<Phase>,
    pub pilot: String,
    pub outcome: Outcome,
    /// Recorded ticks (rows of `steps.csv`).
    pub ticks: u32,
    pub seed: u64,
    /// The first recorded state (after the start push).
    pub x0: F,
    pub y0: F,
    pub theta0: F,
    pub xdot0: F,
    pub ydot0: F,
    pub thetadot0: F,
    /// The start force of the first step, N.
    pub force_x: F,
    pub force_y: F,
    /// The MDA rule the trial was flown under (SPEC 7: `per-axis`, the default, or
    /// `inner-product`); it matters only where an autonomy runs. Empty in logs from before
    /// the column existed.
    #[serde(default, with = "crate::config::log_name::option")]
    pub mda_rule: Option<AllocationRule>,
    /// Why an `aborted` trial was (see [`AbortCause`]); empty otherwise.
    #[serde(default, with = "crate::config::log_name::option")]
    pub aborted_by: Option<AbortCause>,
    /// The person's input settings during the trial (SPEC 4); empty for simulated pilots and
    /// in logs from before the columns.
    #[serde(default, with = "hand_column")]
    pub dominant_hand: Option<Hand>,
    #[serde(default)]
    pub invert_side_axis: Option<bool>,
    #[serde(default)]
    pub dead_zone: Option<F>,
    /// What gave the human's input during the trial: `gamepad`, `keyboard`, both joined by
    /// `+`, `script` (a scripted pilot in the game), or `none` (nothing was pressed); empty
    /// for simulated pilots.
    #[serde(default)]
    pub input_device: Option<String>,
}

impl<F> TrialRow<F> {
    /// Whether the protocol and the paper's analysis count this trial: every trial but a
    /// restarted attempt (flown again) and one recovered after a crash (the protocol never
    /// heard of it). An `aborted` row from before the `aborted_by` column counts, as it did.
    pub fn counts(&self) -> bool {
        !matches!(
            self.aborted_by,
            Some(AbortCause::Restart | AbortCause::Crash)
        )
    }
}

/// The `dominant_hand` column: `left`, `right` or empty.
mod hand_column {
    use crate::config::Hand;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(h: &Option<Hand>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(match h {
            Some(Hand::Left) => "left",
            Some(Hand::Right) => "right",
            None => "",
        })
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Hand>, D::Error> {
        match Option::<String>::deserialize(d)?.as_deref().unwrap_or("") {
            "" => Ok(None),
            "left" => Ok(Some(Hand::Left)),
            "right" => Ok(Some(Hand::Right)),
            other => Err(serde::de::Error::custom(format!(
                "`{other}` is not a hand (left or right)"
            ))),
        }
    }
}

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
}

/// The serialising buffer of one row (a longer row is written in pieces into memory).
const ROW_BUFFER: usize = 512;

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
    fn create(path: PathBuf, header: &[u8]) -> Result<Self, String> {
        let mut file = File::create_new(&path)
            .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        file.write_all(header)
            .map_err(|e| format!("writing {}: {e}", path.display()))?;
        Ok(Self {
            file,
            pending: Vec::new(),
        })
    }

    /// Adds a row to what is pending (a small writer per row: a row is ~150 bytes).
    fn push<R: Serialize>(&mut self, r: &R) -> io::Result<()> {
        let mut w = csv::WriterBuilder::new()
            .has_headers(false)
            .buffer_capacity(ROW_BUFFER)
            .from_writer(&mut self.pending);
        w.serialize(r)?;
        w.flush()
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

/// Writes a run's files, as its [`Durability`] says.
pub struct RunWriter {
    dir: PathBuf,
    durability: Durability,
    steps: LineFile,
    trials: LineFile,
    /// `started.csv`, for [`Durability::Flight`].
    started: Option<LineFile>,
    last_sync: Instant,
    /// Rows written so far (any file).
    rows: u64,
}

impl RunWriter {
    /// Create `dir` (its parents may exist; `dir` itself must not) and its files, for
    /// simulated pilots ([`Durability::Batch`]).
    pub fn create(dir: &Path) -> Result<Self, String> {
        Self::create_with(dir, Durability::Batch)
    }

    /// As [`RunWriter::create`], for a person's recording ([`Durability::Flight`]).
    pub fn create_for_person(dir: &Path) -> Result<Self, String> {
        Self::create_with(dir, Durability::Flight)
    }

    pub fn create_with(dir: &Path, durability: Durability) -> Result<Self, String> {
        if dir.exists() {
            return Err(format!(
                "output folder {} already exists; recorded data is never overwritten, so choose a new folder",
                dir.display()
            ));
        }
        if let Some(parent) = dir.parent().filter(|p| !p.as_os_str().is_empty()) {
            fs::create_dir_all(parent)
                .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
        }
        fs::create_dir(dir)
            .map_err(|e| format!("cannot create output folder {}: {e}", dir.display()))?;
        // Each file gets its header now, so a run stopped before its first trial ends still
        // leaves readable (empty) tables.
        let trial_header = header_line(&TrialRow::<f32>::blank());
        let mut w = Self {
            dir: dir.to_path_buf(),
            durability,
            steps: LineFile::create(dir.join(STEPS_FILE), &header_line(&StepRow::<f32>::blank()))?,
            trials: LineFile::create(dir.join(TRIALS_FILE), &trial_header)?,
            started: match durability {
                Durability::Flight => {
                    Some(LineFile::create(dir.join(STARTED_FILE), &trial_header)?)
                }
                Durability::Batch => None,
            },
            last_sync: Instant::now(),
            rows: 0,
        };
        if durability == Durability::Flight {
            w.sync_all()
                .map_err(|e| format!("writing {}: {e}", dir.display()))?;
        }
        Ok(w)
    }

    /// A fresh folder under `root` named after the current UTC time (see [`fresh_dir`]), for
    /// the game ([`Durability::Flight`]).
    pub fn create_timestamped(root: &Path, prefix: &str) -> Result<Self, String> {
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
    pub fn discard_empty(self) -> Result<(), String> {
        if !self.is_empty() {
            return Err(format!(
                "{} holds recorded trials and is kept",
                self.dir.display()
            ));
        }
        let dir = self.dir.clone();
        drop(self);
        for f in [STEPS_FILE, TRIALS_FILE, STARTED_FILE] {
            let p = dir.join(f);
            if p.exists() {
                fs::remove_file(&p).map_err(|e| format!("cannot remove {}: {e}", p.display()))?;
            }
        }
        fs::remove_dir(&dir).map_err(|e| format!("cannot remove {}: {e}", dir.display()))
    }

    /// A trial begins: under [`Durability::Flight`], the row `trials.csv` would get were it
    /// aborted goes to `started.csv` at once.
    pub fn begin_trial(&mut self, row: &TrialRow) -> io::Result<()> {
        self.rows += 1;
        if let Some(s) = self.started.as_mut() {
            s.push(row)?;
            s.sync()?;
        }
        Ok(())
    }

    /// One tick's row.
    pub fn write_step(&mut self, row: &StepRow) -> io::Result<()> {
        self.rows += 1;
        self.steps.push(row)?;
        if self.durability == Durability::Flight {
            self.steps.write_out()?;
            if self.last_sync.elapsed() >= SYNC_EVERY {
                self.steps.file.sync_data()?;
                self.last_sync = Instant::now();
            }
        }
        Ok(())
    }

    /// A trial ends: its steps are all out, then its row (so a row on disk always has its
    /// steps), both handed to the operating system and, for a person, synced.
    pub fn end_trial(&mut self, row: &TrialRow) -> io::Result<()> {
        self.rows += 1;
        self.steps.write_out()?;
        self.trials.push(row)?;
        match self.durability {
            Durability::Batch => self.trials.write_out(),
            Durability::Flight => self.sync_all(),
        }
    }

    /// Append a finished trial whole: its rows, then its summary.
    pub fn write_trial(&mut self, rows: &[StepRow], trial: &TrialRow) -> io::Result<()> {
        for r in rows {
            self.steps.push(r)?;
        }
        self.end_trial(trial)
    }

    fn sync_all(&mut self) -> io::Result<()> {
        self.steps.sync()?;
        self.trials.sync()?;
        if let Some(s) = self.started.as_mut() {
            s.sync()?;
        }
        self.last_sync = Instant::now();
        Ok(())
    }
}

/// The files of a run folder.
pub const STEPS_FILE: &str = "steps.csv";
pub const TRIALS_FILE: &str = "trials.csv";
/// A person's recording only: each trial's row as it would be were it aborted, written when
/// it starts (see [`Durability::Flight`]).
pub const STARTED_FILE: &str = "started.csv";

/// The CSV header line of a row type: its serde field names, as `csv` writes them before the
/// first row.
fn header_line<R: Serialize>(blank: &R) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.serialize(blank).expect("a row serialises to memory");
    let bytes = w.into_inner().expect("an in-memory writer flushes");
    let end = bytes
        .iter()
        .position(|&b| b == b'\n')
        .map_or(bytes.len(), |i| i + 1);
    bytes[..end].to_vec()
}

impl<F: Default> StepRow<F> {
    /// A row of zeros (for the header).
    fn blank() -> Self {
        Self {
            trial: 0,
            step: 0,
            x: F::default(),
            y: F::default(),
            theta: F::default(),
            xdot: F::default(),
            ydot: F::default(),
            thetadot: F::default(),
            u1: F::default(),
            u2: F::default(),
            ua1: None,
            ua2: None,
            applied1: F::default(),
            applied2: F::default(),
            admitted1: 0,
            admitted2: 0,
            condition: Condition::UserOnly,
        }
    }
}

impl<F: Default> TrialRow<F> {
    /// A row of zeros (for the header).
    fn blank() -> Self {
        Self {
            trial: 0,
            condition: Condition::UserOnly,
            phase: None,
            pilot: String::new(),
            outcome: Outcome::Aborted,
            ticks: 0,
            seed: 0,
            x0: F::default(),
            y0: F::default(),
            theta0: F::default(),
            xdot0: F::default(),
            ydot0: F::default(),
            thetadot0: F::default(),
            force_x: F::default(),
            force_y: F::default(),
            mda_rule: None,
            aborted_by: None,
            dominant_hand: None,
            invert_side_axis: None,
            dead_zone: None,
            input_device: None,
        }
    }
}

/// Every row of a run file (`steps.csv` or `trials.csv`), each checked whole: a cut or damaged
/// row is named with its line.
pub fn read_rows<R: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<R>, String> {
    let mut r = csv::Reader::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    r.deserialize()
        .map(|row| row.map_err(|e| format!("{}: {e}", path.display())))
        .collect()
}

/// The prefix of a claim's temporary file, beside the parameters file it becomes.
pub const CLAIM_PREFIX: &str = ".claim-";

/// Creates `path` holding `text` in one step, or says it exists: the text goes to a temporary
/// file first, which is then linked to `path` (a link never replaces a file), so a reader
/// never sees `path` half-written, and of processes racing to create it exactly one does.
fn create_whole(path: &Path, text: &str) -> io::Result<bool> {
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = path
        .file_name()
        .map_or_else(String::new, |f| f.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!("{CLAIM_PREFIX}{name}-{}-{n}", std::process::id()));
    let mut f = File::create_new(&tmp)?;
    let written = f.write_all(text.as_bytes()).and_then(|()| f.sync_data());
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
pub fn claim_parameters<T: Serialize>(path: &Path, value: &T, other: &str) -> Result<(), String> {
    let text =
        ron::ser::to_string_pretty(value, ron::ser::PrettyConfig::default().struct_names(false))
            .map_err(|e| e.to_string())?;
    let old = match fs::read_to_string(path) {
        Ok(old) => old,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                fs::create_dir_all(dir)
                    .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
            }
            match create_whole(path, &text) {
                Ok(true) => return Ok(()),
                // Another process created it first: compare with what it wrote.
                Ok(false) => fs::read_to_string(path)
                    .map_err(|e| format!("cannot read {}: {e}", path.display()))?,
                Err(e) => return Err(format!("cannot create {}: {e}", path.display())),
            }
        }
        Err(e) => return Err(format!("cannot read {}: {e}", path.display())),
    };
    match old {
        old if old == text => Ok(()),
        old => Err(format!(
            "{} holds {other}, and recorded data is never overwritten: resume it with the same ones, or choose a new --out (first difference: {})",
            path.parent().unwrap_or(path).display(),
            first_difference(
                &old,
                &text,
                &path
                    .file_name()
                    .map_or(String::new(), |n| n.to_string_lossy().into_owned())
            )
        )),
    }
}

/// The first field in which two pretty-printed RON texts differ, by its dotted path, with both
/// values: "`scene.trial.timeout_ticks` is None in study.ron, Some(600) now".
pub fn first_difference(old: &str, new: &str, file: &str) -> String {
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

/// Writes `text` to a file that must not exist yet (its folder is created if needed): model
/// files, reports and participant files are never written over.
pub fn write_new_file(path: &Path, text: &str) -> Result<(), String> {
    use std::io::Write;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    let mut f = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    f.write_all(text.as_bytes())
        .map_err(|e| format!("writing {}: {e}", path.display()))
}

/// A trial's logged rows as a trajectory (state and human input per tick).
pub fn trajectory(rows: &[StepRow]) -> Trajectory {
    Trajectory {
        trial: rows.first().map_or(0, |r| i64::from(r.trial)),
        x: rows
            .iter()
            .map(|r| [r.x, r.y, r.theta, r.xdot, r.ydot, r.thetadot].map(f64::from))
            .collect(),
        u: rows
            .iter()
            .map(|r| [f64::from(r.u1), f64::from(r.u2)])
            .collect(),
    }
}

/// A folder name under `root` that does not exist yet, after the current UTC time:
/// `<prefix>-20261212-063405`, with `-2`, `-3`, ... if that exists.
pub fn fresh_dir(root: &Path, prefix: &str) -> Result<PathBuf, String> {
    let stamp = utc_stamp(std::time::SystemTime::now());
    (1..1000)
        .map(|n| {
            root.join(if n == 1 {
                format!("{prefix}-{stamp}")
            } else {
                format!("{prefix}-{stamp}-{n}")
            })
        })
        .find(|p| !p.exists())
        .ok_or_else(|| format!("no free folder name under {}", root.display()))
}

/// `YYYYmmdd-HHMMSS` in UTC (a time before 1970 or past jiff's range reads as 1970).
pub fn utc_stamp(t: std::time::SystemTime) -> String {
    jiff::Timestamp::try_from(t)
        .unwrap_or(jiff::Timestamp::UNIX_EPOCH)
        .strftime("%Y%m%d-%H%M%S")
        .to_string()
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
            let results: Vec<Result<(), String>> = std::thread::scope(|s| {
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
                    assert!(e.contains("first difference"), "round {round}: {e}");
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

    #[test]
    fn stamp_of_a_known_time() {
        let t = std::time::UNIX_EPOCH + std::time::Duration::from_secs(1_797_057_245);
        assert_eq!(utc_stamp(t), "20261212-063405");
        assert_eq!(utc_stamp(std::time::UNIX_EPOCH), "19700101-000000");
    }

    #[test]
    fn existing_folder_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let err = RunWriter::create(tmp.path()).err().unwrap();
        assert!(err.contains("already exists"), "{err}");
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
                ",mda_rule,aborted_by,dominant_hand,invert_side_axis,dead_zone,input_device\n"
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
