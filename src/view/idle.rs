//! Rest when idle: in the menus and while paused the window redraws only on input or change
//! (winit's reactive mode), at most every [`MENU_WAIT`] otherwise (so a gamepad, which winit
//! does not wake for, is still read); in play it runs at the display's rate.

use crate::session::Screen;
use bevy::prelude::*;
use bevy::winit::{UpdateMode, WinitSettings};
use std::time::Duration;

/// The longest a menu waits between frames without input.
pub const MENU_WAIT: Duration = Duration::from_millis(100);

/// Keeps the window drawing every frame in the menus too (screenshots count frames).
#[derive(Resource)]
pub struct KeepAwake;

pub struct IdlePlugin;

impl Plugin for IdlePlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Update, pace);
    }
}

/// The update modes for `screen`: (focused, unfocused).
pub fn modes(screen: Screen) -> (UpdateMode, UpdateMode) {
    match screen {
        Screen::Playing => (UpdateMode::Continuous, UpdateMode::Continuous),
        Screen::Menu | Screen::Paused => (
            UpdateMode::reactive(MENU_WAIT),
            UpdateMode::reactive_low_power(MENU_WAIT * 10),
        ),
    }
}

fn pace(
    screen: Res<State<Screen>>,
    awake: Option<Res<KeepAwake>>,
    mut settings: ResMut<WinitSettings>,
) {
    if !screen.is_changed() && !settings.is_added() {
        return;
    }
    let (focused, unfocused) = if awake.is_some() {
        (UpdateMode::Continuous, UpdateMode::Continuous)
    } else {
        modes(*screen.get())
    };
    settings.focused_mode = focused;
    settings.unfocused_mode = unfocused;
}
