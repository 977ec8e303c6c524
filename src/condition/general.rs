//! General Koopman: MDA with the autonomy planning on the model fitted on three other novices' trials (30 trials; `assets/models/general.ron` by default).

use super::{Condition, add_installer, install_offline};
use bevy::prelude::*;

pub struct GeneralKoopmanPlugin;

impl Plugin for GeneralKoopmanPlugin {
    fn build(&self, app: &mut App) {
        add_installer(app, Condition::General, install_offline(Condition::General));
    }
}
