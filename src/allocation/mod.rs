//! Allocation: how the human's command and the autonomy's combine into the applied control.

use crate::autonomy::AutonomyCommand;
use crate::bookkeeping::trial::{TrialPhase, TrialState};
use crate::input::PilotCommand;
use crate::schedule::TickSet;
use bevy::prelude::*;

/// The control that reaches the engines, and which axes of the human's input were let through.
#[derive(Resource, Debug, Clone, Copy, PartialEq)]
pub struct AppliedCommand {
    pub u: [f64; 2],
    pub admitted: [bool; 2],
}

impl Default for AppliedCommand {
    fn default() -> Self {
        Self { u: [0.0, 0.0], admitted: [true, true] }
    }
}

/// Resources of the allocation slot, and the rule that holds when no autonomy runs: the human's
/// command passes unchanged.
pub struct AllocationPlugin;

impl Plugin for AllocationPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<AppliedCommand>()
            .init_resource::<AutonomyCommand>()
            .add_systems(FixedUpdate, pass_through.in_set(TickSet::Allocation));
    }
}

fn pass_through(trial: Res<TrialState>, human: Res<PilotCommand>, autonomy: Res<AutonomyCommand>, mut applied: ResMut<AppliedCommand>) {
    if autonomy.0.is_none() {
        let u = if trial.phase == TrialPhase::Flying { human.u } else { [0.0, 0.0] };
        *applied = AppliedCommand { u, admitted: [true, true] };
    }
}
