//! The keyboard pilot, for people without a pad: Up/W main engine, Left/A and Right/D the side
//! engines (Left fires the left engine, u2 = -1, which turns the lander to the left).

use crate::lander::PrimaryLander;
use crate::schedule::InputSet;
use crate::state::{InputSource, PilotCommand};
use bevy::prelude::*;

/// Reads the keyboard into the primary lander's [`PilotCommand`] (the one a person flies);
/// while any flight key is held it wins over the pad.
pub(crate) struct KeyboardPilotPlugin;

impl Plugin for KeyboardPilotPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(FixedUpdate, read_keyboard.in_set(InputSet::Keyboard));
    }
}

/// The flight keys' command, or `None` when none is held.
pub(crate) fn keys_to_command(keys: &ButtonInput<KeyCode>) -> Option<[f64; 2]> {
    let any = |k: [KeyCode; 2]| keys.any_pressed(k);
    let main = any([KeyCode::ArrowUp, KeyCode::KeyW]);
    let left = any([KeyCode::ArrowLeft, KeyCode::KeyA]);
    let right = any([KeyCode::ArrowRight, KeyCode::KeyD]);
    (main || left || right).then(|| {
        [
            if main { 1.0 } else { 0.0 },
            f64::from(i8::from(right) - i8::from(left)),
        ]
    })
}

fn read_keyboard(
    keys: Option<Res<ButtonInput<KeyCode>>>,
    primary: Option<Res<PrimaryLander>>,
    mut landers: Query<&mut PilotCommand>,
) {
    let (Some(keys), Some(primary)) = (keys, primary) else {
        return;
    };
    let Ok(mut cmd) = landers.get_mut(primary.0) else {
        return;
    };
    match keys_to_command(&keys) {
        Some(u) => cmd.set(u, InputSource::Keyboard),
        None if cmd.source == InputSource::Keyboard => cmd.set([0.0, 0.0], InputSource::Keyboard),
        None => {}
    }
}
