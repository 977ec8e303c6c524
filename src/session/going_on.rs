//! A participant's page reloaded in the middle of a part (the introduction, or a variant's
//! session) goes on where the protocol stands on the study server: the trial the closing cut
//! short is recorded as the page left it (`aborted`, the program ended) and counts as the
//! protocol counts it, and the next trial starts after a notice, in the same folder, numbered
//! on.
//!
//! The server reads the part ([`going_on`], in `remote_plan`); the page rebuilds from it what
//! the session held in memory ([`GoingOn::resume`]):
//! - the protocol, replayed over the trials it counts;
//! - the log's archive: every trial's row (training's count and the input devices for
//!   `participant.ron`), with the data collection's ticks for the Individual model's fit;
//! - the Online model, learned again from the recorded ticks of every Online trial, in the
//!   order flown, by the learner's own rule (at the recording's precision, f32, so it is the
//!   live model to within that rounding).
//!
//! When the recorded trials already take the protocol past the part (the page closed as the
//! part ended), there is nothing to go on with: the part is set aside and restarted, as "Run
//! protocol" does in the lab.
use crate::error::{Error, Result};

use crate::bookkeeping::log::{StepRow, TrialRow};
use crate::bookkeeping::run_folder::read_run_folder;
use crate::condition::online::{OnlineLearner, Tick};
use crate::config::{Condition, SceneConfig, Variant};
use crate::experiment::ParticipantFolder;
use crate::experiment::participant_folder::INTRO;
use crate::state::Outcome;
use crate::study::protocol::{Phase, Protocol, Stage};

/// An interrupted part as the study server holds it, for a page to go on with.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GoingOn {
    /// The part: `intro`, or the variant's folder.
    pub part: String,
    /// The next trial's number: one past every trial the part holds.
    pub next_trial: u32,
    /// Every trial of the part in the order flown: its row, and the ticks of those the
    /// session learns from again (the data collection's, Online's); none for the others.
    pub flown: Vec<(TrialRow, Vec<StepRow>)>,
}

/// What a page goes on with ([`GoingOn::resume`]).
#[derive(Debug, Clone)]
pub struct Resumed {
    /// The introduction (else the variant's session).
    pub in_intro: bool,
    pub next_trial: u32,
    /// The protocol where the recorded trials leave it.
    pub protocol: Protocol,
    /// The run log's archive, as the session had it.
    pub archive: Vec<(TrialRow, Vec<StepRow>)>,
    /// The Online model as learned so far (`None` before the first Online trial).
    pub learner: Option<OnlineLearner>,
}

/// Whether a trial's ticks go back to the page: the data collection's (the Individual model's
/// data) and Online's (its live model's).
fn relearned_from<F>(row: &TrialRow<F>) -> bool {
    row.phase == Some(Phase::DataCollection) || row.condition == Condition::Online
}

/// A row at the recording's precision (the files hold f32; read back as f64, exactly).
fn recast<A: serde::Serialize, B: serde::de::DeserializeOwned>(a: &A) -> Result<B> {
    serde_json::to_value(a)
        .and_then(serde_json::from_value)
        .map_err(|e| Error::refused(format!("a recorded row: {e}")))
}

/// Participant folder `folder`'s interrupted `part`, for a page to go on with it.
pub fn going_on(folder: &ParticipantFolder, part: &str) -> Result<GoingOn> {
    let run = folder.part(part);
    let record = read_run_folder(&run)?;
    if let Some(d) = record.damage.first() {
        return Err(Error::refused(format!("{} is damaged: {d}", run.display())));
    }
    let flown = record
        .trials
        .iter()
        .map(|t| {
            let row = recast(&t.row)?;
            let steps = if relearned_from(&t.row) {
                t.steps.iter().map(recast).collect::<Result<_, _>>()?
            } else {
                Vec::new()
            };
            Ok((row, steps))
        })
        .collect::<Result<_>>()
        .map_err(|e| e.context(run.display()))?;
    Ok(GoingOn {
        part: part.to_string(),
        next_trial: record.next_trial(),
        flown,
    })
}

/// A recorded tick as the Online learner saw it in flight.
fn tick_of(r: &StepRow) -> Tick {
    let f = f64::from;
    Tick {
        trial: r.trial,
        x: [r.x, r.y, r.theta, r.xdot, r.ydot, r.thetadot].map(f),
        raw: [f(r.u1), f(r.u2)],
        applied: [f(r.applied1), f(r.applied2)],
        admitted: [r.admitted1 != 0, r.admitted2 != 0],
    }
}

impl GoingOn {
    /// The session of participant row `row` under `variant` where this part leaves it, with
    /// the Online learner of run seed `seed` (as the Online condition would make it); `None`
    /// when the part's trials take the protocol past it.
    pub fn resume(
        &self,
        scene: &SceneConfig,
        variant: Variant,
        row: usize,
        ticks_per_second: f64,
        seed: u64,
    ) -> Option<Resumed> {
        let in_intro = self.part == INTRO;
        let stage = if in_intro {
            Stage::Introduction
        } else {
            Stage::Conditions
        };
        let counted: Vec<(bool, u64)> = self
            .flown
            .iter()
            .filter(|(t, _)| t.counts())
            .map(|(t, _)| (t.outcome == Outcome::Success, u64::from(t.ticks)))
            .collect();
        let protocol = Protocol::replayed(
            scene.protocol.clone(),
            row,
            ticks_per_second,
            stage,
            &counted,
        );
        let inside = if in_intro {
            matches!(protocol.phase, Phase::Training | Phase::DataCollection)
        } else {
            protocol.phase != Phase::Finished
        };
        if !inside {
            return None;
        }
        let online: Vec<Vec<Tick>> = self
            .flown
            .iter()
            .filter(|(t, _)| t.condition == Condition::Online)
            .map(|(_, steps)| steps.iter().map(tick_of).collect())
            .collect();
        let learner =
            (!online.is_empty()).then(|| OnlineLearner::relearned(scene, variant, seed, &online));
        Some(Resumed {
            in_intro,
            next_trial: self.next_trial,
            protocol,
            archive: self.flown.clone(),
            learner,
        })
    }
}
