//! The gamepad pilot: the driving pad's sticks, through the scene's input mapping. The one
//! owner of "the driving pad": the first pad that connects drives; when it is unplugged none
//! does until a pad connects again.

use super::mapping::sticks_to_command;
use crate::config::InputConfig;
use crate::lander::PrimaryLander;
use crate::state::{InputSource, PilotCommand};
use bevy::input::gamepad::{Gamepad, GamepadAxis, GamepadConnection, GamepadConnectionEvent};
use bevy::prelude::*;

/// The mapping in force (dominant hand, inversion, dead zone); the menu may change it.
#[derive(Resource, Debug, Clone, PartialEq, Default)]
pub struct InputSettings(pub InputConfig);

/// The pad that drives the lander (and the menus): the first that connected.
#[derive(Resource, Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ActivePad(pub Option<Entity>);

/// Reads the driving pad into the primary lander's [`PilotCommand`] each tick.
pub struct GamepadPilotPlugin;

impl Plugin for GamepadPilotPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<InputSettings>()
            .init_resource::<ActivePad>()
            .add_systems(PreUpdate, track_pads.after(bevy::input::InputSystems))
            .add_systems(
                FixedUpdate,
                read_gamepad.in_set(crate::schedule::InputSet::Gamepad),
            );
    }
}

/// The first pad to connect drives; when it is unplugged, the next pad to connect does.
pub fn track_pads(
    mut events: MessageReader<GamepadConnectionEvent>,
    mut active: ResMut<ActivePad>,
) {
    for ev in events.read() {
        match &ev.connection {
            GamepadConnection::Connected { .. } => {
                if active.0.is_none() {
                    active.0 = Some(ev.gamepad);
                }
            }
            GamepadConnection::Disconnected => {
                if active.0 == Some(ev.gamepad) {
                    active.0 = None;
                }
            }
        }
    }
}

/// Whether the driving pad (any pad, before one drives) just pressed `b`.
pub fn pad_pressed(pads: &Query<(Entity, &Gamepad)>, active: &ActivePad, b: GamepadButton) -> bool {
    pads.iter()
        .any(|(e, p)| active.0.is_none_or(|a| a == e) && p.just_pressed(b))
}

fn axis(pad: &Gamepad, a: GamepadAxis) -> f64 {
    f64::from(pad.get(a).unwrap_or(0.0))
}

/// The driving pad's sticks.
pub(crate) fn read_gamepad(
    settings: Res<InputSettings>,
    active: Res<ActivePad>,
    pads: Query<&Gamepad>,
    primary: Option<Res<PrimaryLander>>,
    mut landers: Query<&mut PilotCommand>,
) {
    let Some(pad) = active.0.and_then(|e| pads.get(e).ok()) else {
        return;
    };
    let Some(Ok(mut cmd)) = primary.map(|p| landers.get_mut(p.0)) else {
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
