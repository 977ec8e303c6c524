//! A notice screen between two others: the task's instructions before a participant's training,
//! and the end of a protocol. Ticks are stopped; Enter, Space or the pad's A or Start go on.

use super::Screen;
use super::held::HeldAcross;
use crate::config::SuccessConfig;
use crate::input::gamepad::{ActivePad, pad_pressed};
use bevy::prelude::*;

/// What the notice says and where it leads.
#[derive(Resource, Debug, Clone, PartialEq)]
pub struct Notice {
    pub title: String,
    pub lines: Vec<String>,
    /// The screen that "continue" goes to.
    pub then: Screen,
}

impl Default for Notice {
    fn default() -> Self {
        Self {
            title: String::new(),
            lines: Vec::new(),
            then: Screen::Menu,
        }
    }
}

/// The keys and buttons that go on from a notice.
pub const CONTINUE_KEYS: [KeyCode; 3] = [KeyCode::Enter, KeyCode::NumpadEnter, KeyCode::Space];

impl Notice {
    /// The task, before a participant's first training trial (the success conditions from the
    /// scene, SPEC 3).
    pub fn instructions(participant: &str, s: &SuccessConfig, then: Screen) -> Self {
        Self {
            title: format!("Welcome, {participant}: the task"),
            lines: vec![
                "Fly the lander into the green circle and hover there: slowly and upright.".into(),
                format!(
                    "A trial succeeds when the lander is within {} m of the circle's centre, moving slower than {} m/s sideways and {} m/s up or down, turning slower than {} rad/s and tilted less than {} rad.",
                    s.max_distance, s.max_vx, s.max_vy, s.max_angular_velocity, s.max_tilt
                ),
                "A trial fails when the lander touches the ground (legs or body) or leaves the world to the side. Do not land: hovering is the goal.".into(),
                "Main engine: your dominant hand's stick up (or Up / W). Side engines: the other stick left or right (or Left / A, Right / D). The panel on the left shows each condition live.".into(),
                "First a training phase, then trials to record, then blocks with the computer's help. Esc pauses.".into(),
            ],
            then,
        }
    }

    /// The end of a protocol: what was recorded, and back to the menu.
    pub fn finished(participant: &str, recorded: Option<&std::path::Path>) -> Self {
        let mut lines = vec![format!(
            "Every phase of {participant}'s protocol is done. Thank you!"
        )];
        if let Some(dir) = recorded {
            lines.push(format!("Recorded in {}.", dir.display()));
        }
        Self {
            title: "The protocol is finished".into(),
            lines,
            then: Screen::Menu,
        }
    }
}

pub struct NoticePlugin;

impl Plugin for NoticePlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Notice>().add_systems(
            Update,
            go_on
                .run_if(in_state(Screen::Notice))
                .in_set(crate::schedule::FrameSet::Screens),
        );
    }
}

fn go_on(
    keys: Res<ButtonInput<KeyCode>>,
    held: Res<HeldAcross>,
    pads: Query<(Entity, &Gamepad)>,
    active: Res<ActivePad>,
    notice: Res<Notice>,
    mut next: ResMut<NextState<Screen>>,
) {
    let key = CONTINUE_KEYS.iter().any(|&k| held.fresh(&keys, k));
    let pad = [GamepadButton::South, GamepadButton::Start]
        .iter()
        .any(|&b| pad_pressed(&pads, &active, b));
    if key || pad {
        next.set(notice.then);
    }
}
