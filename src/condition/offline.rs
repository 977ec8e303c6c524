//! Individual, General and Expert Koopman (SPEC 8): MDA with the autonomy planning on the
//! library's model for the active condition, fitted on this participant's own data-collection
//! trials (Individual), on three other novices' trials (General; `assets/models/general.ron` by
//! default) or on an expert's (Expert; `assets/models/expert.ron`). The three differ only in
//! the model, so one plugin installs them.

use super::{Condition, ConditionStatus, Installing, add_installer, each_due};
use crate::state::Scene;
use bevy::prelude::*;

/// The conditions whose autonomy plans on a model learned offline.
pub(crate) const OFFLINE: [Condition; 3] =
    [Condition::Individual, Condition::General, Condition::Expert];

pub(crate) struct OfflineKoopmanPlugin;

impl Plugin for OfflineKoopmanPlugin {
    fn build(&self, app: &mut App) {
        add_installer(app, crate::schedule::ConditionSet::Offline, install);
    }
}

/// A planner on the library's model for the active condition, or no autonomy and a reason.
fn install(scene: Res<Scene>, mut landers: Query<Installing>) {
    each_due(&mut landers, &OFFLINE, |_, c, v, library| {
        match library.planner_for(c, v, &scene) {
            Ok(p) => (
                Some(p),
                ConditionStatus {
                    installed: Some((c, v)),
                    error: None,
                },
            ),
            Err(e) => {
                warn!("{e}");
                (
                    None,
                    ConditionStatus {
                        installed: None,
                        error: Some(e.to_string()),
                    },
                )
            }
        }
    });
}
