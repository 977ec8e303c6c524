//! Individual Koopman: MDA with the autonomy planning on the model fitted on this participant's own data-collection trials (User Only, recorded).

use super::{Condition, add_installer, install_offline};
use bevy::prelude::*;

pub struct IndividualKoopmanPlugin;

impl Plugin for IndividualKoopmanPlugin {
    fn build(&self, app: &mut App) {
        add_installer(
            app,
            Condition::Individual,
            install_offline(Condition::Individual),
        );
    }
}
