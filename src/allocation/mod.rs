//! Allocation: how the human's command and the autonomy's combine into the applied control.
//!
//! [`mda`] is SPEC 7's rule and [`rules`] every rule as a plain function; the plugin applies the
//! scene's rule whenever an autonomy runs and passes the human's command through unchanged when
//! none does (User Only).

pub(crate) mod mda;
pub(crate) mod rules;

use crate::schedule::TickSet;
use crate::state::AppliedCommand;
use crate::state::ArbitrationCandidates;
use crate::state::AutonomyCommand;
use crate::state::Observation;
use crate::state::PilotCommand;
use crate::state::Scene;
use crate::state::{TrialPhase, TrialState};
use bevy::prelude::*;
use mda::Agreement;

/// MDA agreement per thruster in the current trial (the experimenter overlay shows it; the
/// report computes agreement over sessions from the logged admitted flags).
#[derive(Component, Debug, Clone, Default, PartialEq)]
pub(crate) struct AgreementCounters {
    pub(crate) trial: Agreement,
}

pub(crate) struct AllocationPlugin;

impl Plugin for AllocationPlugin {
    fn build(&self, app: &mut App) {
        // What a lander needs from allocation: the applied command and the agreement counts.
        app.register_required_components::<crate::lander::Lander, AppliedCommand>()
            .register_required_components::<crate::lander::Lander, AgreementCounters>()
            .add_systems(FixedUpdate, allocate.in_set(TickSet::Allocation));
    }
}

/// What allocation reads and writes of each lander.
type Allocating<'a> = (
    &'a TrialState,
    &'a PilotCommand,
    &'a AutonomyCommand,
    &'a Observation,
    &'a ArbitrationCandidates,
    &'a mut AppliedCommand,
    &'a mut AgreementCounters,
);

fn allocate(scene: Res<Scene>, mut landers: Query<Allocating>) {
    for (trial, human, autonomy, obs, candidates, mut applied, mut agreement) in &mut landers {
        if trial.phase == TrialPhase::Kick {
            agreement.trial = Agreement::default();
        }
        if trial.phase != TrialPhase::Flying {
            *applied = AppliedCommand {
                u: [0.0, 0.0],
                admitted: [true, true],
            };
            continue;
        }
        *applied = match autonomy.0 {
            None => AppliedCommand {
                u: human.u,
                admitted: [true, true],
            },
            Some(ua) => {
                let ctx = rules::Context {
                    goal_distance: obs.x[0].hypot(obs.x[1]),
                    candidates: &candidates.0,
                };
                let a = rules::allocate(&scene.allocation, human.u, ua, ctx);
                agreement.trial.record(a.admitted);
                AppliedCommand {
                    u: a.u,
                    admitted: a.admitted,
                }
            }
        };
    }
}
