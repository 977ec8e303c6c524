//! Runs the active planner in the tick's `Autonomy` set.

use super::planner::Planner;
use crate::schedule::TickSet;
use crate::state::ActiveVariant;
use crate::state::AutonomyCommand;
use crate::state::Observation;
use crate::state::PlanPreview;
use crate::state::{TrialPhase, TrialState};
use bevy::prelude::*;

/// The planner of the active condition; `None` under User Only.
#[derive(Resource, Default)]
pub struct ActivePlanner(pub Option<Planner>);

pub struct AutonomyPlugin;

impl Plugin for AutonomyPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<AutonomyCommand>()
            .init_resource::<ActiveVariant>()
            .init_resource::<ActivePlanner>()
            .init_resource::<PlanPreview>()
            .add_systems(FixedUpdate, plan.in_set(TickSet::Autonomy));
    }
}

fn plan(
    trial: Res<TrialState>,
    obs: Res<Observation>,
    mut planner: ResMut<ActivePlanner>,
    mut cmd: ResMut<AutonomyCommand>,
    mut preview: ResMut<PlanPreview>,
) {
    cmd.0 = match planner.0.as_mut() {
        Some(p) => {
            if trial.phase == TrialPhase::Kick {
                p.reset();
            }
            (trial.phase == TrialPhase::Flying).then(|| p.control(&obs.x))
        }
        None => None,
    };
    if preview.wanted {
        let path = match (planner.0.as_ref(), cmd.0) {
            (Some(p), Some(u)) => p.predicted_path(&obs.x, u),
            _ => Vec::new(),
        };
        preview.path = path;
    }
}
