//! The gamepad pilot: the first connected pad's sticks, through the scene's input mapping.

use super::mapping::sticks_to_command;
use crate::config::InputConfig;
use crate::schedule::TickSet;
use crate::state::{InputSource, PilotCommand};
use bevy::input::gamepad::{Gamepad, GamepadAxis};
use bevy::prelude::*;

/// The mapping in force (dominant hand, inversion, dead zone); the menu may change it.
#[derive(Resource, Debug, Clone, PartialEq, Default)]
pub struct InputSettings(pub InputConfig);

/// Reads the gamepad into [`PilotCommand`] each tick.
pub struct GamepadPilotPlugin;

impl Plugin for GamepadPilotPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<InputSettings>()
            .init_resource::<PilotCommand>()
            .add_systems(FixedUpdate, read_gamepad.in_set(TickSet::Input));
    }
}

fn axis(pad: &Gamepad, a: GamepadAxis) -> f64 {
    f64::from(pad.get(a).unwrap_or(0.0))
}

/// The first connected pad (lowest entity) drives the lander.
pub(crate) fn read_gamepad(
    settings: Res<InputSettings>,
    pads: Query<(Entity, &Gamepad)>,
    mut cmd: ResMut<PilotCommand>,
) {
    let Some((_, pad)) = pads.iter().min_by_key(|(e, _)| *e) else {
        return;
    };
    let left = [
        axis(pad, GamepadAxis::LeftStickX),
        axis(pad, GamepadAxis::LeftStickY),
    ];
    let right = [
        axis(pad, GamepadAxis::RightStickX),
        axis(pad, GamepadAxis::RightStickY),
    ];
    cmd.set(
        sticks_to_command(&settings.0, left, right),
        InputSource::Gamepad,
    );
}
