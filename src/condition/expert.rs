//! Expert Koopman: MDA with the autonomy planning on the model fitted on an expert's trials (`assets/models/expert.ron` by default).

use super::{Condition, add_installer, install_offline};
use bevy::prelude::*;

pub struct ExpertKoopmanPlugin;

impl Plugin for ExpertKoopmanPlugin {
    fn build(&self, app: &mut App) {
        add_installer(app, Condition::Expert, install_offline(Condition::Expert));
    }
}
