//! A notice screen between two others: the task's instructions before a participant's training,
//! what comes next at each change of the protocol's phase (a break between blocks), the start
//! of a session of the conditions, and the end of a protocol. Ticks are stopped; Enter, Space
//! or the pad's A or Start go on; Esc (or the pad's B) goes back to the menu, withdrawing
//! nothing: what was recorded stays, and "Run protocol" offers to go on. On a participant's
//! page ([`super::ParticipantPage`]) there is no way back, and the end screen stays.

use super::Screen;
use super::held::HeldAcross;
use crate::config::SuccessConfig;
use crate::input::gamepad::{ActivePad, pad_pressed};
use crate::study::protocol::{Phase, Protocol};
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

/// "1 trial", "10 trials".
fn trials(n: u32) -> String {
    if n == 1 {
        "1 trial".into()
    } else {
        format!("{n} trials")
    }
}

/// `0.5` -> "0.5", `15.0` -> "15".
fn minutes(m: f64) -> String {
    if m.fract() == 0.0 {
        format!("{m:.0}")
    } else {
        format!("{m}")
    }
}

/// The keys and buttons that go on from a notice.
pub const CONTINUE_KEYS: [KeyCode; 3] = [KeyCode::Enter, KeyCode::NumpadEnter, KeyCode::Space];

impl Notice {
    /// The task, before a participant's first training trial (the success conditions from the
    /// scene, SPEC 3).
    pub fn instructions(participant: &str, s: &SuccessConfig, then: Screen) -> Self {
        Self {
            title: if participant.is_empty() {
                "Welcome: the task".to_string()
            } else {
                format!("Welcome, {participant}: the task")
            },
            lines: vec![
                "Fly the lander into the green circle and hover there: slowly and upright.".into(),
                format!(
                    "A trial succeeds when the lander is within {} m of the circle's centre, moving slower than {} m/s sideways and {} m/s up or down, turning slower than {} rad/s and tilted less than {} rad.",
                    s.max_distance, s.max_vx, s.max_vy, s.max_angular_velocity, s.max_tilt
                ),
                "A trial fails when the lander touches the ground (legs or body) or leaves the world to the side. Do not land: hovering is the goal.".into(),
                "Main engine: your dominant hand's stick up (or Up / W). Side engines: the other stick left or right (or Left / A, Right / D). The bars on the left show how close you are to each limit: all of them left of their line is a success.".into(),
                "Esc pauses.".into(),
            ],
            then,
        }
    }

    /// The task, with the protocol's plan: how training ends and what follows.
    pub fn instructions_for(
        participant: &str,
        s: &SuccessConfig,
        protocol: &Protocol,
        then: Screen,
    ) -> Self {
        let mut n = Self::instructions(participant, s, then);
        let c = &protocol.cfg;
        n.lines.insert(
            n.lines.len() - 1,
            format!(
                "First, training: it ends after {} successes in a row, or after {} minutes. Then {} to record on your own, then {} blocks of {} (in some the computer helps), then {} last.",
                c.training_successes_in_a_row,
                minutes(c.training_minutes),
                trials(c.data_collection_trials),
                protocol.order.len(),
                trials(c.trials_per_condition),
                trials(c.online_trials)
            ),
        );
        n
    }

    /// Before a session of the conditions only (the introduction is recorded: the linear
    /// session, or a session restarted after an interruption).
    pub fn conditions_session(participant: &str, protocol: &Protocol) -> Self {
        let c = &protocol.cfg;
        Self {
            title: if participant.is_empty() {
                "Welcome back".to_string()
            } else {
                format!("Welcome back, {participant}")
            },
            lines: vec![format!(
                "This session: {} blocks of {} (in some the computer helps), then {} last.",
                protocol.order.len(),
                trials(c.trials_per_condition),
                trials(c.online_trials)
            )],
            then: Screen::Playing,
        }
    }

    /// A page reloaded mid-part, before the trial it goes on with: where the protocol stands
    /// (`session::going_on`). Training has no count to give, only how it ends.
    pub fn going_on(protocol: &Protocol) -> Self {
        let c = &protocol.cfg;
        let blocks = protocol.order.len();
        let left = |n: u32| trials(n.saturating_sub(protocol.in_phase));
        let now = match protocol.phase {
            Phase::Training => format!(
                "You are in training: it ends after {} successes in a row, or after {} minutes in all.",
                c.training_successes_in_a_row,
                minutes(c.training_minutes)
            ),
            Phase::DataCollection => format!(
                "You are recording the trials on your own: {} to go.",
                left(c.data_collection_trials)
            ),
            Phase::Block(k) => format!(
                "You are in block {} of {blocks}: {} to go in it.",
                k + 1,
                left(c.trials_per_condition)
            ),
            Phase::Online => format!("You are in the last part: {} to go.", left(c.online_trials)),
            Phase::Finished => "Every part is done.".to_string(),
        };
        Self {
            title: "Welcome back".to_string(),
            lines: vec![
                "The study goes on where you left it. The trial you were flying when the page closed is recorded as it stood.".to_string(),
                now,
            ],
            then: Screen::Playing,
        }
    }

    /// What comes next when the protocol moves from `was` to its current phase; `None` when
    /// nothing needs saying (the end has its own notice).
    pub fn phase_change(was: Phase, protocol: &Protocol) -> Option<Self> {
        let c = &protocol.cfg;
        let blocks = protocol.order.len();
        let (title, what) = match (was, protocol.phase) {
            (_, Phase::Finished) | (_, Phase::Training) => return None,
            (_, Phase::DataCollection) => (
                "Training is over".to_string(),
                format!(
                    "Next: {} to record, on your own, as in training.",
                    trials(c.data_collection_trials)
                ),
            ),
            (Phase::DataCollection | Phase::Training, Phase::Block(0)) => (
                format!("Block 1 of {blocks}"),
                format!(
                    "The recorded trials are done. Next: block 1 of {blocks}, {}. In some blocks the computer helps with the engines: fly as you have learned.",
                    trials(c.trials_per_condition)
                ),
            ),
            (_, Phase::Block(k)) => (
                format!("Break: block {} of {blocks} is next", k + 1),
                format!(
                    "Block {k} is done: take a short break. Block {} of {blocks} has {}.",
                    k + 1,
                    trials(c.trials_per_condition)
                ),
            ),
            (_, Phase::Online) => (
                "The last part".to_string(),
                format!(
                    "Every block is done: take a short break. Next: the last {}.",
                    trials(c.online_trials)
                ),
            ),
        };
        Some(Self {
            title,
            lines: vec![what],
            then: Screen::Playing,
        })
    }

    /// The end of a protocol: what was recorded, and back to the menu (a participant's page:
    /// the thanks only, unnamed).
    pub fn finished(participant: &str, recorded: Option<&std::path::Path>) -> Self {
        let mut lines = vec![if participant.is_empty() {
            "Every part of the study is done. Thank you for taking part!".to_string()
        } else {
            format!("Every phase of {participant}'s protocol is done. Thank you!")
        }];
        if let Some(dir) = recorded {
            lines.push(format!("Recorded in {}.", dir.display()));
        }
        Self {
            title: if participant.is_empty() {
                "The study is finished"
            } else {
                "The protocol is finished"
            }
            .into(),
            lines,
            then: Screen::Menu,
        }
    }
}

pub struct NoticePlugin;

impl Plugin for NoticePlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Notice>()
            .init_resource::<LeftNotice>()
            .add_systems(OnEnter(Screen::Notice), log_notice)
            .add_systems(
                Update,
                go_on
                    .run_if(in_state(Screen::Notice))
                    .in_set(crate::schedule::FrameSet::Screens),
            );
    }
}

/// What leaving a notice with Esc has to say in the menu (the menu takes it).
#[derive(Resource, Debug, Clone, Default)]
pub struct LeftNotice(pub Option<String>);

/// The experimenter's terminal follows the protocol: each notice's title.
fn log_notice(notice: Res<Notice>) {
    info!("notice: {}", notice.title);
}

/// The keys and pad buttons a notice reads.
#[derive(bevy::ecs::system::SystemParam)]
struct Presses<'w, 's> {
    keys: Res<'w, ButtonInput<KeyCode>>,
    held: Res<'w, HeldAcross>,
    pads: Query<'w, 's, (Entity, &'static Gamepad)>,
    active: Res<'w, ActivePad>,
}

impl Presses<'_, '_> {
    /// A fresh press of any of `keys` or `buttons` (a key held as the notice opened does not
    /// count until released).
    fn any(&self, keys: &[KeyCode], buttons: &[GamepadButton]) -> bool {
        keys.iter().any(|&k| self.held.fresh(&self.keys, k))
            || buttons
                .iter()
                .any(|&b| pad_pressed(&self.pads, &self.active, b))
    }
}

fn go_on(
    presses: Presses,
    notice: Res<Notice>,
    mut next: ResMut<NextState<Screen>>,
    mut left: ResMut<LeftNotice>,
    mut log: Single<&mut crate::bookkeeping::trial::RunLog>,
    page: Option<Res<super::ParticipantPage>>,
) {
    let ahead = presses.any(
        &CONTINUE_KEYS,
        &[GamepadButton::South, GamepadButton::Start],
    );
    let back = presses.any(&[KeyCode::Escape], &[GamepadButton::East]);
    if page.is_some() {
        // A participant's page has no menu to go back to: the end screen stays.
        if ahead && notice.then != Screen::Menu {
            next.set(notice.then);
        }
        return;
    }
    if back {
        // No trial is in flight on a notice: nothing to abort, nothing withdrawn. A recording
        // that holds nothing yet (the task's notice before training) is not left behind as an
        // interrupted one.
        if notice.then != Screen::Menu {
            let empty = log.writer.as_ref().is_some_and(|w| w.is_empty());
            let said = if empty {
                match log.writer.take().map(|w| w.discard_empty()) {
                    Some(Err(e)) => e.to_string(),
                    _ => "Back in the menu: nothing was recorded yet".into(),
                }
            } else {
                "Back in the menu: everything recorded is kept; Run protocol again offers to restart the interrupted part, keeping what was recorded aside".into()
            };
            left.0 = Some(said);
        }
        next.set(Screen::Menu);
    } else if ahead {
        next.set(notice.then);
    }
}
