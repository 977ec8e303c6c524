//! The protocol follower (SPEC 8): one plugin that drives a participant's protocol, for the
//! game's "Run protocol" and for `mbsc study` alike.
//!
//! In the tick's `Protocol` set, after bookkeeping: when a trial has ended it feeds the
//! protocol; on a phase change it sets the next trial's condition and the log's phase; when
//! the data collection ends it fits the Individual model from those trials (and saves it,
//! where asked). The run is over when the protocol's phase is `Finished`.

use super::protocol::{Fed, Phase, Protocol};
use crate::bookkeeping::files::{utc_stamp, write_new_file};
use crate::bookkeeping::log::trajectory;
use crate::bookkeeping::trial::RunLog;
use crate::condition::library::ModelLibrary;
use crate::config::SceneConfig;
use crate::config::{Basis, Condition};
use crate::learning::model_file::{LearnedModel, ModelSource};
use crate::schedule::TickSet;
use crate::state::{ActiveCondition, Outcome, Scene, TrialState};
use bevy::prelude::*;
use std::path::PathBuf;

/// Where the Individual model goes when the data collection ends.
#[derive(Debug, Clone, PartialEq)]
pub struct IndividualModel {
    /// The model's `sources` line.
    pub source: String,
    /// Save it here (a time-stamped name beside it if the file exists); `None`: keep it in
    /// memory only.
    pub save_to: Option<PathBuf>,
}

/// A lander's protocol in force. On a lander without it the follower does nothing.
#[derive(Component, Debug, Clone)]
pub struct ProtocolRun {
    pub protocol: Protocol,
    /// What the protocol has been told of the run.
    fed: Fed,
    /// Fit the Individual model when the data collection ends (the game); the study runner
    /// fits every participant's models itself, since General needs the others' data.
    pub individual: Option<IndividualModel>,
    /// A save that failed, for whoever shows messages.
    pub error: Option<String>,
}

impl ProtocolRun {
    /// `protocol` from the run's current trial on: its condition and phase take effect now.
    pub fn begin(
        protocol: Protocol,
        trial: &TrialState,
        log: &mut RunLog,
        condition: &mut ActiveCondition,
        individual: Option<IndividualModel>,
    ) -> Self {
        log.phase = Some(protocol.phase);
        if let Some(c) = protocol.condition() {
            condition.0 = c;
        }
        Self {
            protocol,
            fed: Fed {
                trials: trial.trials_done,
                ticks: trial.total_ticks,
            },
            individual,
            error: None,
        }
    }

    /// As [`ProtocolRun::begin`], for lander `e` of an App's world (the study runner).
    pub fn begin_in(world: &mut World, e: Entity, protocol: Protocol) {
        let mut l = world.entity_mut(e);
        let trial = l.get::<TrialState>().expect("a lander").clone();
        let mut condition = *l.get::<ActiveCondition>().expect("a lander");
        let mut log = l.get_mut::<RunLog>().expect("a lander");
        let run = Self::begin(protocol, &trial, &mut log, &mut condition, None);
        l.insert((condition, run));
    }

    pub fn finished(&self) -> bool {
        self.protocol.phase == Phase::Finished
    }
}

/// Installs the follower in the tick's `Protocol` set.
pub struct ProtocolFollowerPlugin;

impl Plugin for ProtocolFollowerPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, follow.in_set(TickSet::Protocol));
    }
}

fn follow(
    scene: Res<Scene>,
    mut landers: Query<(
        &mut ProtocolRun,
        &TrialState,
        &mut RunLog,
        &mut ActiveCondition,
        &mut ModelLibrary,
    )>,
) {
    for (mut run, trial, mut log, mut condition, mut library) in &mut landers {
        let run = &mut *run;
        let success = trial.last_outcome == Some(Outcome::Success);
        let Some(was) =
            run.protocol
                .feed(&mut run.fed, trial.trials_done, trial.total_ticks, success)
        else {
            continue;
        };
        log.phase = Some(run.protocol.phase);
        if was == Phase::DataCollection
            && let Some(ind) = &run.individual
        {
            let (model, origin, error, source) = fit_individual(&log, &scene, ind);
            run.error = error;
            match source {
                Some(src) => library.insert_file(Condition::Individual, model, origin, src),
                None => library.insert(Condition::Individual, model, origin),
            }
        }
        if let Some(c) = run.protocol.condition() {
            condition.0 = c;
        }
    }
}

/// The Individual model from the run's data-collection trials (kept in the log's archive),
/// where it was saved, a save error, and the saved file by content.
fn fit_individual(
    log: &RunLog,
    scene: &SceneConfig,
    ind: &IndividualModel,
) -> (LearnedModel, String, Option<String>, Option<ModelSource>) {
    let data: Vec<_> = log
        .archive
        .iter()
        .flatten()
        .filter(|(t, _)| t.phase == Some(Phase::DataCollection) && t.counts())
        .map(|(_, rows)| trajectory(rows))
        .collect();
    let model = LearnedModel::fit(
        Basis::Nonlinear,
        &data,
        scene.learning.reset_jump,
        scene.physics.dt,
        vec![ind.source.clone()],
    );
    let Some(path) = &ind.save_to else {
        return (model, ind.source.clone(), None, None);
    };
    // Never over an older model: a second one gets a time stamp.
    let path = if path.exists() {
        path.with_file_name(format!(
            "individual-{}.ron",
            utc_stamp(crate::bookkeeping::files::now())
        ))
    } else {
        path.clone()
    };
    let text = model.to_ron_string();
    let error = write_new_file(&path, &text).err().map(|e| e.to_string());
    let source = error
        .is_none()
        .then(|| ModelSource::of(&path, text.as_bytes()));
    (model, path.display().to_string(), error, source)
}
