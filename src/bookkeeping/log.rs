//! The run's CSV files: `steps.csv` (one row per tick), `trials.csv` (one row per trial) and,
//! for a person's recording, `started.csv` (one row per trial as it starts).
//!
//! `steps.csv` begins with SPEC section 10's columns, so every tool that reads the study's
//! trajectory format reads it. A run writes into a folder it creates itself: an existing folder
//! is refused, so no recorded data is ever overwritten. How rows reach the disk is the writer's
//! `writer::Durability`; how a folder is read back, damaged or not, is `run_folder`.
use crate::error::{Error, Result};

use crate::config::online::SampleInput;
use crate::config::{AllocationRule, Condition, Hand};
use crate::learning::data::Trajectory;
use crate::state::Outcome;
use crate::state::Phase;
use serde::{Deserialize, Serialize};
use std::path::Path;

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
    /// An Online trial's learner (`online.sample_input`: `raw`, the authors' and the default,
    /// `applied` or `applied-every-tick`); empty under the other conditions and in logs from
    /// before the column.
    #[serde(default, with = "crate::config::log_name::option")]
    pub online_learner: Option<SampleInput>,
    /// The samples the Online learner learned in the trial; and of those, how many pair the
    /// transition with a thrust of the human's that MDA cut on the main and on the side axis
    /// (the raw input fires that engine, the applied control does not: under the `raw`
    /// learner, a sample that names a thrust which never reached the lander).
    /// Empty outside Online and in logs from before the columns.
    #[serde(default)]
    pub online_samples: Option<u32>,
    #[serde(default)]
    pub online_cut_main: Option<u32>,
    #[serde(default)]
    pub online_cut_side: Option<u32>,
    /// On a participant's web page: the seconds the page was hidden during the trial (another
    /// tab, a minimised window) and out of focus (another window in front), and how often
    /// full screen was left. Empty in the lab, for simulated participants, and in logs from
    /// before the columns.
    #[serde(default)]
    pub hidden_seconds: Option<F>,
    #[serde(default)]
    pub unfocused_seconds: Option<F>,
    #[serde(default)]
    pub fullscreen_exits: Option<u32>,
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

/// The files of a run folder.
pub const STEPS_FILE: &str = "steps.csv";
pub const TRIALS_FILE: &str = "trials.csv";
/// A person's recording only: each trial's row as it would be were it aborted, written when
/// it starts (see [`Durability::Flight`]).
pub const STARTED_FILE: &str = "started.csv";

impl<F: Default> StepRow<F> {
    /// A row of zeros (for the header).
    pub fn blank() -> Self {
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
    pub fn blank() -> Self {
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
            online_learner: None,
            online_samples: None,
            online_cut_main: None,
            online_cut_side: None,
            hidden_seconds: None,
            unfocused_seconds: None,
            fullscreen_exits: None,
        }
    }
}

/// Every row of a run file (`steps.csv` or `trials.csv`), each checked whole: a cut or damaged
/// row is named with its line.
pub fn read_rows<R: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<R>> {
    let mut r = csv::Reader::from_path(path).map_err(Error::in_file(path))?;
    r.deserialize()
        .map(|row| row.map_err(Error::in_file(path)))
        .collect()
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
