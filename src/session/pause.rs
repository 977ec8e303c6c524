//! The pause screen: resume, restart the trial, or back to the menu (the trial in flight is
//! recorded as `aborted`); also where the game waits when the driving pad is unplugged.

use super::Screen;
use super::main_menu::Menu;
use super::menu_model::{ITEMS, Item};
use crate::bookkeeping::log::AbortCause;
use crate::bookkeeping::trial::{RunLog, abort_trial};
use crate::input::gamepad::{ActivePad, pad_pressed};
use crate::state::{ActiveCondition, TrialStart, TrialState};
use bevy::input::gamepad::{GamepadConnection, GamepadConnectionEvent};
use bevy::prelude::*;
use strum::VariantArray;

/// The pause menu.
#[derive(Resource, Debug, Clone)]
pub struct PauseMenu {
    pub cursor: usize,
    /// Why the game paused by itself (the pad was unplugged), if it did.
    pub reason: Option<String>,
    /// Its lines: all of them, or on a participant's page [`PARTICIPANT_ITEMS`].
    pub items: &'static [PauseItem],
}

impl Default for PauseMenu {
    fn default() -> Self {
        Self {
            cursor: 0,
            reason: None,
            items: PauseItem::VARIANTS,
        }
    }
}

/// A participant's page pauses with "Resume" only: restarting a trial or leaving the protocol
/// are the experimenter's.
pub const PARTICIPANT_ITEMS: &[PauseItem] = &[PauseItem::Resume];

/// The pause menu's lines, top to bottom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, strum::VariantArray)]
pub enum PauseItem {
    Resume,
    /// Fly the trial in flight again (recorded as `aborted`, `aborted_by = restart`).
    RestartTrial,
    /// End the session here (the trial in flight recorded as `aborted`).
    BackToMenu,
}

impl PauseItem {
    pub fn label(self) -> &'static str {
        match self {
            PauseItem::Resume => "Resume",
            PauseItem::RestartTrial => "Restart trial",
            PauseItem::BackToMenu => "Back to menu",
        }
    }
}

impl PauseMenu {
    /// The pause menu as it opens, on a participant's page or not.
    pub fn for_page(page: bool) -> Self {
        Self {
            items: if page {
                PARTICIPANT_ITEMS
            } else {
                PauseItem::VARIANTS
            },
            ..Self::default()
        }
    }

    /// The line under the cursor.
    pub fn item(&self) -> PauseItem {
        self.items[self.cursor.min(self.items.len() - 1)]
    }
}

pub struct PausePlugin;

impl Plugin for PausePlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<PauseMenu>()
            .add_systems(
                PreUpdate,
                pause_on_unplug.after(crate::input::gamepad::track_pads),
            )
            .add_systems(
                Update,
                pause_keys
                    .run_if(in_state(Screen::Paused))
                    .in_set(crate::schedule::FrameSet::Screens),
            );
    }
}

/// Unplugging the driving pad mid-flight pauses with a message; plugging one back resumes.
fn pause_on_unplug(
    mut events: MessageReader<GamepadConnectionEvent>,
    active: Res<ActivePad>,
    screen: Res<State<Screen>>,
    mut next: ResMut<NextState<Screen>>,
    mut pause: ResMut<PauseMenu>,
    page: Option<Res<super::ParticipantPage>>,
) {
    for ev in events.read() {
        match &ev.connection {
            GamepadConnection::Connected { .. } => {
                if *screen.get() == Screen::Paused && pause.reason.is_some() && active.0.is_some() {
                    pause.reason = None;
                    next.set(Screen::Playing);
                }
            }
            GamepadConnection::Disconnected => {
                if active.0.is_none() && *screen.get() == Screen::Playing {
                    *pause = PauseMenu {
                        cursor: 0,
                        reason: Some("The gamepad was unplugged: plug it back in to resume".into()),
                        items: PauseMenu::for_page(page.is_some()).items,
                    };
                    next.set(Screen::Paused);
                }
            }
        }
    }
}

/// What the pause screen's keys and buttons do.
#[derive(bevy::ecs::system::SystemParam)]
struct Leave<'w, 's> {
    lander: Single<
        'w,
        's,
        (
            &'static mut TrialState,
            &'static mut RunLog,
            &'static ActiveCondition,
            Option<&'static TrialStart>,
        ),
    >,
    menu: ResMut<'w, Menu>,
}

fn pause_keys(
    keys: Res<ButtonInput<KeyCode>>,
    held: Res<super::held::HeldAcross>,
    pads: Query<(Entity, &Gamepad)>,
    active: Res<ActivePad>,
    mut pause: ResMut<PauseMenu>,
    mut next: ResMut<NextState<Screen>>,
    mut leave: Leave,
) {
    let n = pause.items.len();
    let pressed =
        |k: KeyCode, b: GamepadButton| held.fresh(&keys, k) || pad_pressed(&pads, &active, b);
    if pressed(KeyCode::ArrowUp, GamepadButton::DPadUp) {
        pause.cursor = (pause.cursor + n - 1) % n;
    }
    if pressed(KeyCode::ArrowDown, GamepadButton::DPadDown) {
        pause.cursor = (pause.cursor + 1) % n;
    }
    let resume = pressed(KeyCode::Escape, GamepadButton::Start);
    let choose = pressed(KeyCode::Enter, GamepadButton::South);
    if resume && pause.reason.is_none() {
        next.set(Screen::Playing);
        return;
    }
    if !choose {
        return;
    }
    let l = &mut leave;
    let cause = match pause.item() {
        PauseItem::Resume => {
            if pause.reason.is_none() || active.0.is_some() || pads.is_empty() {
                pause.reason = None;
                next.set(Screen::Playing);
            }
            return;
        }
        PauseItem::RestartTrial => AbortCause::Restart,
        PauseItem::BackToMenu => AbortCause::Menu,
    };
    let (trial, log, condition, start) = &mut *l.lander;
    abort_trial(trial, log, condition, *start, cause);
    match cause {
        AbortCause::Restart => {
            pause.reason = None;
            next.set(Screen::Playing);
        }
        _ => {
            let m = &mut l.menu.0;
            m.message = Some("Back in the menu: the trial was recorded as aborted".into());
            m.cursor = m.cursor.min(ITEMS.len() - 1);
            if m.item() != Item::FreePlay && m.item() != Item::Protocol {
                m.cursor = ITEMS.iter().position(|i| *i == Item::FreePlay).unwrap_or(0);
            }
            next.set(Screen::Menu);
        }
    }
}
