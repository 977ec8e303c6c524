//! Reading a run folder back (`steps.csv`, `trials.csv` and, for a person's recording,
//! `started.csv`), as every reader does: the report, the completeness check, replay, the
//! game's resume offer and `mbsc fit`.
//!
//! A folder may have been left by a process that was killed, or by a machine that lost power
//! (see `log::Durability`). What it holds is read as it is, never repaired on disk:
//! - a cut last line (the process died inside a write) is left out, with a note;
//! - a trial whose steps reached the disk but whose row did not is given the row `started.csv`
//!   holds for it (or one made from its steps), as `aborted`, recovered after a crash
//!   (`AbortCause::Crash`), with a note.
//!
//! Anything else that does not add up (a row whose steps are not all there, a row that does
//! not parse) is damage, reported as such.
use crate::error::{Error, Result};

use super::log::{AbortCause, STARTED_FILE, STEPS_FILE, StepRow, TRIALS_FILE, TrialRow};
use crate::learning::data::Trajectory;
use crate::state::Outcome;
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;
use std::path::Path;

/// One trial: its row of `trials.csv` (or the recovered one) and its ticks.
#[derive(Debug, Clone)]
pub struct RecordedTrial {
    pub row: TrialRow<f64>,
    pub steps: Vec<StepRow<f64>>,
}

impl RecordedTrial {
    /// Whether its row was made on reading: the trial was cut short by a crash.
    pub fn recovered(&self) -> bool {
        self.row.aborted_by == Some(AbortCause::Crash)
    }

    /// The trial as learning data: the state and the human's input per tick.
    pub fn trajectory(&self) -> Trajectory {
        Trajectory {
            trial: i64::from(self.row.trial),
            x: self
                .steps
                .iter()
                .map(|s| [s.x, s.y, s.theta, s.xdot, s.ydot, s.thetadot])
                .collect(),
            u: self.steps.iter().map(|s| [s.u1, s.u2]).collect(),
        }
    }
}

/// A run folder as read: its trials by number, what was recovered, and what is damaged.
#[derive(Debug, Clone, Default)]
pub struct RunRecord {
    pub trials: Vec<RecordedTrial>,
    /// What the reader did about a folder left by a crash, for people (one line each).
    pub notes: Vec<String>,
    /// What does not add up (rows without all their steps): the folder is damaged.
    pub damage: Vec<String>,
}

impl RunRecord {
    /// The trials the protocol counts (see [`TrialRow::counts`]).
    pub fn counted(&self) -> impl Iterator<Item = &RecordedTrial> {
        self.trials.iter().filter(|t| t.row.counts())
    }

    /// The trials left out of the counts: restarted attempts and those recovered after a
    /// crash.
    pub fn left_out(&self) -> impl Iterator<Item = &RecordedTrial> {
        self.trials.iter().filter(|t| !t.row.counts())
    }

    /// The next free trial number (one past the highest recorded).
    pub fn next_trial(&self) -> u32 {
        self.trials
            .iter()
            .map(|t| t.row.trial + 1)
            .max()
            .unwrap_or(0)
    }

    /// "7 trials", "7 trials, 1 recovered after a crash", for people.
    pub fn describe(&self) -> String {
        let n = self.trials.len();
        let mut s = if n == 1 {
            "1 trial".to_string()
        } else {
            format!("{n} trials")
        };
        let recovered = self.trials.iter().filter(|t| t.recovered()).count();
        if recovered > 0 {
            s.push_str(&format!(", {recovered} recovered after a crash"));
        }
        s
    }
}

/// The rows of one of the folder's files; a cut last line is dropped with a note. A missing
/// `started.csv` (simulated runs, older recordings) is no rows.
fn rows_of<R: DeserializeOwned>(dir: &Path, name: &str, notes: &mut Vec<String>) -> Result<Vec<R>> {
    let path = dir.join(name);
    let mut bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if name == STARTED_FILE && e.kind() == std::io::ErrorKind::NotFound => {
            return Ok(Vec::new());
        }
        Err(e) => return Err(Error::refused(format!("{}: {e}", path.display()))),
    };
    if !bytes.is_empty() && bytes.last() != Some(&b'\n') {
        let keep = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let lines = bytes[..keep].iter().filter(|&&b| b == b'\n').count();
        bytes.truncate(keep);
        notes.push(format!(
            "{}: line {} was cut short (the process ended while writing it) and is left out",
            path.display(),
            lines + 1
        ));
    }
    let mut r = csv::Reader::from_reader(bytes.as_slice());
    r.deserialize()
        .map(|row| row.map_err(|e| Error::parse(path.display(), e)))
        .collect()
}

/// Reads run folder `dir` (see the module's text for what a crash leaves and how it is read).
pub fn read_run_folder(dir: &Path) -> Result<RunRecord> {
    let mut notes = Vec::new();
    let rows: Vec<TrialRow<f64>> = rows_of(dir, TRIALS_FILE, &mut notes)?;
    let started: Vec<TrialRow<f64>> = rows_of(dir, STARTED_FILE, &mut notes)?;
    let mut steps: BTreeMap<u32, Vec<StepRow<f64>>> = BTreeMap::new();
    for s in rows_of::<StepRow<f64>>(dir, STEPS_FILE, &mut notes)? {
        steps.entry(s.trial).or_default().push(s);
    }
    let mut damage = Vec::new();
    let mut trials: BTreeMap<u32, RecordedTrial> = BTreeMap::new();
    for row in rows {
        let s = steps.remove(&row.trial).unwrap_or_default();
        if s.len() != row.ticks as usize {
            damage.push(format!(
                "{}: trial {} has {} of its {} steps",
                dir.display(),
                row.trial,
                s.len(),
                row.ticks
            ));
        }
        trials.insert(row.trial, RecordedTrial { row, steps: s });
    }
    let mut started: BTreeMap<u32, TrialRow<f64>> =
        started.into_iter().map(|r| (r.trial, r)).collect();
    for (index, s) in steps {
        let mut row = started
            .remove(&index)
            .unwrap_or_else(|| row_from_steps(index, &s));
        row.outcome = Outcome::Aborted;
        row.aborted_by = Some(AbortCause::Crash);
        row.ticks = s.len() as u32;
        notes.push(format!(
            "{}: trial {index} has {} recorded ticks but no row in {TRIALS_FILE}: recovered after a crash, as aborted",
            dir.display(),
            s.len()
        ));
        trials.insert(index, RecordedTrial { row, steps: s });
    }
    Ok(RunRecord {
        trials: trials.into_values().collect(),
        notes,
        damage,
    })
}

/// A row for a trial that has steps and nothing else: its number, condition and first state.
fn row_from_steps(index: u32, s: &[StepRow<f64>]) -> TrialRow<f64> {
    let first = &s[0];
    TrialRow {
        trial: index,
        condition: first.condition,
        phase: None,
        pilot: String::new(),
        outcome: Outcome::Aborted,
        ticks: s.len() as u32,
        seed: 0,
        x0: first.x,
        y0: first.y,
        theta0: first.theta,
        xdot0: first.xdot,
        ydot0: first.ydot,
        thetadot0: first.thetadot,
        force_x: 0.0,
        force_y: 0.0,
        mda_rule: None,
        aborted_by: Some(AbortCause::Crash),
        dominant_hand: None,
        invert_side_axis: None,
        dead_zone: None,
        input_device: None,
        online_learner: None,
        online_samples: None,
        online_cut_main: None,
        online_cut_side: None,
        hidden_seconds: None,
        unfocused_seconds: None,
        fullscreen_exits: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bookkeeping::writer::RunWriter;

    const STEP: &str = "0,0.5,0.5,0,0,0,0,1,0,,,1,0,1,1,user-only\n";

    fn folder_with(trials: &str, steps: &str) -> tempfile::TempDir {
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path().join("r");
        drop(RunWriter::create(&d).unwrap());
        let append = |f: &str, text: &str| {
            use std::io::Write;
            let mut file = std::fs::OpenOptions::new()
                .append(true)
                .open(d.join(f))
                .unwrap();
            file.write_all(text.as_bytes()).unwrap();
        };
        append(TRIALS_FILE, trials);
        append(STEPS_FILE, steps);
        tmp
    }

    #[test]
    fn a_cut_last_line_is_left_out_with_a_note() {
        let steps = format!("0,{STEP}0,{}", &STEP[..10]);
        let tmp = folder_with("", &steps);
        let r = read_run_folder(&tmp.path().join("r")).unwrap();
        assert!(r.notes[0].contains("line 3 was cut short"), "{:?}", r.notes);
        // The one whole step is a trial with no row: recovered.
        assert_eq!(r.trials.len(), 1);
        assert!(r.trials[0].recovered());
        assert_eq!(r.trials[0].row.ticks, 1);
        assert_eq!(r.trials[0].row.outcome, Outcome::Aborted);
        assert!(!r.trials[0].row.counts());
        assert!(
            r.notes[1].contains("recovered after a crash"),
            "{:?}",
            r.notes
        );
        assert_eq!(r.describe(), "1 trial, 1 recovered after a crash");
        assert!(r.damage.is_empty());
    }

    #[test]
    fn a_folder_from_before_the_new_columns_reads_as_it_did() {
        // trials.csv as the game wrote it before `aborted_by` and the input settings, with a
        // restart-era `aborted` row: it counts, as it always did.
        let tmp = tempfile::tempdir().unwrap();
        let d = tmp.path().join("old");
        std::fs::create_dir(&d).unwrap();
        std::fs::write(
            d.join(TRIALS_FILE),
            "trial,condition,phase,pilot,outcome,ticks,seed,x0,y0,theta0,xdot0,ydot0,thetadot0,force_x,force_y,mda_rule\n0,user-only,block1,P04,aborted,1,7,0,0,0,0,0,0,0,0,per-axis\n",
        )
        .unwrap();
        std::fs::write(
            d.join(STEPS_FILE),
            format!("trial,step,x,y,theta,xdot,ydot,thetadot,u1,u2,ua1,ua2,applied1,applied2,admitted1,admitted2,condition\n0,{STEP}"),
        )
        .unwrap();
        let r = read_run_folder(&d).unwrap();
        assert!(r.notes.is_empty() && r.damage.is_empty(), "{r:?}");
        assert_eq!(r.trials[0].row.aborted_by, None);
        assert!(r.trials[0].row.counts());
        assert_eq!(r.trials[0].row.dominant_hand, None);
    }

    #[test]
    fn a_row_without_all_its_steps_is_damage() {
        let row = "0,user-only,free,p,success,2,1,0,0,0,0,0,0,0,0,per-axis,,,,,,,,,,,,\n";
        let tmp = folder_with(row, &format!("0,{STEP}"));
        let r = read_run_folder(&tmp.path().join("r")).unwrap();
        assert_eq!(r.damage.len(), 1, "{:?}", r.damage);
        assert!(r.damage[0].contains("trial 0 has 1 of its 2 steps"));
        assert!(r.notes.is_empty());
        assert_eq!(r.next_trial(), 1);
    }
}
