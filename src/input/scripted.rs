//! The scripted pilot plugin: a [`Pilot`] flies, for headless runs and tests.

use super::pilot::Pilot;
use crate::state::Observation;
use crate::state::{InputSource, PilotCommand};
use crate::state::{TrialPhase, TrialState};
use bevy::prelude::*;

/// The pilot in charge of a lander's stick.
#[derive(Component)]
pub(crate) struct ScriptedPilot(pub(crate) Box<dyn Pilot>);

/// Runs each lander's [`ScriptedPilot`], when it has one, every tick.
pub(crate) struct ScriptedPilotPlugin;

impl Plugin for ScriptedPilotPlugin {
    fn build(&self, app: &mut App) {
        // What a lander needs from the input stage: the pilot's command (every App has this
        // plugin; the devices' plugins write the same command for the game's lander).
        app.register_required_components::<crate::lander::Lander, crate::state::PilotCommand>()
            .add_systems(FixedUpdate, fly.in_set(crate::schedule::InputSet::Scripted));
    }
}

fn fly(
    mut landers: Query<(
        &mut ScriptedPilot,
        &TrialState,
        &Observation,
        &mut PilotCommand,
    )>,
) {
    for (mut pilot, trial, obs, mut cmd) in &mut landers {
        if trial.phase == TrialPhase::Kick {
            pilot.0.reset(trial.seed);
        }
        let u = pilot.0.command(&obs.x);
        cmd.set(u, InputSource::Script);
    }
}
