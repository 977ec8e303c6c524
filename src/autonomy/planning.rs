//! Runs the active planner in the tick's `Autonomy` set.

use super::planner::Planner;
use crate::allocation::rules::{Candidate, candidate_grid};
use crate::config::AllocationRule;
use crate::lander::Lander;
use crate::schedule::TickSet;
use crate::state::ArbitrationCandidates;
use crate::state::AutonomyCommand;
use crate::state::Observation;
use crate::state::PilotCommand;
use crate::state::PlanPreview;
use crate::state::Scene;
use crate::state::{TrialPhase, TrialState};
use bevy::prelude::*;

/// The planner of the active condition; `None` under User Only.
#[derive(Component, Default)]
pub(crate) struct ActivePlanner(pub(crate) Option<Planner>);

pub(crate) struct AutonomyPlugin;

impl Plugin for AutonomyPlugin {
    fn build(&self, app: &mut App) {
        // What a lander needs from the autonomy: its planner, its command, the plan drawn, and
        // the candidates MDA arbitrates between.
        app.register_required_components::<Lander, ActivePlanner>()
            .register_required_components::<Lander, AutonomyCommand>()
            .register_required_components::<Lander, PlanPreview>()
            .register_required_components::<Lander, ArbitrationCandidates>()
            .add_systems(FixedUpdate, plan.in_set(TickSet::Autonomy));
    }
}

/// What the autonomy reads and writes of each lander.
type Planning<'a> = (
    &'a TrialState,
    &'a Observation,
    &'a PilotCommand,
    &'a mut ActivePlanner,
    &'a mut AutonomyCommand,
    &'a mut PlanPreview,
    &'a mut ArbitrationCandidates,
);

fn plan(scene: Res<Scene>, mut landers: Query<Planning>) {
    for (trial, obs, human, mut planner, mut cmd, mut preview, mut candidates) in &mut landers {
        cmd.0 = match planner.0.as_mut() {
            Some(p) => {
                if trial.phase == TrialPhase::Kick {
                    p.reset();
                }
                (trial.phase == TrialPhase::Flying).then(|| p.control(&obs.x))
            }
            None => None,
        };
        candidates.0.clear();
        if let (Some(p), Some(ua)) = (planner.0.as_ref(), cmd.0)
            && scene.allocation.rule == AllocationRule::Arbitration
        {
            // The grid, then the human's and the autonomy's own controls (so the human's passes
            // unchanged when it is good enough, and the planner's choice is always there).
            let mut us = candidate_grid(scene.allocation.arbitration_levels);
            us.push(human.u);
            us.push(ua);
            candidates.0.extend(us.into_iter().map(|u| Candidate {
                u,
                cost: p.predicted_cost(&obs.x, u),
            }));
        }
        if preview.wanted {
            let path = match (planner.0.as_ref(), cmd.0) {
                (Some(p), Some(u)) => p.predicted_path(&obs.x, u),
                _ => Vec::new(),
            };
            preview.path = path;
        }
    }
}
