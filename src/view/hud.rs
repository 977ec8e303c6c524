//! The HUD: trial number, condition, last outcome, time, and the controls.

use crate::bookkeeping::trial::TrialState;
use crate::condition::ActiveCondition;
use crate::input::PilotCommand;
use crate::physics::Scene;
use bevy::prelude::*;

/// The status line's text.
#[derive(Component)]
struct StatusText;

/// A small status panel at the top left and the controls at the bottom.
pub struct HudPlugin;

impl Plugin for HudPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(Startup, spawn_hud)
            .add_systems(Update, update_status);
    }
}

fn spawn_hud(mut commands: Commands) {
    let font = TextFont {
        font_size: FontSize::Vh(3.0),
        ..default()
    };
    commands.spawn((
        StatusText,
        Text::new(""),
        font.clone(),
        TextColor(Color::srgb(0.92, 0.93, 0.96)),
        Node {
            position_type: PositionType::Absolute,
            top: px(12),
            left: px(14),
            ..default()
        },
    ));
    commands.spawn((
        Text::new("Gamepad: dominant stick up = main engine, other stick left/right = side engines    Keyboard: Up/W, Left/A, Right/D"),
        TextFont { font_size: FontSize::Vh(2.1), ..default() },
        TextColor(Color::srgb(0.65, 0.67, 0.72)),
        Node { position_type: PositionType::Absolute, bottom: px(10), left: px(14), ..default() },
    ));
}

/// `Trial 3 | User Only | 4.2 s | last: success | 2 of 3 succeeded`, then the stick values.
pub fn status_line(trial: &TrialState, condition: &str, dt: f64, command: [f64; 2]) -> String {
    let last = trial
        .last_outcome
        .map_or("none yet".to_string(), |o| o.as_str().replace('_', " "));
    format!(
        "Trial {}   |   {}   |   {:.1} s   |   last: {}   |   {} of {} succeeded\nmain {:+.2}   side {:+.2}",
        trial.index + 1,
        condition,
        f64::from(trial.step) * dt,
        last,
        trial.successes(),
        trial.trials_done,
        command[0],
        command[1],
    )
}

fn update_status(
    scene: Res<Scene>,
    trial: Res<TrialState>,
    condition: Res<ActiveCondition>,
    cmd: Res<PilotCommand>,
    mut text: Query<&mut Text, With<StatusText>>,
) {
    if let Ok(mut t) = text.single_mut() {
        t.0 = status_line(&trial, condition.0.label(), scene.physics.dt, cmd.u);
    }
}
