//! Autonomy: what the planner (SAC or LQR on the learned Koopman model) would do.
//!
//! The condition plugins write [`AutonomyCommand`] in the tick's `Autonomy` set; under User Only
//! nothing writes it and it stays `None`.

use bevy::prelude::*;

/// The autonomy's control `u_a` for this tick, when an autonomy runs.
#[derive(Resource, Debug, Clone, Copy, PartialEq, Default)]
pub struct AutonomyCommand(pub Option<[f64; 2]>);
