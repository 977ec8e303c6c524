//! User Only: the pilot alone. The autonomy is removed and the human's command passes unchanged.

use crate::condition::{Condition, ConditionStatus, Installing, add_installer, each_due};
use bevy::prelude::*;

pub(crate) struct UserOnlyPlugin;

impl Plugin for UserOnlyPlugin {
    fn build(&self, app: &mut App) {
        add_installer(app, crate::schedule::ConditionSet::UserOnly, install);
    }
}

fn install(mut landers: Query<Installing>) {
    each_due(&mut landers, &[Condition::UserOnly], |_, c, _, _| {
        let status = ConditionStatus {
            installed: Some((c, Default::default())),
            error: None,
        };
        (None, status)
    });
}
