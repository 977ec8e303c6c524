//! The tick's shared state, in one place below every stage, so that stages import it downward
//! only: the scene (a resource, shared by every lander of an App) and each lander's tick state
//! (components of its [`crate::lander::Lander`] entity), which each set of
//! [`crate::schedule::TickSet`] writes and the next sets read.
//!
//! | state | written by | read by |
//! | --- | --- | --- |
//! | [`Scene`] (resource) | the app, at start | every stage |
//! | [`ActiveCondition`], [`ActiveVariant`] | the menu, the protocol follower | `Condition` (installs the planner), `Bookkeeping` |
//! | [`TrialState`] (with [`TrialPhase`], [`Outcome`]) | `Reset`, `Bookkeeping` | every stage |
//! | [`TrialStart`] | `Reset` | `Engines` (the start push), `Bookkeeping` |
//! | [`PilotCommand`] | `Input` | `Allocation`, `Learning`, `Bookkeeping` |
//! | [`AutonomyCommand`] | `Autonomy` | `Allocation`, `Bookkeeping` |
//! | [`ArbitrationCandidates`] | `Autonomy` (under the `arbitration` rule) | `Allocation` |
//! | [`PlanPreview`] | `Autonomy` (when the window wants it) | the window only |
//! | [`AppliedCommand`] | `Allocation` | `Engines`, `Learning`, `Bookkeeping` |
//! | [`Observation`] (with [`Contacts`]) | `Reset`, `Observe` | `Input`, `Autonomy`, `Learning`, `Bookkeeping` |
//! | [`OnlineSamples`] | `Learning` (the Online learner) | `Bookkeeping` |

use crate::config::{Condition, SceneConfig, Variant};
use crate::seed;
use bevy::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A point or vector in the plane, m.
pub type V2 = [f64; 2];

/// The scene in force, as a resource.
#[derive(Resource, Debug, Clone, Deref)]
pub struct Scene(pub SceneConfig);

/// The condition the lander's current trial runs under.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ActiveCondition(pub Condition);

/// The variant the conditions install (nonlinear: 25 functions + SAC; linear: 9 + LQR).
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ActiveVariant(pub Variant);

/// Where the current trial is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TrialPhase {
    /// A new world is spawned at the start of the next tick.
    #[default]
    Spawn,
    /// The first tick: the start force pushes, no input, nothing recorded.
    Kick,
    /// Recorded ticks under the pilot's control.
    Flying,
    /// The run's last trial has ended.
    Done,
}

/// The trial counter and the run's tally.
#[derive(Component, Debug, Clone, PartialEq)]
pub struct TrialState {
    pub run_seed: u64,
    /// Index of the current trial (0-based).
    pub index: u32,
    /// The current trial's seed (from the run seed and the index).
    pub seed: u64,
    pub phase: TrialPhase,
    /// Recorded ticks of the current trial so far.
    pub step: u32,
    /// Stop after this many trials (`None`: until the program stops).
    pub max_trials: Option<u32>,
    pub last_outcome: Option<Outcome>,
    pub counts: BTreeMap<Outcome, u32>,
    pub trials_done: u32,
    /// Recorded ticks over the whole run.
    pub total_ticks: u64,
    /// The first recorded state of the current trial.
    pub first_state: [f64; 6],
}

impl TrialState {
    pub fn new(run_seed: u64, max_trials: Option<u32>) -> Self {
        Self::starting_at(run_seed, 0, max_trials)
    }

    /// A run whose first trial is number `first` (its seed that trial's): the conditions after
    /// an introduction are numbered on from it.
    pub fn starting_at(run_seed: u64, first: u32, max_trials: Option<u32>) -> Self {
        Self {
            run_seed,
            index: first,
            seed: seed::trial_seed(run_seed, first),
            phase: if max_trials == Some(0) {
                TrialPhase::Done
            } else {
                TrialPhase::Spawn
            },
            step: 0,
            max_trials,
            last_outcome: None,
            counts: BTreeMap::new(),
            trials_done: 0,
            total_ticks: 0,
            first_state: [0.0; 6],
        }
    }

    /// Successes so far.
    pub fn successes(&self) -> u32 {
        self.counts.get(&Outcome::Success).copied().unwrap_or(0)
    }

    /// Abandon the current trial and start a new one at the next tick (same index and seed).
    pub fn restart(&mut self) {
        if self.phase != TrialPhase::Done {
            self.phase = TrialPhase::Spawn;
            self.step = 0;
        }
    }
}

/// The end of a trial.
#[derive(strum::IntoStaticStr, strum::EnumString, strum::VariantArray, strum::Display)]
#[strum(serialize_all = "snake_case")]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Inside the goal, slow and upright.
    Success,
    /// The hull touched the terrain.
    Crash,
    /// A leg touched the terrain (the authors' code ends the trial on any leg contact).
    LegContact,
    /// The lander left the world to the left or the right.
    OutOfBounds,
    /// The optional tick limit ran out (not in the study).
    Timeout,
    /// The program stopped during the trial (the rows are kept).
    Aborted,
}

impl crate::config::Named for Outcome {}

/// Contacts with the terrain after a physics step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Contacts {
    pub hull: bool,
    pub leg: bool,
}

/// How the current trial started.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct TrialStart(pub StartDraw);

/// How a trial starts: hull pose and the force that acts during its first step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartDraw {
    pub position: V2,
    pub angle: f64,
    pub force: V2,
}

/// `x = [px - gx, py - gy, angle, vx, vy, angular velocity]` now (`x`) and one tick before
/// (`prev`), with the contacts of the last step. The angle is continuous, as Box2D's is: it
/// is unwrapped from Rapier's rotation tick by tick.
#[derive(Component, Debug, Clone, Copy, PartialEq, Default)]
pub struct Observation {
    pub x: [f64; 6],
    pub prev: [f64; 6],
    pub contacts: Contacts,
}

impl Observation {
    /// The state of a freshly spawned lander, at rest.
    pub fn reset_to(&mut self, scene: &SceneConfig, start: &StartDraw) {
        let g = scene.goal.position;
        self.x = [
            start.position[0] - g.0,
            start.position[1] - g.1,
            start.angle,
            0.0,
            0.0,
            0.0,
        ];
        self.prev = self.x;
        self.contacts = Contacts::default();
    }
}

/// Where the current command came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum InputSource {
    #[default]
    None,
    Gamepad,
    Keyboard,
    Script,
}

/// The human's command `u_h = [main, side]`, each in [-1, 1]: every pilot writes it, the
/// allocation reads it.
#[derive(Component, Debug, Clone, Copy, PartialEq, Default)]
pub struct PilotCommand {
    pub u: [f64; 2],
    pub source: InputSource,
}
impl PilotCommand {
    /// Store a command, clamped to [-1, 1] with NaN read as 0.
    pub fn set(&mut self, u: [f64; 2], source: InputSource) {
        let clean = |v: f64| {
            if v.is_finite() {
                v.clamp(-1.0, 1.0)
            } else {
                0.0
            }
        };
        self.u = [clean(u[0]), clean(u[1])];
        self.source = source;
    }
}

/// The autonomy's control `u_a` for this tick, when an autonomy runs.
#[derive(Component, Debug, Clone, Copy, PartialEq, Default)]
pub struct AutonomyCommand(pub Option<[f64; 2]>);

/// `arbitration`'s candidate controls with the cost over the planner's horizon that the
/// Koopman model predicts for each, computed by the autonomy only under that rule.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct ArbitrationCandidates(pub Vec<Candidate>);

/// A control and its cost over the planner's horizon, as the Koopman model predicts it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    pub u: [f64; 2],
    pub cost: f64,
}

/// The autonomy's predicted path over its horizon (goal-relative x, y and angle per tick, from
/// its Koopman model, starting at this tick's state), for the experimenter overlay's ghost. Computed
/// only while `wanted` (the window sets it when the overlay is on); never read by the tick.
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub struct PlanPreview {
    pub wanted: bool,
    pub path: Vec<[f64; 3]>,
}

/// The control that reaches the engines, and which axes of the human's input were let through.
#[derive(Component, Debug, Clone, Copy, PartialEq)]
pub struct AppliedCommand {
    pub u: [f64; 2],
    pub admitted: [bool; 2],
}

impl Default for AppliedCommand {
    fn default() -> Self {
        Self {
            u: [0.0, 0.0],
            admitted: [true, true],
        }
    }
}

/// What the Online learner learned in one trial (SPEC 5 and 8): the samples, and of
/// those, how many pair the transition with a thrust of the human's that MDA cut on the main
/// and on the side axis (the raw input fires that engine, the applied control does not).
/// `trials.csv` records them for every Online trial.
#[derive(Component, Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OnlineSamples {
    /// The trial counted (a learner's first sample of a new trial starts the counts again).
    pub trial: u32,
    pub learned: u32,
    /// Main, side.
    pub cut: [u32; 2],
}

impl OnlineSamples {
    /// The counts of trial `index`: zero if nothing was learned in it yet.
    pub fn of(&self, index: u32) -> Self {
        if self.trial == index {
            *self
        } else {
            Self {
                trial: index,
                ..Self::default()
            }
        }
    }
}

/// Where a protocol session is (SPEC 8): the trials of `trials.csv` belong to one of these, or
/// to free play.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Training,
    DataCollection,
    /// The k-th counterbalanced block (0-based).
    Block(usize),
    Online,
    Finished,
}

impl Phase {
    /// The name in `trials.csv`'s `phase` column.
    pub fn label(self) -> String {
        match self {
            Phase::Training => "training".into(),
            Phase::DataCollection => "data".into(),
            Phase::Block(k) => format!("block{}", k + 1),
            Phase::Online => "online".into(),
            Phase::Finished => "finished".into(),
        }
    }

    /// The phase of a `phase` column's name (`None` for anything else).
    pub fn from_label(s: &str) -> Option<Self> {
        Some(match s {
            "training" => Phase::Training,
            "data" => Phase::DataCollection,
            "online" => Phase::Online,
            "finished" => Phase::Finished,
            _ => {
                let k: usize = s.strip_prefix("block")?.parse().ok()?;
                Phase::Block(k.checked_sub(1)?)
            }
        })
    }
}

/// The `phase` column of `trials.csv`: the protocol phase, or `free` outside a protocol.
pub mod phase_column {
    use super::Phase;
    use serde::{Deserialize, Deserializer, Serializer};

    pub const FREE: &str = "free";

    pub fn serialize<S: Serializer>(p: &Option<Phase>, s: S) -> Result<S::Ok, S::Error> {
        match p {
            Some(p) => s.serialize_str(&p.label()),
            None => s.serialize_str(FREE),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Phase>, D::Error> {
        let s = String::deserialize(d)?;
        if s == FREE {
            return Ok(None);
        }
        Phase::from_label(&s)
            .map(Some)
            .ok_or_else(|| serde::de::Error::custom(format!("unknown phase `{s}`")))
    }
}
