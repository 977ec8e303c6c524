//! Allocation: how the human's command and the autonomy's combine into the applied control.
//!
//! [`mda`] is the plain-Rust rule (SPEC 7). The plugin applies it whenever an autonomy runs and
//! passes the human's command through unchanged when none does (User Only).

pub mod mda;

use crate::schedule::TickSet;
use crate::state::AppliedCommand;
use crate::state::AutonomyCommand;
use crate::state::PilotCommand;
use crate::state::Scene;
use crate::state::{TrialPhase, TrialState};
use bevy::prelude::*;
use mda::Agreement;

/// MDA agreement per thruster in the current trial (the experimenter overlay shows it; the
/// report computes agreement over sessions from the logged admitted flags).
#[derive(Resource, Debug, Clone, Default, PartialEq)]
pub struct AgreementCounters {
    pub trial: Agreement,
}

pub struct AllocationPlugin;

impl Plugin for AllocationPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<AppliedCommand>()
            .init_resource::<AutonomyCommand>()
            .init_resource::<AgreementCounters>()
            .add_systems(FixedUpdate, allocate.in_set(TickSet::Allocation));
    }
}

fn allocate(
    scene: Res<Scene>,
    trial: Res<TrialState>,
    human: Res<PilotCommand>,
    autonomy: Res<AutonomyCommand>,
    mut applied: ResMut<AppliedCommand>,
    mut agreement: ResMut<AgreementCounters>,
) {
    if trial.phase == TrialPhase::Kick {
        agreement.trial = Agreement::default();
    }
    if trial.phase != TrialPhase::Flying {
        *applied = AppliedCommand {
            u: [0.0, 0.0],
            admitted: [true, true],
        };
        return;
    }
    *applied = match autonomy.0 {
        None => AppliedCommand {
            u: human.u,
            admitted: [true, true],
        },
        Some(ua) => {
            let (u, admitted) = mda::allocate(scene.allocation.rule, human.u, ua);
            agreement.trial.record(admitted);
            AppliedCommand { u, admitted }
        }
    };
}
